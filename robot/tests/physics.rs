//! Physics property tests of the plant (docs/model.md §1): energy conservation, power
//! balance with friction and an external force, rigid-motion invariance, a closed
//! form (differential drive with CM offset) derived by hand, step-size independence
//! and the rolling constraints along integrated trajectories.
//!
//! Every tolerance is a measured value with a margin, and every test prints what it
//! measured (`cargo test -p nhwmm-robot --release --test physics -- --nocapture`).
//! The independent pieces (kinetic energy, power, the base dynamics of test 4) are
//! written out here by hand from docs/model.md §1, not taken from `nhwmm_robot`.

use nalgebra::{Rotation2, Vector2};
use nhwmm_robot::dynamics::input_power;
use nhwmm_robot::kinematics::{coordinate_rates, Kinematics};
use nhwmm_robot::{kinetic_energy, Coords, Inputs, Integrator, Params, Speeds, State};

// ---------------------------------------------------------------------------
// helpers
// ---------------------------------------------------------------------------

const H_COMM: f64 = 1e-3;

/// Heading unit vector at angle `a` and its left normal.
fn frame(a: f64) -> (Vector2<f64>, Vector2<f64>) {
    let (s, c) = a.sin_cos();
    (Vector2::new(c, s), Vector2::new(-s, c))
}

/// Case-1 pose of docs/model.md §3, moving: all four speeds nonzero, the base turning.
fn moving_start() -> State {
    State {
        q: Coords::from([
            -0.10,
            -0.05,
            0.0,
            0.0,
            0.0,
            60f64.to_radians(),
            -30f64.to_radians(),
        ]),
        nu: Speeds::new(4.0, -1.5, 0.9, -1.3),
    }
}

/// Parameters that switch on every term the public reference leaves at zero:
/// wheel yaw inertia, off-centre link CMs and viscous friction on every joint.
fn rich_params() -> Params {
    Params {
        i_m: 0.003,
        l_c1: 0.21,
        l_c2: 0.14,
        c_w: 0.02,
        c_1: 0.15,
        c_2: 0.08,
        ..Default::default()
    }
}

/// Smooth, time-varying torques and end-effector force (evaluated at `t_k`, held).
fn varying_inputs(t: f64) -> Inputs {
    Inputs {
        tau: [
            0.3 + 0.4 * (2.0 * t).sin(),
            -0.1 + 0.3 * (1.7 * t).cos(),
            0.6 * (3.1 * t).sin(),
            0.1 - 0.4 * (2.3 * t).cos(),
        ]
        .into(),
        force: Vector2::new(0.8 * (1.1 * t).sin(), -0.5 + 0.6 * (0.9 * t).cos()),
    }
}

fn max_abs_diff(a: &State, b: &State) -> f64 {
    (a.q - b.q).amax().max((a.nu - b.nu).amax())
}

/// Velocities of every body, written out from docs/model.md §1 without the crate's
/// Jacobians: `(cm, hub_R, hub_L, link1_cm, link2_cm, end_effector)` and `omega`.
struct BodyVelocities {
    omega: f64,
    cm: Vector2<f64>,
    hub_r: Vector2<f64>,
    hub_l: Vector2<f64>,
    link1: Vector2<f64>,
    link2: Vector2<f64>,
    ee: Vector2<f64>,
}

fn body_velocities(p: &Params, q: &Coords, nu: &Speeds) -> BodyVelocities {
    let (e, n) = frame(q[2]);
    let (_, n1) = frame(q[5]);
    let (_, n2) = frame(q[6]);
    let v = p.r * (nu[0] + nu[1]) / 2.0;
    let omega = p.r * (nu[0] - nu[1]) / (2.0 * p.b);
    // The axle midpoint P0 moves along e at v (no skid); every chassis point at
    // `rho` from P0 moves at v e + omega z x rho. The CM sits at rho = d e.
    let cm = v * e + omega * p.d * n;
    // hubs at P0 -+ b n: z x (-+ b n) = +- b e
    let hub_r = (v + omega * p.b) * e;
    let hub_l = (v - omega * p.b) * e;
    let joint1 = v * e + omega * (p.d + p.l_a) * n;
    let link1 = joint1 + p.l_c1 * nu[2] * n1;
    let elbow = joint1 + p.l_1 * nu[2] * n1;
    BodyVelocities {
        omega,
        cm,
        hub_r,
        hub_l,
        link1,
        link2: elbow + p.l_c2 * nu[3] * n2,
        ee: elbow + p.l_2 * nu[3] * n2,
    }
}

