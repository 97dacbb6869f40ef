//! The floating-point types a scene can be generated in: `f64` (the default, what every
//! integrator in [`crate::integrate`] runs in) and `f32` (for small targets whose FPU has no
//! double precision; see [`crate::integrate`]).
//!
//! Generated code is `no_std`, where `f64::sin` and friends do not exist, so the elementary
//! functions here forward to `libm` (its `f32` variants for `f32`).

use core::fmt::{Debug, Display};
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// A floating-point type a scene can be generated in: `f32` or `f64`.
///
/// # Example
///
/// ```
/// use bgdsl::Real;
///
/// fn hypot<T: Real>(a: T, b: T) -> T {
///     (a * a + b * b).sqrt()
/// }
/// assert_eq!(hypot(3.0f32, 4.0), 5.0);
/// assert_eq!(hypot(3.0f64, 4.0), 5.0);
/// assert_eq!(f32::from_f64(0.1), 0.1f32);
/// ```
pub trait Real:
    sealed::Sealed
    + Copy
    + Default
    + PartialOrd
    + Debug
    + Display
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Send
    + Sync
    + 'static
{
    /// `0`.
    const ZERO: Self;
    /// `1`.
    const ONE: Self;
    /// Not a number.
    const NAN: Self;
    /// `+inf`.
    const INFINITY: Self;
    /// `-inf`.
    const NEG_INFINITY: Self;
    /// The machine epsilon of the type.
    const EPSILON: Self;
    /// The type's name, `"f32"` or `"f64"`.
    const NAME: &'static str;

    /// `v` rounded to the nearest value of this type.
    fn from_f64(v: f64) -> Self;
    /// The value as an `f64` (exact).
    fn to_f64(self) -> f64;
    /// `n` as this type.
    fn from_usize(n: usize) -> Self;
    /// Neither NaN nor infinite.
    fn is_finite(self) -> bool;

    /// Square root.
    fn sqrt(self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Tangent.
    fn tan(self) -> Self;
    /// `e^x`.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// Hyperbolic sine.
    fn sinh(self) -> Self;
    /// Hyperbolic cosine.
    fn cosh(self) -> Self;
    /// Arc tangent.
    fn atan(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `self^y`.
    fn pow(self, y: Self) -> Self;
    /// The larger of the two (the other when one is NaN).
    fn max(self, y: Self) -> Self;
    /// The smaller of the two (the other when one is NaN).
    fn min(self, y: Self) -> Self;
    /// The largest value of this type below `self` (`self` itself for NaN and `-inf`): the
    /// left limit at a breakpoint, where a time function has already switched at `self`.
    fn next_down(self) -> Self;

    /// `s` itself when `Self` is `f64` (the integrators' bridge to their `f64` methods),
    /// else `None`. Not for use outside `bgdsl`.
    #[doc(hidden)]
    fn as_f64_slice(s: &[Self]) -> Option<&[f64]>;
    /// `s` itself when `Self` is `f64`, else `None`. Not for use outside `bgdsl`.
    #[doc(hidden)]
    fn as_f64_slice_mut(s: &mut [Self]) -> Option<&mut [f64]>;
    /// `s` itself when `Self` is `f64`, else `None`. Not for use outside `bgdsl`.
    #[doc(hidden)]
    fn from_f64_slice(s: &[f64]) -> Option<&[Self]>;
    /// `s` itself when `Self` is `f64`, else `None`. Not for use outside `bgdsl`.
    #[doc(hidden)]
    fn from_f64_slice_mut(s: &mut [f64]) -> Option<&mut [Self]>;
}

macro_rules! real_impl {
    ($t:ty, $name:literal, $($f:ident => $libm:ident),* ; pow => $pow:ident, max => $max:ident, min => $min:ident, bridge => $bridge:ident) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const NAN: Self = <$t>::NAN;
            const INFINITY: Self = <$t>::INFINITY;
            const NEG_INFINITY: Self = <$t>::NEG_INFINITY;
            const EPSILON: Self = <$t>::EPSILON;
            const NAME: &'static str = $name;

            #[inline]
            fn from_f64(v: f64) -> Self {
                v as $t
            }
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline]
            fn from_usize(n: usize) -> Self {
                n as $t
            }
            #[inline]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            $(
                #[inline]
                fn $f(self) -> Self {
                    libm::$libm(self)
                }
            )*
            #[inline]
            fn pow(self, y: Self) -> Self {
                libm::$pow(self, y)
            }
            #[inline]
            fn max(self, y: Self) -> Self {
                libm::$max(self, y)
            }
            #[inline]
            fn min(self, y: Self) -> Self {
                libm::$min(self, y)
            }
            #[inline]
            fn next_down(self) -> Self {
                <$t>::next_down(self)
            }
            $bridge!();
        }
    };
}

/// The `f64` bridge of `f64`: the identity.
macro_rules! bridge_f64 {
    () => {
        #[inline]
        fn as_f64_slice(s: &[Self]) -> Option<&[f64]> {
            Some(s)
        }
        #[inline]
        fn as_f64_slice_mut(s: &mut [Self]) -> Option<&mut [f64]> {
            Some(s)
        }
        #[inline]
        fn from_f64_slice(s: &[f64]) -> Option<&[Self]> {
            Some(s)
        }
        #[inline]
        fn from_f64_slice_mut(s: &mut [f64]) -> Option<&mut [Self]> {
            Some(s)
        }
    };
}

/// The `f64` bridge of `f32`: none (the `f64`-only methods are refused before they run).
macro_rules! bridge_none {
    () => {
        #[inline]
        fn as_f64_slice(_: &[Self]) -> Option<&[f64]> {
            None
        }
        #[inline]
        fn as_f64_slice_mut(_: &mut [Self]) -> Option<&mut [f64]> {
            None
        }
        #[inline]
        fn from_f64_slice(_: &[f64]) -> Option<&[Self]> {
            None
        }
        #[inline]
        fn from_f64_slice_mut(_: &mut [f64]) -> Option<&mut [Self]> {
            None
        }
    };
}

real_impl!(f64, "f64",
    sqrt => sqrt, sin => sin, cos => cos, tan => tan, exp => exp, ln => log, tanh => tanh,
    sinh => sinh, cosh => cosh, atan => atan, abs => fabs;
    pow => pow, max => fmax, min => fmin, bridge => bridge_f64);
real_impl!(f32, "f32",
    sqrt => sqrtf, sin => sinf, cos => cosf, tan => tanf, exp => expf, ln => logf, tanh => tanhf,
    sinh => sinhf, cosh => coshf, atan => atanf, abs => fabsf;
    pow => powf, max => fmaxf, min => fminf, bridge => bridge_none);

#[cfg(test)]
mod tests {
    use super::Real;

    #[test]
    fn both_types_agree_with_libm_and_round_on_conversion() {
        assert_eq!(Real::sin(0.5f64), libm::sin(0.5));
        assert_eq!(Real::sin(0.5f32), libm::sinf(0.5));
        assert_eq!(f32::from_f64(1.0 + 1e-12), 1.0f32);
        assert_eq!(Real::to_f64(0.1f32), 0.1f32 as f64);
        assert!(!Real::is_finite(f32::from_f64(1e300)), "overflow to inf");
        assert_eq!(<f32 as Real>::NAME, "f32");
    }
}
