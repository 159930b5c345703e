//! The FMI layer's contract on bad input, through the C ABI of the three built
//! FMUs (issue 7, points 3-5): what a call returns and logs, non-finite results,
//! bounded work per call, restored states validated as at initialization, FMU
//! states reused, warnings returned as fmi2Warning, `#` escaped, and reads in
//! initialization mode that open nothing.

use fmi_layer::ffi::*;
use fmi_layer::snapshot;
use nhwmm_tests::{without_phase, Api, Description, Instance};
use std::ffi::{CStr, CString};
use std::net::TcpListener;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

const OK: fmi2Status = Status::Ok as fmi2Status;
const WARNING: fmi2Status = Status::Warning as fmi2Status;
const ERROR: fmi2Status = Status::Error as fmi2Status;

fn fmu(id: &'static str) -> &'static (Api, Description) {
    static P: OnceLock<(Api, Description)> = OnceLock::new();
    static C: OnceLock<(Api, Description)> = OnceLock::new();
    static G: OnceLock<(Api, Description)> = OnceLock::new();
    let cell = match id {
        "NhwmmPlant" => &P,
        "NhwmmController" => &C,
        _ => &G,
    };
    cell.get_or_init(|| {
        let api = Api::load(id);
        let desc = Description::of(&api);
        (api, desc)
    })
}

fn set_reals(i: &Instance, d: &Description, pairs: &[(&str, f64)]) -> fmi2Status {
    let vrs: Vec<u32> = pairs.iter().map(|(n, _)| d.vr(n)).collect();
    let xs: Vec<f64> = pairs.iter().map(|(_, x)| *x).collect();
    i.set_real(&vrs, &xs)
}

fn set_int(i: &Instance, d: &Description, name: &str, x: i32) -> fmi2Status {
    let vr = d.vr(name);
    unsafe { (i.api.fmi2SetInteger)(i.c, &vr, 1, &x) }
}

fn set_str(i: &Instance, d: &Description, name: &str, x: &str) -> fmi2Status {
    let vr = d.vr(name);
    let s = CString::new(x).unwrap();
    let p = s.as_ptr();
    unsafe { (i.api.fmi2SetString)(i.c, &vr, 1, &p) }
}

/// Every Real output of the FMU, by value reference.
fn real_outputs(d: &Description) -> Vec<u32> {
    d.xml
        .split("<ScalarVariable")
        .skip(1)
        .filter(|v| v.contains("causality=\"output\"") && v.contains("<Real"))
        .map(|v| {
            let r = v.split("valueReference=\"").nth(1).unwrap();
            r[..r.find('"').unwrap()].parse().unwrap()
        })
        .collect()
}

fn all_finite(i: &Instance, d: &Description) -> bool {
    let (s, v) = i.get_real(&real_outputs(d));
    assert!(s == OK || s == WARNING, "{:?}", i.log.lines());
    v.iter().all(|x| x.is_finite())
}

const PLANT_TORQUES: [&str; 4] = ["tau_R", "tau_L", "tau_1", "tau_2"];

#[test]
fn call_trace_logs_the_status_the_call_returns() {
    let (api, d) = fmu("NhwmmPlant");
    let inst = Instance::new(api, d, "p");
    let calls = [c"logCalls".as_ptr()];
    assert_eq!(
        unsafe { (api.fmi2SetDebugLogging)(inst.c, fmi2True, 1, calls.as_ptr()) },
        OK
    );
    // refused at fmi2ExitInitializationMode (r = 0 is refused at set: its bound)
    assert_eq!(set_reals(&inst, d, &[("L_a", -0.116)]), OK);
    assert_eq!(inst.setup(0.0), OK);
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.exit(), ERROR);
    let exits: Vec<_> = inst
        .log
        .lines()
        .into_iter()
        .filter(|l| l.category == "logCalls" && l.message.contains("fmi2ExitInitializationMode"))
        .collect();
    assert_eq!(exits.len(), 1, "{exits:?}");
    assert_eq!(exits[0].status, ERROR);
    assert!(exits[0].message.ends_with("-> fmi2Error"), "{exits:?}");
    // the error itself is logged before the trace line
    assert!(inst.log.has(&["L_a", "singular"]));
    assert_eq!(set_reals(&inst, d, &[("L_a", 0.1)]), OK);
    assert_eq!(inst.exit(), OK);
    let last = inst.log.lines().pop().unwrap();
    assert_eq!((last.status, last.category.as_str()), (OK, "logCalls"));
    assert!(last.message.ends_with("-> fmi2OK"), "{last:?}");
}

