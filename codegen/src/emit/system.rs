//! The scene's `Scene` struct and its `::bgdsl::GeneratedScene` impls: the scene's functions
//! on slices, which `bgdsl` turns into a `System` with one blanket impl (so the text carries
//! no copy of the `System` methods); and, for a non-autonomous scene, `time_derivative`.

use super::{Precision, body};
use crate::equations::SceneEquations;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// `INFO`, the struct `Scene` and its `GeneratedScene` impls: one in the scene's precision and,
/// for an `f32` scene, one in `f64` (arguments rounded to `f32`, results widened, no exact
/// step map: `exact` discretizes at run time), so every `f64` integrator drives the `f32`
/// arithmetic. `exact_map` is the body of `GeneratedScene::exact_map`, if the scene has one;
/// `constrained`: the scene has admissibility constraints ([`constraint_items`]).
pub(crate) fn scene_impls(
    precision: Precision,
    autonomous: bool,
    exact_map: TokenStream,
    constrained: bool,
) -> TokenStream {
    let flags = Flags {
        autonomous,
        constrained,
    };
    let native = impl_for(quote!(Scalar), false, flags, exact_map);
    let widened = match precision {
        Precision::F64 => quote!(),
        Precision::F32 => {
            let i = impl_for(quote!(f64), true, flags, quote!());
            quote! {
                /// The `f32` scene for the `f64` integrators: arguments rounded to `f32`,
                /// results widened (no exact step map: `exact` discretizes at run time).
                #i
            }
        }
    };
    quote! {
        /// The scene's names, Jacobian pattern and flags, for `::bgdsl::GeneratedScene`.
        pub const INFO: ::bgdsl::SceneInfo = ::bgdsl::SceneInfo {
            state_names: &STATE_NAMES,
            state_kinds: &STATE_KINDS,
            input_names: &INPUT_NAMES,
            output_names: &OUTPUT_NAMES,
            jac_rows: &JAC_ROWS,
            jac_cols: &JAC_COLS,
            linear: LINEAR,
            autonomous: AUTONOMOUS,
            spectral_radius_bound: SPECTRAL_RADIUS_BOUND,
            breakpoints: &BREAKPOINTS,
        };

        /// This scene as a [`::bgdsl::System`] for the integrators (through
        /// [`::bgdsl::GeneratedScene`]).
        #[derive(Clone, Copy, Debug, Default)]
        pub struct Scene;

        #native
        #widened
    }
}

/// What a scene's `GeneratedScene` impl overrides beyond the required items.
#[derive(Clone, Copy)]
struct Flags {
    autonomous: bool,
    constrained: bool,
}

