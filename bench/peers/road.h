/* The recorded road of export.py: heights (m) and rates (m/s) under each wheel, sampled
 * every dt seconds from t = 0, read back by cubic Hermite interpolation in time (C1, the
 * same kind of interpolant ridelab uses on its own road grid).
 *
 * ROAD.txt: "NW N DT" (wheels, samples, sample interval in s).
 * ROAD.f64: N rows of 2*NW little-endian doubles: NW heights, then NW rates. */
#ifndef PEERS_ROAD_H
#define PEERS_ROAD_H
#include <stdio.h>
#include <stdlib.h>

typedef struct {
    int nw;
    long n;
    double dt, inv_dt;
    double *d; /* n x 2nw */
} road_t;

static int road_load(road_t *r, const char *meta, const char *data) {
    FILE *f = fopen(meta, "r");
    if (!f) return 1;
    if (fscanf(f, "%d %ld %lf", &r->nw, &r->n, &r->dt) != 3) { fclose(f); return 1; }
    fclose(f);
    r->inv_dt = 1.0 / r->dt;
    size_t cnt = (size_t)r->n * 2 * r->nw;
    r->d = malloc(sizeof(double) * cnt);
    f = fopen(data, "rb");
    if (!f) return 1;
    size_t got = fread(r->d, sizeof(double), cnt, f);
    fclose(f);
    return got != cnt;
}

/* Heights h[w] and rates v[w] of every wheel at time t. */
static inline void road_eval(const road_t *r, double t, double *h, double *v) {
    double s = t * r->inv_dt;
    long k = (long)s;
    if (k < 0) k = 0;
    if (k > r->n - 2) k = r->n - 2;
    double th = s - (double)k, dt = r->dt;
    double th2 = th * th, om = 1.0 - th;
    double h00 = (1.0 + 2.0 * th) * om * om, h10 = th * om * om;
    double h01 = th2 * (3.0 - 2.0 * th), h11 = th2 * (th - 1.0);
    double d00 = 6.0 * th2 - 6.0 * th, d10 = 3.0 * th2 - 4.0 * th + 1.0;
    double d11 = 3.0 * th2 - 2.0 * th;
    int nw = r->nw;
    const double *a = r->d + (size_t)k * 2 * nw, *b = a + 2 * nw;
    for (int w = 0; w < nw; w++) {
        double z0 = a[w], r0 = a[nw + w], z1 = b[w], r1 = b[nw + w];
        h[w] = h00 * z0 + h10 * dt * r0 + h01 * z1 + h11 * dt * r1;
        v[w] = d00 * (z0 - z1) * r->inv_dt + d10 * r0 + d11 * r1;
    }
}
#endif