#[test]
fn plant_huge_torques_never_step_ok_with_a_non_finite_output() {
    let (api, d) = fmu("NhwmmPlant");
    let inst = Instance::new(api, d, "p");
    inst.initialize();
    let pairs: Vec<_> = PLANT_TORQUES.iter().map(|n| (*n, 1e6)).collect();
    assert_eq!(set_reals(&inst, d, &pairs), OK);
    let mut failed = false;
    for k in 0..50 {
        let before = inst.serialize();
        let outputs_before = inst.get_real(&real_outputs(d)).1;
        let s = inst.step(k as f64 * 1e-3, 1e-3);
        if s == OK {
            assert!(
                all_finite(&inst, d),
                "step {k} returned fmi2OK with a non-finite output"
            );
            continue;
        }
        assert_eq!(s, ERROR);
        // the state is exactly as before the failed step (all but the phase)
        assert_eq!(inst.get_real(&real_outputs(d)).1, outputs_before);
        assert_eq!(without_phase(inst.serialize()), without_phase(before));
        let msg = inst.log.lines().last().unwrap().message.clone();
        assert!(
            !msg.starts_with("fmi2DoStep at t = 0, h = 0.001: the reduced"),
            "{msg}"
        );
        assert!(msg.contains("kept as it was before the step"), "{msg}");
        assert!(
            ["kinetic_energy", "dtheta_", "theta_", "reached"]
                .iter()
                .any(|w| msg.contains(w)),
            "the message names what overflowed: {msg}"
        );
        failed = true;
        break;
    }
    assert!(failed, "1e6 N.m torques must overflow within 50 ms");
}

#[test]
fn plant_stiff_friction_is_blamed_on_overflow_not_on_the_inertia_matrix() {
    let (api, d) = fmu("NhwmmPlant");
    let inst = Instance::new(api, d, "p");
    assert_eq!(
        set_reals(&inst, d, &[("c_w", 1e12), ("dtheta_R0", 1.0)]),
        OK
    );
    inst.initialize();
    let mut status = OK;
    for k in 0..20 {
        status = inst.step(k as f64 * 1e-3, 1e-3);
        if status != OK {
            break;
        }
        assert!(all_finite(&inst, d));
    }
    assert_eq!(status, ERROR);
    let msg = inst.log.lines().last().unwrap().message.clone();
    assert!(
        msg.starts_with("fmi2DoStep at t = 0, h = 0.001: the state overflowed"),
        "{msg}"
    );
    assert!(msg.contains("would change by"), "{msg}");
    assert!(!msg.contains("positive definite"), "{msg}");
}

