//! The tyre of NhwmmContactPlant from first principles (docs/contact.md §1 "Tyre"):
//! Coulomb's bound on the friction impulse by the robot's momentum balance, and a
//! slipping wheel's spin-up on its whole spin inertia. The rolling agreement with
//! NhwmmPlant is `cross_validation.rs`; the coasting turn against a plain MuJoCo
//! contact model is `engine.rs`'s `coasting_turn_*`.
//!
//! `cargo test --release -p nhwmm-contact-plant --test tyre -- --nocapture` prints the
//! measured ratios.

use nhwmm_contact_plant::compare::Run;
use nhwmm_contact_plant::ContactPlant;
use nhwmm_robot::Params;

/// MuJoCo's step, and the communication step of these runs: one MuJoCo step per
/// communication step, so that the outputs `N_R`, `N_L` before each step are the
/// loads its friction bound is taken from.
const DT: f64 = 1e-4;

/// The start values of a robot rolling at `v` [m/s] and turning at `yaw_rate`
/// [rad/s] (docs/model.md §1.3: `v = r (w_R + w_L) / 2`, `yaw = r (w_R - w_L) / 2b`),
/// the arm turning with the base, MuJoCo's step [`DT`], friction `mu`.
fn rolling(v: f64, yaw_rate: f64, mu: f64) -> Vec<(&'static str, f64)> {
    let p = Params::default();
    vec![
        ("mu", mu),
        ("max_substep", DT),
        ("solref_timeconst", 2.0 * DT),
        ("dtheta_R0", (v + p.b * yaw_rate) / p.r),
        ("dtheta_L0", (v - p.b * yaw_rate) / p.r),
        ("dtheta_10", yaw_rate),
        ("dtheta_20", yaw_rate),
    ]
}

fn run(set: &[(&str, f64)]) -> Run<ContactPlant> {
    let mut run = Run::<ContactPlant>::new(set);
    run.h = DT;
    run
}

/// A violent coasting skid (2 m/s, 2.5 rad/s: 5 m/s2 of centripetal acceleration
/// against mu g = 2.9 m/s2 at mu = 0.3): the horizontal momentum the robot gains in
/// each MuJoCo step is what the ground gives it through the tyres (the normal forces
/// and gravity are vertical, the caster frictionless, no input), so Coulomb bounds it
/// by `mu (N_R + N_L) dt`. Checked step by step over 1 s; over the skid (the steps
/// that end with a wheel sliding) the bound must be reached, not just kept.
#[test]
fn a_skid_takes_no_more_friction_than_coulomb_gives() {
    let mu = 0.3;
    let mut run = run(&rolling(2.0, 2.5, mu));
    let (mut worst, mut impulse, mut bound, mut slipping) = (0.0_f64, 0.0, 0.0, 0);
    let steps = (1.0 / DT).round() as usize;
    for _ in 0..steps {
        let (p0, n) = (run.model.momentum(), run.get("N_R") + run.get("N_L"));
        run.step([0.0; 6]);
        let p1 = run.model.momentum();
        let dp = (p1[0] - p0[0]).hypot(p1[1] - p0[1]);
        let cap = mu * n * DT;
        if cap > 0.0 {
            worst = worst.max(dp / cap);
        }
        // over the skid: the steps at whose end a wheel still slides
        if run.flag("slipping") {
            impulse += dp;
            bound += cap;
            slipping += 1;
        }
    }
    let ratio = impulse / bound;
    println!(
        "skid: friction impulse / mu int (N_R + N_L) dt = {ratio:.6} over the {slipping} steps of 0.1 ms (of {steps}) that end slipping, worst step {worst:.7}"
    );
    // the tolerance: the momentum of the end state is that of the moved configuration,
    // O(dt^2) away from the impulse of the step (measured: 5e-6)
    assert!(worst <= 1.0 + 2e-5, "a step took {worst} mu N dt");
    assert!(slipping > steps / 10, "{slipping} of {steps}: no skid");
    assert!(ratio > 0.9, "{ratio}: the tyres did not use their friction");
}

/// A wheel that cannot carry its torque spins up as Coulomb says: `I_w dw/dt = tau -
/// mu N r` with the whole wheel's spin inertia `I_w` (the tyre force `mu N` at the
/// contact point, `r` below the hub), summed step by step with the load `N` of the
/// step's bound. From rest, 1 N.m on each wheel at mu = 0.05 (the right wheel's 30 N
/// carry 0.08 N.m), 50 ms.
#[test]
fn a_slipping_wheel_spins_up_on_its_whole_inertia() {
    let (mu, tau) = (0.05, 1.0);
    let p = Params::default();
    let mut run = run(&rolling(0.0, 0.0, mu));
    let w0 = [run.get("dtheta_R"), run.get("dtheta_L")];
    let mut expected = w0;
    for _ in 0..(0.05 / DT).round() as usize {
        let n = [run.get("N_R"), run.get("N_L")];
        for (e, n) in expected.iter_mut().zip(n) {
            *e += (tau - mu * n * p.r) / p.i_w * DT;
        }
        run.step([tau, tau, 0.0, 0.0, 0.0, 0.0]);
        assert!(run.flag("slipping") || run.t < 2e-3, "t = {}: rolls", run.t);
    }
    let got = [run.get("dtheta_R"), run.get("dtheta_L")];
    let ratio: [f64; 2] = std::array::from_fn(|k| (got[k] - w0[k]) / (expected[k] - w0[k]));
    println!("spin-up over 50 ms: measured / (tau - mu N r) / I_w = {ratio:.6?} (R, L); wheel rates {got:.2?} rad/s");
    for r in ratio {
        assert!((r - 1.0).abs() < 1e-3, "{ratio:?}");
    }
}
