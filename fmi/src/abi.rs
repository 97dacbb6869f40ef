//! The entry points of FMI 2.0 (`fmi2FunctionTypes.h`), given their C names by
//! [`export_fmi2!`](crate::export_fmi2) in the FMU crate.
//!
//! Each one turns raw pointers into references and slices (the only `unsafe` of the
//! workspace, each block justified by the FMI 2.0 calling contract), then calls the safe
//! [`Instance`](crate::instance::Instance) inside `catch_unwind`: a panic becomes
//! `fmi2Fatal` and a logged message, never an unwind into C. Null pointers where the
//! standard requires a valid one are `fmi2Error`, with a logged message.
//!
//! These functions are public only for the macro: they take raw pointers from the importer
//! and trust the FMI contract about them (valid for the lengths given, the component one
//! returned by [`instantiate`] and not yet freed, no concurrent calls on one component).
// The functions below are `pub` and safe to call from the macro's expansion (which must not
// contain `unsafe` itself); their pointer arguments come straight from the C importer.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use core::ffi::{CStr, c_char, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::Fmu;
use crate::instance::{Instance, Kind};

pub(crate) use crate::ffi::Sink;
pub use crate::ffi::{CallbackFunctions, Component, EventInfo, Logger, Status};

static PLATFORM: &CStr = c"default";
static VERSION: &CStr = c"2.0";

pub fn get_types_platform() -> *const c_char {
    PLATFORM.as_ptr()
}

pub fn get_version() -> *const c_char {
    VERSION.as_ptr()
}

/// A C string argument as `&str`; `None` for a null pointer or invalid UTF-8.
fn string<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        return None;
    }
    // SAFETY: FMI passes fmi2String arguments as NUL-terminated strings that stay valid for
    // the duration of the call; the result does not outlive it (the callers copy it).
    unsafe { CStr::from_ptr(p) }.to_str().ok()
}

/// A read-only array argument of `n` entries; `None` for a null pointer with `n > 0`.
fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: FMI guarantees that an array argument with its length points to that many
    // initialized elements, valid and unaliased by writes for the duration of the call.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// A writable array argument of `n` entries; `None` for a null pointer with `n > 0`.
fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: FMI guarantees that an output array argument with its length points to that
    // many writable elements owned by the caller, not aliased by the other arguments, for
    // the duration of the call (f64 and c_int have no invalid bit patterns).
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// Runs `f` on the instance behind `c`, catching panics.
fn with(c: Component, what: &str, f: impl FnOnce(&mut Instance) -> Status) -> Status {
    if c.is_null() {
        return Status::Error;
    }
    // SAFETY: a non-null component is one that `instantiate` returned (a leaked
    // `Box<Instance>`) and `free_instance` has not yet freed, and FMI forbids calling
    // functions of one component concurrently, so this is the only reference to it.
    let inst = unsafe { &mut *c.cast::<Instance>() };
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(s) => s,
        Err(_) => {
            inst.fail_fatal(&format!("{what}: internal error (a panic was caught)"));
            Status::Fatal
        }
    }
}

pub fn instantiate(
    fmu: &'static Fmu,
    name: *const c_char,
    kind: c_int,
    guid: *const c_char,
    _resources: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> Component {
    let sink = if functions.is_null() {
        Sink {
            logger: None,
            env: core::ptr::null_mut(),
        }
    } else {
        // SAFETY: a non-null `functions` points to the importer's fmi2CallbackFunctions,
        // valid during this call; its two fields are copied out.
        let f = unsafe { &*functions };
        Sink {
            logger: f.logger,
            env: f.component_environment,
        }
    };
    let result = catch_unwind(AssertUnwindSafe(|| {
        let name = string(name).unwrap_or("");
        Instance::new(fmu, name, kind, string(guid), sink, logging_on != 0)
    }));
    match result {
        Ok(Some(inst)) => Box::into_raw(Box::new(inst)).cast(),
        _ => core::ptr::null_mut(),
    }
}

pub fn free_instance(c: Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: `c` came from `instantiate` (Box::into_raw of a Box<Instance>) and FMI calls
    // fmi2FreeInstance once per instance, after which the importer never uses it again.
    let inst = unsafe { Box::from_raw(c.cast::<Instance>()) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(inst)));
}