#[test]
fn initialization_refuses_parameters_with_non_finite_derived_quantities() {
    let (api, d) = fmu("NhwmmPlant");
    for pairs in [
        vec![("dtheta_20", 1e160)],
        vec![("dtheta_L0", -1e300)],
        vec![("d", -1e6), ("dtheta_R0", 1e150)],
        vec![("L_1", 1e200), ("m_2", 1e200)],
    ] {
        let inst = Instance::new(api, d, "p");
        assert_eq!(set_reals(&inst, d, &pairs), OK);
        assert_eq!(inst.setup(0.0), OK);
        assert_eq!(inst.enter(), OK);
        let s = inst.exit();
        assert_eq!(s, ERROR, "{pairs:?} initialized: {:?}", inst.log.lines());
        assert!(inst.log.has(&["fmi2ExitInitializationMode"]));
    }
    // d = -1e6 alone: either refused, or every output finite
    let inst = Instance::new(api, d, "p");
    assert_eq!(set_reals(&inst, d, &[("d", -1e6)]), OK);
    assert_eq!(inst.setup(0.0), OK);
    assert_eq!(inst.enter(), OK);
    if inst.exit() == OK {
        assert!(all_finite(&inst, d));
    }

    let (api, d) = fmu("NhwmmGateway");
    for pairs in [
        vec![("k_t", f64::MAX)],
        vec![("k_t", 1e300), ("gear_1", 1e10)],
        vec![("gear_w", 1e306)],
    ] {
        let inst = Instance::new(api, d, "g");
        assert_eq!(set_reals(&inst, d, &pairs), OK);
        assert_eq!(inst.setup(0.0), OK);
        assert_eq!(inst.enter(), OK);
        assert_eq!(inst.exit(), ERROR, "{pairs:?}: {:?}", inst.log.lines());
        assert!(
            inst.log.has(&["is not a positive finite number"]),
            "{:?}",
            inst.log.lines()
        );
    }
}

/// Angles at the end of the number line are a jump from the last sample acted on
/// (controller/src/sample_check.rs): the sample is not acted on, the torques are zero,
/// every output finite, a warning says why; the next sensible sample is acted on.
#[test]
fn controller_overflowing_measurements_are_not_acted_on() {
    let (api, d) = fmu("NhwmmController");
    for pairs in [
        vec![("q_1", -f64::MAX), ("q_2", -f64::MAX)],
        vec![("theta_R", -f64::MAX)],
    ] {
        let inst = Instance::new(api, d, "c");
        inst.initialize();
        assert_eq!(inst.step(0.0, 1e-3), OK);
        let (_, good) = inst.get_real(&pairs.iter().map(|(n, _)| d.vr(n)).collect::<Vec<_>>());
        assert_eq!(set_reals(&inst, d, &pairs), OK);
        inst.log.clear();
        assert_eq!(inst.step(1e-3, 1e-3), WARNING, "{pairs:?}");
        assert!(all_finite(&inst, d), "{pairs:?}");
        assert!(
            inst.log.has(&["encoder angle jumped"]),
            "{:?}",
            inst.log.lines()
        );
        let torques: Vec<u32> = PLANT_TORQUES.iter().map(|n| d.vr(n)).collect();
        assert_eq!(inst.get_real(&torques).1, vec![0.0; 4], "{pairs:?}");
        let back: Vec<(&str, f64)> = pairs.iter().map(|(n, _)| *n).zip(good).collect();
        assert_eq!(set_reals(&inst, d, &back), OK);
        assert_eq!(inst.step(2e-3, 1e-3), OK, "{:?}", inst.log.lines());
    }
}

#[test]
fn plant_work_per_call_is_bounded() {
    let (api, d) = fmu("NhwmmPlant");
    let inst = Instance::new(api, d, "p");
    // the declared minimum of max_substep
    assert_eq!(set_reals(&inst, d, &[("max_substep", 1e-7)]), ERROR);
    // the bound below is 20,000 internal steps: 5 s at this max_substep
    assert_eq!(set_reals(&inst, d, &[("max_substep", 2.5e-4)]), OK);
    inst.initialize();
    for h in [1000.0, 1e9, 1e300] {
        assert_eq!(inst.step(0.0, h), ERROR, "h = {h}");
        assert!(
            inst.log.has(&["internal steps", "split the step"]),
            "{:?}",
            inst.log.lines()
        );
    }
    // refused before running: the instance goes on
    assert_eq!(inst.step(0.0, 1e-3), OK, "{:?}", inst.log.lines());
    // a longest allowed step still runs
    assert_eq!(inst.step(1e-3, 5.0), OK, "{:?}", inst.log.lines());
    assert_eq!(inst.step(5.001, 5.001), ERROR);
}

