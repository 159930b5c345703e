//! NhwmmController through its C ABI: configuration refused at initialization with
//! clear messages, FMU states that belong to another model refused, and the
//! controller's own state round trip.

use fmi_layer::ffi::*;
use nhwmm_tests::{Api, Description, Instance};
use std::sync::OnceLock;

const ERROR: fmi2Status = Status::Error as fmi2Status;
const OK: fmi2Status = Status::Ok as fmi2Status;

fn load(id: &'static str) -> (Api, Description) {
    let api = Api::load(id);
    let desc = Description::of(&api);
    (api, desc)
}

fn controller() -> &'static (Api, Description) {
    static C: OnceLock<(Api, Description)> = OnceLock::new();
    C.get_or_init(|| load("NhwmmController"))
}

fn set_integer(inst: &Instance, vr: u32, x: i32) -> fmi2Status {
    unsafe { (inst.api.fmi2SetInteger)(inst.c, &vr, 1, &x) }
}

type Configure = Box<dyn Fn(&Instance, &Description)>;

/// Sets up, applies `configure` in initialization mode, and exits initialization.
fn exit_with(configure: impl Fn(&Instance, &Description)) -> (fmi2Status, Vec<String>) {
    let (api, desc) = controller();
    let inst = Instance::new(api, desc, "c");
    assert_eq!(inst.setup(0.0), OK);
    assert_eq!(inst.enter(), OK);
    configure(&inst, desc);
    let status = inst.exit();
    (
        status,
        inst.log.lines().into_iter().map(|l| l.message).collect(),
    )
}

#[test]
fn default_configuration_initializes() {
    let (status, log) = exit_with(|_, _| {});
    assert_eq!(status, OK, "{log:?}");
}

#[test]
fn bad_configuration_is_refused_at_initialization() {
    // enumerated Integers (case, null_space, ...) and the bounds of the gains are
    // refused already at set time (issue 7: tests/tests/robustness_abi.rs; issue 17:
    // tests/tests/declared_bounds.rs): a refused Kp leaves the default, which
    // initializes
    let (status, log) = exit_with(|i, d| assert_eq!(i.set_real(&[d.vr("Kp")], &[-1.0]), ERROR));
    assert_eq!(status, OK, "{log:?}");
    assert!(
        log.iter()
            .any(|m| m.contains("Kp = -1 lies outside its declared range")),
        "{log:?}"
    );
    let cases: [(&str, Configure, &[&str]); 2] = [
        (
            "L_a",
            Box::new(|i, d| assert_eq!(i.set_real(&[d.vr("L_a")], &[-0.116]), OK)),
            &["controller model", "singular"],
        ),
        (
            "q_2",
            Box::new(|i, d| assert_eq!(i.set_real(&[d.vr("q_2")], &[0.0]), OK)),
            &["singular", "stretched or folded"],
        ),
    ];
    for (what, configure, words) in cases {
        let (status, log) = exit_with(configure);
        assert_eq!(status, ERROR, "{what} accepted");
        assert!(
            log.iter().any(|m| words.iter().all(|w| m.contains(w))),
            "{what}: {log:?}"
        );
    }
}

#[test]
fn a_state_of_another_model_is_refused() {
    let (capi, cdesc) = controller();
    let (papi, pdesc) = load("NhwmmPlant");
    let plant = Instance::new(&papi, &pdesc, "p");
    plant.initialize();
    let ctrl = Instance::new(capi, cdesc, "c");
    ctrl.initialize();
    assert_eq!(ctrl.deserialize(&plant.serialize()), ERROR);
    assert!(
        ctrl.log
            .has(&["belongs to model NhwmmPlant", "not NhwmmController"]),
        "{:?}",
        ctrl.log.lines()
    );
    assert_eq!(plant.deserialize(&ctrl.serialize()), ERROR);
    assert!(
        plant.log.has(&["belongs to model NhwmmController"]),
        "{:?}",
        plant.log.lines()
    );
}

#[test]
fn controller_state_round_trip_reproduces_the_torques() {
    let (api, desc) = controller();
    let inst = Instance::new(api, desc, "c");
    inst.initialize();
    let meas: Vec<u32> = ["theta_R", "theta_L", "q_1", "q_2"]
        .iter()
        .map(|n| desc.vr(n))
        .collect();
    let torques: Vec<u32> = ["tau_R", "tau_L", "tau_1", "tau_2"]
        .iter()
        .map(|n| desc.vr(n))
        .collect();
    let feed = |k: usize| {
        let t = k as f64 * 1e-3;
        let m = [0.5 * t, 0.3 * t, 1.047 + 0.1 * t, -1.57 + 0.05 * t];
        assert_eq!(inst.set_real(&meas, &m), OK);
        assert_eq!(inst.step(t, 1e-3), OK, "{:?}", inst.log.lines());
        inst.get_real(&torques).1
    };
    (0..50).for_each(|k| {
        feed(k);
    });
    let saved = inst.serialize();
    let first: Vec<Vec<f64>> = (50..80).map(feed).collect();
    assert_eq!(inst.deserialize(&saved), OK);
    let again: Vec<Vec<f64>> = (50..80).map(feed).collect();
    assert_eq!(first, again);
    assert!(first.iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn unknown_case_and_null_space_are_refused_when_set() {
    let (api, desc) = controller();
    let inst = Instance::new(api, desc, "c");
    assert_eq!(set_integer(&inst, desc.vr("case"), 7), ERROR);
    assert!(inst
        .log
        .has(&["case = 7", "outside its declared range [0, 3]"]));
    assert_eq!(set_integer(&inst, desc.vr("null_space"), 3), ERROR);
    assert!(inst.log.has(&["null_space = 3", "[1, 2]"]));
    // nothing was set: the defaults initialize
    inst.initialize();
}