pub fn set_debug_logging(
    c: Component,
    on: c_int,
    _n: usize,
    _cats: *const *const c_char,
) -> Status {
    with(c, "fmi2SetDebugLogging", |i| i.set_logging(on != 0))
}

pub fn setup_experiment(
    c: Component,
    tol_defined: c_int,
    tol: f64,
    start: f64,
    stop_defined: c_int,
    stop: f64,
) -> Status {
    with(c, "fmi2SetupExperiment", |i| {
        i.setup_experiment(
            (tol_defined != 0).then_some(tol),
            start,
            (stop_defined != 0).then_some(stop),
        )
    })
}

pub fn enter_initialization_mode(c: Component) -> Status {
    with(
        c,
        "fmi2EnterInitializationMode",
        Instance::enter_initialization_mode,
    )
}

pub fn exit_initialization_mode(c: Component) -> Status {
    with(
        c,
        "fmi2ExitInitializationMode",
        Instance::exit_initialization_mode,
    )
}

pub fn terminate(c: Component) -> Status {
    with(c, "fmi2Terminate", Instance::terminate)
}

pub fn reset(c: Component) -> Status {
    with(c, "fmi2Reset", Instance::reset)
}

pub fn get_real(c: Component, vr: *const c_uint, n: usize, v: *mut f64) -> Status {
    with(c, "fmi2GetReal", |i| {
        match (slice(vr, n), slice_mut(v, n)) {
            (Some(vr), Some(v)) => i.get_real(vr, v),
            _ => i.fail("fmi2GetReal: null array for a non-empty request"),
        }
    })
}

pub fn set_real(c: Component, vr: *const c_uint, n: usize, v: *const f64) -> Status {
    with(c, "fmi2SetReal", |i| match (slice(vr, n), slice(v, n)) {
        (Some(vr), Some(v)) => i.set_real(vr, v),
        _ => i.fail("fmi2SetReal: null array for a non-empty request"),
    })
}

/// Integer, Boolean and String access: the scene has no such variables, so only an empty
/// request succeeds.
pub fn no_variables(
    c: Component,
    what: &'static str,
    _vr: *const c_uint,
    n: usize,
    _v: *mut c_void,
) -> Status {
    with(c, what, |i| {
        if n == 0 {
            Status::Ok
        } else {
            i.fail(&format!(
                "{what}: this FMU has only Real variables; no value reference of that type exists"
            ))
        }
    })
}

/// A capability the modelDescription.xml does not claim (FMU state, input derivatives,
/// asynchronous steps): `fmi2Error` with a message.
pub fn unsupported(c: Component, what: &'static str, _p: *mut c_void) -> Status {
    with(c, what, |i| {
        i.fail(&format!(
            "{what} is not supported by this FMU (modelDescription.xml does not claim it)"
        ))
    })
}

pub fn get_directional_derivative(
    c: Component,
    unknown: *const c_uint,
    n_unknown: usize,
    known: *const c_uint,
    n_known: usize,
    dv_known: *const f64,
    dv_unknown: *mut f64,
) -> Status {
    with(c, "fmi2GetDirectionalDerivative", |i| {
        match (
            slice(unknown, n_unknown),
            slice(known, n_known),
            slice(dv_known, n_known),
            slice_mut(dv_unknown, n_unknown),
        ) {
            (Some(u), Some(k), Some(dk), Some(du)) => i.directional_derivative(u, k, dk, du),
            _ => i.fail("fmi2GetDirectionalDerivative: null array for a non-empty request"),
        }
    })
}

pub fn enter_event_mode(c: Component) -> Status {
    with(c, "fmi2EnterEventMode", |i| {
        i.require_kind(Kind::Me, "fmi2EnterEventMode")
    })
}