#[test]
fn restored_states_are_validated_as_at_initialization() {
    let (api, d) = fmu("NhwmmPlant");
    let inst = Instance::new(api, d, "p");
    // a max_substep other than the default, to find it in the blob below
    assert_eq!(set_reals(&inst, d, &[("max_substep", 2.5e-4)]), OK);
    inst.initialize();
    assert_eq!(inst.step(0.0, 1e-3), OK);
    let good = inst.serialize();
    let phase_at = snapshot::payload_range(&good).unwrap().start;
    assert_eq!(good[phase_at], 2, "stepComplete is the third phase");
    // phases a saved state never holds: stepCanceled, fatal (stepFailed, after a
    // discarded step, it may: tests/tests/contact_abi.rs)
    for phase in [4u8, 7] {
        let mut bad = good.clone();
        bad[phase_at] = phase;
        snapshot::reseal(&mut bad);
        assert_eq!(inst.deserialize(&bad), ERROR, "phase {phase}");
        assert!(inst.log.has(&["never saves"]), "{:?}", inst.log.lines());
    }
    // max_substep patched to 1e-300: in the values (first), in the model (last)
    let pattern = 2.5e-4f64.to_le_bytes();
    let hits: Vec<usize> = good
        .windows(8)
        .enumerate()
        .filter(|(_, w)| *w == pattern)
        .map(|(i, _)| i)
        .collect();
    assert!(hits.len() >= 2, "{hits:?}");
    for (at, words) in [
        (hits[0], "outside its declared range"),
        (*hits.last().unwrap(), "max_substep"),
    ] {
        let mut bad = good.clone();
        bad[at..at + 8].copy_from_slice(&1e-300f64.to_le_bytes());
        snapshot::reseal(&mut bad);
        assert_eq!(inst.deserialize(&bad), ERROR);
        assert!(inst.log.has(&[words]), "{:?}", inst.log.lines());
    }
    // a non-finite value anywhere in the values
    let x_at = good
        .windows(8)
        .position(|w| w == inst.get_real(&[d.vr("x_c")]).1[0].to_le_bytes())
        .unwrap();
    let mut bad = good.clone();
    bad[x_at..x_at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    snapshot::reseal(&mut bad);
    assert_eq!(inst.deserialize(&bad), ERROR);
    assert!(inst.log.has(&["not a finite number"]));
    // nothing was changed by the refusals; the good state restores and steps
    assert_eq!(inst.deserialize(&good), OK);
    assert_eq!(inst.step(1e-3, 1e-3), OK);
    // status queries: not in stepCanceled (refused already at restore) nor error
    let mut t = 0.0;
    assert_eq!(
        unsafe { (api.fmi2GetRealStatus)(inst.c, fmi2LastSuccessfulTime, &mut t) },
        OK
    );
    assert_eq!(t, 2e-3);
}

#[test]
fn deserialize_reuses_the_state_it_is_given() {
    for id in ["NhwmmPlant", "NhwmmController", "NhwmmGateway"] {
        let (api, d) = fmu(id);
        let inst = Instance::new(api, d, "s");
        inst.initialize();
        let blob = inst.serialize();
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        unsafe {
            assert_eq!(
                (api.fmi2DeSerializeFMUstate)(inst.c, blob.as_ptr() as _, blob.len(), &mut state),
                OK
            );
            let first = state;
            for _ in 0..100_000 {
                assert_eq!(
                    (api.fmi2DeSerializeFMUstate)(
                        inst.c,
                        blob.as_ptr() as _,
                        blob.len(),
                        &mut state
                    ),
                    OK
                );
                assert_eq!(state, first, "{id}: a new state was allocated");
            }
            assert_eq!((api.fmi2SetFMUstate)(inst.c, state), OK);
            assert_eq!((api.fmi2FreeFMUstate)(inst.c, &mut state), OK);
        }
    }
}

#[test]
fn a_call_that_logs_a_warning_returns_fmi2_warning() {
    let (api, d) = fmu("NhwmmController");
    let inst = Instance::new(api, d, "c");
    inst.initialize();
    assert_eq!(inst.step(0.0, 1e-3), OK);
    assert_eq!(inst.step(1e-3, 1e-3), OK);
    // an encoder jump of 1000 rad in 1 ms is not acted on, with a warning
    let (_, before) = inst.get_real(&[d.vr("theta_R")]);
    assert_eq!(set_reals(&inst, d, &[("theta_R", 1000.0)]), OK);
    inst.log.clear();
    assert_eq!(inst.step(2e-3, 1e-3), WARNING, "{:?}", inst.log.lines());
    assert!(inst.log.has(&["encoder angle jumped"]));
    // the next quiet step (the glitch gone) is fmi2OK again
    assert_eq!(set_reals(&inst, d, &[("theta_R", before[0])]), OK);
    assert_eq!(inst.step(3e-3, 1e-3), OK, "{:?}", inst.log.lines());
}

#[test]
fn hash_signs_in_messages_are_escaped() {
    let (api, d) = fmu("NhwmmGateway");
    let inst = Instance::new(api, d, "g");
    assert_eq!(set_int(&inst, d, "mode", 1), OK);
    assert_eq!(set_str(&inst, d, "link", "board#7"), OK);
    assert_eq!(inst.setup(0.0), OK);
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.exit(), ERROR);
    let lines = inst.log.lines();
    assert!(inst.log.has(&["board##7"]), "{lines:?}");
    for l in &lines {
        assert!(
            !l.message.replace("##", "").contains('#'),
            "an unescaped #: {l:?}"
        );
    }
}