/// Kinetic energy of all bodies of docs/model.md §1, summed body by body.
fn kinetic_energy_by_hand(p: &Params, q: &Coords, nu: &Speeds) -> f64 {
    let w = body_velocities(p, q, nu);
    0.5 * (p.m_c * w.cm.norm_squared()
        + p.m_w * (w.hub_r.norm_squared() + w.hub_l.norm_squared())
        + p.m_1 * w.link1.norm_squared()
        + p.m_2 * w.link2.norm_squared()
        + (p.i_c + 2.0 * p.i_m) * w.omega * w.omega
        + p.i_w * (nu[0] * nu[0] + nu[1] * nu[1])
        + p.i_1 * nu[2] * nu[2]
        + p.i_2 * nu[3] * nu[3])
}

/// (power of motors and external force, power dissipated by friction), by hand:
/// each motor torque times its joint's relative rate, `F . v_e`, `c x^2`.
fn power_by_hand(p: &Params, q: &Coords, nu: &Speeds, u: &Inputs) -> (f64, f64) {
    let w = body_velocities(p, q, nu);
    let dq1 = nu[2] - w.omega;
    let dq2 = nu[3] - nu[2];
    let supplied =
        u.tau[0] * nu[0] + u.tau[1] * nu[1] + u.tau[2] * dq1 + u.tau[3] * dq2 + u.force.dot(&w.ee);
    let lost = p.c_w * (nu[0] * nu[0] + nu[1] * nu[1]) + p.c_1 * dq1 * dq1 + p.c_2 * dq2 * dq2;
    (supplied, lost)
}

// ---------------------------------------------------------------------------
// 1. energy conservation
// ---------------------------------------------------------------------------

/// No input, no friction, moving start: kinetic energy is a constant of motion
/// (the constraints are ideal and scleronomic, the plane is horizontal). With RK4
/// at the default internal step the drift is truncation error of order
/// `(omega h)^4` per unit time.
#[test]
fn energy_is_conserved_without_inputs_or_friction() {
    let base = Params::default();
    let cases = [
        ("Table I", base),
        (
            "I_m = 0.003, l_c1 = 0.21, l_c2 = 0.14",
            Params {
                i_m: 0.003,
                l_c1: 0.21,
                l_c2: 0.14,
                ..base
            },
        ),
    ];
    let integrator = Integrator::default();
    let u = Inputs::default();
    for (name, p) in cases {
        let mut s = moving_start();
        let e0 = kinetic_energy(&p, &s.q, &s.nu);
        let mut worst = 0.0f64;
        for _ in 0..10_000 {
            s = integrator.step(&p, &s, &u, H_COMM).unwrap();
            worst = worst.max((kinetic_energy(&p, &s.q, &s.nu) - e0).abs() / e0);
        }
        let end = (kinetic_energy(&p, &s.q, &s.nu) - e0) / e0;
        eprintln!(
            "energy [{name}]: T0 = {e0:.6} J, phi(10 s) = {:.3} rad, max |dT|/T0 over 10 s = {worst:.3e}, at 10 s = {end:.3e}",
            s.q[2]
        );
        // The brief's target is 1e-9; measured 5.7e-14 (both parameter sets). A sign
        // or factor error in the bias forces gives 1e-3 or more.
        assert!(worst < 1e-11, "[{name}] relative energy drift {worst:e}");
        // The motion really is nontrivial: the base turned and the arm swung.
        assert!(s.q[2].abs() > 1.0 && (s.q[5] - moving_start().q[5]).abs() > 1.0);
    }
}

// ---------------------------------------------------------------------------
// 2. power balance
// ---------------------------------------------------------------------------

