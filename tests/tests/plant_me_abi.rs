//! NhwmmPlant as a Model Exchange FMU through its C ABI: the state machine of FMI
//! 2.0 §3.2.3 (every function of the table in every state an importer can reach,
//! accepted or refused as `fmi_layer::machine::Call` says), and the reduced ODE
//! against the Co-Simulation step it shares its right-hand side with.

use fmi_layer::ffi::*;
use fmi_layer::machine::{Call, Interface, Phase};
use nhwmm_tests::{Api, Description, Instance, RESOURCES};
use std::sync::OnceLock;

const ERROR: fmi2Status = Status::Error as fmi2Status;
const OK: fmi2Status = Status::Ok as fmi2Status;
const N: usize = 11;

fn plant() -> &'static (Api, Description) {
    static P: OnceLock<(Api, Description)> = OnceLock::new();
    P.get_or_init(|| {
        let api = Api::load("NhwmmPlant");
        let desc = Description::of(&api);
        (api, desc)
    })
}

fn me_instance<'a>(api: &'a Api, desc: &Description) -> Instance<'a> {
    Instance::try_new(api, &desc.guid, "me", fmi2ModelExchange, RESOURCES)
        .unwrap_or_else(|log| panic!("ME instantiate refused: {:?}", log.lines()))
}

/// A new Model Exchange instance brought into `phase` the way an importer does.
fn in_phase<'a>(api: &'a Api, desc: &Description, phase: Phase) -> Instance<'a> {
    let inst = me_instance(api, desc);
    let c = inst.c;
    unsafe {
        if phase == Phase::Instantiated {
            return inst;
        }
        assert_eq!(inst.setup(0.0), OK);
        assert_eq!(inst.enter(), OK);
        if phase == Phase::InitializationMode {
            return inst;
        }
        assert_eq!(inst.exit(), OK, "{:?}", inst.log.lines());
        let mut info = fmi2EventInfo::default();
        assert_eq!((api.fmi2NewDiscreteStates)(c, &mut info), OK);
        match phase {
            Phase::EventMode => {}
            Phase::ContinuousTimeMode => {
                assert_eq!((api.fmi2EnterContinuousTimeMode)(c), OK)
            }
            Phase::Terminated => assert_eq!((api.fmi2Terminate)(c), OK),
            _ => unreachable!("{phase:?}"),
        }
    }
    inst
}

