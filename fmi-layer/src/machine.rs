//! The FMI 2.0 Co-Simulation state machine (standard section 4.2.4): which call is
//! allowed in which state. Pure data, so the table is tested on its own.

use serde::{Deserialize, Serialize};

/// The states of a co-simulation slave (FMI 2.0 CS section 4.2.4), each named after
/// the standard's state. `StepInProgress` never occurs: `fmi2DoStep` is synchronous
/// (`canRunAsynchronuously = false`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// `instantiated`: after `fmi2Instantiate` or `fmi2Reset`; parameters and start
    /// values may be set, `fmi2SetupExperiment` called.
    Instantiated,
    /// `initializationMode`: between `fmi2EnterInitializationMode` and
    /// `fmi2ExitInitializationMode`; inputs and parameters may be set, outputs read.
    InitializationMode,
    /// `stepComplete` (of `slaveInitialized`): after `fmi2ExitInitializationMode` or a
    /// successful `fmi2DoStep`; the only state in which `fmi2DoStep` is allowed.
    StepComplete,
    /// `stepFailed`: `fmi2DoStep` returned `fmi2Discard` (a model's
    /// [`crate::ModelError::Discard`]); the values and the model are those from
    /// before the step. Any other failed step goes to [`Phase::Error`].
    StepFailed,
    /// `stepCanceled`: a pending step was canceled by `fmi2CancelStep`. Never entered
    /// here: no step is ever pending.
    StepCanceled,
    /// `terminated`: after `fmi2Terminate`; outputs may still be read.
    Terminated,
    /// `error`: entered here when `fmi2DoStep` fails (but for a discarded step) or the model panics (a refused
    /// call returns `fmi2Error` but keeps the state, see [`crate::instance`]); reads,
    /// FMU state calls, `fmi2Reset` and `fmi2FreeInstance` remain allowed.
    Error,
    /// `fatal`: the model computations are irreparably corrupted; no call is allowed.
    /// Never entered here.
    Fatal,
}

impl Phase {
    /// The standard's name of the state (`"stepComplete"`, ...), for log lines.
    pub fn name(self) -> &'static str {
        match self {
            Self::Instantiated => "instantiated",
            Self::InitializationMode => "initializationMode",
            Self::StepComplete => "stepComplete",
            Self::StepFailed => "stepFailed",
            Self::StepCanceled => "stepCanceled",
            Self::Terminated => "terminated",
            Self::Error => "error",
            Self::Fatal => "fatal",
        }
    }
}

/// Every instance function of the FMI 2.0 CS API, for the permission table of
/// section 4.2.4 ([`Call::allowed_in`]); each typed family (`fmi2GetReal`, ...) is one
/// variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    /// `fmi2SetDebugLogging`: turns log categories on or off.
    SetDebugLogging,
    /// `fmi2FreeInstance`: releases the instance.
    FreeInstance,
    /// `fmi2SetupExperiment`: tolerance, start and stop time.
    SetupExperiment,
    /// `fmi2EnterInitializationMode`: to [`Phase::InitializationMode`].
    EnterInitializationMode,
    /// `fmi2ExitInitializationMode`: configures and starts the model, to [`Phase::StepComplete`].
    ExitInitializationMode,
    /// `fmi2Terminate`: ends the simulation, to [`Phase::Terminated`].
    Terminate,
    /// `fmi2Reset`: back to [`Phase::Instantiated`] with the start values.
    Reset,
    /// `fmi2GetReal`, `fmi2GetInteger`, `fmi2GetBoolean`, `fmi2GetString`.
    Get,
    /// `fmi2SetReal`, `fmi2SetInteger`, `fmi2SetBoolean`, `fmi2SetString`.
    Set,
    /// `fmi2GetFMUstate`: saves the instance state.
    GetFmuState,
    /// `fmi2SetFMUstate`: restores a saved state.
    SetFmuState,
    /// `fmi2FreeFMUstate`: releases a saved state.
    FreeFmuState,
    /// `fmi2SerializedFMUstateSize`: the byte size of a saved state.
    SerializedFmuStateSize,
    /// `fmi2SerializeFMUstate`: copies a saved state into bytes.
    SerializeFmuState,
    /// `fmi2DeSerializeFMUstate`: makes a saved state from bytes.
    DeSerializeFmuState,
    /// `fmi2GetDirectionalDerivative` (not provided).
    GetDirectionalDerivative,
    /// `fmi2SetRealInputDerivatives` (not provided: inputs are held over a step).
    SetRealInputDerivatives,
    /// `fmi2GetRealOutputDerivatives` (not provided).
    GetRealOutputDerivatives,
    /// `fmi2DoStep`: one communication step.
    DoStep,
    /// `fmi2CancelStep` (not provided: no step is ever pending).
    CancelStep,
    /// `fmi2GetStatus`, `fmi2GetRealStatus`, `fmi2GetIntegerStatus`, `fmi2GetBooleanStatus`,
    /// `fmi2GetStringStatus`.
    GetStatus,
}