/// `T(t) - T(0) = integral of (motor power + F . v_e - friction losses)`, with the
/// inputs held over each 1 ms step, friction on every joint, `I_m > 0` and
/// off-centre link CMs. The energy is computed by hand (body by body) and the power
/// by hand (torque times relative joint rate), then integrated by composite Simpson
/// over 20 sub-intervals of each communication step (the integrand is smooth within
/// a step, so Simpson's error ~ h^4 P'''' is ~1e-18 J per step).
#[test]
fn energy_change_equals_input_work_minus_friction_losses() {
    let p = rich_params();
    let integrator = Integrator::default();
    const NSUB: usize = 20; // even: Simpson
    let dt = H_COMM / NSUB as f64;
    let mut s = moving_start();
    let t0_energy = kinetic_energy_by_hand(&p, &s.q, &s.nu);
    let (mut work_in, mut work_lost, mut gross) = (0.0f64, 0.0f64, 0.0f64);
    let (mut worst_mismatch, mut worst_ke, mut worst_power) = (0.0f64, 0.0f64, 0.0f64);
    let steps = 5_000;
    for k in 0..steps {
        let u = varying_inputs(k as f64 * H_COMM);
        let (mut step_in, mut step_lost, mut step_gross) = (0.0, 0.0, 0.0);
        for j in 0..=NSUB {
            if j > 0 {
                s = integrator.step(&p, &s, &u, dt).unwrap();
            }
            let (pin, plost) = power_by_hand(&p, &s.q, &s.nu, &u);
            // the crate's own net power E (tau - friction).nu + J_e^T F . nu
            let net = input_power(&p, &s.q, &s.nu, &u.tau, &u.force);
            worst_power = worst_power.max((net - (pin - plost)).abs() / (pin.abs() + plost));
            let wgt = if j == 0 || j == NSUB {
                1.0
            } else if j % 2 == 1 {
                4.0
            } else {
                2.0
            };
            step_in += wgt * pin;
            step_lost += wgt * plost;
            step_gross += wgt * (pin.abs() + plost);
        }
        work_in += step_in * dt / 3.0;
        work_lost += step_lost * dt / 3.0;
        gross += step_gross * dt / 3.0;
        let t_hand = kinetic_energy_by_hand(&p, &s.q, &s.nu);
        let t_crate = kinetic_energy(&p, &s.q, &s.nu);
        worst_ke = worst_ke.max((t_hand - t_crate).abs() / t_hand);
        worst_mismatch = worst_mismatch.max((t_hand - t0_energy - (work_in - work_lost)).abs());
    }
    let t_end = kinetic_energy_by_hand(&p, &s.q, &s.nu);
    let rel = worst_mismatch / gross;
    eprintln!(
        "power balance over {} s: T0 = {t0_energy:.6} J, T_end = {t_end:.6} J, work in = {work_in:.6} J, friction loss = {work_lost:.6} J, gross |work| = {gross:.6} J",
        steps as f64 * H_COMM
    );
    eprintln!(
        "power balance: max |dT - (W_in - W_fric)| = {worst_mismatch:.3e} J, relative to gross work {rel:.3e}"
    );
    eprintln!(
        "power balance: crate kinetic_energy vs by hand max rel {worst_ke:.3e}; crate input_power vs by hand max rel {worst_power:.3e}"
    );
    // Both sides are substantial, so the balance is a real check of the torque map,
    // the friction and the force's Jacobian.
    assert!(work_lost > 0.1 * t0_energy && work_in.abs() > 0.1 * t0_energy);
    // measured 2.3e-15 of the gross work (1.2e-13 J); the RK4 error of the state is
    // ~1e-13, so 1e-11 leaves margin without hiding any modelling error (a 1e-6
    // relative error in one inertia already fails it)
    assert!(
        rel < 1e-11,
        "power balance mismatch {rel:e} of the gross work"
    );
    assert!(
        worst_ke < 1e-13,
        "H does not give the bodies' kinetic energy: {worst_ke:e}"
    );
    assert!(
        worst_power < 1e-13,
        "input_power differs from the power by hand: {worst_power:e}"
    );
}