/// Calls `call` once with valid arguments; its status.
fn invoke(api: &Api, desc: &Description, inst: &Instance, call: Call) -> fmi2Status {
    let c = inst.c;
    let tau = [desc.vr("tau_R")];
    let x_c = [desc.vr("x_c")];
    let (mut x, mut real, mut b1, mut b2) = ([0.5; N], 0.0, 0, 0);
    let none: [u32; 0] = [];
    let (mut int, mut boolean, mut string) = (0, 0, std::ptr::null());
    let mut status = 0;
    let mut info = fmi2EventInfo::default();
    unsafe {
        match call {
            Call::SetDebugLogging => (api.fmi2SetDebugLogging)(c, fmi2True, 0, std::ptr::null()),
            Call::FreeInstance => unreachable!("freed on drop"),
            Call::SetupExperiment => inst.setup(0.0),
            Call::EnterInitializationMode => inst.enter(),
            Call::ExitInitializationMode => inst.exit(),
            Call::Terminate => (api.fmi2Terminate)(c),
            Call::Reset => (api.fmi2Reset)(c),
            Call::GetReal => (api.fmi2GetReal)(c, x_c.as_ptr(), 1, &mut real),
            Call::GetInteger => (api.fmi2GetInteger)(c, none.as_ptr(), 0, &mut int),
            Call::GetBoolean => (api.fmi2GetBoolean)(c, none.as_ptr(), 0, &mut boolean),
            Call::GetString => (api.fmi2GetString)(c, none.as_ptr(), 0, &mut string),
            Call::SetReal => inst.set_real(&tau, &[0.1]),
            Call::SetInteger => (api.fmi2SetInteger)(c, none.as_ptr(), 0, &int),
            Call::SetBoolean => (api.fmi2SetBoolean)(c, none.as_ptr(), 0, &boolean),
            Call::SetString => (api.fmi2SetString)(c, none.as_ptr(), 0, &string),
            Call::GetFMUstate
            | Call::SetFMUstate
            | Call::FreeFMUstate
            | Call::SerializedFMUstateSize
            | Call::SerializeFMUstate
            | Call::DeSerializeFMUstate => {
                let mut s: fmi2FMUstate = std::ptr::null_mut();
                let got = (api.fmi2GetFMUstate)(c, &mut s);
                if call == Call::GetFMUstate || got != OK {
                    (api.fmi2FreeFMUstate)(c, &mut s);
                    return got;
                }
                let mut size = 0;
                let mut bytes = vec![0 as fmi2Byte; 1 << 16];
                let st = match call {
                    Call::SetFMUstate => (api.fmi2SetFMUstate)(c, s),
                    Call::SerializedFMUstateSize => {
                        (api.fmi2SerializedFMUstateSize)(c, s, &mut size)
                    }
                    Call::SerializeFMUstate => {
                        (api.fmi2SerializeFMUstate)(c, s, bytes.as_mut_ptr(), bytes.len())
                    }
                    Call::DeSerializeFMUstate => {
                        assert_eq!((api.fmi2SerializedFMUstateSize)(c, s, &mut size), OK);
                        assert_eq!(
                            (api.fmi2SerializeFMUstate)(c, s, bytes.as_mut_ptr(), size),
                            OK
                        );
                        let mut t: fmi2FMUstate = std::ptr::null_mut();
                        let st = (api.fmi2DeSerializeFMUstate)(c, bytes.as_ptr(), size, &mut t);
                        (api.fmi2FreeFMUstate)(c, &mut t);
                        st
                    }
                    _ => OK,
                };
                let freed = (api.fmi2FreeFMUstate)(c, &mut s);
                if call == Call::FreeFMUstate {
                    freed
                } else {
                    st
                }
            }
            Call::GetDirectionalDerivative => (api.fmi2GetDirectionalDerivative)(
                c,
                x_c.as_ptr(),
                1,
                tau.as_ptr(),
                1,
                &1.0,
                &mut real,
            ),
            Call::SetRealInputDerivatives => {
                (api.fmi2SetRealInputDerivatives)(c, tau.as_ptr(), 1, &1, &0.0)
            }
            Call::GetRealOutputDerivatives => {
                (api.fmi2GetRealOutputDerivatives)(c, x_c.as_ptr(), 1, &1, &mut real)
            }
            Call::DoStep => inst.step(0.0, 1e-3),
            Call::CancelStep => (api.fmi2CancelStep)(c),
            Call::GetStatus => (api.fmi2GetStatus)(c, fmi2DoStepStatus, &mut status),
            Call::GetRealStatus => (api.fmi2GetRealStatus)(c, fmi2LastSuccessfulTime, &mut real),
            Call::GetIntegerStatus => (api.fmi2GetIntegerStatus)(c, fmi2DoStepStatus, &mut int),
            Call::GetBooleanStatus => (api.fmi2GetBooleanStatus)(c, fmi2Terminated, &mut boolean),
            Call::GetStringStatus => (api.fmi2GetStringStatus)(c, fmi2PendingStatus, &mut string),
            Call::EnterEventMode => (api.fmi2EnterEventMode)(c),
            Call::NewDiscreteStates => (api.fmi2NewDiscreteStates)(c, &mut info),
            Call::EnterContinuousTimeMode => (api.fmi2EnterContinuousTimeMode)(c),
            Call::CompletedIntegratorStep => {
                (api.fmi2CompletedIntegratorStep)(c, fmi2True, &mut b1, &mut b2)
            }
            Call::SetTime => (api.fmi2SetTime)(c, 0.0),
            Call::SetContinuousStates => (api.fmi2SetContinuousStates)(c, x.as_ptr(), N),
            Call::GetDerivatives => (api.fmi2GetDerivatives)(c, x.as_mut_ptr(), N),
            Call::GetEventIndicators => (api.fmi2GetEventIndicators)(c, x.as_mut_ptr(), 0),
            Call::GetContinuousStates => (api.fmi2GetContinuousStates)(c, x.as_mut_ptr(), N),
            Call::GetNominalsOfContinuousStates => {
                (api.fmi2GetNominalsOfContinuousStates)(c, x.as_mut_ptr(), N)
            }
        }
    }
}

