//! FMI 2.0 export of a bgdsl scene: the C ABI of `fmi2Functions.h` over any [`System`], for
//! co-simulation (the scene steps itself with [`bgdsl::integrate::Integrator`]) and model
//! exchange (the importer's solver calls the derivative), and the `modelDescription.xml`
//! that describes it ([`xml`]).
//!
//! # Design
//!
//! No published Rust crate exports FMI 2.0 (`fmi` and `fmi-sim` import FMUs;
//! `fmi-export` targets FMI 3.0; `fmi-schema` reads the XML schema), so the minimal C ABI is
//! written here by hand after the standard's `fmi2FunctionTypes.h` and
//! `fmi2TypesPlatform.h` (the `"default"` platform: `fmi2Real = double`, `fmi2Integer = int`,
//! `fmi2Boolean = int`, value references `unsigned int`).
//!
//! A generated FMU crate (written by `bgsim fmu`) holds the scene's generated module, one
//! `static` [`Fmu`] and one line, [`export_fmi2!`], which gives the entry points of [`abi`]
//! their C names. All `unsafe` of the workspace lives in this crate (`abi`), each block with
//! a `// SAFETY:` comment; every entry point catches panics (`catch_unwind`), so none crosses
//! the FFI boundary: a panic becomes `fmi2Fatal` with a logged message.
//!
//! Value references follow one [`Layout`]: states, then their derivatives, then inputs, then
//! outputs; the XML and the ABI both take them from it.

pub mod abi;
mod ffi;
mod instance;
pub mod xml;

use bgdsl::System;
use bgdsl::integrate::Method;

/// How a co-simulation FMU steps: the method and its step or tolerances, chosen at export.
#[derive(Clone, Copy, Debug)]
pub struct CoSimulation {
    /// The integration method (`exact` for linear, autonomous scenes).
    pub method: Method,
    /// The step of fixed-step methods and of `exact` (a communication step must be a whole
    /// number of these for `exact`); `None`: each communication step is one step.
    pub step: Option<f64>,
    /// Relative tolerance of adaptive methods (overridden by `fmi2SetupExperiment`'s
    /// tolerance when the importer defines one).
    pub rtol: f64,
    /// Absolute tolerance of adaptive methods, the same for every state.
    pub atol: f64,
}

/// One exported scene: what the entry points need at run time.
pub struct Fmu {
    /// The GUID written into modelDescription.xml; `fmi2Instantiate` refuses another.
    pub guid: &'static str,
    /// The scene.
    pub system: &'static (dyn System + Sync),
    /// The names of its inputs (the generated module's `INPUT_NAMES`), for messages.
    pub input_names: &'static [&'static str],
    /// The model's parameters in this scene, `(name, value)`: constants, folded into the
    /// generated code (readable, never settable).
    pub constants: &'static [(&'static str, f64)],
    /// Co-simulation, when exported.
    pub co_simulation: Option<CoSimulation>,
    /// Whether model exchange is exported.
    pub model_exchange: bool,
}

impl Fmu {
    /// The value-reference layout of this scene.
    pub fn layout(&self) -> Layout {
        Layout {
            n: self.system.n_states(),
            nu: self.system.n_inputs(),
            ny: self.system.n_outputs(),
            nc: self.constants.len(),
        }
    }
}

/// What a value reference names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variable {
    /// State `i`.
    State(usize),
    /// The time derivative of state `i`.
    Derivative(usize),
    /// Input `k`.
    Input(usize),
    /// Output `j`.
    Output(usize),
    /// Constant (parameter) `c`.
    Constant(usize),
}

/// Value references: `0..n` the states, `n..2n` their derivatives, `2n..2n+nu` the inputs,
/// then the `ny` outputs, then the `nc` constants.
///
/// # Example
///
/// ```
/// use bgdsl_fmi::{Layout, Variable};
/// let l = Layout { n: 2, nu: 1, ny: 3, nc: 1 };
/// assert_eq!(l.variable(3), Some(Variable::Derivative(1)));
/// assert_eq!(l.reference(Variable::Output(0)), 5);
/// assert_eq!(l.variable(8), Some(Variable::Constant(0)));
/// assert_eq!(l.variable(9), None);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub n: usize,
    pub nu: usize,
    pub ny: usize,
    pub nc: usize,
}

