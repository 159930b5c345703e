//! The FMI 2.0 state machines of Model Exchange (standard section 3.2.3) and
//! Co-Simulation (section 4.2.4): which call is allowed in which state. Pure data,
//! so the tables are tested on their own.

use serde::{Deserialize, Serialize};

/// The states of an instance (FMI 2.0 §3.2.3 for Model Exchange, §4.2.4 for
/// Co-Simulation), each named after the standard's state; the two interfaces share
/// `instantiated`, `initializationMode`, `terminated`, `error` and `fatal`.
/// `StepInProgress` never occurs: `fmi2DoStep` is synchronous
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
    // Model Exchange's own states come last: a saved state stores the phase's
    // index, which Co-Simulation's states keep from before Model Exchange
    /// `eventMode` (Model Exchange): after `fmi2ExitInitializationMode` or
    /// `fmi2EnterEventMode`; discrete states are updated by `fmi2NewDiscreteStates`.
    EventMode,
    /// `continuousTimeMode` (Model Exchange): the master integrates the continuous
    /// states (`fmi2SetTime`, `fmi2SetContinuousStates`, `fmi2GetDerivatives`).
    ContinuousTimeMode,
}

impl Phase {
    /// The standard's name of the state (`"stepComplete"`, ...), for log lines.
    pub fn name(self) -> &'static str {
        match self {
            Self::Instantiated => "instantiated",
            Self::InitializationMode => "initializationMode",
            Self::EventMode => "eventMode",
            Self::ContinuousTimeMode => "continuousTimeMode",
            Self::StepComplete => "stepComplete",
            Self::StepFailed => "stepFailed",
            Self::StepCanceled => "stepCanceled",
            Self::Terminated => "terminated",
            Self::Error => "error",
            Self::Fatal => "fatal",
        }
    }
}

/// The interface an instance was made for (`fmuType` of `fmi2Instantiate`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Interface {
    /// `fmi2ModelExchange` (FMI 2.0 §3): the master integrates the continuous states.
    ModelExchange,
    /// `fmi2CoSimulation` (FMI 2.0 §4): the FMU integrates over each `fmi2DoStep`.
    CoSimulation,
}

impl Interface {
    /// The standard's name of the interface, for log lines.
    pub fn name(self) -> &'static str {
        match self {
            Self::ModelExchange => "Model Exchange",
            Self::CoSimulation => "Co-Simulation",
        }
    }
}

