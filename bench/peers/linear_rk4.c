/* Hand-written classical RK4 loop for the linear full car, x' = A x + B u(t).
 *
 * Reads the model exported by export.py (A, B as whitespace-separated text) and the
 * recorded road (heights and rates under each wheel, sampled at a fixed rate, read by
 * cubic Hermite interpolation, as ridelab reads its own road grid). Fixed step h, from
 * t = 0 to the duration; the states after every step are stored in memory (states only,
 * no other channel), which is the same output as ridelab with [output] limited to the
 * states at 1 kHz when h = 1 ms.
 *
 * Usage: linear_rk4 MODEL.txt ROAD.txt ROAD.f64 STEP DURATION REPS [TRAJ_OUT.f64]
 * Prints one JSON line: median / min wall time over REPS (clock_gettime, CLOCK_MONOTONIC,
 * the integration loop only, not file reading), the final state and a checksum.
 * A dense matrix-vector product is used, as the peer is "the same A, B", not a
 * re-derivation of the model.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "road.h"
#include "timing.h"

static int N, M;          /* states, inputs */
static double *A, *B;     /* row-major N x N, N x M */
static road_t road;

static void rhs(double t, const double *x, double *dx, double *u) {
    road_eval(&road, t, u, u + road.nw);
    for (int i = 0; i < N; i++) {
        const double *a = A + (size_t)i * N, *b = B + (size_t)i * M;
        double s = 0.0;
        for (int j = 0; j < N; j++) s += a[j] * x[j];
        for (int j = 0; j < M; j++) s += b[j] * u[j];
        dx[i] = s;
    }
}

int main(int argc, char **argv) {
    if (argc < 7) {
        fprintf(stderr, "usage: %s MODEL.txt ROAD.txt ROAD.f64 STEP DURATION REPS [TRAJ.f64]\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[1], "r");
    if (!f || fscanf(f, "%d %d", &N, &M) != 2) { fprintf(stderr, "bad model\n"); return 1; }
    A = malloc(sizeof(double) * N * N);
    B = malloc(sizeof(double) * N * M);
    for (int i = 0; i < N * N; i++) if (fscanf(f, "%lf", &A[i]) != 1) return 1;
    for (int i = 0; i < N * M; i++) if (fscanf(f, "%lf", &B[i]) != 1) return 1;
    fclose(f);
    if (road_load(&road, argv[2], argv[3]) || 2 * road.nw != M) { fprintf(stderr, "bad road\n"); return 1; }
    double h = atof(argv[4]), dur = atof(argv[5]);
    int reps = atoi(argv[6]);
    long nsteps = lround(dur / h);
    double *traj = malloc(sizeof(double) * (size_t)(nsteps + 1) * N);
    double *x = calloc(N, sizeof(double)), *k1 = malloc(N * sizeof(double)),
           *k2 = malloc(N * sizeof(double)), *k3 = malloc(N * sizeof(double)),
           *k4 = malloc(N * sizeof(double)), *tmp = malloc(N * sizeof(double)),
           *u = malloc(M * sizeof(double));
    double *times = malloc(sizeof(double) * reps);
    for (int r = 0; r < reps; r++) {
        double t0 = now();
        memset(x, 0, N * sizeof(double));
        memcpy(traj, x, N * sizeof(double));
        for (long s = 0; s < nsteps; s++) {
            double t = s * h;
            rhs(t, x, k1, u);
            for (int i = 0; i < N; i++) tmp[i] = x[i] + 0.5 * h * k1[i];
            rhs(t + 0.5 * h, tmp, k2, u);
            for (int i = 0; i < N; i++) tmp[i] = x[i] + 0.5 * h * k2[i];
            rhs(t + 0.5 * h, tmp, k3, u);
            for (int i = 0; i < N; i++) tmp[i] = x[i] + h * k3[i];
            rhs(t + h, tmp, k4, u);
            for (int i = 0; i < N; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            memcpy(traj + (size_t)(s + 1) * N, x, N * sizeof(double));
        }
        times[r] = now() - t0;
    }
    double sum = 0.0;
    for (size_t i = 0; i < (size_t)(nsteps + 1) * N; i++) sum += fabs(traj[i]);
    if (argc > 7) {
        FILE *o = fopen(argv[7], "wb");
        fwrite(traj, sizeof(double), (size_t)(nsteps + 1) * N, o);
        fclose(o);
    }
    double tmin = times[0];
    for (int r = 0; r < reps; r++) if (times[r] < tmin) tmin = times[r];
    qsort(times, reps, sizeof(double), cmp);
    double med = reps % 2 ? times[reps / 2] : 0.5 * (times[reps / 2 - 1] + times[reps / 2]);
    printf("{\"median_s\": %.9g, \"min_s\": %.9g, \"reps\": %d, \"steps\": %ld, \"rhs_evals\": %ld, \"checksum\": %.17g, \"x_end\": [",
           med, tmin, reps, nsteps, 4 * nsteps, sum);
    for (int i = 0; i < N; i++) printf("%s%.17g", i ? ", " : "", x[i]);
    printf("]}\n");
    return 0;
}
