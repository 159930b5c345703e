//! NhwmmContactPlant driven through its C ABI (the built release .so): what used to
//! end the host process or write outside the FMI logger (issue 20), each refused with
//! fmi2Error and a message, the instance unchanged; steps shorter than MuJoCo's.

use fmi_layer::ffi::*;
use fmi_layer::snapshot;
use nhwmm_tests::{Api, Description, Instance};
use std::sync::OnceLock;

const ERROR: fmi2Status = Status::Error as fmi2Status;
const OK: fmi2Status = Status::Ok as fmi2Status;

fn contact() -> &'static (Api, Description) {
    static P: OnceLock<(Api, Description)> = OnceLock::new();
    P.get_or_init(|| {
        let api = Api::load("NhwmmContactPlant");
        let desc = Description::of(&api);
        (api, desc)
    })
}

const OUTPUTS: [&str; 8] = ["x_c", "y_c", "phi", "x_e", "y_e", "N_R", "N_L", "N_caster"];

/// Sets `name = x` and returns the status of fmi2SetReal.
fn set(inst: &Instance, desc: &Description, name: &str, x: f64) -> fmi2Status {
    inst.set_real(&[desc.vr(name)], &[x])
}

/// `caster_r = 1e200` or `r = 1e200` (which made MuJoCo end the process at
/// fmi2ExitInitializationMode: "mju_makeFrame: xaxis of contact frame undefined") is
/// refused at fmi2SetReal with the declared range; the instance then initializes.
#[test]
fn huge_geometry_is_refused_when_set() {
    let (api, desc) = contact();
    for (name, x) in [
        ("caster_r", 1e200),
        ("r", 1e200),
        ("r", -1e300),
        ("caster_x", 1e200),
        ("L_1", 1e200),
        ("b", 1e-300),
        ("max_substep", 1e-300),
    ] {
        let inst = Instance::new(api, desc, "c");
        assert_eq!(inst.setup(0.0), OK);
        assert_eq!(inst.enter(), OK);
        assert_eq!(set(&inst, desc, name, x), ERROR, "{name} = {x}");
        assert!(
            inst.log
                .has(&[&format!("{name} = {x:e} lies outside its declared range")]),
            "{name}: {:?}",
            inst.log.lines()
        );
        assert_eq!(inst.exit(), OK, "{:?}", inst.log.lines());
        assert_eq!(inst.step(0.0, 1e-3), OK, "{:?}", inst.log.lines());
    }
}

/// The byte offsets of `x`'s little-endian bytes in the payload of `blob`.
fn offsets(blob: &[u8], x: f64) -> Vec<usize> {
    let r = snapshot::payload_range(blob).unwrap();
    let pattern = x.to_le_bytes();
    (r.start..r.end - 7)
        .filter(|&at| blob[at..at + 8] == pattern)
        .collect()
}

/// A CRC-valid FMU state whose copy of `r` or `caster_r` (the model's own, the
/// instance's values, or both) is ±1e300, or whose MuJoCo step is 1e-300, is refused
/// by fmi2DeSerializeFMUstate / fmi2SetFMUstate with fmi2Error and a message, before
/// MuJoCo sees it; the instance is unchanged and steps on.
#[test]
fn forged_states_are_refused_before_mujoco_sees_them() {
    let (api, desc) = contact();
    let inst = Instance::new(api, desc, "c");
    inst.initialize();
    assert_eq!(inst.step(0.0, 1e-3), OK);
    let good = inst.serialize();
    let defaults = [("r", 0.0508), ("caster_r", 0.025), ("max_substep", 1e-4)];
    for (name, start) in defaults {
        let at = offsets(&good, start);
        // the instance's value and the model's copy (with `max_substep`: MuJoCo's step)
        assert_eq!(at.len(), 2, "{name}: {at:?}");
        for forged in [1e300_f64, -1e300, 1e-300] {
            for which in [vec![at[0]], vec![at[1]], at.clone()] {
                let mut blob = good.clone();
                for &k in &which {
                    blob[k..k + 8].copy_from_slice(&forged.to_le_bytes());
                }
                snapshot::reseal(&mut blob);
                inst.log.clear();
                assert_eq!(
                    inst.deserialize(&blob),
                    ERROR,
                    "{name} = {forged} at {which:?}"
                );
                let lines = inst.log.lines();
                let why = &lines.last().expect("a message").message;
                assert!(
                    why.contains("FMU state") && why.contains(&format!("{name} = {forged:e}")),
                    "{name} = {forged} at {which:?}: {lines:?}"
                );
                println!("{name} = {forged:e} at {which:?}: {why}");
                assert_eq!(inst.serialize(), good, "{name}: the instance changed");
            }
        }
    }
    assert_eq!(inst.step(1e-3, 1e-3), OK, "{:?}", inst.log.lines());
}

/// The outputs, all finite.
fn outputs(inst: &Instance, desc: &Description) -> Vec<f64> {
    let vrs: Vec<u32> = OUTPUTS.iter().map(|n| desc.vr(n)).collect();
    let (s, xs) = inst.get_real(&vrs);
    assert_eq!(s, OK);
    assert!(xs.iter().all(|x| x.is_finite()), "{xs:?}");
    xs
}