// ---------------------------------------------------------------------------
// 3. rigid-motion invariance
// ---------------------------------------------------------------------------

/// Rotating the world by `alpha` about the origin and translating by `shift`, with
/// the end-effector force rotated alike, maps the trajectory onto itself: positions
/// rotate and translate, the absolute angles `phi`, `theta_1`, `theta_2` shift by
/// `alpha`, wheel angles and every speed are unchanged.
#[test]
fn trajectory_is_invariant_under_rotation_and_translation_of_the_world() {
    let p = rich_params();
    let integrator = Integrator::default();
    let rot = Rotation2::new(0.83);
    let alpha = rot.angle();
    let shift = Vector2::new(1.7, -2.4);
    let transform = |s: &State| {
        let pos = rot * Vector2::new(s.q[0], s.q[1]) + shift;
        let mut q = s.q;
        q[0] = pos.x;
        q[1] = pos.y;
        q[2] += alpha;
        q[5] += alpha;
        q[6] += alpha;
        State { q, nu: s.nu }
    };
    let mut a = moving_start();
    let mut b = transform(&a);
    // translation only: x_c, y_c enter no term of the dynamics
    let mut c = State {
        q: a.q + Coords::from([shift.x, shift.y, 0.0, 0.0, 0.0, 0.0, 0.0]),
        nu: a.nu,
    };
    let (mut worst, mut worst_translate) = (0.0f64, 0.0f64);
    for k in 0..3_000 {
        let u = varying_inputs(k as f64 * H_COMM);
        let ub = Inputs {
            tau: u.tau,
            force: rot * u.force,
        };
        a = integrator.step(&p, &a, &u, H_COMM).unwrap();
        b = integrator.step(&p, &b, &ub, H_COMM).unwrap();
        c = integrator.step(&p, &c, &u, H_COMM).unwrap();
        worst = worst.max(max_abs_diff(&transform(&a), &b));
        let mut back = c;
        back.q[0] -= shift.x;
        back.q[1] -= shift.y;
        worst_translate = worst_translate.max(max_abs_diff(&back, &a));
    }
    eprintln!(
        "invariance over 3 s: rotation by {alpha} rad + translation: max deviation {worst:.3e}; translation only: {worst_translate:.3e} (base travelled to ({:.3}, {:.3}), phi = {:.3})",
        a.q[0], a.q[1], a.q[2]
    );
    // measured 5.2e-14 (rotation) and 2.5e-14 (translation): rounding of sin/cos at
    // shifted angles and of the shifted positions, amplified by the motion
    assert!(worst < 1e-10, "rotation invariance broken: {worst:e}");
    assert!(
        worst_translate < 1e-12,
        "translation invariance broken: {worst_translate:e}"
    );
}

// ---------------------------------------------------------------------------
// 4. closed form: differential drive with CM offset
// ---------------------------------------------------------------------------

/// Base dynamics derived by hand (Kane's method in the quasi-velocities `v`, `omega`;
/// `v` is the axle midpoint's forward speed, the CM sits `d` ahead of it):
///
/// - velocities: CM `v e + d omega n`; hubs `(v +- b omega) e` (right +, left -);
///   wheel spins `w_R,L = (v +- b omega) / r`; chassis and wheel yaw `omega`.
/// - accelerations (`e' = omega n`, `n' = -omega e`): CM `(v' - d omega^2) e +
///   (v omega + d omega') n`; hubs `(v' +- b omega') e + (...) n`.
/// - partial velocities w.r.t. `v`: CM `e`, hubs `e`, spins `1/r`; w.r.t. `omega`:
///   CM `d n`, hubs `+- b e`, spins `+- b / r`, yaw 1.
/// - generalized inertia forces: `M v' - m_c d omega^2` and `J omega' + m_c d v omega`
///   with `M = m_c + 2 m_w + 2 I_w / r^2`,
///   `J = I_c + 2 I_m + m_c d^2 + 2 m_w b^2 + 2 I_w b^2 / r^2`.
/// - generalized active forces (power `sum (tau_i - c_w w_i) w_i`):
///   `F_v = (tau_R + tau_L - c_w (w_R + w_L)) / r`,
///   `F_omega = b (tau_R - tau_L - c_w (w_R - w_L)) / r`.
///
/// So `M v' = F_v + m_c d omega^2` and `J omega' = F_omega - m_c d v omega`, with
/// `x' = v cos phi - d omega sin phi`, `y' = v sin phi + d omega cos phi`.
/// (Check: `d/dt (M v^2 + J omega^2) / 2 = v F_v + omega F_omega`, the offset terms
/// cancel, as they must for workless constraint forces.)
struct DiffDrive {
    mass: f64,
    yaw: f64,
    /// 1 for the model above; 0 drops the CM-offset coupling (control experiment)
    coupling: f64,
    p: Params,
}

