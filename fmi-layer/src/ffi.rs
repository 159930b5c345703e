//! The C types of FMI 2.0 (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`), written out
//! so the FMUs need no C headers or bindgen to build.

#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

use std::ffi::{c_char, c_int, c_uint, c_void};

/// `fmi2Component`: the opaque instance pointer `fmi2Instantiate` returns.
pub type fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the master's opaque pointer, passed back to its callbacks.
pub type fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: the opaque pointer to a saved FMU state (`fmi2GetFMUstate`).
pub type fmi2FMUstate = *mut c_void;
/// `fmi2ValueReference`: the handle of a variable (`valueReference` in the modelDescription).
pub type fmi2ValueReference = c_uint;
/// `fmi2Real`: a Real value (`double`).
pub type fmi2Real = f64;
/// `fmi2Integer`: an Integer value (`int`).
pub type fmi2Integer = c_int;
/// `fmi2Boolean`: a Boolean value (`int`; [`fmi2True`] or [`fmi2False`]).
pub type fmi2Boolean = c_int;
/// `fmi2Char`: one character of an [`fmi2String`].
pub type fmi2Char = c_char;
/// `fmi2String`: a NUL-terminated string.
pub type fmi2String = *const fmi2Char;
/// `fmi2Byte`: one byte of a serialized FMU state.
pub type fmi2Byte = c_char;
/// `fmi2Status`: the return code of every FMI function (values of [`Status`]).
pub type fmi2Status = c_int;
/// `fmi2Type`: the interface `fmi2Instantiate` is asked for ([`fmi2ModelExchange`] or [`fmi2CoSimulation`]).
pub type fmi2Type = c_int;
/// `fmi2StatusKind`: what an `fmi2GetXXXStatus` call asks about.
pub type fmi2StatusKind = c_int;

/// `fmi2True`: the C representation of true.
pub const fmi2True: fmi2Boolean = 1;
/// `fmi2False`: the C representation of false.
pub const fmi2False: fmi2Boolean = 0;

/// `fmi2ModelExchange`: the Model Exchange interface (FMI 2.0 §3).
pub const fmi2ModelExchange: fmi2Type = 0;
/// `fmi2CoSimulation`: the Co-Simulation interface.
pub const fmi2CoSimulation: fmi2Type = 1;

/// `fmi2DoStepStatus`: the status of a pending asynchronous `fmi2DoStep`.
pub const fmi2DoStepStatus: fmi2StatusKind = 0;
/// `fmi2PendingStatus`: the description of a pending asynchronous `fmi2DoStep`.
pub const fmi2PendingStatus: fmi2StatusKind = 1;
/// `fmi2LastSuccessfulTime`: the end time of the last successful step.
pub const fmi2LastSuccessfulTime: fmi2StatusKind = 2;
/// `fmi2Terminated`: whether the slave asks to end the simulation.
pub const fmi2Terminated: fmi2StatusKind = 3;

/// `fmi2CallbackLogger`: C-variadic; we always pass the message through `"%s"`.
pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        ...
    ),
>;
/// `fmi2CallbackAllocateMemory`: the master's `calloc` (unused: `canNotUseMemoryManagementFunctions`).
pub type fmi2CallbackAllocateMemory = Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>;
/// `fmi2CallbackFreeMemory`: the master's `free` (unused, as [`fmi2CallbackAllocateMemory`]).
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(*mut c_void)>;
/// `fmi2StepFinished`: the callback ending an asynchronous step (unused: steps are synchronous).
pub type fmi2StepFinished = Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>;

/// `fmi2CallbackFunctions`: the callbacks the master passes to `fmi2Instantiate`.
#[repr(C)]
pub struct fmi2CallbackFunctions {
    /// Logs a message of the instance (`fmi2CallbackLogger`).
    pub logger: fmi2CallbackLogger,
    /// Allocates zeroed memory (`fmi2CallbackAllocateMemory`).
    pub allocateMemory: fmi2CallbackAllocateMemory,
    /// Frees memory from `allocateMemory` (`fmi2CallbackFreeMemory`).
    pub freeMemory: fmi2CallbackFreeMemory,
    /// Reports the end of an asynchronous step (`fmi2StepFinished`).
    pub stepFinished: fmi2StepFinished,
    /// The master's pointer, passed back as the first argument of `logger` and `stepFinished`.
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// `fmi2EventInfo`: what `fmi2NewDiscreteStates` reports (Model Exchange, FMI 2.0 §3.2.2).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct fmi2EventInfo {
    /// Another `fmi2NewDiscreteStates` is needed (an event iteration).
    pub newDiscreteStatesNeeded: fmi2Boolean,
    /// The model asks to end the simulation.
    pub terminateSimulation: fmi2Boolean,
    /// The nominals of the continuous states changed.
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    /// The values of the continuous states changed (the solver must restart).
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    /// Whether [`Self::nextEventTime`] holds the next time event.
    pub nextEventTimeDefined: fmi2Boolean,
    /// The time of the next time event, if [`Self::nextEventTimeDefined`].
    pub nextEventTime: fmi2Real,
}

/// The FMI 2.0 status codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(i32)]
pub enum Status {
    /// `fmi2OK`: all well.
    Ok = 0,
    /// `fmi2Warning`: done, but something is questionable (logged).
    Warning = 1,
    /// `fmi2Discard`: the request cannot be answered now (e.g. an unavailable status kind).
    Discard = 2,
    /// `fmi2Error`: the call failed; the instance may go on only as the standard allows.
    Error = 3,
    /// `fmi2Fatal`: the model computations of all instances are irreparably corrupted.
    Fatal = 4,
    /// `fmi2Pending`: an asynchronous step is still running (never returned here).
    Pending = 5,
}

impl Status {
    /// The C name of the status (`"fmi2OK"`, ...), for log lines.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ok => "fmi2OK",
            Self::Warning => "fmi2Warning",
            Self::Discard => "fmi2Discard",
            Self::Error => "fmi2Error",
            Self::Fatal => "fmi2Fatal",
            Self::Pending => "fmi2Pending",
        }
    }
}