pub fn new_discrete_states(c: Component, info: *mut EventInfo) -> Status {
    with(c, "fmi2NewDiscreteStates", |i| {
        if info.is_null() {
            return i.fail("fmi2NewDiscreteStates: null fmi2EventInfo");
        }
        // SAFETY: a non-null `info` points to the importer's fmi2EventInfo, writable for
        // the duration of the call.
        let info = unsafe { &mut *info };
        info.new_discrete_states_needed = 0;
        info.terminate_simulation = 0;
        info.nominals_of_continuous_states_changed = 0;
        info.values_of_continuous_states_changed = 0;
        info.next_event_time_defined = 0;
        info.next_event_time = 0.0;
        i.require_kind(Kind::Me, "fmi2NewDiscreteStates")
    })
}

pub fn enter_continuous_time_mode(c: Component) -> Status {
    with(c, "fmi2EnterContinuousTimeMode", |i| {
        i.require_kind(Kind::Me, "fmi2EnterContinuousTimeMode")
    })
}

pub fn completed_integrator_step(
    c: Component,
    _no_set_prior: c_int,
    enter_event: *mut c_int,
    terminate: *mut c_int,
) -> Status {
    with(c, "fmi2CompletedIntegratorStep", |i| {
        match (slice_mut(enter_event, 1), slice_mut(terminate, 1)) {
            (Some(e), Some(t)) => {
                e[0] = 0;
                t[0] = 0;
                i.require_kind(Kind::Me, "fmi2CompletedIntegratorStep")
            }
            _ => i.fail("fmi2CompletedIntegratorStep: null output argument"),
        }
    })
}

pub fn set_time(c: Component, t: f64) -> Status {
    with(c, "fmi2SetTime", |i| i.set_time(t))
}

pub fn set_continuous_states(c: Component, x: *const f64, n: usize) -> Status {
    with(c, "fmi2SetContinuousStates", |i| match slice(x, n) {
        Some(x) => i.set_continuous_states(x),
        None => i.fail("fmi2SetContinuousStates: null array"),
    })
}

pub fn get_derivatives(c: Component, dx: *mut f64, n: usize) -> Status {
    with(c, "fmi2GetDerivatives", |i| match slice_mut(dx, n) {
        Some(dx) => i.get_derivatives(dx),
        None => i.fail("fmi2GetDerivatives: null array"),
    })
}

pub fn get_event_indicators(c: Component, _z: *mut f64, n: usize) -> Status {
    with(c, "fmi2GetEventIndicators", |i| {
        if n == 0 {
            Status::Ok
        } else {
            i.fail("fmi2GetEventIndicators: this FMU has no event indicators (numberOfEventIndicators = 0)")
        }
    })
}

pub fn get_continuous_states(c: Component, x: *mut f64, n: usize) -> Status {
    with(c, "fmi2GetContinuousStates", |i| match slice_mut(x, n) {
        Some(x) => i.get_continuous_states(x),
        None => i.fail("fmi2GetContinuousStates: null array"),
    })
}

pub fn get_nominals(c: Component, x: *mut f64, n: usize) -> Status {
    with(
        c,
        "fmi2GetNominalsOfContinuousStates",
        |i| match slice_mut(x, n) {
            Some(x) => i.get_nominals(x),
            None => i.fail("fmi2GetNominalsOfContinuousStates: null array"),
        },
    )
}

pub fn do_step(c: Component, t: f64, h: f64, _no_set_prior: c_int) -> Status {
    with(c, "fmi2DoStep", |i| i.do_step(t, h))
}

/// `fmi2LastSuccessfulTime` (kind 2) is the only Real status.
pub fn get_real_status(c: Component, kind: c_int, v: *mut f64) -> Status {
    with(c, "fmi2GetRealStatus", |i| match slice_mut(v, 1) {
        Some(v) if kind == 2 => {
            v[0] = i.time();
            Status::Ok
        }
        _ => i.fail("fmi2GetRealStatus: only fmi2LastSuccessfulTime is available"),
    })
}