/// [`Call`] from the function table: its instance functions (sections `common`,
/// `cs`, `me`), each a variant named after the C function without `fmi2`.
macro_rules! calls {
    ([] extra $extra:tt global $global:tt
        common { $( $cv:ident = $cc:ident $ca:tt $(-> $cr:ty)? => $ci:ident; )* }
        cs { $( $sv:ident = $sc:ident $sa:tt $(-> $sr:ty)? => $si:ident; )* }
        me { $( $mv:ident = $mc:ident $ma:tt $(-> $mr:ty)? => $mi:ident; )* }
    ) => {
        /// Every instance function of the FMI 2.0 API (the function table's
        /// `common`, `cs` and `me` sections), for the permission tables of FMI 2.0
        /// §3.2.3 (Model Exchange) and §4.2.4 (Co-Simulation): [`Call::allowed_in`].
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Call {
            $( #[doc = concat!("`", stringify!($cc), "`")] $cv, )*
            $( #[doc = concat!("`", stringify!($sc), "` (Co-Simulation)")] $sv, )*
            $( #[doc = concat!("`", stringify!($mc), "` (Model Exchange)")] $mv, )*
        }

        impl Call {
            /// Every call, in the table's order.
            pub const ALL: &'static [Call] = &[$(Self::$cv,)* $(Self::$sv,)* $(Self::$mv,)*];

            /// The C name of the function (`"fmi2DoStep"`, ...), for log lines.
            pub fn name(self) -> &'static str {
                match self {
                    $( Self::$cv => stringify!($cc), )*
                    $( Self::$sv => stringify!($sc), )*
                    $( Self::$mv => stringify!($mc), )*
                }
            }

            /// The interface the function belongs to (`None`: both).
            #[inline]
            pub fn interface(self) -> Option<Interface> {
                match self {
                    $( Self::$cv => None, )*
                    $( Self::$sv => Some(Interface::CoSimulation), )*
                    $( Self::$mv => Some(Interface::ModelExchange), )*
                }
            }
        }
    };
}
crate::fmi2_functions!(calls);

impl Call {
    /// The standard's tables of allowed calls, column by column: FMI 2.0.4 §3.2.3
    /// (Model Exchange) and §4.2.4 (Co-Simulation). The interfaces' own states are
    /// disjoint, so one table serves both; [`Self::serves`] adds which interface a
    /// function belongs to. Inlined: with the call known where it is checked, the
    /// table folds to that call's column.
    #[inline]
    pub fn allowed_in(self, phase: Phase) -> bool {
        use Phase::*;
        let after_init = matches!(
            phase,
            EventMode
                | ContinuousTimeMode
                | StepComplete
                | StepFailed
                | StepCanceled
                | Terminated
                | Error
        );
        let me_running = matches!(phase, EventMode | ContinuousTimeMode);
        match self {
            Self::SetDebugLogging | Self::FreeInstance | Self::Reset => phase != Fatal,
            Self::SetupExperiment | Self::EnterInitializationMode => phase == Instantiated,
            Self::ExitInitializationMode => phase == InitializationMode,
            Self::Terminate => me_running || matches!(phase, StepComplete | StepFailed),
            Self::GetReal | Self::GetInteger | Self::GetBoolean | Self::GetString => {
                phase == InitializationMode || after_init
            }
            Self::SetReal | Self::SetInteger | Self::SetBoolean | Self::SetString => {
                me_running || matches!(phase, Instantiated | InitializationMode | StepComplete)
            }
            Self::GetFMUstate
            | Self::SetFMUstate
            | Self::FreeFMUstate
            | Self::SerializedFMUstateSize
            | Self::SerializeFMUstate
            | Self::DeSerializeFMUstate => phase != Fatal,
            Self::GetDirectionalDerivative => phase == InitializationMode || after_init,
            // Co-Simulation (§4.2.4)
            Self::SetRealInputDerivatives => {
                matches!(phase, Instantiated | InitializationMode | StepComplete)
            }
            Self::GetRealOutputDerivatives => {
                matches!(
                    phase,
                    StepComplete | StepFailed | StepCanceled | Terminated | Error
                )
            }
            Self::DoStep => phase == StepComplete,
            // only while a step is pending, which never happens here
            Self::CancelStep => false,
            // stepInProgress never occurs; not stepCanceled (the standard's table)
            Self::GetStatus
            | Self::GetRealStatus
            | Self::GetIntegerStatus
            | Self::GetBooleanStatus
            | Self::GetStringStatus => matches!(phase, StepComplete | StepFailed | Terminated),
            // Model Exchange (§3.2.3)
            Self::EnterEventMode | Self::SetTime => me_running,
            Self::NewDiscreteStates | Self::EnterContinuousTimeMode => phase == EventMode,
            Self::CompletedIntegratorStep | Self::SetContinuousStates => {
                phase == ContinuousTimeMode
            }
            Self::GetEventIndicators | Self::GetContinuousStates => {
                me_running || matches!(phase, InitializationMode | Terminated | Error)
            }
            Self::GetDerivatives => me_running || matches!(phase, Terminated | Error),
            Self::GetNominalsOfContinuousStates => {
                me_running || matches!(phase, Instantiated | Terminated | Error)
            }
        }
    }

    /// Whether an instance of `interface` provides this function at all.
    #[inline]
    pub fn serves(self, interface: Interface) -> bool {
        self.interface().is_none_or(|i| i == interface)
    }

    /// Whether [`Self::allowed_in`] allows this call only in states of its own
    /// interface, so that allowed implies [`Self::serves`] (the per-step check of
    /// `fmi2DoStep` is then one comparison).
    #[inline]
    pub fn only_in_own_states(self) -> bool {
        matches!(
            self,
            Self::DoStep
                | Self::CancelStep
                | Self::EnterEventMode
                | Self::NewDiscreteStates
                | Self::EnterContinuousTimeMode
                | Self::CompletedIntegratorStep
                | Self::SetTime
                | Self::SetContinuousStates
        )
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
        assert!(!Call::GetReal.allowed_in(Phase::Instantiated));
        assert!(Call::GetReal.allowed_in(Phase::InitializationMode));
        assert!(Call::GetReal.allowed_in(Phase::Error));
    }

    #[test]
    fn setters_stop_after_termination() {
        assert!(Call::SetReal.allowed_in(Phase::Instantiated));
        assert!(!Call::SetReal.allowed_in(Phase::Terminated));
        assert!(!Call::SetReal.allowed_in(Phase::StepFailed));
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
    fn model_exchange_integrates_only_in_continuous_time_mode() {
        use Phase::*;
        for phase in [
            Instantiated,
            InitializationMode,
            EventMode,
            Terminated,
            Error,
        ] {
            assert!(!Call::SetContinuousStates.allowed_in(phase), "{phase:?}");
            assert!(
                !Call::CompletedIntegratorStep.allowed_in(phase),
                "{phase:?}"
            );
        }
        assert!(Call::SetContinuousStates.allowed_in(ContinuousTimeMode));
        assert!(Call::NewDiscreteStates.allowed_in(EventMode));
        assert!(!Call::NewDiscreteStates.allowed_in(ContinuousTimeMode));
        assert!(!Call::DoStep.allowed_in(EventMode));
        assert!(!Call::DoStep.serves(Interface::ModelExchange));
        assert!(!Call::SetTime.serves(Interface::CoSimulation));
        assert!(Call::GetReal.serves(Interface::ModelExchange));
    }

    #[test]
    fn calls_only_in_own_states_are_allowed_nowhere_else() {
        use Phase::*;
        let phases = [
            Instantiated,
            InitializationMode,
            EventMode,
            ContinuousTimeMode,
            StepComplete,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
            Fatal,
        ];
        let own = |p: Phase| match p {
            EventMode | ContinuousTimeMode => Some(Interface::ModelExchange),
            StepComplete | StepFailed | StepCanceled => Some(Interface::CoSimulation),
            _ => None,
        };
        for call in Call::ALL.iter().filter(|c| c.only_in_own_states()) {
            for p in phases.iter().filter(|p| call.allowed_in(**p)) {
                assert_eq!(own(*p), call.interface(), "{} in {p:?}", call.name());
            }
        }
    }

    #[test]
    fn the_table_names_every_call_after_its_c_function() {
        assert_eq!(Call::DoStep.name(), "fmi2DoStep");
        assert_eq!(
            Call::GetNominalsOfContinuousStates.name(),
            "fmi2GetNominalsOfContinuousStates"
        );
        // the instance functions are the exported ones but the three global ones
        // (fmi2GetTypesPlatform, fmi2GetVersion, fmi2Instantiate)
        for (interface, list) in [
            (Interface::CoSimulation, crate::functions::CO_SIMULATION),
            (Interface::ModelExchange, crate::functions::MODEL_EXCHANGE),
        ] {
            let served: Vec<&str> = Call::ALL
                .iter()
                .filter(|c| c.serves(interface))
                .map(|c| c.name())
                .collect();
            assert_eq!(served, list[3..], "{interface:?}");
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