/// Functions the plant declares it does not provide: refused wherever they are called.
fn unsupported(call: Call) -> bool {
    matches!(
        call,
        Call::GetDirectionalDerivative
            | Call::SetRealInputDerivatives
            | Call::GetRealOutputDerivatives
            | Call::CancelStep
    )
}

#[test]
fn every_function_in_every_state_is_accepted_or_refused_as_the_standard_says() {
    let (api, desc) = plant();
    let mut checked = 0;
    for phase in [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::EventMode,
        Phase::ContinuousTimeMode,
        Phase::Terminated,
    ] {
        for &call in Call::ALL.iter().filter(|c| **c != Call::FreeInstance) {
            let inst = in_phase(api, desc, phase);
            let status = invoke(api, desc, &inst, call);
            let allowed = call.serves(Interface::ModelExchange)
                && call.allowed_in(phase)
                && !unsupported(call);
            if allowed {
                assert!(
                    status < ERROR,
                    "{} in {phase:?}: status {status}, {:?}",
                    call.name(),
                    inst.log.lines()
                );
            } else {
                assert_eq!(
                    status,
                    ERROR,
                    "{} in {phase:?} was not refused",
                    call.name()
                );
                assert!(
                    inst.log.has(&[call.name()]),
                    "{} in {phase:?}: no reason logged: {:?}",
                    call.name(),
                    inst.log.lines()
                );
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 5 * (Call::ALL.len() - 1));
}

#[test]
fn co_simulation_only_fmus_refuse_model_exchange() {
    let api = Api::load("NhwmmController");
    let desc = Description::of(&api);
    let refused = Instance::try_new(&api, &desc.guid, "me", fmi2ModelExchange, RESOURCES);
    let log = refused.err().expect("the controller has no Model Exchange");
    assert!(log.has(&["Co-Simulation FMU only"]), "{:?}", log.lines());
}

/// The reduced ODE is the Co-Simulation step's: at the case-1 start with torques,
/// the derivatives a solver reads equal the rates an explicit Euler step of the CS
/// FMU converges to (`(x(h) - x(0)) / h` for a small h agrees to O(h)).
#[test]
fn derivatives_are_the_co_simulation_steps_right_hand_side() {
    let (api, desc) = plant();
    let me = in_phase(api, desc, Phase::ContinuousTimeMode);
    let inputs: Vec<u32> = ["tau_R", "tau_L", "tau_1", "tau_2"]
        .iter()
        .map(|n| desc.vr(n))
        .collect();
    let tau = [0.3, 0.1, 0.05, -0.02];
    assert_eq!(me.set_real(&inputs, &tau), OK);
    let (mut x0, mut dx) = ([0.0; N], [0.0; N]);
    unsafe {
        assert_eq!((api.fmi2GetContinuousStates)(me.c, x0.as_mut_ptr(), N), OK);
        assert_eq!((api.fmi2GetDerivatives)(me.c, dx.as_mut_ptr(), N), OK);
    }
    let cs = Instance::new(api, desc, "cs");
    cs.initialize();
    assert_eq!(cs.set_real(&inputs, &tau), OK);
    let h = 1e-6;
    assert_eq!(cs.step(0.0, h), OK);
    let states: Vec<u32> = desc
        .doc
        .model_variables
        .variables
        .iter()
        .filter_map(|v| v.real.as_ref()?.derivative)
        .map(|i| desc.doc.model_variables.variables[i as usize - 1].value_reference)
        .collect();
    assert_eq!(states.len(), N);
    let (_, x1) = cs.get_real(&states);
    for i in 0..N {
        let fd = (x1[i] - x0[i]) / h;
        assert!(
            (fd - dx[i]).abs() <= 1e-5 * (1.0 + dx[i].abs()),
            "state {i}: finite difference {fd}, derivative {}",
            dx[i]
        );
    }
    // and the derivative variables read the same numbers
    let ders: Vec<u32> = desc
        .doc
        .model_variables
        .variables
        .iter()
        .filter(|v| v.real.as_ref().is_some_and(|r| r.derivative.is_some()))
        .map(|v| v.value_reference)
        .collect();
    let (st, read) = me.get_real(&ders);
    assert_eq!(st, OK);
    assert_eq!(read, dx);
}

#[test]
fn wrong_lengths_and_non_finite_states_are_refused() {
    let (api, desc) = plant();
    let me = in_phase(api, desc, Phase::ContinuousTimeMode);
    let mut x = [0.0; N];
    unsafe {
        assert_eq!(
            (api.fmi2GetContinuousStates)(me.c, x.as_mut_ptr(), N - 1),
            ERROR
        );
        assert!(me.log.has(&["10 elements", "11 continuous states"]));
        assert_eq!((api.fmi2GetContinuousStates)(me.c, x.as_mut_ptr(), N), OK);
        let mut bad = x;
        bad[3] = f64::NAN;
        assert_eq!((api.fmi2SetContinuousStates)(me.c, bad.as_ptr(), N), ERROR);
        let mut after = [0.0; N];
        assert_eq!(
            (api.fmi2GetContinuousStates)(me.c, after.as_mut_ptr(), N),
            OK
        );
        assert_eq!(after, x, "a refused set changes nothing");
        assert_eq!((api.fmi2GetEventIndicators)(me.c, x.as_mut_ptr(), 1), ERROR);
        assert_eq!((api.fmi2SetTime)(me.c, f64::INFINITY), ERROR);
    }
}

/// The pulse of docs/model.md §2.1, Model Exchange: its edges are time events, and it acts from
/// the event at `t_dist` to the one at `t_dist + T_dist`.
#[test]
fn the_pulse_edges_are_time_events() {
    let (api, desc) = plant();
    let me = me_instance(api, desc);
    let names = ["F_dist_x", "t_dist", "T_dist"];
    let vrs: Vec<u32> = names.iter().map(|n| desc.vr(n)).collect();
    assert_eq!(me.set_real(&vrs, &[5.0, 0.5, 0.25]), OK);
    assert_eq!(me.setup(0.0), OK);
    assert_eq!(me.enter(), OK);
    assert_eq!(me.exit(), OK);
    let mut info = fmi2EventInfo::default();
    let der = |c| {
        let mut dx = [0.0; N];
        assert_eq!(
            unsafe { (api.fmi2GetDerivatives)(c, dx.as_mut_ptr(), N) },
            OK
        );
        dx
    };
    unsafe {
        assert_eq!((api.fmi2NewDiscreteStates)(me.c, &mut info), OK);
        assert_eq!((info.nextEventTimeDefined, info.nextEventTime), (1, 0.5));
        let before = der(me.c);
        assert_eq!((api.fmi2EnterContinuousTimeMode)(me.c), OK);
        assert_eq!((api.fmi2SetTime)(me.c, 0.5), OK);
        assert_eq!(der(me.c), before, "up to the event the pulse is off");
        assert_eq!((api.fmi2EnterEventMode)(me.c), OK);
        assert_eq!((api.fmi2NewDiscreteStates)(me.c, &mut info), OK);
        assert_eq!((info.nextEventTimeDefined, info.nextEventTime), (1, 0.75));
        assert_ne!(der(me.c), before, "after it the pulse acts");
        assert_eq!((api.fmi2SetTime)(me.c, 0.75), OK);
        assert_eq!((api.fmi2NewDiscreteStates)(me.c, &mut info), OK);
        assert_eq!(info.nextEventTimeDefined, 0);
        assert_eq!(der(me.c), before, "and ends at t_dist + T_dist");
    }
}
