//! NhwmmContactPlant against NhwmmPlant (docs/contact.md §2): with high friction and
//! no caster drag the contact model follows the ideal nonholonomic one to <= 2e-4 m
//! (base CM and end-effector) over 3 s of the public reference case and of a smooth
//! torque profile; the gap shrinks as the contact is made stiffer and the step
//! smaller; friction forces stay inside the cone; no energy is created.
//!
//! Both models run in process through `fmi_layer::Model`, with the same start values.
//! `cargo test --release -p nhwmm-contact-plant --test cross_validation -- --nocapture`
//! prints the convergence table of docs/contact.md.

use nhwmm_contact_plant::compare::{self, Run};
use nhwmm_contact_plant::ContactPlant;
use nhwmm_plant::Plant;
use nhwmm_studies::simulate::Profile;

const H: f64 = compare::H;
const STOP: f64 = 3.0;

/// The public reference case's inputs (constant torques, data/reference/README.md).
fn reference(t: f64) -> [f64; 6] {
    Profile::Reference.inputs(t)
}

/// `nhwmm simulate-plant --profile smooth`: the wheels accelerate steering left then
/// right, the arm joints swing (its first 3 s).
fn smooth(t: f64) -> [f64; 6] {
    Profile::Smooth.inputs(t)
}

/// [`compare::gap`] over `STOP`.
fn gap(inputs: impl Fn(f64) -> [f64; 6], set: &[(&str, f64)]) -> (f64, f64) {
    compare::gap(inputs, set, STOP)
}

#[test]
fn follows_the_ideal_plant_on_the_reference_case() {
    let (base, ee) = gap(reference, &[]);
    println!("reference case: base {base:.3e} m, end-effector {ee:.3e} m");
    assert!(
        base <= 2e-4 && ee <= 2e-4,
        "base {base:e} m, end-effector {ee:e} m"
    );
}

#[test]
fn follows_the_ideal_plant_on_a_smooth_profile() {
    let (base, ee) = gap(smooth, &[]);
    println!("smooth profile: base {base:.3e} m, end-effector {ee:.3e} m");
    assert!(
        base <= 2e-4 && ee <= 2e-4,
        "base {base:e} m, end-effector {ee:e} m"
    );
}

/// A force at the end-effector (the plant's input `F_x`, `F_y`, world frame) moves both
/// plants alike: the
/// contact plant applies it at the end-effector point.
#[test]
fn follows_the_ideal_plant_under_an_end_effector_force() {
    let (base, ee) = gap(
        |t| {
            let mut u = reference(t);
            u[4] = 2.0;
            u[5] = -1.5;
            u
        },
        &[],
    );
    println!("end-effector force (2, -1.5) N: base {base:.3e} m, end-effector {ee:.3e} m");
    assert!(
        base <= 2e-4 && ee <= 2e-4,
        "base {base:e} m, end-effector {ee:e} m"
    );
}

#[test]
fn the_gap_shrinks_with_stiffer_contacts_and_smaller_steps() {
    println!("| max_substep [s] | solref_timeconst [s] | base gap [m] | end-effector gap [m] |");
    println!("|---|---|---|---|");
    let mut last = (f64::INFINITY, f64::INFINITY);
    for dt in [8e-4, 4e-4, 2e-4, 1e-4, 5e-5] {
        let (base, ee) = gap(
            reference,
            &[("max_substep", dt), ("solref_timeconst", 2.0 * dt)],
        );
        println!("| {dt:e} | {:e} | {base:.2e} | {ee:.2e} |", 2.0 * dt);
        assert!(base < last.0 && ee < last.1, "no convergence at dt = {dt}");
        last = (base, ee);
    }
}

/// Runs the contact plant with `set` under `inputs` and checks every communication
/// point: friction inside the cone, kinetic energy gained at most the input work.
fn check_cone_and_energy(inputs: impl Fn(f64) -> [f64; 6], set: &[(&str, f64)]) -> bool {
    let mut run = Run::<ContactPlant>::new(set);
    let relative = ["theta_R", "theta_L", "q_1", "q_2"];
    let ke0 = run.get("kinetic_energy");
    let mut work = 0.0;
    let mut slipped = false;
    let mut creep = 0.0_f64;
    for k in 0..(STOP / H).round() as usize {
        let u = inputs(k as f64 * H);
        let before = relative.map(|n| run.get(n));
        run.step(u);
        // constant torques over the step: the work is exact
        work += (0..4)
            .map(|i| u[i] * (run.get(relative[i]) - before[i]))
            .sum::<f64>();
        // the last MuJoCo step's tyre force within mu times the load it was bounded by
        let c = run.model.contacts();
        for w in 0..2 {
            let (f, bound) = (c.tyre.force[w], c.tyre.bound[w]);
            assert!(
                f <= bound * (1.0 + 1e-12),
                "t = {}: wheel {w} tyre force {f} N outside its bound {bound} N",
                run.t
            );
        }
        let gained = run.get("kinetic_energy") - ke0;
        assert!(
            gained <= work + 1e-9 * work.abs().max(1.0) + 1e-7,
            "t = {}: kinetic energy gained {gained} J, input work {work} J",
            run.t
        );
        slipped |= run.flag("slipping");
        creep = creep.max(run.get("slip_R").max(run.get("slip_L")));
    }
    println!("{set:?}: largest slip speed {creep:.2e} m/s");
    slipped
}

#[test]
fn friction_stays_in_the_cone_and_no_energy_is_created() {
    assert!(!check_cone_and_energy(reference, &[]));
    assert!(!check_cone_and_energy(smooth, &[]));
}

#[test]
fn at_low_friction_the_wheels_slip_inside_the_cone() {
    // mu = 0.1: the right wheel (about 24 N of load) can take 0.1 * 24 N * r ~ 0.12
    // N.m before it slips, and is driven with 0.3 N.m
    assert!(check_cone_and_energy(reference, &[("mu", 0.1)]));
}

#[test]
fn caster_rolling_resistance_drags_the_base() {
    // 0.1 % of the caster's load against its motion (docs/contact.md §1)
    let rr = 1e-3;
    let mut ideal = Run::<Plant>::new(&[]);
    let mut dragged = Run::<ContactPlant>::new(&[("caster_rr", rr)]);
    for k in 0..(STOP / H).round() as usize {
        let u = reference(k as f64 * H);
        ideal.step(u);
        dragged.step(u);
        let (f, n) = (dragged.get("F_caster"), dragged.get("N_caster"));
        assert!(
            (f - rr * n).abs() <= 1e-12 * n,
            "k = {k}: F_caster {f} N, N_caster {n} N"
        );
    }
    let gap = (ideal.get("x_c") - dragged.get("x_c")).hypot(ideal.get("y_c") - dragged.get("y_c"));
    println!("caster_rr = {rr}: base {gap:.3e} m from the ideal plant after {STOP} s");
    // far beyond the 6e-5 m of the undragged contact plant, and slower than the ideal one
    assert!(gap > 1e-3, "{gap}");
    assert!(dragged.get("kinetic_energy") < ideal.get("kinetic_energy"));
}
