/* Hand-written DOPRI5 loop for the 7-DOF full car with four Spencer (modified Bouc-Wen)
 * MR dampers, anti-roll bars and lift-off tyres: the equations of docs/models.md §2, §3,
 * §10, written out by hand (no matrices), on the recorded road of export.py.
 *
 * The integrator mirrors what docs/scenarios.md ([simulation] dopri5), docs/models.md §6
 * and ridelab's Runner describe: Dormand-Prince 5(4) with FSAL, error norm the r.m.s. over
 * all 26 states of e_i / (atol + rtol max(|x_i|, |x_i,new|)), Hairer's PI controller
 * (beta 0.04, safety 0.9, step ratio in [0.2, 10], no growth right after a rejection),
 * Hairer's initial-step heuristic before the first step, 4th-order dense output. The
 * constant command is held and sampled every TS seconds (zero-order hold): every sample
 * instant and every road breakpoint ends an integration segment, where f is evaluated
 * afresh (the step-size controller's memory is kept). Tyre lift-off / touch-down
 * (contact force W + F_t crossing 0) is located by bisection on the dense output to
 * ~1e-13 s and the step is retaken to end on it, then the method restarts there.
 * Outputs (the 26 states and the three body accelerations, one f evaluation each) are
 * taken at t_k = k / output_rate, from the dense output inside a segment.
 *
 * Usage: mr_dopri5 PARAMS.txt ROAD.txt ROAD.f64 REPS [RTOL ATOL] [TRAJ_OUT.f64]
 * Prints one JSON line (median / min of REPS wall times of the whole run, clock_gettime
 * CLOCK_MONOTONIC; steps, rejected, rhs evaluations, events; final state; checksum).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "road.h"
#include "timing.h"

#define NC 4
#define NQ 7
#define NX 26
#define NOUT (NX + 3)

/* ---- model parameters (PARAMS.txt, written by export.py) ---- */
static double M_BODY, I_PITCH, I_ROLL;
static double CX[NC], CY[NC], MU[NC], KS[NC], KT[NC], CT[NC], W[NC];
static int LIFT;                      /* tyres can lift off */
static int NBAR, BAR_L[2], BAR_R[2];
static double BAR_K[2];
/* Spencer damper, force coefficients already multiplied by force_scale */
static double C0A, C0B, C1A, C1B, ALA, ALB, K0, K1, GAM, BET, AA, ETA, CMIN, CMAX;
static double CMD, TS, DUR, RATE, RTOL, ATOL, MAXSTEP;
static int NBRK;
static double BRK[64];
static road_t road;

typedef struct { long steps, rejected, rhs, events; } stats_t;
static stats_t st;

/* f(t, x) for the held command v. Also returns the three body accelerations in dx[7..9]. */
static void rhs(double t, const double *x, double v, double *dx) {
    double zr[NC], vr[NC];
    road_eval(&road, t, zr, vr);
    const double *q = x, *qd = x + NQ;
    double d[NC], dd[NC], f[NC], tire[NC];
    double vc = v < CMIN ? CMIN : (v > CMAX ? CMAX : v);
    for (int i = 0; i < NC; i++) {
        double zc = q[0] + CX[i] * q[1] + CY[i] * q[2];
        double zcd = qd[0] + CX[i] * qd[1] + CY[i] * qd[2];
        d[i] = zc - q[3 + i];
        dd[i] = zcd - qd[3 + i];
        const double *s = x + 2 * NQ + 3 * i;
        double z = s[0], y = s[1], u = s[2];
        double c0 = C0A + C0B * u, c1 = C1A + C1B * u, al = ALA + ALB * u;
        double yd = (al * z + c0 * dd[i] + K0 * (d[i] - y)) / (c0 + c1);
        double w = dd[i] - yd;
        double *r = dx + 2 * NQ + 3 * i;
        r[0] = -GAM * fabs(w) * z * fabs(z) - BET * w * (z * z) + AA * w; /* n = 2 */
        r[1] = yd;
        r[2] = ETA * (vc - u);
        f[i] = -KS[i] * d[i] - (c1 * yd + K1 * d[i]);
        double dyn = KT[i] * (zr[i] - q[3 + i]) + CT[i] * (vr[i] - qd[3 + i]);
        tire[i] = (LIFT && W[i] + dyn < 0.0) ? -W[i] : dyn;
    }
    for (int b = 0; b < NBAR; b++) {
        double fb = -BAR_K[b] * (d[BAR_L[b]] - d[BAR_R[b]]);
        f[BAR_L[b]] += fb;
        f[BAR_R[b]] -= fb;
    }
    double gh = 0.0, gp = 0.0, gr = 0.0;
    for (int i = 0; i < NC; i++) {
        gh += f[i];
        gp += CX[i] * f[i];
        gr += CY[i] * f[i];
        dx[NQ + 3 + i] = (-f[i] + tire[i]) / MU[i];
    }
    memcpy(dx, qd, NQ * sizeof(double));
    dx[NQ + 0] = gh / M_BODY;
    dx[NQ + 1] = gp / I_PITCH;
    dx[NQ + 2] = gr / I_ROLL;
}