impl Layout {
    /// The variable a value reference names, or `None` when it names none.
    pub fn variable(&self, vr: u32) -> Option<Variable> {
        let v = vr as usize;
        let (n, nu, ny, nc) = (self.n, self.nu, self.ny, self.nc);
        if v < n {
            Some(Variable::State(v))
        } else if v < 2 * n {
            Some(Variable::Derivative(v - n))
        } else if v < 2 * n + nu {
            Some(Variable::Input(v - 2 * n))
        } else if v < 2 * n + nu + ny {
            Some(Variable::Output(v - 2 * n - nu))
        } else if v < 2 * n + nu + ny + nc {
            Some(Variable::Constant(v - 2 * n - nu - ny))
        } else {
            None
        }
    }

    /// The value reference of a variable.
    pub fn reference(&self, var: Variable) -> u32 {
        let v = match var {
            Variable::State(i) => i,
            Variable::Derivative(i) => self.n + i,
            Variable::Input(k) => 2 * self.n + k,
            Variable::Output(j) => 2 * self.n + self.nu + j,
            Variable::Constant(c) => 2 * self.n + self.nu + self.ny + c,
        };
        v as u32
    }

    /// The number of value references.
    pub fn len(&self) -> usize {
        2 * self.n + self.nu + self.ny + self.nc
    }