/// `[x, y, phi, theta_R, theta_L, v, omega]`
type DdState = [f64; 7];

impl DiffDrive {
    fn new(p: &Params) -> Self {
        let (r, b, d) = (p.r, p.b, p.d);
        Self {
            mass: p.m_c + 2.0 * p.m_w + 2.0 * p.i_w / (r * r),
            yaw: p.i_c
                + 2.0 * p.i_m
                + p.m_c * d * d
                + 2.0 * p.m_w * b * b
                + 2.0 * p.i_w * b * b / (r * r),
            coupling: 1.0,
            p: *p,
        }
    }

    fn wheel_rates(&self, v: f64, omega: f64) -> (f64, f64) {
        let p = &self.p;
        ((v + p.b * omega) / p.r, (v - p.b * omega) / p.r)
    }

    fn rhs(&self, x: &DdState, tau_r: f64, tau_l: f64) -> DdState {
        let p = &self.p;
        let (phi, v, omega) = (x[2], x[5], x[6]);
        let (w_r, w_l) = self.wheel_rates(v, omega);
        let f_v = (tau_r + tau_l - p.c_w * (w_r + w_l)) / p.r;
        let f_omega = p.b * (tau_r - tau_l - p.c_w * (w_r - w_l)) / p.r;
        let (s, c) = phi.sin_cos();
        [
            v * c - p.d * omega * s,
            v * s + p.d * omega * c,
            omega,
            w_r,
            w_l,
            (f_v + self.coupling * p.m_c * p.d * omega * omega) / self.mass,
            (f_omega - self.coupling * p.m_c * p.d * v * omega) / self.yaw,
        ]
    }

    /// Classical RK4 with step `dt`.
    fn rk4(&self, x: &DdState, tau_r: f64, tau_l: f64, dt: f64) -> DdState {
        let add = |x: &DdState, k: &DdState, h: f64| -> DdState {
            std::array::from_fn(|i| x[i] + h * k[i])
        };
        let k1 = self.rhs(x, tau_r, tau_l);
        let k2 = self.rhs(&add(x, &k1, dt / 2.0), tau_r, tau_l);
        let k3 = self.rhs(&add(x, &k2, dt / 2.0), tau_r, tau_l);
        let k4 = self.rhs(&add(x, &k3, dt), tau_r, tau_l);
        std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }
}

