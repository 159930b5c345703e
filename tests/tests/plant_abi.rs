//! NhwmmPlant driven through its C ABI (the built release .so), covering the FMI
//! layer's refusals, instance independence and FMU-state portability.

use fmi_layer::ffi::*;
use nhwmm_tests::{Api, Description, Instance, RESOURCES};
use std::ffi::CString;
use std::sync::OnceLock;

const ERROR: fmi2Status = Status::Error as fmi2Status;
const OK: fmi2Status = Status::Ok as fmi2Status;

fn plant() -> &'static (Api, Description) {
    static P: OnceLock<(Api, Description)> = OnceLock::new();
    P.get_or_init(|| {
        let api = Api::load("NhwmmPlant");
        let desc = Description::of(&api);
        (api, desc)
    })
}

fn vrs(desc: &Description, names: &[&str]) -> Vec<u32> {
    names.iter().map(|n| desc.vr(n)).collect()
}

const INPUTS: [&str; 6] = ["tau_R", "tau_L", "tau_1", "tau_2", "F_x", "F_y"];
const STATES: [&str; 11] = [
    "x_c", "y_c", "phi", "theta_R", "theta_L", "theta_1", "theta_2", "dtheta_R", "dtheta_L",
    "dtheta_1", "dtheta_2",
];

fn drive(inst: &Instance, desc: &Description, k: usize) {
    let t = k as f64 * 1e-3;
    let u = [
        0.3 + 0.1 * (3.0 * t).sin(),
        0.1,
        0.05 * (2.0 * t).cos(),
        -0.02,
        0.1,
        -0.05,
    ];
    assert_eq!(inst.set_real(&vrs(desc, &INPUTS), &u), OK);
    assert_eq!(inst.step(t, 1e-3), OK, "{:?}", inst.log.lines());
}

#[test]
fn version_and_platform() {
    let (api, _) = plant();
    unsafe {
        assert_eq!(
            std::ffi::CStr::from_ptr((api.fmi2GetVersion)())
                .to_str()
                .unwrap(),
            "2.0"
        );
        assert_eq!(
            std::ffi::CStr::from_ptr((api.fmi2GetTypesPlatform)())
                .to_str()
                .unwrap(),
            "default"
        );
    }
}