/// `impl GeneratedScene<T> for Scene`: the scene's array functions called with slices, directly
/// (`T` the scene's `Scalar`) or `narrowed` (`T = f64` for an `f32` scene).
fn impl_for(t: TokenStream, narrowed: bool, flags: Flags, exact_map: TokenStream) -> TokenStream {
    let p = quote!(::bgdsl::__private);
    let (call, scalar, x0) = if narrowed {
        (
            quote!(#p::narrowed),
            quote!(#p::narrowed_scalar),
            quote!(#p::widen(&X0, x0)),
        )
    } else {
        (
            quote!(#p::apply),
            quote!(#p::apply_scalar),
            quote!(x0.copy_from_slice(&X0)),
        )
    };
    let constraints = match (flags.constrained, narrowed) {
        (false, _) => quote!(),
        (true, false) => quote! {
            const CONSTRAINT_NAMES: &'static [&'static str] = &CONSTRAINT_NAMES;
            fn violated_constraint(t: #t, x: &[#t], u: &[#t]) -> ::core::option::Option<usize> {
                violated_constraint(t, #p::array(x), #p::array(u))
            }
        },
        (true, true) => quote! {
            const CONSTRAINT_NAMES: &'static [&'static str] = &CONSTRAINT_NAMES;
            fn violated_constraint(t: f64, x: &[f64], u: &[f64]) -> ::core::option::Option<usize> {
                violated_constraint(t as f32, &#p::narrow(x), &#p::narrow(u))
            }
        },
    };
    let time = if flags.autonomous {
        quote!()
    } else {
        quote! {
            fn time_derivative(t: #t, x: &[#t], u: &[#t], dfdt: &mut [#t]) -> bool {
                #call(time_derivative, t, x, u, dfdt);
                true
            }
        }
    };
    quote! {
        impl ::bgdsl::GeneratedScene<#t> for Scene {
            const INFO: ::bgdsl::SceneInfo = INFO;
            fn initial_state(x0: &mut [#t]) { #x0 }
            fn derivative(t: #t, x: &[#t], u: &[#t], dx: &mut [#t]) {
                #call(derivative, t, x, u, dx)
            }
            fn outputs(t: #t, x: &[#t], u: &[#t], y: &mut [#t]) {
                #call(outputs, t, x, u, y)
            }
            fn energy(t: #t, x: &[#t], u: &[#t]) -> #t {
                #scalar(energy, t, x, u)
            }
            fn jacobian(t: #t, x: &[#t], u: &[#t], jac: &mut [#t]) {
                #call(jacobian, t, x, u, jac)
            }
            #time
            #constraints
            #exact_map
        }
    }
}

/// For a non-autonomous scene, the function `time_derivative` (`∂f/∂t`, right-hand at
/// breakpoints); an autonomous scene has none (the trait's default says it has no time terms).
pub(super) fn time_items(s: &SceneEquations) -> TokenStream {
    if s.autonomous {
        return TokenStream::new();
    }
    let targets: Vec<TokenStream> = (0..s.states.len())
        .map(|i| {
            let i = Literal::usize_unsuffixed(i);
            quote!(dfdt[#i])
        })
        .collect();
    let code = body(&s.dag, &s.time_derivative, &targets);
    quote! {
        /// The explicit time derivative `dfdt = ∂f/∂t (t, x, u)`, states and inputs held: at a
        /// breakpoint the derivative of the piece that holds from there on (right-hand).
        #[inline]
        pub fn time_derivative(t: Scalar, x: &[Scalar; N], u: &[Scalar; NU], dfdt: &mut [Scalar; N]) {
            #code
        }
    }
}

/// For a scene with admissibility constraints (a Neo-Hookean mesh's `MESH.eK.J`): `NC`,
/// `CONSTRAINT_NAMES` and `violated_constraint`, the first `k` with `!(g_k > 0)` (so NaN
/// counts as violated). Nothing for a scene without any: the trait's defaults say none.
pub(super) fn constraint_items(s: &SceneEquations) -> TokenStream {
    if s.constraints.is_empty() {
        return TokenStream::new();
    }
    let nc = Literal::usize_unsuffixed(s.constraints.len());
    let names = s.constraints.iter().map(|c| c.name.as_str());
    let roots: Vec<_> = s.constraints.iter().map(|c| c.value).collect();
    let targets: Vec<TokenStream> = (0..roots.len())
        .map(|k| {
            let k = Literal::usize_unsuffixed(k);
            quote!(g[#k])
        })
        .collect();
    let code = body(&s.dag, &roots, &targets);
    quote! {
        /// Number of admissibility constraints.
        pub const NC: usize = #nc;
        /// The constraints' names (`MESH.eK.J`: triangle K's area ratio `det F`).
        pub const CONSTRAINT_NAMES: [&str; NC] = [#(#names),*];
        /// The first constraint `g_k > 0` that `(t, x, u)` violates (NaN violates every one),
        /// or `None` when the state is admissible.
        #[inline]
        pub fn violated_constraint(t: Scalar, x: &[Scalar; N], u: &[Scalar; NU]) -> ::core::option::Option<usize> {
            let mut g: [Scalar; NC] = [0.0; NC];
            #code
            g.iter().position(|v| !(*v > 0.0))
        }
    }
}
