/* Times CasADi's generated C per call: the right-hand side f(x) = A x + c and its Jacobian.
 *
 * Compiled by peers/casadi/bench.py with `gcc -O3 -march=native` against `rhs.c` (the C that
 * CasADi generates, a separate object, so nothing is inlined or hoisted out of the loop) and
 * `input.h` (N, the state X, written by the script). Each sample times CALLS consecutive calls;
 * an empty asm statement with a memory clobber after every call keeps the input and outputs
 * live (the counterpart of Rust's black_box). Prints one JSON object: for each function the
 * minimum and median over the samples of the time per call, and the outputs for the check.
 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "rhs.h"
#include "input.h"
#include "timing.h"


typedef int (*casadi_fn)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
typedef int (*work_fn)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);

/* Times one function; writes its output into `out` (length `nout`). */
static void time_fn(const char *name, casadi_fn f, work_fn wf, casadi_real *out, long nout,
                    long samples, long calls, int last) {
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    wf(&sz_arg, &sz_res, &sz_iw, &sz_w);
    const casadi_real **arg = calloc((size_t)sz_arg + 1, sizeof(*arg));
    casadi_real **res = calloc((size_t)sz_res + 1, sizeof(*res));
    casadi_int *iw = calloc((size_t)sz_iw + 1, sizeof(*iw));
    casadi_real *w = calloc((size_t)sz_w + 1, sizeof(*w));
    double *t = malloc((size_t)samples * sizeof(double));
    arg[0] = X;
    res[0] = out;
    for (long k = 0; k < calls; k++) { /* warm-up */
        f(arg, res, iw, w, 0);
        __asm__ volatile("" : : "r"(out), "r"(X) : "memory");
    }
    for (long s = 0; s < samples; s++) {
        double t0 = now();
        for (long k = 0; k < calls; k++) {
            f(arg, res, iw, w, 0);
            __asm__ volatile("" : : "r"(out), "r"(X) : "memory");
        }
        t[s] = (now() - t0) / (double)calls;
    }
    qsort(t, (size_t)samples, sizeof(double), cmp);
    printf("\"%s\": {\"min_s\": %.6e, \"median_s\": %.6e, \"samples\": %ld, \"calls\": %ld, \"out\": [",
           name, t[0], t[samples / 2], samples, calls);
    for (long i = 0; i < nout; i++) printf("%s%.17g", i ? ", " : "", out[i]);
    printf("]}%s\n", last ? "" : ",");
    free(arg); free(res); free(iw); free(w); free(t);
}

int main(int argc, char **argv) {
    long samples = argc > 1 ? atol(argv[1]) : 200;
    long calls = argc > 2 ? atol(argv[2]) : 1000;
    static casadi_real dx[N];
    static casadi_real jac[JAC_NNZ];
    printf("{");
    time_fn("derivative", rhs, rhs_work, dx, N, samples, calls, 0);
    time_fn("jacobian", jac_rhs, jac_rhs_work, jac, JAC_NNZ, samples, calls, 1);
    printf("}\n");
    return 0;
}