/// With massless links (`m_1 = m_2 = 0`) the arm decouples from the base: link CM
/// velocities then carry no energy, and the links' rotational energy
/// `I_1 dtheta_1^2 / 2 + I_2 dtheta_2^2 / 2` depends on the ABSOLUTE link rates only
/// (docs/model.md §1.1: `theta_1`, `theta_2` are absolute), so `H` is block diagonal and `c` has
/// no arm terms. With `tau_1 = tau_2 = 0`, `c_1 = c_2 = 0` and no end-effector force
/// no torque reacts on the chassis either; `I_1, I_2 > 0` keep `H` nonsingular.
/// The base must then be the differential drive above, and the links spin at
/// constant absolute rates.
#[test]
fn massless_arm_base_is_a_differential_drive_with_cm_offset() {
    let p = Params {
        m_1: 0.0,
        m_2: 0.0,
        i_m: 0.003,
        c_w: 0.02,
        c_1: 0.0,
        c_2: 0.0,
        ..Default::default()
    };
    assert_eq!(p.validate(), Ok(()));
    let torques = |t: f64| (0.6 + 0.4 * (1.5 * t).sin(), 0.2 + 0.5 * (0.8 * t).cos());
    let mut s = moving_start();
    s.q[2] = 0.4; // start off the x axis
    let dd = DiffDrive::new(&p);
    let v0 = p.r * (s.nu[0] + s.nu[1]) / 2.0;
    let omega0 = p.r * (s.nu[0] - s.nu[1]) / (2.0 * p.b);
    let mut x: DdState = [s.q[0], s.q[1], s.q[2], s.q[3], s.q[4], v0, omega0];
    let start = s;
    let integrator = Integrator::default();
    const FINE: usize = 100; // 1e-5 s for the hand model's RK4
    let (mut worst_pos, mut worst_ang, mut worst_rate) = (0.0f64, 0.0f64, 0.0f64);
    let (mut worst_arm_rate, mut worst_arm_angle) = (0.0f64, 0.0f64);
    let steps = 5_000;
    for k in 0..steps {
        let t = k as f64 * H_COMM;
        let (tr, tl) = torques(t);
        let u = Inputs {
            tau: [tr, tl, 0.0, 0.0].into(),
            force: Vector2::zeros(),
        };
        s = integrator.step(&p, &s, &u, H_COMM).unwrap();
        for _ in 0..FINE {
            x = dd.rk4(&x, tr, tl, H_COMM / FINE as f64);
        }
        let (w_r, w_l) = dd.wheel_rates(x[5], x[6]);
        worst_pos = worst_pos
            .max((s.q[0] - x[0]).abs())
            .max((s.q[1] - x[1]).abs());
        worst_ang = worst_ang
            .max((s.q[2] - x[2]).abs())
            .max((s.q[3] - x[3]).abs())
            .max((s.q[4] - x[4]).abs());
        worst_rate = worst_rate
            .max((s.nu[0] - w_r).abs())
            .max((s.nu[1] - w_l).abs());
        let tk = (k + 1) as f64 * H_COMM;
        worst_arm_rate = worst_arm_rate
            .max((s.nu[2] - start.nu[2]).abs())
            .max((s.nu[3] - start.nu[3]).abs());
        worst_arm_angle = worst_arm_angle
            .max((s.q[5] - (start.q[5] + start.nu[2] * tk)).abs())
            .max((s.q[6] - (start.q[6] + start.nu[3] * tk)).abs());
    }
    eprintln!(
        "differential drive over {} s: base at ({:.4}, {:.4}), phi = {:.4}, wheel rates ({:.4}, {:.4}) rad/s",
        steps as f64 * H_COMM,
        x[0],
        x[1],
        x[2],
        s.nu[0],
        s.nu[1]
    );
    eprintln!(
        "differential drive: max |dx|,|dy| = {worst_pos:.3e} m, max |d phi|,|d theta_w| = {worst_ang:.3e} rad, max |d wheel rate| = {worst_rate:.3e} rad/s, arm rates drift {worst_arm_rate:.3e} rad/s, arm angles vs theta0 + w t {worst_arm_angle:.3e} rad"
    );
    // the run is far from trivial
    assert!((x[2] - start.q[2]).abs() > 0.5 && x[0].hypot(x[1]) > 0.5);
    // measured 2.0e-13 m, 4.3e-12 rad (wheel angles reach ~100 rad: 5e4 additions of
    // rounding ~ulp(100)/2 bound this at ~3e-10), 4.3e-13 rad/s; both sides are RK4
    // (the default internal step and 0.01 ms)
    assert!(
        worst_pos < 1e-10,
        "x_c, y_c differ from the closed form by {worst_pos:e}"
    );
    assert!(
        worst_ang < 1e-9,
        "phi or wheel angles differ by {worst_ang:e}"
    );
    assert!(worst_rate < 1e-10, "wheel rates differ by {worst_rate:e}");
    // H is block diagonal and the arm's generalized force is zero, so the arm rates
    // stay constant to rounding (measured: exactly); the angles accumulate 5e4 RK4
    // increments on values ~5 rad, a rounding bound of ~5e4 * ulp(5)/2 = 2e-11.
    assert!(
        worst_arm_rate < 1e-13,
        "massless arm did not decouple: arm rates drift {worst_arm_rate:e}"
    );
    assert!(
        worst_arm_angle < 1e-10,
        "massless arm did not decouple: arm angles off by {worst_arm_angle:e}"
    );
}