    /// True when the scene has no variables at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Gives the FMI 2.0 entry points their C names in the crate that invokes it (the generated
/// FMU crate, a `cdylib`), each forwarding to [`abi`] with the [`Fmu`] `static` named.
///
/// ```text
/// static FMU: bgdsl_fmi::Fmu = bgdsl_fmi::Fmu { /* ... */ };
/// bgdsl_fmi::export_fmi2!(FMU);
/// ```
#[macro_export]
macro_rules! export_fmi2 {
    ($fmu:ident) => {
        #[doc(hidden)]
        pub mod __bgdsl_fmi2_exports {
            use ::core::ffi::{c_char, c_int, c_uint, c_void};
            use $crate::abi::{self as a, Component, Status};

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                a::get_types_platform()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                a::get_version()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2SetDebugLogging(
                c: Component,
                on: c_int,
                n: usize,
                cats: *const *const c_char,
            ) -> Status {
                a::set_debug_logging(c, on, n, cats)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2Instantiate(
                name: *const c_char,
                kind: c_int,
                guid: *const c_char,
                resources: *const c_char,
                functions: *const a::CallbackFunctions,
                visible: c_int,
                logging_on: c_int,
            ) -> Component {
                a::instantiate(
                    &super::$fmu,
                    name,
                    kind,
                    guid,
                    resources,
                    functions,
                    visible,
                    logging_on,
                )
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2FreeInstance(c: Component) {
                a::free_instance(c)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2SetupExperiment(
                c: Component,
                tol_defined: c_int,
                tol: f64,
                start: f64,
                stop_defined: c_int,
                stop: f64,
            ) -> Status {
                a::setup_experiment(c, tol_defined, tol, start, stop_defined, stop)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2EnterInitializationMode(c: Component) -> Status {
                a::enter_initialization_mode(c)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2ExitInitializationMode(c: Component) -> Status {
                a::exit_initialization_mode(c)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2Terminate(c: Component) -> Status {
                a::terminate(c)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2Reset(c: Component) -> Status {
                a::reset(c)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetReal(
                c: Component,
                vr: *const c_uint,
                n: usize,
                v: *mut f64,
            ) -> Status {
                a::get_real(c, vr, n, v)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetInteger(
                c: Component,
                vr: *const c_uint,
                n: usize,
                v: *mut c_int,
            ) -> Status {
                a::no_variables(c, "fmi2GetInteger", vr, n, v.cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetBoolean(
                c: Component,
                vr: *const c_uint,
                n: usize,
                v: *mut c_int,
            ) -> Status {
                a::no_variables(c, "fmi2GetBoolean", vr, n, v.cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetString(
                c: Component,
                vr: *const c_uint,
                n: usize,
                v: *mut *const c_char,
            ) -> Status {
                a::no_variables(c, "fmi2GetString", vr, n, v.cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2SetReal(
                c: Component,
                vr: *const c_uint,
                n: usize,
                v: *const f64,
            ) -> Status {
                a::set_real(c, vr, n, v)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2SetInteger(
                c: Component,
                vr: *const c_uint,
                n: usize,
                v: *const c_int,
            ) -> Status {
                a::no_variables(c, "fmi2SetInteger", vr, n, v.cast_mut().cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2SetBoolean(
                c: Component,
                vr: *const c_uint,
                n: usize,
                v: *const c_int,
            ) -> Status {
                a::no_variables(c, "fmi2SetBoolean", vr, n, v.cast_mut().cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2SetString(
                c: Component,
                vr: *const c_uint,
                n: usize,
                v: *const *const c_char,
            ) -> Status {
                a::no_variables(c, "fmi2SetString", vr, n, v.cast_mut().cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetFMUstate(c: Component, s: *mut *mut c_void) -> Status {
                a::unsupported(c, "fmi2GetFMUstate", s.cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2SetFMUstate(c: Component, s: *mut c_void) -> Status {
                a::unsupported(c, "fmi2SetFMUstate", s)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2FreeFMUstate(c: Component, s: *mut *mut c_void) -> Status {
                a::unsupported(c, "fmi2FreeFMUstate", s.cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2SerializedFMUstateSize(
                c: Component,
                s: *mut c_void,
                _size: *mut usize,
            ) -> Status {
                a::unsupported(c, "fmi2SerializedFMUstateSize", s)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2SerializeFMUstate(
                c: Component,
                s: *mut c_void,
                _bytes: *mut c_char,
                _size: usize,
            ) -> Status {
                a::unsupported(c, "fmi2SerializeFMUstate", s)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2DeSerializeFMUstate(
                c: Component,
                _bytes: *const c_char,
                _size: usize,
                s: *mut *mut c_void,
            ) -> Status {
                a::unsupported(c, "fmi2DeSerializeFMUstate", s.cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetDirectionalDerivative(
                c: Component,
                unknown: *const c_uint,
                n_unknown: usize,
                known: *const c_uint,
                n_known: usize,
                dv_known: *const f64,
                dv_unknown: *mut f64,
            ) -> Status {
                a::get_directional_derivative(
                    c, unknown, n_unknown, known, n_known, dv_known, dv_unknown,
                )
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2EnterEventMode(c: Component) -> Status {
                a::enter_event_mode(c)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2NewDiscreteStates(
                c: Component,
                info: *mut a::EventInfo,
            ) -> Status {
                a::new_discrete_states(c, info)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2EnterContinuousTimeMode(c: Component) -> Status {
                a::enter_continuous_time_mode(c)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2CompletedIntegratorStep(
                c: Component,
                no_set_prior: c_int,
                enter_event: *mut c_int,
                terminate: *mut c_int,
            ) -> Status {
                a::completed_integrator_step(c, no_set_prior, enter_event, terminate)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2SetTime(c: Component, t: f64) -> Status {
                a::set_time(c, t)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2SetContinuousStates(
                c: Component,
                x: *const f64,
                n: usize,
            ) -> Status {
                a::set_continuous_states(c, x, n)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetDerivatives(c: Component, dx: *mut f64, n: usize) -> Status {
                a::get_derivatives(c, dx, n)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetEventIndicators(
                c: Component,
                z: *mut f64,
                n: usize,
            ) -> Status {
                a::get_event_indicators(c, z, n)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetContinuousStates(
                c: Component,
                x: *mut f64,
                n: usize,
            ) -> Status {
                a::get_continuous_states(c, x, n)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: Component,
                x: *mut f64,
                n: usize,
            ) -> Status {
                a::get_nominals(c, x, n)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2SetRealInputDerivatives(
                c: Component,
                _vr: *const c_uint,
                _n: usize,
                _order: *const c_int,
                v: *const f64,
            ) -> Status {
                a::unsupported(c, "fmi2SetRealInputDerivatives", v.cast_mut().cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetRealOutputDerivatives(
                c: Component,
                _vr: *const c_uint,
                _n: usize,
                _order: *const c_int,
                v: *mut f64,
            ) -> Status {
                a::unsupported(c, "fmi2GetRealOutputDerivatives", v.cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2DoStep(
                c: Component,
                t: f64,
                h: f64,
                no_set_prior: c_int,
            ) -> Status {
                a::do_step(c, t, h, no_set_prior)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2CancelStep(c: Component) -> Status {
                a::unsupported(c, "fmi2CancelStep", ::core::ptr::null_mut())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetStatus(c: Component, _k: c_int, v: *mut c_int) -> Status {
                a::unsupported(c, "fmi2GetStatus", v.cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetRealStatus(c: Component, k: c_int, v: *mut f64) -> Status {
                a::get_real_status(c, k, v)
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetIntegerStatus(
                c: Component,
                _k: c_int,
                v: *mut c_int,
            ) -> Status {
                a::unsupported(c, "fmi2GetIntegerStatus", v.cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetBooleanStatus(
                c: Component,
                _k: c_int,
                v: *mut c_int,
            ) -> Status {
                a::unsupported(c, "fmi2GetBooleanStatus", v.cast())
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetStringStatus(
                c: Component,
                _k: c_int,
                v: *mut *const c_char,
            ) -> Status {
                a::unsupported(c, "fmi2GetStringStatus", v.cast())
            }
        }
    };
}
