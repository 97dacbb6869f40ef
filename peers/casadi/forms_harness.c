/* Per-call times of case1's derivative and Jacobian through the C ABI, in one run: the
 * generated code's forms (the no_std probe's exports: the default derivative, the block form
 * the cost model chooses, and the straight-line, dense and table forms; the Jacobian's copy of
 * A_VALUES) against CasADi's generated C, and a floor for any Jacobian: storing its bytes.
 * Every function sits in a separate object (the probe's static library, CasADi's rhs.o), so nothing is inlined
 * into the timing loop on either side; an empty asm with a memory clobber after each call keeps
 * inputs and outputs live. Built and run by peers/casadi/forms.sh, once against the probe built
 * for the baseline x86-64 target and once against it built with -C target-cpu=native.
 * Prints one line per function: minimum and median ns per call over the samples, which are
 * taken in interleaved rounds (each round one batch of every function).
 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "rhs.h"
#include "input.h"
#include "timing.h"

void probe_case1_derivative(double t, const double *x, double *dx);
void probe_dense_case1_derivative(double t, const double *x, double *dx);
void probe_tables_case1_derivative(double t, const double *x, double *dx);
void probe_straight_case1_derivative(double t, const double *x, double *dx);
void probe_case1_jacobian(const double *x, double *jac);


static const casadi_real *arg[8];
static casadi_real *res[8];
static casadi_int iw[64];
static casadi_real w[4096];
static double dx[N], jac[JAC_NNZ];

static void cas_rhs(void) { arg[0] = X; res[0] = dx; rhs(arg, res, iw, w, 0); }
static void cas_jac(void) { arg[0] = X; res[0] = jac; jac_rhs(arg, res, iw, w, 0); }
static void gen_default(void) { probe_case1_derivative(0.0, X, dx); }
static void gen_straight(void) { probe_straight_case1_derivative(0.0, X, dx); }
static void gen_dense(void) { probe_dense_case1_derivative(0.0, X, dx); }
static void gen_tables(void) { probe_tables_case1_derivative(0.0, X, dx); }
static void gen_jac(void) { probe_case1_jacobian(X, jac); }
/* The least any Jacobian function can do: store JAC_NNZ doubles (here one value, with the
 * widest stores the compiler has for -march=native, no loads). Not a contender: the floor. */
__attribute__((noinline)) static void store_floor(void) {
    for (int i = 0; i < JAC_NNZ; i++) jac[i] = 1.0;
}

/* One batch of `calls` consecutive calls of f, in seconds per call. */
static double batch(void (*f)(void), long calls) {
    double t0 = now();
    for (long k = 0; k < calls; k++) {
        f();
        __asm__ volatile("" : : "r"(dx), "r"(jac), "r"(X) : "memory");
    }
    return (now() - t0) / (double)calls;
}

#define NFN 8
static const char *names[NFN] = {
    "derivative, CasADi", "derivative, bgdsl default (blocks)",
    "derivative, bgdsl straight-line", "derivative, bgdsl dense", "derivative, bgdsl tables",
    "Jacobian, CasADi", "Jacobian, bgdsl (copy of A_VALUES)", "floor: storing JAC_NNZ doubles",
};
static void (*fns[NFN])(void) = {
    cas_rhs, gen_default, gen_straight, gen_dense, gen_tables, cas_jac, gen_jac, store_floor,
};

/* Interleaved: each round times one batch of every function in turn, so a burst of load from
 * elsewhere on a shared machine falls on all of them alike, not on one function's window.
 * Prints the minimum and the median over the rounds. */
static void time_all(long samples, long calls) {
    double *t = malloc((size_t)(samples * NFN) * sizeof(double));
    for (int f = 0; f < NFN; f++) batch(fns[f], calls);
    for (long s = 0; s < samples; s++)
        for (int f = 0; f < NFN; f++) t[f * samples + s] = batch(fns[f], calls);
    for (int f = 0; f < NFN; f++) {
        double *tf = t + f * samples;
        qsort(tf, (size_t)samples, sizeof(double), cmp);
        printf("| %s | %.1f | %.1f |\n", names[f], tf[0] * 1e9, tf[samples / 2] * 1e9);
    }
    free(t);
}

int main(int argc, char **argv) {
    long samples = argc > 1 ? atol(argv[1]) : 200;
    long calls = argc > 2 ? atol(argv[2]) : 2000;
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    rhs_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    if (sz_iw > 64 || sz_w > 4096) return 2;
    jac_rhs_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    if (sz_iw > 64 || sz_w > 4096) return 2;
    /* The same rates from both sides (max-norm relative 1e-12), before any timing. */
    double ref[N], scale = 0.0, diff = 0.0;
    cas_rhs();
    for (int i = 0; i < N; i++) ref[i] = dx[i];
    void (*forms[4])(void) = {gen_default, gen_straight, gen_dense, gen_tables};
    for (int f = 0; f < 4; f++) {
        forms[f]();
        for (int i = 0; i < N; i++) {
            double a = ref[i] < 0 ? -ref[i] : ref[i], d = dx[i] - ref[i];
            if (a > scale) scale = a;
            if (d < 0) d = -d;
            if (d > diff) diff = d;
        }
    }
    if (!(diff <= 1e-12 * scale)) { fprintf(stderr, "derivatives disagree: %g\n", diff); return 1; }
    printf("| function | min ns | median ns |\n| --- | ---: | ---: |\n");
    time_all(samples, calls);
    return 0;
}