#[test]
fn instantiate_refuses_with_reasons() {
    let (api, desc) = plant();
    let bad_guid = Instance::try_new(
        api,
        "{00000000-0000-0000-0000-000000000000}",
        "p",
        fmi2CoSimulation,
        RESOURCES,
    )
    .err()
    .unwrap();
    assert!(
        bad_guid.has(&["GUID", "does not match"]),
        "{:?}",
        bad_guid.lines()
    );
    // NhwmmPlant is Model Exchange too (plant_me_abi.rs); no third interface exists
    let other = Instance::try_new(api, &desc.guid, "p", 7, RESOURCES)
        .err()
        .unwrap();
    assert!(other.has(&["fmuType 7"]), "{:?}", other.lines());
    let empty = Instance::try_new(api, &desc.guid, "", fmi2CoSimulation, RESOURCES)
        .err()
        .unwrap();
    assert!(empty.has(&["instanceName"]), "{:?}", empty.lines());
    let not_uri = Instance::try_new(api, &desc.guid, "p", fmi2CoSimulation, "/no/scheme")
        .err()
        .unwrap();
    assert!(
        not_uri.has(&["fmuResourceLocation"]),
        "{:?}",
        not_uri.lines()
    );
    // null pointers: name, GUID, resources, callbacks
    let log = Box::<nhwmm_tests::Log>::default();
    let cb = nhwmm_tests::callbacks(&log);
    let guid = CString::new(desc.guid.clone()).unwrap();
    let res = CString::new(RESOURCES).unwrap();
    unsafe {
        let c = (api.fmi2Instantiate)(
            std::ptr::null(),
            fmi2CoSimulation,
            guid.as_ptr(),
            res.as_ptr(),
            &*cb,
            0,
            0,
        );
        assert!(c.is_null());
        let c = (api.fmi2Instantiate)(
            c"p".as_ptr(),
            fmi2CoSimulation,
            std::ptr::null(),
            res.as_ptr(),
            &*cb,
            0,
            0,
        );
        assert!(c.is_null());
        // a null resource location is accepted with a warning (issue 7: some masters
        // pass NULL, and these FMUs read no resources)
        let c = (api.fmi2Instantiate)(
            c"p".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &*cb,
            0,
            0,
        );
        assert!(!c.is_null());
        (api.fmi2FreeInstance)(c);
        let c = (api.fmi2Instantiate)(
            c"p".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            res.as_ptr(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(c.is_null());
    }
    assert!(
        log.has(&["instanceName is a null pointer"])
            && log.has(&["fmuGUID"])
            && log.lines().iter().any(|l| l.status == 1
                && l.message
                    .contains("fmuResourceLocation is a null pointer; accepted")),
        "{:?}",
        log.lines()
    );
}

#[test]
fn wrong_state_calls_are_refused_and_logged() {
    let (api, desc) = plant();
    let inst = Instance::new(api, desc, "p");
    let x = [desc.vr("x_c")];
    // instantiated: no stepping, no getting, no exit, no terminate
    assert_eq!(inst.step(0.0, 1e-3), ERROR);
    assert!(
        inst.log.has(&["fmi2DoStep", "instantiated"]),
        "{:?}",
        inst.log.lines()
    );
    assert_eq!(inst.get_real(&x).0, ERROR);
    assert_eq!(inst.exit(), ERROR);
    assert_eq!(unsafe { (api.fmi2Terminate)(inst.c) }, ERROR);
    assert!(inst
        .log
        .has(&["fmi2Terminate", "not allowed", "instantiated"]));
    // initialization mode: no setup, no step
    assert_eq!(inst.setup(0.0), OK);
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.setup(0.0), ERROR);
    assert_eq!(inst.step(0.0, 1e-3), ERROR);
    assert!(inst.log.has(&["fmi2DoStep", "initializationMode"]));
    assert_eq!(inst.enter(), ERROR);
    // outputs are readable in initialization mode, from the start values
    let (s, v) = inst.get_real(&x);
    assert_eq!((s, v[0]), (OK, -0.10));
    assert_eq!(inst.exit(), OK);
    assert_eq!(inst.enter(), ERROR);
    // terminated: no step, no set
    assert_eq!(unsafe { (api.fmi2Terminate)(inst.c) }, OK);
    assert_eq!(inst.step(0.0, 1e-3), ERROR);
    assert_eq!(inst.set_real(&[desc.vr("tau_R")], &[1.0]), ERROR);
    assert!(
        inst.log.has(&["fmi2SetReal", "terminated"]),
        "{:?}",
        inst.log.lines()
    );
    // reset brings it back
    assert_eq!(unsafe { (api.fmi2Reset)(inst.c) }, OK);
    inst.initialize();
    assert_eq!(inst.step(0.0, 1e-3), OK);
}

#[test]
fn bad_values_are_refused_and_change_nothing() {
    let (api, desc) = plant();
    let inst = Instance::new(api, desc, "p");
    let m_c = desc.vr("m_c");
    assert_eq!(inst.set_real(&[m_c], &[f64::NAN]), ERROR);
    assert!(
        inst.log.has(&["m_c", "not a finite number"]),
        "{:?}",
        inst.log.lines()
    );
    assert_eq!(inst.set_real(&[m_c], &[f64::INFINITY]), ERROR);
    // a batch with one bad entry writes none of it
    assert_eq!(
        inst.set_real(&[desc.vr("m_w"), m_c], &[0.5, f64::NAN]),
        ERROR
    );
    assert_eq!(inst.set_real(&[9999], &[1.0]), ERROR);
    assert!(inst.log.has(&["unknown value reference 9999"]));
    assert_eq!(
        inst.set_real(&[desc.vr("x_c")], &[1.0]),
        ERROR,
        "outputs are not settable"
    );
    inst.initialize();
    let (_, v) = inst.get_real(&[desc.vr("m_w"), m_c]);
    assert_eq!(v, vec![0.159, 17.25]);
    // fixed parameters are frozen after initialization; inputs are not
    assert_eq!(inst.set_real(&[m_c], &[20.0]), ERROR);
    assert!(
        inst.log.has(&["m_c is a fixed parameter"]),
        "{:?}",
        inst.log.lines()
    );
    assert_eq!(inst.set_real(&[desc.vr("tau_R")], &[0.2]), OK);
    assert_eq!(inst.set_real(&[desc.vr("tau_R")], &[f64::NAN]), ERROR);
    assert_eq!(inst.get_real(&[desc.vr("tau_R")]).1[0], 0.2);
    // wrong type, null pointers
    let mut i = 0;
    assert_eq!(
        unsafe { (api.fmi2GetInteger)(inst.c, &m_c, 1, &mut i) },
        ERROR
    );
    assert!(
        inst.log.has(&["m_c", "Real", "not Integer"]),
        "{:?}",
        inst.log.lines()
    );
    let mut x = 0.0;
    assert_eq!(
        unsafe { (api.fmi2GetReal)(inst.c, std::ptr::null(), 1, &mut x) },
        ERROR
    );
    assert_eq!(
        unsafe { (api.fmi2GetReal)(inst.c, &m_c, 1, std::ptr::null_mut()) },
        ERROR
    );
    assert!(inst.log.has(&["null pointer"]));
    assert_eq!(
        unsafe { (api.fmi2GetReal)(std::ptr::null_mut(), &m_c, 1, &mut x) },
        ERROR
    );
    assert_eq!(
        unsafe { (api.fmi2DoStep)(std::ptr::null_mut(), 0.0, 1e-3, 0) },
        ERROR
    );
    // the instance still steps: nothing was lost
    assert_eq!(inst.step(0.0, 1e-3), OK);
}

#[test]
fn non_physical_parameters_are_refused() {
    let (api, desc) = plant();
    // declared bounds (masses, inertias, friction >= 0; m_c, b, r, L_1, L_2 > 0)
    // are enforced at set
    let inst = Instance::new(api, desc, "p");
    for name in ["m_c", "r"] {
        assert_eq!(inst.set_real(&[desc.vr(name)], &[0.0]), ERROR, "{name}");
        assert!(
            inst.log.has(&[name, "outside its declared range"]),
            "{:?}",
            inst.log.lines()
        );
    }
    // the rest of the physics is checked at fmi2ExitInitializationMode
    // the look-ahead point on the axle, L_a = -d: not a bound, refused there
    {
        let (name, bad, good, words) = ("L_a", -0.116, 0.1, ["L_a", "singular"]);
        let inst = Instance::new(api, desc, "p");
        assert_eq!(inst.set_real(&[desc.vr(name)], &[bad]), OK);
        assert_eq!(inst.setup(0.0), OK);
        assert_eq!(inst.enter(), OK);
        assert_eq!(inst.exit(), ERROR);
        assert!(inst.log.has(&words), "{name}: {:?}", inst.log.lines());
        // corrected, the same instance initializes
        assert_eq!(inst.set_real(&[desc.vr(name)], &[good]), OK);
        assert_eq!(inst.exit(), OK, "{:?}", inst.log.lines());
    }
}

#[test]
fn do_step_checks_time_and_step_size() {
    let (api, desc) = plant();
    let inst = Instance::new(api, desc, "p");
    inst.initialize();
    assert_eq!(inst.step(0.0, 0.0), ERROR);
    assert_eq!(inst.step(0.0, -1e-3), ERROR);
    assert_eq!(inst.step(0.0, f64::NAN), ERROR);
    assert_eq!(inst.step(0.5, 1e-3), ERROR);
    assert!(
        inst.log.has(&["does not continue"]),
        "{:?}",
        inst.log.lines()
    );
    assert_eq!(inst.step(0.0, 1e-3), OK);
    let mut t = 0.0;
    assert_eq!(
        unsafe { (api.fmi2GetRealStatus)(inst.c, fmi2LastSuccessfulTime, &mut t) },
        OK
    );
    assert_eq!(t, 1e-3);
    let mut b = 1;
    assert_eq!(
        unsafe { (api.fmi2GetBooleanStatus)(inst.c, fmi2Terminated, &mut b) },
        OK
    );
    assert_eq!(b, fmi2False);
    let mut s = 0;
    assert_eq!(
        unsafe { (api.fmi2GetStatus)(inst.c, fmi2DoStepStatus, &mut s) },
        Status::Discard as i32
    );
}

#[test]
fn unsupported_functions_say_why() {
    let (api, desc) = plant();
    let inst = Instance::new(api, desc, "p");
    inst.initialize();
    unsafe {
        assert_eq!((api.fmi2CancelStep)(inst.c), ERROR);
        assert_eq!(
            (api.fmi2GetDirectionalDerivative)(
                inst.c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null_mut()
            ),
            ERROR
        );
        assert_eq!(
            (api.fmi2SetRealInputDerivatives)(
                inst.c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null()
            ),
            ERROR
        );
        assert_eq!(
            (api.fmi2GetRealOutputDerivatives)(
                inst.c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null_mut()
            ),
            ERROR
        );
    }
    assert!(inst.log.has(&["providesDirectionalDerivative is false"]));
    assert!(inst.log.has(&["canInterpolateInputs is false"]));
    assert!(inst.log.has(&["maxOutputDerivativeOrder is 0"]));
    // they refused without harming the instance
    assert_eq!(inst.step(0.0, 1e-3), OK);
}

#[test]
fn debug_logging_categories() {
    let (api, desc) = plant();
    let inst = Instance::new(api, desc, "p");
    let calls = [c"logCalls".as_ptr()];
    assert_eq!(
        unsafe { (api.fmi2SetDebugLogging)(inst.c, fmi2True, 1, calls.as_ptr()) },
        OK
    );
    inst.initialize();
    assert!(inst
        .log
        .lines()
        .iter()
        .any(|l| l.category == "logCalls" && l.message.contains("fmi2ExitInitializationMode")));
    let unknown = [c"logNoSuchThing".as_ptr()];
    assert_eq!(
        unsafe { (api.fmi2SetDebugLogging)(inst.c, fmi2True, 1, unknown.as_ptr()) },
        ERROR
    );
    assert!(inst.log.has(&["unknown log category", "logNoSuchThing"]));
    // all off: even errors are silent, as the master asked
    assert_eq!(
        unsafe { (api.fmi2SetDebugLogging)(inst.c, fmi2False, 0, std::ptr::null()) },
        OK
    );
    inst.log.clear();
    assert_eq!(inst.step(9.0, 1e-3), ERROR);
    assert!(inst.log.lines().is_empty(), "{:?}", inst.log.lines());
    for cat in ["logStatusError", "logStatusWarning", "logAll", "logCalls"] {
        assert!(
            desc.xml.contains(&format!("<Category name=\"{cat}\"")),
            "{cat} not declared"
        );
    }
}

#[test]
fn interleaved_instances_are_independent() {
    let (api, desc) = plant();
    let states = vrs(desc, &STATES);
    let alone = |m_c: f64| {
        let inst = Instance::new(api, desc, "alone");
        assert_eq!(inst.set_real(&[desc.vr("m_c")], &[m_c]), OK);
        inst.initialize();
        (0..500).for_each(|k| drive(&inst, desc, k));
        inst.get_real(&states).1
    };
    let (a_alone, b_alone) = (alone(17.25), alone(25.0));
    let a = Instance::new(api, desc, "a");
    let b = Instance::new(api, desc, "b");
    assert_eq!(b.set_real(&[desc.vr("m_c")], &[25.0]), OK);
    a.initialize();
    b.initialize();
    for k in 0..500 {
        drive(&a, desc, k);
        drive(&b, desc, k);
    }
    assert_eq!(a.get_real(&states).1, a_alone);
    assert_eq!(b.get_real(&states).1, b_alone);
    assert_ne!(a_alone, b_alone);
}

#[test]
fn fmu_state_rolls_back_and_resets() {
    let (api, desc) = plant();
    let states = vrs(desc, &STATES);
    let inst = Instance::new(api, desc, "p");
    inst.initialize();
    (0..100).for_each(|k| drive(&inst, desc, k));
    let saved = inst.serialize();
    (100..300).for_each(|k| drive(&inst, desc, k));
    let first = inst.get_real(&states).1;
    assert_eq!(inst.deserialize(&saved), OK, "{:?}", inst.log.lines());
    (100..300).for_each(|k| drive(&inst, desc, k));
    assert_eq!(inst.get_real(&states).1, first);
    assert_eq!(unsafe { (api.fmi2Reset)(inst.c) }, OK);
    inst.initialize();
    assert_eq!(
        inst.get_real(&[desc.vr("x_c"), desc.vr("dtheta_R")]).1,
        vec![-0.10, 0.0]
    );
}

#[test]
fn corrupt_or_foreign_states_are_refused() {
    let (api, desc) = plant();
    let inst = Instance::new(api, desc, "p");
    inst.initialize();
    drive(&inst, desc, 0);
    let good = inst.serialize();
    let before = inst.get_real(&vrs(desc, &STATES)).1;
    let mut flipped = good.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 1;
    assert_eq!(inst.deserialize(&flipped), ERROR);
    assert!(inst.log.has(&["checksum"]), "{:?}", inst.log.lines());
    assert_eq!(inst.deserialize(&good[..good.len() - 7]), ERROR);
    assert_eq!(inst.deserialize(b"not a state at all"), ERROR);
    assert_eq!(inst.deserialize(&[]), ERROR);
    // nothing changed, and the instance goes on
    assert_eq!(inst.get_real(&vrs(desc, &STATES)).1, before);
    drive(&inst, desc, 1);
}

#[test]
fn serialized_state_continues_bit_identically_in_another_process() {
    let (api, desc) = plant();
    let states = vrs(desc, &STATES);
    let inst = Instance::new(api, desc, "p");
    inst.initialize();
    (0..250).for_each(|k| drive(&inst, desc, k));
    let file = std::env::temp_dir().join(format!("nhwmm-plant-state-{}.bin", std::process::id()));
    std::fs::write(&file, inst.serialize()).unwrap();
    // continue here with the last inputs held
    let mut here = Vec::new();
    for k in 250..350 {
        assert_eq!(inst.step(k as f64 * 1e-3, 1e-3), OK);
        here.push(
            inst.get_real(&states)
                .1
                .iter()
                .map(|x| format!("{:016x}", x.to_bits()))
                .collect::<Vec<_>>()
                .join(" "),
        );
    }
    let vr_list = states
        .iter()
        .map(u32::to_string)
        .collect::<Vec<_>>()
        .join(",");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_restore_and_step"))
        .args([
            "NhwmmPlant",
            file.to_str().unwrap(),
            "0.25",
            "0.001",
            "100",
            &vr_list,
        ])
        .env("NHWMM_LIB_DIR", nhwmm_tests::lib_dir())
        .output()
        .unwrap();
    std::fs::remove_file(&file).ok();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let there: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    assert_eq!(there.len(), 100);
    assert_eq!(here, there);
}
