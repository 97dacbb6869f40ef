//! The C types of FMI 2.0 (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`) that the entry points
//! ([`crate::abi`]) and the safe instance both use, and the log sink over the importer's
//! logger callback.

use core::ffi::{CStr, c_char, c_int, c_void};

/// `fmi2Component`: a pointer to a boxed instance (`crate::instance::Instance`).
pub type Component = *mut c_void;

/// `fmi2Status`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

/// `fmi2CallbackLogger`: `printf`-style; the message is passed as the format with every `%`
/// doubled and no further arguments.
pub type Logger = Option<
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...),
>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Logger,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    pub component_environment: *mut c_void,
}

/// `fmi2EventInfo`.
#[repr(C)]
pub struct EventInfo {
    pub new_discrete_states_needed: c_int,
    pub terminate_simulation: c_int,
    pub nominals_of_continuous_states_changed: c_int,
    pub values_of_continuous_states_changed: c_int,
    pub next_event_time_defined: c_int,
    pub next_event_time: f64,
}

/// Where log messages go: the importer's logger and its environment.
#[derive(Clone, Copy)]
pub(crate) struct Sink {
    pub(crate) logger: Logger,
    pub(crate) env: *mut c_void,
}

impl Sink {
    /// Sends one message (never panics: interior NULs are replaced).
    pub(crate) fn log(&self, instance: &CStr, status: Status, category: &str, message: &str) {
        let Some(logger) = self.logger else {
            return;
        };
        let clean = |s: &str| {
            std::ffi::CString::new(s.replace('\0', " ")).unwrap_or_else(|_| c"?".to_owned())
        };
        let category = clean(category);
        let message = clean(&message.replace('%', "%%"));
        // SAFETY: `logger` is the importer's fmi2CallbackLogger, which the FMI contract makes
        // callable with the component environment it gave and NUL-terminated strings; the
        // message is its own format string with every `%` doubled, so it reads no variadic
        // argument.
        unsafe {
            logger(
                self.env,
                instance.as_ptr(),
                status,
                category.as_ptr(),
                message.as_ptr(),
            )
        };
    }
}