/// Steps shorter than MuJoCo's (`max_substep` = 0.1 ms) are one MuJoCo step of their
/// length: h = 1e-13 s and 3e-5 s, and a run to 2 s as OMSimulator makes it (1 ms
/// steps, its time a sum of steps, the last step what is left: 1.09e-13 s).
#[test]
fn steps_shorter_than_mujocos_are_taken() {
    let (api, desc) = contact();
    let inst = Instance::new(api, desc, "c");
    inst.initialize();
    let before = outputs(&inst, desc);
    assert_eq!(inst.step(0.0, 1e-13), OK, "{:?}", inst.log.lines());
    let after = outputs(&inst, desc);
    // 1e-13 s moves nothing visibly (the contacts take their load over milliseconds)
    for (a, b) in after.iter().zip(&before).take(5) {
        assert!((a - b).abs() < 1e-9, "{before:?} -> {after:?}");
    }
    assert_eq!(inst.step(1e-13, 3e-5), OK, "{:?}", inst.log.lines());

    let inst = Instance::new(api, desc, "omsimulator");
    inst.initialize();
    let (stop, mut t, mut shortest) = (2.0, 0.0_f64, f64::INFINITY);
    while t < stop {
        let h = (stop - t).min(1e-3);
        assert_eq!(
            inst.step(t, h),
            OK,
            "t = {t}, h = {h}: {:?}",
            inst.log.lines()
        );
        shortest = shortest.min(h);
        t += h;
    }
    assert!(shortest < 1e-12, "the last step was {shortest} s");
    let end = outputs(&inst, desc);
    // the robot rests on its wheels and caster
    assert!(end[5] > 10.0 && end[6] > 10.0 && end[7] > 10.0, "{end:?}");
}

/// A run that MuJoCo cannot follow (a torque of 1e12 N.m on a wheel): the step is
/// discarded (fmi2Discard), MuJoCo's own warning reaches the FMI logger (and only it: the fuzz
/// test checks standard error), the instance keeps its state.
#[test]
fn mujoco_warnings_reach_the_fmi_logger() {
    let (api, desc) = contact();
    let inst = Instance::new(api, desc, "c");
    inst.initialize();
    assert_eq!(set(&inst, desc, "tau_R", 1e12), OK);
    let good = inst.serialize();
    assert_eq!(inst.step(0.0, 1e-3), Status::Discard as fmi2Status);
    let lines = inst.log.lines();
    assert!(
        lines
            .iter()
            .any(|l| l.message.starts_with("MuJoCo: ") && l.status == Status::Warning as i32),
        "{lines:?}"
    );
    assert!(inst.log.has(&["fmi2DoStep", "MuJoCo warning"]), "{lines:?}");
    assert_eq!(
        nhwmm_tests::without_phase(inst.serialize()),
        nhwmm_tests::without_phase(good)
    );
}

/// An unstable step (a torque so large that MuJoCo's accelerations run away) is
/// fmi2Discard with MuJoCo's reason: the outputs are those from before the step, the
/// instance is in stepFailed (no further step), and a state saved before the step
/// restores it, after which a sane step succeeds (FMI 2.0 section 4.2.3).
#[test]
fn an_unstable_step_is_discarded_and_the_state_before_it_restores() {
    const DISCARD: fmi2Status = Status::Discard as fmi2Status;
    let (api, desc) = contact();
    let inst = Instance::new(api, desc, "c");
    inst.initialize();
    assert_eq!(inst.step(0.0, 1e-3), OK);
    let outputs: Vec<u32> = OUTPUTS.iter().map(|n| desc.vr(n)).collect();
    let before = inst.get_real(&outputs).1;
    let mut saved: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(unsafe { (api.fmi2GetFMUstate)(inst.c, &mut saved) }, OK);
    assert_eq!(set(&inst, desc, "tau_1", 1e15), OK);
    assert_eq!(inst.step(1e-3, 1e-3), DISCARD, "{:?}", inst.log.lines());
    assert!(
        inst.log.has(&[
            "fmi2DoStep at t = 0.001",
            "the state is kept as it was before the step"
        ]),
        "{:?}",
        inst.log.lines()
    );
    assert!(inst
        .log
        .lines()
        .iter()
        .any(|l| l.status == DISCARD && l.category == "logStatusDiscard"));
    assert_eq!(inst.get_real(&outputs), (OK, before));
    // stepFailed: no step until a state is restored; a state saved there restores
    assert_eq!(inst.step(1e-3, 1e-3), ERROR);
    let failed = inst.serialize();
    assert_eq!(inst.deserialize(&failed), OK, "{:?}", inst.log.lines());
    assert_eq!(inst.step(1e-3, 1e-3), ERROR);
    let mut last = f64::NAN;
    let s = unsafe { (api.fmi2GetRealStatus)(inst.c, fmi2LastSuccessfulTime, &mut last) };
    assert_eq!((s, last), (OK, 1e-3));
    assert_eq!(unsafe { (api.fmi2SetFMUstate)(inst.c, saved) }, OK);
    assert_eq!(set(&inst, desc, "tau_1", 0.1), OK);
    assert_eq!(inst.step(1e-3, 1e-3), OK, "{:?}", inst.log.lines());
    assert_eq!(unsafe { (api.fmi2FreeFMUstate)(inst.c, &mut saved) }, OK);
}