/* Event functions: the tyre contact forces W + F_t (unclipped). */
static void events(double t, const double *x, double *g) {
    double zr[NC], vr[NC];
    road_eval(&road, t, zr, vr);
    for (int i = 0; i < NC; i++)
        g[i] = W[i] + KT[i] * (zr[i] - x[3 + i]) + CT[i] * (vr[i] - x[NQ + 3 + i]);
}

/* ---- DOPRI5 ---- */
static const double C2 = 1.0 / 5.0, C3 = 3.0 / 10.0, C4 = 4.0 / 5.0, C5 = 8.0 / 9.0;
static const double A21 = 1.0 / 5.0, A31 = 3.0 / 40.0, A32 = 9.0 / 40.0, A41 = 44.0 / 45.0,
                    A42 = -56.0 / 15.0, A43 = 32.0 / 9.0, A51 = 19372.0 / 6561.0,
                    A52 = -25360.0 / 2187.0, A53 = 64448.0 / 6561.0, A54 = -212.0 / 729.0,
                    A61 = 9017.0 / 3168.0, A62 = -355.0 / 33.0, A63 = 46732.0 / 5247.0,
                    A64 = 49.0 / 176.0, A65 = -5103.0 / 18656.0, A71 = 35.0 / 384.0,
                    A73 = 500.0 / 1113.0, A74 = 125.0 / 192.0, A75 = -2187.0 / 6784.0,
                    A76 = 11.0 / 84.0;
static const double E1 = 71.0 / 57600.0, E3 = -71.0 / 16695.0, E4 = 71.0 / 1920.0,
                    E5 = -17253.0 / 339200.0, E6 = 22.0 / 525.0, E7 = -1.0 / 40.0;
static const double D1 = -12715105075.0 / 11282082432.0, D3 = 87487479700.0 / 32700410799.0,
                    D4 = -10690763975.0 / 1880347072.0, D5 = 701980252875.0 / 199316789632.0,
                    D6 = -1453857185.0 / 822651844.0, D7 = 69997945.0 / 29380423.0;

static double K[7][NX], X1[NX], TMP[NX], RC[5][NX];
static double h_next, fac_old, d_t0, d_h;
static int rejected_flag;

static double scale(double a, double b) { return ATOL + RTOL * fmax(fabs(a), fabs(b)); }

static void start(double t, const double *x, double v) {
    rhs(t, x, v, K[0]);
    st.rhs++;
}

static double initial_step(double t, const double *x, double v) {
    double d0 = 0, d1 = 0;
    for (int i = 0; i < NX; i++) {
        double sk = scale(x[i], x[i]);
        d0 += (x[i] / sk) * (x[i] / sk);
        d1 += (K[0][i] / sk) * (K[0][i] / sk);
    }
    d0 = sqrt(d0 / NX);
    d1 = sqrt(d1 / NX);
    double h0 = (d0 < 1e-10 || d1 < 1e-10) ? 1e-6 : 0.01 * d0 / d1;
    h0 = fmin(h0, MAXSTEP);
    for (int i = 0; i < NX; i++) TMP[i] = x[i] + h0 * K[0][i];
    rhs(t + h0, TMP, v, K[1]);
    st.rhs++;
    double d2 = 0;
    for (int i = 0; i < NX; i++) {
        double sk = scale(x[i], x[i]);
        double e = (K[1][i] - K[0][i]) / sk;
        d2 += e * e;
    }
    d2 = sqrt(d2 / NX) / h0;
    double dm = fmax(d1, d2);
    double h1 = dm <= 1e-15 ? fmax(h0 * 1e-3, 1e-6) : pow(0.01 / dm, 0.2);
    return fmin(fmin(100.0 * h0, h1), MAXSTEP);
}