/// The offset terms of the hand model matter: dropping `m_c d omega^2` and
/// `m_c d v omega` (same inertias `M`, `J`) moves the base by far more than the
/// tolerance of the test above, so that test resolves them.
#[test]
fn cm_offset_terms_are_resolved_by_the_closed_form_test() {
    let p = Params {
        m_1: 0.0,
        m_2: 0.0,
        ..Default::default()
    };
    let coupled = DiffDrive::new(&p);
    let uncoupled = DiffDrive {
        coupling: 0.0,
        ..DiffDrive::new(&p)
    };
    let mut x: DdState = [0.0, 0.0, 0.0, 0.0, 0.0, 0.2, 1.0];
    let mut y = x;
    for _ in 0..10_000 {
        x = coupled.rk4(&x, 0.3, 0.1, 1e-4);
        y = uncoupled.rk4(&y, 0.3, 0.1, 1e-4);
    }
    let gap = (x[0] - y[0]).hypot(x[1] - y[1]);
    eprintln!("dropping the CM-offset terms moves the base by {gap:.3e} m after 1 s");
    assert!(gap > 1e-4);
}

// ---------------------------------------------------------------------------
// 5. step-size independence
// ---------------------------------------------------------------------------

fn run_for_one_second(p: &Params, s0: &State, u: &Inputs, h: f64) -> (State, usize) {
    let integrator = Integrator::default();
    let mut s = *s0;
    let mut t = 0.0f64;
    let mut k = 0usize;
    // steps of h; the last one ends exactly at 1 s
    while 1.0 - t > 1e-12 {
        let step = h.min(1.0 - t);
        s = integrator.step(p, &s, u, step).unwrap();
        k += 1;
        t = k as f64 * h;
    }
    (s, k)
}

/// Constant inputs: the state after 1 s does not depend on the communication step,
/// since the integrator subdivides every step into internal steps of at most the default max_substep.
#[test]
fn state_after_one_second_is_independent_of_the_communication_step() {
    let p = rich_params();
    let s0 = moving_start();
    let u = varying_inputs(0.4);
    let (ref_state, _) = run_for_one_second(&p, &s0, &u, 1e-3);
    let mut worst = 0.0f64;
    for h in [0.37e-3, 10e-3, 1.0] {
        let (s, n) = run_for_one_second(&p, &s0, &u, h);
        let dev = max_abs_diff(&s, &ref_state);
        worst = worst.max(dev);
        eprintln!(
            "step independence: {n} steps of {:.2} ms vs 1000 steps of 1 ms: max deviation {dev:.3e}",
            h * 1e3
        );
    }
    // Finer reference: internal steps of 1e-5 s bound the integrator's own error.
    let fine = Integrator { max_substep: 1e-5 };
    let mut sf = s0;
    for _ in 0..1000 {
        sf = fine.step(&p, &sf, &u, 1e-3).unwrap();
    }
    let truncation = max_abs_diff(&sf, &ref_state);
    eprintln!(
        "step independence: default integrator vs 1e-5 s internal steps after 1 s: {truncation:.3e} (phi moved {:.3} rad)",
        ref_state.q[2] - s0.q[2]
    );
    // measured 5.5e-14 for 0.37 ms (92.5 us internal steps, a different RK4 error);
    // exactly 0 for 10 ms and one 1 s step (same internal steps); 1.8e-13
    // against 1e-5 s internal steps
    assert!(
        worst < 1e-10,
        "communication step changes the result by {worst:e}"
    );
    assert!(
        truncation < 1e-10,
        "integrator truncation error {truncation:e}"
    );
}

// ---------------------------------------------------------------------------
// 6. rolling constraints along a trajectory
// ---------------------------------------------------------------------------

