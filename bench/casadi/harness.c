/* Times CasADi's generated W1 function with the method of examples/time_w1.rs:
 * N evaluations per repetition, parameters varied as workloads::w1_params, the minimum
 * over R repetitions of (elapsed / N), in ns. */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef double casadi_real;
typedef long long int casadi_int;
int w1(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int w1_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w);

static double now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e9 + t.tv_nsec;
}

int main(int argc, char** argv) {
    long n = argc > 1 ? atol(argv[1]) : 200000;
    int reps = argc > 2 ? atoi(argv[2]) : 15;
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    w1_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    casadi_real* w = malloc(sizeof(casadi_real) * (sz_w + 1));
    casadi_int* iw = malloc(sizeof(casadi_int) * (sz_iw + 1));
    static double a[144], b1[72], b2[72], c[144], d1[72], d2[72];
    double p[14];
    const casadi_real* arg[1] = {p};
    casadi_real* res[6] = {a, b1, b2, c, d1, d2};
    double best = 1e30, sink = 0;
    for (int r = 0; r < reps; r++) {
        double t0 = now_ns();
        for (long i = 0; i < n; i++) {
            double d = (double)(i % 64) * 1e-4;
            p[0] = 25.0 + d; p[1] = 0.55 + d; p[2] = 0.60 - d; p[3] = 0.95 + 0.5 * d;
            p[4] = 0.010 + 0.1 * d; p[5] = -0.020 - 0.1 * d; p[6] = 0.015 + 0.2 * d;
            p[7] = 0.010 + 0.01 * d; p[8] = -0.005 - 0.01 * d; p[9] = 0.080 + 0.02 * d;
            p[10] = 1.0 + d; p[11] = 1.0 - d; p[12] = 1.0 + 2.0 * d; p[13] = 1.0 - 2.0 * d;
            w1(arg, res, iw, w, 0);
            __asm__ volatile("" : : "g"(a), "g"(b1), "g"(b2), "g"(c), "g"(d1), "g"(d2) : "memory");
        }
        double per = (now_ns() - t0) / n;
        if (per < best) best = per;
        sink += a[100];
    }
    printf("casadi-c  %.1f ns/eval (min of %d x %ld)  [%g]\n", best, reps, n, sink > 1e300 ? sink : 0.0);
    return 0;
}
