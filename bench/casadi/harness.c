/* Times CasADi's generated W1 function with the method of examples/time_w1.rs: parameters
 * varied as workloads::w1_params, the minimum over R repetitions of (elapsed / N) at each
 * of 16 placements (stack and output buffers moved by 0, 256, ..., 3840 bytes), reported as
 * the median over placements with the range, in ns. Usage: casadi_w1 [N [R]]
 * (defaults 100000 and 5). */
#include <alloca.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef double casadi_real;
typedef long long int casadi_int;
int w1(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int w1_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w);

#define OFFSETS 16
#define STEP 256
#define PLANT 576 /* doubles: A 144, B1 72, B2 72, C 144, D1 72, D2 72 */

static double buffer[PLANT + OFFSETS * STEP / sizeof(double)];

static double now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e9 + t.tv_nsec;
}

/* N evaluations into the plant at `out`; ns per evaluation. */
__attribute__((noinline)) static double run(long n, double* out, casadi_int* iw, casadi_real* w) {
    double p[14];
    const casadi_real* arg[1] = {p};
    casadi_real* res[6] = {out, out + 144, out + 216, out + 288, out + 432, out + 504};
    double t0 = now_ns();
    for (long i = 0; i < n; i++) {
        double d = (double)(i % 64) * 1e-4;
        p[0] = 25.0 + d; p[1] = 0.55 + d; p[2] = 0.60 - d; p[3] = 0.95 + 0.5 * d;
        p[4] = 0.010 + 0.1 * d; p[5] = -0.020 - 0.1 * d; p[6] = 0.015 + 0.2 * d;
        p[7] = 0.010 + 0.01 * d; p[8] = -0.005 - 0.01 * d; p[9] = 0.080 + 0.02 * d;
        p[10] = 1.0 + d; p[11] = 1.0 - d; p[12] = 1.0 + 2.0 * d; p[13] = 1.0 - 2.0 * d;
        w1(arg, res, iw, w, 0);
        __asm__ volatile("" : : "g"(out) : "memory");
    }
    return (now_ns() - t0) / n;
}

/* One run with the stack moved down by k * STEP bytes and the plant at byte k * STEP of
 * the buffer. */
__attribute__((noinline)) static double at_offset(int k, long n, casadi_int* iw,
                                                  casadi_real* w) {
    volatile char* pad = alloca(k * STEP + 1);
    pad[0] = 0;
    return run(n, buffer + k * STEP / sizeof(double), iw, w);
}

static int by_value(const void* a, const void* b) {
    double x = *(const double*)a, y = *(const double*)b;
    return (x > y) - (x < y);
}

int main(int argc, char** argv) {
    long n = argc > 1 ? atol(argv[1]) : 100000;
    int reps = argc > 2 ? atoi(argv[2]) : 5;
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    w1_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    casadi_real* w = malloc(sizeof(casadi_real) * (sz_w + 1));
    casadi_int* iw = malloc(sizeof(casadi_int) * (sz_iw + 1));
    /* Repetitions go round all placements (as in time_w1.rs). */
    double per_offset[OFFSETS];
    for (int k = 0; k < OFFSETS; k++) per_offset[k] = 1e30;
    for (int r = 0; r < reps; r++) {
        for (int k = 0; k < OFFSETS; k++) {
            double per = at_offset(k, n, iw, w);
            if (per < per_offset[k]) per_offset[k] = per;
        }
    }
    qsort(per_offset, OFFSETS, sizeof(double), by_value);
    double median = (per_offset[OFFSETS / 2 - 1] + per_offset[OFFSETS / 2]) / 2.0;
    printf("casadi-c                 %.1f ns/eval (median of %d placements, range %.1f-%.1f; "
           "min of %d x %ld each)  [%g]\n",
           median, OFFSETS, per_offset[0], per_offset[OFFSETS - 1], reps, n,
           buffer[100] > 1e300 ? buffer[100] : 0.0);
    return 0;
}