/// Along an integrated trajectory with moving start, inputs, friction and a force:
/// (a) the three constraints of docs/model.md §1 hold pointwise for `q' = S(q) nu`;
/// (b) integrated along the trajectory, each hub's displacement computed from the
/// integrated `q` (positions via the geometry of docs/model.md §1.2) equals `integral of r w e(phi) dt`
/// (it rolls its wheel angle's worth of arc and never skids), and the axle
/// midpoint's displacement equals `integral of v e(phi) dt`.
#[test]
fn rolling_constraints_hold_along_a_trajectory() {
    let p = rich_params();
    let integrator = Integrator::default();
    const NSUB: usize = 10;
    let dt = H_COMM / NSUB as f64;
    let hubs = |q: &Coords| {
        let (e, n) = frame(q[2]);
        let p0 = Vector2::new(q[0], q[1]) - p.d * e;
        (p0 - p.b * n, p0 + p.b * n, p0)
    };
    let rolled = |s: &State| {
        let (e, _) = frame(s.q[2]);
        (
            p.r * s.nu[0] * e,
            p.r * s.nu[1] * e,
            p.r * (s.nu[0] + s.nu[1]) / 2.0 * e,
        )
    };
    let mut s = moving_start();
    let start = hubs(&s.q);
    let (mut int_r, mut int_l, mut int_0) = (Vector2::zeros(), Vector2::zeros(), Vector2::zeros());
    let mut worst_pointwise = 0.0f64;
    let mut worst_integral = 0.0f64;
    let mut path = 0.0f64;
    for k in 0..4_000 {
        let u = varying_inputs(k as f64 * H_COMM);
        let (mut sr, mut sl, mut s0) = (Vector2::zeros(), Vector2::zeros(), Vector2::zeros());
        for j in 0..=NSUB {
            if j > 0 {
                s = integrator.step(&p, &s, &u, dt).unwrap();
            }
            let w = if j == 0 || j == NSUB {
                1.0
            } else if j % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let (a, b, c) = rolled(&s);
            sr += w * a;
            sl += w * b;
            s0 += w * c;
            // (a) pointwise
            let qd = coordinate_rates(&p, &s.q, &s.nu);
            let (sn, cs) = s.q[2].sin_cos();
            let fwd = qd[0] * cs + qd[1] * sn;
            let residuals = [
                -qd[0] * sn + qd[1] * cs - p.d * qd[2],
                fwd + p.b * qd[2] - p.r * s.nu[0],
                fwd - p.b * qd[2] - p.r * s.nu[1],
            ];
            let scale = qd[0].abs() + qd[1].abs() + (p.b + p.d) * qd[2].abs() + p.r * s.nu.amax();
            for res in residuals {
                worst_pointwise = worst_pointwise.max(res.abs() / scale);
            }
            // and the crate's hub velocities agree with the rolled velocities
            let kin = Kinematics::new(&p, &s.q, &s.nu);
            worst_pointwise = worst_pointwise
                .max((kin.hub_right.jac * s.nu - a).norm() / scale)
                .max((kin.hub_left.jac * s.nu - b).norm() / scale);
        }
        int_r += sr * dt / 3.0;
        int_l += sl * dt / 3.0;
        int_0 += s0 * dt / 3.0;
        path += (p.r * (s.nu[0] + s.nu[1]) / 2.0).abs() * H_COMM;
        let now = hubs(&s.q);
        worst_integral = worst_integral
            .max((now.0 - start.0 - int_r).norm())
            .max((now.1 - start.1 - int_l).norm())
            .max((now.2 - start.2 - int_0).norm());
    }
    eprintln!(
        "constraints over 4 s (path ~{path:.3} m, phi = {:.3} rad): pointwise max relative residual {worst_pointwise:.3e}; hub displacement vs rolled arc max {worst_integral:.3e} m",
        s.q[2]
    );
    assert!(path > 0.5 && s.q[2].abs() > 0.5);
    // measured: pointwise 1.9e-16 (an ulp), hub displacement 1.2e-14 m (RK4 + Simpson)
    assert!(
        worst_pointwise < 1e-14,
        "constraint residual {worst_pointwise:e}"
    );
    assert!(
        worst_integral < 1e-11,
        "hubs skid or slip: {worst_integral:e} m"
    );
}