/* One attempt of size h from (t, x); on acceptance X1 holds the new state and RC the
 * dense-output coefficients. */
static int attempt(double t, const double *x, double v, double h) {
    double *k1 = K[0], *k2 = K[1], *k3 = K[2], *k4 = K[3], *k5 = K[4], *k6 = K[5], *k7 = K[6];
    for (int i = 0; i < NX; i++) TMP[i] = x[i] + h * A21 * k1[i];
    rhs(t + C2 * h, TMP, v, k2);
    for (int i = 0; i < NX; i++) TMP[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
    rhs(t + C3 * h, TMP, v, k3);
    for (int i = 0; i < NX; i++) TMP[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
    rhs(t + C4 * h, TMP, v, k4);
    for (int i = 0; i < NX; i++)
        TMP[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
    rhs(t + C5 * h, TMP, v, k5);
    for (int i = 0; i < NX; i++)
        TMP[i] = x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
    rhs(t + h, TMP, v, k6);
    for (int i = 0; i < NX; i++)
        X1[i] = x[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
    rhs(t + h, X1, v, k7);
    st.rhs += 6;
    double err = 0;
    for (int i = 0; i < NX; i++) {
        double e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        double sk = scale(x[i], X1[i]);
        err += (e / sk) * (e / sk);
    }
    err = sqrt(err / NX);
    double fac11 = pow(err, 0.2 - 0.75 * 0.04); /* Hairer's PI exponent 1/5 - 0.75 beta, as ridelab */
    if (err <= 1.0) {
        double fac = fac11 / pow(fac_old, 0.04) / 0.9;
        fac = fac < 0.1 ? 0.1 : (fac > 5.0 ? 5.0 : fac);
        if (rejected_flag) {
            fac = fmax(fac, 1.0);
            rejected_flag = 0;
        }
        h_next = h / fac;
        fac_old = fmax(err, 1e-4);
        d_t0 = t;
        d_h = h;
        for (int i = 0; i < NX; i++) {
            double y0 = x[i], y1 = X1[i], dy = y1 - y0, bspl = h * k1[i] - dy;
            RC[0][i] = y0;
            RC[1][i] = dy;
            RC[2][i] = bspl;
            RC[3][i] = dy - h * k7[i] - bspl;
            RC[4][i] = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
        return 1;
    }
    double shrink = isfinite(err) ? fmin(fac11 / 0.9, 10.0) : 10.0;
    h_next = h / fmax(shrink, 1.0);
    rejected_flag = 1;
    return 0;
}

static void dense(double t, double *out) {
    double th = d_h == 0.0 ? 1.0 : (t - d_t0) / d_h, th1 = 1.0 - th;
    for (int i = 0; i < NX; i++)
        out[i] = RC[0][i] + th * (RC[1][i] + th1 * (RC[2][i] + th * (RC[3][i] + th1 * RC[4][i])));
}

static int same(double a, double b) { return fabs(a - b) <= 1e-9 * fmax(fabs(a), 1.0); }

/* ---- the run ---- */
static double *OUT; /* nout x NOUT */
static long nout, kout;

static void record(double t, const double *x, double v) {
    double dx[NX];
    rhs(t, x, v, dx);
    st.rhs++;
    double *o = OUT + (size_t)kout * NOUT;
    memcpy(o, x, NX * sizeof(double));
    o[NX] = dx[NQ];
    o[NX + 1] = dx[NQ + 1];
    o[NX + 2] = dx[NQ + 2];
    kout++;
}

static double g_old[NC], g_new[NC], XS[NX];

/* Earliest sign change of an event function over [t0, t1], or -1. */
static double locate(double t0, double t1) {
    int crossed[NC], any = 0;
    for (int e = 0; e < NC; e++) {
        crossed[e] = (g_old[e] > 0.0) != (g_new[e] > 0.0);
        any |= crossed[e];
    }
    if (!any) return -1.0;
    double lo = t0, hi = t1, g[NC];
    for (int it = 0; it < 80; it++) {
        if (hi - lo <= 1e-13 * fmax(fabs(hi), 1.0)) break;
        double mid = 0.5 * (lo + hi);
        dense(mid, XS);
        events(mid, XS, g);
        int c = 0;
        for (int e = 0; e < NC; e++)
            if (crossed[e] && ((g[e] > 0.0) != (g_old[e] > 0.0))) c = 1;
        if (c) hi = mid; else lo = mid;
    }
    if (hi - t0 <= 1e-12 * fmax(fabs(t0), 1.0) || same(hi, t1)) return -1.0;
    return hi;
}

static int integrate_segment(double *tp, double *x, double v, double end) {
    double t = *tp;
    start(t, x, v);
    events(t, x, g_old);
    double cap = end;
    int fresh = 1;
    while (t < end && !same(t, end)) {
        if (fresh && h_next <= 0.0) h_next = initial_step(t, x, v);
        fresh = 0;
        double h = fmin(h_next, MAXSTEP), rest = cap - t;
        if (rest <= 1.01 * h) h = rest;
        if (same(t + h, cap) || t + h > cap) h = cap - t;
        if (!(h > 0.0) || h < 1e-14 * fmax(fabs(t), 1.0)) {
            fprintf(stderr, "step size underflow at t = %g\n", t);
            return 1;
        }
        if (!attempt(t, x, v, h)) {
            st.rejected++;
            continue;
        }
        double t1 = t + h;
        int landing = cap < end && same(t1, cap);
        if (!landing) {
            events(t1, X1, g_new);
            double te = locate(t, t1);
            if (te >= 0.0) {
                st.rejected++;
                cap = te;
                continue;
            }
        }
        while (kout < nout) {
            double ts = kout / RATE;
            if (ts > t1 || same(ts, end) || ts > end) break;
            dense(ts, XS);
            record(ts, XS, v);
        }
        /* commit: FSAL */
        memcpy(K[0], K[6], NX * sizeof(double));
        st.steps++;
        t = t1;
        memcpy(x, X1, NX * sizeof(double));
        for (int i = 0; i < NX; i++)
            if (!isfinite(x[i])) { fprintf(stderr, "diverged at t = %g\n", t); return 1; }
        if (landing) {
            st.events++;
            cap = end;
            start(t, x, v);
        }
        events(t, x, g_old);
    }
    *tp = t;
    return 0;
}

static int run(double *x) {
    memset(&st, 0, sizeof st);
    h_next = 0.0;
    fac_old = 1e-4;
    rejected_flag = 0;
    kout = 0;
    for (int i = 0; i < NX; i++) x[i] = 0.0;
    for (int i = 0; i < NC; i++) x[2 * NQ + 3 * i + 2] = CMIN; /* coil starts at command_min */
    double t = 0.0, v = CMD; /* the controller's first sample, at t = 0 */
    long next_sample = 1;
    int next_break = 0;
    record(0.0, x, v);
    double last = (nout - 1) / RATE;
    while (!same(t, last) && t < last) {
        while (next_break < NBRK && BRK[next_break] <= t + 1e-9 * fmax(fabs(t), 1.0)) next_break++;
        double end = last;
        if (next_sample * TS < end) end = next_sample * TS;
        if (next_break < NBRK && BRK[next_break] < end) end = BRK[next_break];
        if (integrate_segment(&t, x, v, end)) return 1;
        t = end;
        if (same(t, next_sample * TS)) {
            v = CMD; /* constant command: the sample holds the same value */
            next_sample++;
        }
        while (kout < nout && same(kout / RATE, t)) record(t, x, v);
    }
    return 0;
}

static int rd(FILE *f, const char *key, double *v, int n) {
    char name[64];
    if (fscanf(f, "%63s", name) != 1 || strcmp(name, key)) {
        fprintf(stderr, "params: expected %s\n", key);
        exit(1);
    }
    for (int i = 0; i < n; i++)
        if (fscanf(f, "%lf", &v[i]) != 1) { fprintf(stderr, "params: %s\n", key); exit(1); }
    return 0;
}

int main(int argc, char **argv) {
    if (argc < 5) {
        fprintf(stderr, "usage: %s PARAMS.txt ROAD.txt ROAD.f64 REPS [RTOL ATOL] [TRAJ.f64]\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[1], "r");
    if (!f) return 1;
    double b3[3], tmp[16];
    rd(f, "body", b3, 3); M_BODY = b3[0]; I_PITCH = b3[1]; I_ROLL = b3[2];
    for (int i = 0; i < NC; i++) {
        rd(f, "corner", tmp, 7);
        CX[i] = tmp[0]; CY[i] = tmp[1]; MU[i] = tmp[2]; KS[i] = tmp[3];
        KT[i] = tmp[4]; CT[i] = tmp[5]; W[i] = tmp[6];
    }
    rd(f, "lift_off", tmp, 1); LIFT = tmp[0] != 0.0;
    rd(f, "bars", tmp, 1); NBAR = (int)tmp[0];
    for (int b = 0; b < NBAR; b++) {
        rd(f, "bar", tmp, 3);
        BAR_L[b] = (int)tmp[0]; BAR_R[b] = (int)tmp[1]; BAR_K[b] = tmp[2];
    }
    rd(f, "spencer", tmp, 16);
    C0A = tmp[0]; C0B = tmp[1]; C1A = tmp[2]; C1B = tmp[3]; ALA = tmp[4]; ALB = tmp[5];
    K0 = tmp[6]; K1 = tmp[7]; GAM = tmp[8]; BET = tmp[9]; AA = tmp[10];
    if (tmp[11] != 2.0) { fprintf(stderr, "only n = 2 is written out\n"); return 1; }
    ETA = tmp[12]; CMIN = tmp[13]; CMAX = tmp[14]; CMD = tmp[15];
    rd(f, "run", tmp, 6);
    TS = tmp[0]; DUR = tmp[1]; RATE = tmp[2]; RTOL = tmp[3]; ATOL = tmp[4]; MAXSTEP = tmp[5];
    rd(f, "breakpoints", tmp, 1); NBRK = (int)tmp[0];
    if (NBRK > 64) return 1;
    rd(f, "t", BRK, NBRK);
    fclose(f);
    if (road_load(&road, argv[2], argv[3]) || road.nw != NC) { fprintf(stderr, "bad road\n"); return 1; }
    int reps = atoi(argv[4]);
    int a = 5;
    if (argc > 6) { RTOL = atof(argv[5]); ATOL = atof(argv[6]); a = 7; }
    nout = (long)floor(DUR * RATE + 1e-9) + 1;
    OUT = malloc(sizeof(double) * (size_t)nout * NOUT);
    double x[NX], *times = malloc(sizeof(double) * reps);
    for (int r = 0; r < reps; r++) {
        double t0 = now();
        if (run(x)) return 1;
        times[r] = now() - t0;
    }
    double sum = 0.0;
    for (size_t i = 0; i < (size_t)kout * NOUT; i++) sum += fabs(OUT[i]);
    if (argc > a) {
        FILE *o = fopen(argv[a], "wb");
        fwrite(OUT, sizeof(double), (size_t)kout * NOUT, o);
        fclose(o);
    }
    double tmin = times[0];
    for (int r = 0; r < reps; r++) if (times[r] < tmin) tmin = times[r];
    qsort(times, reps, sizeof(double), cmp);
    double med = reps % 2 ? times[reps / 2] : 0.5 * (times[reps / 2 - 1] + times[reps / 2]);
    printf("{\"median_s\": %.9g, \"min_s\": %.9g, \"reps\": %d, \"steps\": %ld, \"rejected\": %ld, "
           "\"rhs_evals\": %ld, \"events\": %ld, \"samples\": %ld, \"checksum\": %.17g, \"x_end\": [",
           med, tmin, reps, st.steps, st.rejected, st.rhs, st.events, kout, sum);
    for (int i = 0; i < NX; i++) printf("%s%.17g", i ? ", " : "", x[i]);
    printf("]}\n");
    return 0;
}
