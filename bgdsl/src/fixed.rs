//! The step kernels that run in any precision, `f32` or `f64`: one classical Runge-Kutta
//! step and one velocity-Verlet step, shared by the stepper's `rk4` and `verlet` in both
//! precisions so that they round alike.
//!
//! A scene generated in `f32` (`bgsim generate --precision f32`, or `precision = f32` in the
//! `model!` macro) implements `System<f32>`; [`crate::integrate::Integrator`] and
//! [`crate::integrate::integrate`] run it with `f32` states, `f32` arithmetic and
//! caller-provided `f32` workspace with `rk4`, `verlet` and `exact` (the compile-time step
//! map), as a microcontroller without a double-precision FPU would.

use crate::{Real, StateKind};

/// One classical Runge-Kutta step of `f` from `(t, x)`; `k` holds `k1 .. k4` and a scratch
/// state. Inlined, so that the slice lengths of a generated scene are constants to the
/// compiler where `f` converts them to arrays (no panic path).
#[inline(always)]
pub(crate) fn rk4_step<T: Real>(
    mut f: impl FnMut(T, &[T], &mut [T]),
    t: T,
    h: T,
    x: &mut [T],
    k: &mut [&mut [T]; 5],
) {
    let [k1, k2, k3, k4, tmp] = k;
    let half = T::from_f64(0.5) * h;
    let axpy = |out: &mut [T], x: &[T], c: T, k: &[T]| {
        for ((o, x), k) in out.iter_mut().zip(x).zip(k) {
            *o = *x + c * *k;
        }
    };
    f(t, x, k1);
    axpy(tmp, x, half, k1);
    f(t + half, tmp, k2);
    axpy(tmp, x, half, k2);
    f(t + half, tmp, k3);
    axpy(tmp, x, h, k3);
    f(t + h, tmp, k4);
    let (two, sixth) = (T::from_f64(2.0), h / T::from_f64(6.0));
    for ((((x, a), b), c), d) in x.iter_mut().zip(&**k1).zip(&**k2).zip(&**k3).zip(&**k4) {
        *x += sixth * (*a + two * (*b + *c) + *d);
    }
}

/// One velocity-Verlet step (half kick, drift, half kick) of `f` from `(t, x)`; `fbuf` holds
/// `f` at the current point when `cached`. Inlined, as [`rk4_step`].
#[inline(always)]
pub(crate) fn verlet_step<T: Real>(
    mut f: impl FnMut(T, &[T], &mut [T]),
    kind: impl Fn(usize) -> StateKind,
    t: T,
    h: T,
    x: &mut [T],
    fbuf: &mut [T],
    cached: &mut bool,
) {
    let half = T::from_f64(0.5) * h;
    let kick = |x: &mut [T], f: &[T]| {
        for (i, (x, f)) in x.iter_mut().zip(f).enumerate() {
            if kind(i) == StateKind::Momentum {
                *x += half * *f;
            }
        }
    };
    if !*cached {
        f(t, x, fbuf);
    }
    kick(x, fbuf);
    f(t + half, x, fbuf);
    for (i, (x, f)) in x.iter_mut().zip(&*fbuf).enumerate() {
        if kind(i) == StateKind::Displacement {
            *x += h * *f;
        }
    }
    f(t + h, x, fbuf);
    kick(x, fbuf);
    *cached = true;
}
