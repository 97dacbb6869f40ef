/* Links the probe's derivatives into a program; run by .ci/no_std_probe.sh. */
#include <stdio.h>
void probe_case1_derivative(double t, const double *x, double *dx);
void probe_case3_undamped_derivative(double t, const double *x, double *dx);
void probe_case3_damped_derivative(double t, const double *x, double *dx);
void probe_case4_derivative(double t, const double *x, double *dx);
void probe_case5_derivative(double t, const double *x, double *dx);
void probe_tables_case1_derivative(double t, const double *x, double *dx);
void probe_dense_case1_derivative(double t, const double *x, double *dx);
void probe_straight_case1_derivative(double t, const double *x, double *dx);
void probe_case1_jacobian(const double *x, double *jac);
double probe_tables_case1_energy(const double *x);
void probe_case1_exact_step(double *x);
double probe_case1_modal(double *x, double *z, unsigned long i);
double probe_case3_undamped_modal_error(void);
void probe_two_mass_time_derivative(double t, const double *x, double *dfdt);
void probe_f32_case1_derivative(float t, const float *x, float *dx);
void probe_f32_case1_exact_step(float *x);
float probe_controller_run(unsigned samples);


int main(void) {
    double x[56] = {0}, dx[56];
    probe_case1_derivative(0.0, x, dx);
    probe_case3_undamped_derivative(0.0, x, dx);
    probe_case3_damped_derivative(0.0, x, dx);
    probe_case4_derivative(0.0, x, dx);
    probe_case5_derivative(0.0, x, dx);
    probe_tables_case1_derivative(0.0, x, dx);
    double y[56] = {0};
    probe_case1_exact_step(y);
    if (y[55] >= 0.0 && y[27] >= 0.0) return 1; /* the load pushes r4 down */
    if (probe_tables_case1_energy(x) != 0.0) return 1;
    /* The modal step from rest reaches the same state as the exact step (max-norm relative). */
    double xm[56] = {0}, zm[56];
    double s21 = probe_case1_modal(xm, zm, 21);
    double scale = 0.0, diff = 0.0;
    for (int i = 0; i < 56; i++) {
        double a = y[i] < 0.0 ? -y[i] : y[i], d = xm[i] - y[i];
        if (a > scale) scale = a;
        if (d < 0.0) d = -d;
        if (d > diff) diff = d;
    }
    if (!(diff <= 1e-12 * scale) || s21 != xm[21] || probe_case1_modal(xm, zm, 56) != -1e300) return 1;
    /* The undamped scene's rotation blocks follow its exact step. */
    double eu = probe_case3_undamped_modal_error();
    printf("no_std probe: case3_undamped modal vs exact step, 10 steps: %g\n", eu);
    if (!(eu <= 1e-12)) return 1;
    /* At rest, case 1's only nonzero rate is r4's vertical momentum: the load, -0.01 N. */
    probe_case1_derivative(0.0, x, dx);
    double sum = 0.0;
    for (int i = 0; i < 56; i++) sum += dx[i];
    printf("no_std probe: sum of case1 dx at rest = %g\n", sum);
    if (!(sum > -0.0100001 && sum < -0.0099999)) return 1;
    /* The dense and straight-line forms give the same rates at a state off rest as the
     * default form (blocks: summed in another order, so to rounding). */
    double xs[56], d1[56], d2[56], d3[56], jac[286];
    for (int i = 0; i < 56; i++) xs[i] = 1e-3 * (double)((i * 7) % 11 - 5);
    probe_case1_derivative(0.0, xs, d1);
    probe_dense_case1_derivative(0.0, xs, d2);
    probe_straight_case1_derivative(0.0, xs, d3);
    for (int i = 0; i < 56; i++) {
        double d = d1[i] - d2[i], e = d1[i] - d3[i];
        if (d < -1e-15 || d > 1e-15 || e < -1e-15 || e > 1e-15) return 1;
    }
    /* The Jacobian's nonzeros: dq = M^-1 p, so 100 (1 / 0.01 kg) among them. */
    probe_case1_jacobian(xs, jac);
    int hundreds = 0;
    for (int i = 0; i < 286; i++) hundreds += jac[i] == 100.0;
    if (hundreds != 28) return 1;
    /* The two-mass model's time derivative at t = 0: only the sine load's, 0.5 * 5 cos(0). */
    double x4[4] = {0}, dfdt[4];
    probe_two_mass_time_derivative(0.0, x4, dfdt);
    if (dfdt[2] != 2.5 || dfdt[0] != 0.0) return 1;
    /* The f32 scene: the same load, in single precision. */
    float xf[56] = {0}, dxf[56];
    probe_f32_case1_derivative(0.0f, xf, dxf);
    float sumf = 0.0f;
    for (int i = 0; i < 56; i++) sumf += dxf[i];
    probe_f32_case1_exact_step(xf);
    printf("no_std probe: sum of f32 case1 dx at rest = %g\n", sumf);
    /* The PI controller in the loop: r4.uy at its set-point, -0.2 mm, after 3 s at 1 kHz. */
    float held = probe_controller_run(3000);
    printf("no_std probe: controller loop holds r4.uy at %g m\n", held);
    if (!(held > -2.02e-4f && held < -1.98e-4f)) return 1;
    return (sumf > -0.0100001f && sumf < -0.0099999f && xf[55] + xf[27] < 0.0f) ? 0 : 1;
}