impl Call {
    /// The C name of the function (`"fmi2DoStep"`, ...; `fmi2GetXXX` for a family),
    /// for log lines.
    pub fn name(self) -> &'static str {
        match self {
            Self::SetDebugLogging => "fmi2SetDebugLogging",
            Self::FreeInstance => "fmi2FreeInstance",
            Self::SetupExperiment => "fmi2SetupExperiment",
            Self::EnterInitializationMode => "fmi2EnterInitializationMode",
            Self::ExitInitializationMode => "fmi2ExitInitializationMode",
            Self::Terminate => "fmi2Terminate",
            Self::Reset => "fmi2Reset",
            Self::Get => "fmi2GetXXX",
            Self::Set => "fmi2SetXXX",
            Self::GetFmuState => "fmi2GetFMUstate",
            Self::SetFmuState => "fmi2SetFMUstate",
            Self::FreeFmuState => "fmi2FreeFMUstate",
            Self::SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
            Self::SerializeFmuState => "fmi2SerializeFMUstate",
            Self::DeSerializeFmuState => "fmi2DeSerializeFMUstate",
            Self::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Self::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Self::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Self::DoStep => "fmi2DoStep",
            Self::CancelStep => "fmi2CancelStep",
            Self::GetStatus => "fmi2GetXXXStatus",
        }
    }

    /// The standard's table of allowed calls (FMI 2.0.4, section 4.2.4), column by column.
    pub fn allowed_in(self, phase: Phase) -> bool {
        use Phase::*;
        let after_init = matches!(
            phase,
            StepComplete | StepFailed | StepCanceled | Terminated | Error
        );
        match self {
            Self::SetDebugLogging | Self::FreeInstance => phase != Fatal,
            Self::SetupExperiment | Self::EnterInitializationMode => phase == Instantiated,
            Self::ExitInitializationMode => phase == InitializationMode,
            Self::Terminate => matches!(phase, StepComplete | StepFailed),
            Self::Reset => phase != Fatal,
            Self::Get => phase == InitializationMode || after_init,
            Self::Set | Self::SetRealInputDerivatives => {
                matches!(phase, Instantiated | InitializationMode | StepComplete)
            }
            Self::GetFmuState
            | Self::SetFmuState
            | Self::FreeFmuState
            | Self::SerializedFmuStateSize
            | Self::SerializeFmuState
            | Self::DeSerializeFmuState => phase != Fatal,
            Self::GetDirectionalDerivative => phase == InitializationMode || after_init,
            Self::GetRealOutputDerivatives => after_init,
            Self::DoStep => phase == StepComplete,
            // only while a step is pending, which never happens here
            Self::CancelStep => false,
            // stepInProgress never occurs; not stepCanceled (the standard's table)
            Self::GetStatus => matches!(phase, StepComplete | StepFailed | Terminated),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn do_step_only_when_initialized() {
        for phase in [
            Phase::Instantiated,
            Phase::InitializationMode,
            Phase::Terminated,
            Phase::Error,
            Phase::StepFailed,
        ] {
            assert!(!Call::DoStep.allowed_in(phase), "{phase:?}");
        }
        assert!(Call::DoStep.allowed_in(Phase::StepComplete));
    }

    #[test]
    fn getters_need_initialization_mode_or_later() {
        assert!(!Call::Get.allowed_in(Phase::Instantiated));
        assert!(Call::Get.allowed_in(Phase::InitializationMode));
        assert!(Call::Get.allowed_in(Phase::Error));
    }

    #[test]
    fn setters_stop_after_termination() {
        assert!(Call::Set.allowed_in(Phase::Instantiated));
        assert!(!Call::Set.allowed_in(Phase::Terminated));
        assert!(!Call::Set.allowed_in(Phase::StepFailed));
    }

    #[test]
    fn status_queries_only_where_the_standard_allows_them() {
        use Phase::*;
        for phase in [StepComplete, StepFailed, Terminated] {
            assert!(Call::GetStatus.allowed_in(phase), "{phase:?}");
        }
        for phase in [Instantiated, InitializationMode, StepCanceled, Error, Fatal] {
            assert!(!Call::GetStatus.allowed_in(phase), "{phase:?}");
        }
    }

    #[test]
    fn nothing_but_free_or_reset_recovers_from_error() {
        assert!(!Call::DoStep.allowed_in(Phase::Error));
        assert!(!Call::Terminate.allowed_in(Phase::Error));
        assert!(Call::Reset.allowed_in(Phase::Error));
        assert!(Call::FreeInstance.allowed_in(Phase::Error));
        assert!(!Call::Reset.allowed_in(Phase::Fatal));
    }
}
