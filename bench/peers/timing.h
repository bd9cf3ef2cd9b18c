/* What both C peers time with: a monotonic clock (s) and the comparison for qsort that
 * takes the median of the repetitions. */
#ifndef PEERS_TIMING_H
#define PEERS_TIMING_H
#include <time.h>

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmp(const void *a, const void *b) {
    double d = *(const double *)a - *(const double *)b;
    return (d > 0) - (d < 0);
}
#endif