/// A TCP listener that counts the connections it accepts and holds them open.
fn counting_listener() -> (u16, Arc<AtomicUsize>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let count = Arc::new(AtomicUsize::new(0));
    let c = count.clone();
    std::thread::spawn(move || {
        let mut held = Vec::new();
        for stream in listener.incoming().flatten() {
            c.fetch_add(1, Ordering::SeqCst);
            held.push(stream);
        }
    });
    (port, count)
}

#[test]
fn reads_in_initialization_mode_open_no_link() {
    let (api, d) = fmu("NhwmmGateway");
    let (port, accepts) = counting_listener();
    let inst = Instance::new(api, d, "g");
    assert_eq!(set_int(&inst, d, "mode", 1), OK);
    assert_eq!(set_str(&inst, d, "link", &format!("127.0.0.1:{port}")), OK);
    assert_eq!(set_reals(&inst, d, &[("timeout", 0.2)]), OK);
    assert_eq!(inst.setup(0.0), OK);
    assert_eq!(inst.enter(), OK);
    let counts: Vec<u32> = ["count_R", "count_L", "count_1", "count_2"]
        .iter()
        .map(|n| d.vr(n))
        .collect();
    for k in 0..20 {
        let (s, _) = inst.get_real(&[d.vr("tau_R"), d.vr("theta_R_enc")]);
        assert_eq!(s, OK, "{:?}", inst.log.lines());
        let mut out = [0i32; 4];
        let s = unsafe { (api.fmi2GetInteger)(inst.c, counts.as_ptr(), 4, out.as_mut_ptr()) };
        assert_eq!(s, OK);
        // a set makes the next read compute the preview again
        assert_eq!(
            set_reals(&inst, d, &[("tau_R_cmd", f64::from(k) * 0.01)]),
            OK
        );
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    assert_eq!(accepts.load(Ordering::SeqCst), 0, "a read opened the link");
    // exit opens it (the listener never answers the handshake, so it times out)
    assert_eq!(inst.exit(), ERROR);
    std::thread::sleep(std::time::Duration::from_millis(100));
    assert_eq!(accepts.load(Ordering::SeqCst), 1);
}

#[test]
fn get_string_buffers_stay_valid_across_other_calls() {
    let (api, d) = fmu("NhwmmGateway");
    let inst = Instance::new(api, d, "g");
    let vrs = [d.vr("link"), d.vr("frame_log")];
    let mut out = [std::ptr::null::<std::ffi::c_char>(); 2];
    let read = |out: &mut [fmi2String; 2]| unsafe {
        (api.fmi2GetString)(inst.c, vrs.as_ptr(), 2, out.as_mut_ptr())
    };
    assert_eq!(inst.setup(0.0), OK);
    assert_eq!(inst.enter(), OK);
    assert_eq!(read(&mut out), OK);
    let text = |p: fmi2String| unsafe { CStr::from_ptr(p) }.to_str().unwrap().to_owned();
    assert_eq!(text(out[0]), "127.0.0.1:5555");
    // other calls of the instance leave the returned strings alone
    assert_eq!(set_str(&inst, d, "link", "10.0.0.1:1"), OK);
    assert_eq!(inst.get_real(&[d.vr("tau_R")]).0, OK);
    assert_eq!(inst.exit(), OK, "{:?}", inst.log.lines());
    assert_eq!(inst.step(0.0, 1e-3), OK);
    assert_eq!(text(out[0]), "127.0.0.1:5555");
    assert_eq!(text(out[1]), "");
    // the next fmi2GetString returns the new value
    let mut again = [std::ptr::null::<std::ffi::c_char>(); 2];
    assert_eq!(read(&mut again), OK);
    assert_eq!(text(again[0]), "10.0.0.1:1");
}

#[test]
fn every_enumerated_integer_refuses_codes_outside_its_set() {
    for (id, name, codes) in [
        ("NhwmmController", "null_space", 1..=2),
        ("NhwmmController", "case", 0..=3),
        ("NhwmmController", "pose_source", 0..=1),
        ("NhwmmController", "rate_source", 0..=1),
        ("NhwmmController", "rate_estimator", 0..=1),
        ("NhwmmGateway", "mode", 0..=1),
    ] {
        let (api, d) = fmu(id);
        let inst = Instance::new(api, d, "e");
        for bad in [*codes.start() - 1, *codes.end() + 1, i32::MIN, i32::MAX] {
            assert_eq!(set_int(&inst, d, name, bad), ERROR, "{name} = {bad}");
            assert!(
                inst.log.has(&[name, "outside its declared range"]),
                "{name}: {:?}",
                inst.log.lines()
            );
        }
        for good in codes {
            assert_eq!(set_int(&inst, d, name, good), OK, "{name} = {good}");
        }
        // the declaration carries the set
        let at = d.xml.find(&format!("name=\"{name}\"")).unwrap();
        let decl = &d.xml[at..at + d.xml[at..].find("</ScalarVariable>").unwrap()];
        assert!(decl.contains("min=") && decl.contains("max="), "{decl}");
    }
}

/// Reals that are truly dimensionless: ratios of two quantities of one kind (gears;
/// the controller's friction coefficient, a force over a force, like the contact
/// plant's `mu`).
const DIMENSIONLESS: [&str; 4] = ["gear_w", "gear_1", "gear_2", "mu_hat"];

#[test]
fn every_dimensional_real_declares_its_unit() {
    for id in ["NhwmmPlant", "NhwmmController", "NhwmmGateway"] {
        let (_, d) = fmu(id);
        let mut without = Vec::new();
        for v in d.xml.split("<ScalarVariable").skip(1) {
            let v = &v[..v.find("</ScalarVariable>").unwrap()];
            let name = v.split("name=\"").nth(1).unwrap();
            let name = &name[..name.find('"').unwrap()];
            if let Some(real) = v.split("<Real").nth(1) {
                let real = &real[..real.find("/>").unwrap_or(real.len())];
                if !real.contains(" unit=\"") {
                    without.push(name.to_owned());
                }
            }
        }
        let unexpected: Vec<_> = without
            .iter()
            .filter(|n| !DIMENSIONLESS.contains(&n.as_str()))
            .collect();
        assert!(
            unexpected.is_empty(),
            "{id}: Reals without a unit: {unexpected:?}"
        );
    }
    // and K_F is a gain per unit of force and mass: 1/kg
    let (_, d) = fmu("NhwmmController");
    let at = d.xml.find("name=\"K_F\"").unwrap();
    assert!(d.xml[at..]
        .split("</ScalarVariable>")
        .next()
        .unwrap()
        .contains("unit=\"1/kg\""));
}
