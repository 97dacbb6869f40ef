//! Elementary functions for generated code, in the scene's precision ([`Real`]: `f64` or
//! `f32`). Generated code is `no_std`: `f64::sin` and friends live in `std`, so these forward to
//! `libm`. The run-time twin uses `std`'s; the two agree to within an ulp or so.

use crate::Real;

macro_rules! unary {
    ($($(#[$doc:meta])* $name:ident),*) => {
        $(
            $(#[$doc])*
            #[inline]
            pub fn $name<T: Real>(x: T) -> T {
                x.$name()
            }
        )*
    };
}

unary!(
    /// Square root.
    sqrt,
    /// Sine.
    sin,
    /// Cosine.
    cos,
    /// Tangent.
    tan,
    /// `e^x`.
    exp,
    /// Natural logarithm.
    ln,
    /// Hyperbolic tangent.
    tanh,
    /// Hyperbolic sine.
    sinh,
    /// Hyperbolic cosine.
    cosh,
    /// Arc tangent.
    atan,
    /// Absolute value.
    abs
);

/// `x^y`.
#[inline]
pub fn pow<T: Real>(x: T, y: T) -> T {
    x.pow(y)
}
/// The larger of the two (the other when one is NaN).
#[inline]
pub fn max<T: Real>(x: T, y: T) -> T {
    Real::max(x, y)
}
/// The smaller of the two (the other when one is NaN).
#[inline]
pub fn min<T: Real>(x: T, y: T) -> T {
    Real::min(x, y)
}
/// -1, 0 or 1 (NaN stays NaN).
#[inline]
pub fn sign<T: Real>(x: T) -> T {
    if x > T::ZERO {
        T::ONE
    } else if x < T::ZERO {
        -T::ONE
    } else {
        x
    }
}
/// The Heaviside step, `H(0) = 1`.
#[inline]
pub fn heaviside<T: Real>(x: T) -> T {
    if x >= T::ZERO { T::ONE } else { T::ZERO }
}
