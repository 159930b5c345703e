//! Projected reduced dynamics `H(q) nu' + c(q, nu) = S^T Q` (paper (10)).
//!
//! Built body by body (Kane's form of the projection): for a body whose CM moves
//! as `p' = J nu`, `p'' = J nu' + b`, with yaw rate `w nu`, the kinetic energy
//! `m |p'|^2 / 2 + I (w nu)^2 / 2` contributes `m J^T J + I w^T w` to `H` and
//! `m J^T b` to `c`. Planar rotations have constant rate rows, so they add no
//! bias; a wheel's spin about its axle (`I_w`) and yaw about a vertical diameter
//! (`I_m`) are principal axes, so the axle's turning adds no term in the plane.

use crate::kinematics::{nu, relative_joint_rates, Coords, Kinematics, PointMotion, Speeds};
use crate::params::Params;
use nalgebra::{Matrix4, RowVector4, Vector2, Vector4};

/// Motor torques `[tau_R, tau_L, tau_1, tau_2]`, each acting on its physical joint.
pub type Torques = Vector4<f64>;

/// `H` and `c` of (10) at one state.
#[derive(Debug, Clone, Copy)]
pub struct ReducedDynamics {
    pub h: Matrix4<f64>,
    pub c: Vector4<f64>,
}

fn add_point_mass(h: &mut Matrix4<f64>, c: &mut Vector4<f64>, m: f64, pm: &PointMotion) {
    if m != 0.0 {
        *h += m * pm.jac.transpose() * pm.jac;
        *c += m * pm.jac.transpose() * pm.bias;
    }
}

fn add_rotor(h: &mut Matrix4<f64>, inertia: f64, rate: &RowVector4<f64>) {
    if inertia != 0.0 {
        *h += inertia * rate.transpose() * rate;
    }
}

fn unit_row(i: usize) -> RowVector4<f64> {
    let mut r = RowVector4::zeros();
    r[i] = 1.0;
    r
}

impl ReducedDynamics {
    pub fn new(p: &Params, k: &Kinematics) -> Self {
        let mut h = Matrix4::zeros();
        let mut c = Vector4::zeros();
        add_point_mass(&mut h, &mut c, p.m_c, &k.cm);
        add_point_mass(&mut h, &mut c, p.m_w, &k.hub_right);
        add_point_mass(&mut h, &mut c, p.m_w, &k.hub_left);
        add_point_mass(&mut h, &mut c, p.m_1, &k.link1_cm);
        add_point_mass(&mut h, &mut c, p.m_2, &k.link2_cm);
        // chassis and both wheels yaw with the base
        add_rotor(&mut h, p.i_c + 2.0 * p.i_m, &k.base.domega);
        // wheel spin relative to the chassis (docs/model.md §1)
        add_rotor(&mut h, p.i_w, &unit_row(nu::R));
        add_rotor(&mut h, p.i_w, &unit_row(nu::L));
        add_rotor(&mut h, p.i_1, &unit_row(nu::ARM_1));
        add_rotor(&mut h, p.i_2, &unit_row(nu::ARM_2));
        Self { h, c }
    }
}

/// `E`: how motor torques enter the generalized forces on `nu`, `S^T Q = E tau`.
///
/// `tau_1` acts on `q_1 = theta_1 - phi`, so it pushes `theta_1` and reacts on the
/// chassis yaw, which `phi' = r (dtheta_R - dtheta_L) / (2 b)` spreads over the
/// wheels; `tau_2` acts on `q_2 = theta_2 - theta_1` (docs/model.md §1).
pub fn actuation_matrix(p: &Params) -> Matrix4<f64> {
    let k = p.yaw_per_wheel_rate();
    Matrix4::new(
        1.0, 0.0, -k, 0.0, //
        0.0, 1.0, k, 0.0, //
        0.0, 0.0, 1.0, -1.0, //
        0.0, 0.0, 0.0, 1.0,
    )
}

/// Viscous friction torques on each joint's relative rate, in the motor-torque
/// convention: they enter as `E (tau - friction)`.
pub fn friction_torques(p: &Params, nu_: &Speeds) -> Torques {
    let (dq1, dq2) = relative_joint_rates(p, nu_);
    Torques::new(
        p.c_w * nu_[nu::R],
        p.c_w * nu_[nu::L],
        p.c_1 * dq1,
        p.c_2 * dq2,
    )
}

/// Generalized forces on `nu`: `S^T Q = E (tau - friction) + J_e^T F` with the
/// world-frame force `F` at the end-effector.
pub fn generalized_forces(
    p: &Params,
    k: &Kinematics,
    nu_: &Speeds,
    tau: &Torques,
    force: &Vector2<f64>,
) -> Vector4<f64> {
    actuation_matrix(p) * (tau - friction_torques(p, nu_)) + k.end_effector.jac.transpose() * force
}

/// `nu'` from (10), or `None` where `H` is not positive definite.
pub fn accelerations(
    p: &Params,
    q: &Coords,
    nu_: &Speeds,
    tau: &Torques,
    force: &Vector2<f64>,
) -> Option<Vector4<f64>> {
    accelerations_at(p, &Kinematics::new(p, q, nu_), nu_, tau, force)
}

/// [`accelerations`] with the kinematics of the state already built.
pub fn accelerations_at(
    p: &Params,
    k: &Kinematics,
    nu_: &Speeds,
    tau: &Torques,
    force: &Vector2<f64>,
) -> Option<Vector4<f64>> {
    let dynamics = ReducedDynamics::new(p, k);
    let rhs = generalized_forces(p, k, nu_, tau, force) - dynamics.c;
    dynamics.h.cholesky().map(|ch| ch.solve(&rhs))
}

/// Kinetic energy of all bodies, `nu^T H nu / 2`.
pub fn kinetic_energy(p: &Params, q: &Coords, nu_: &Speeds) -> f64 {
    let k = Kinematics::new(p, q, nu_);
    0.5 * nu_.dot(&(ReducedDynamics::new(p, &k).h * nu_))
}

/// Power delivered by the motors and the external force, net of friction.
pub fn input_power(
    p: &Params,
    q: &Coords,
    nu_: &Speeds,
    tau: &Torques,
    force: &Vector2<f64>,
) -> f64 {
    let k = Kinematics::new(p, q, nu_);
    generalized_forces(p, &k, nu_, tau, force).dot(nu_)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (Params, Coords, Speeds) {
        let p = Params {
            i_m: 0.003,
            l_c1: 0.2,
            ..Default::default()
        };
        let q = Coords::from([0.3, -0.2, 0.7, 1.0, -2.0, 1.1, -0.4]);
        let nu_ = Speeds::new(1.3, -0.4, 0.5, -0.9);
        (p, q, nu_)
    }

    #[test]
    fn inertia_matrix_is_symmetric_positive_definite() {
        let (p, q, nu_) = sample();
        let d = ReducedDynamics::new(&p, &Kinematics::new(&p, &q, &nu_));
        assert!((d.h - d.h.transpose()).norm() < 1e-15);
        assert!(d.h.cholesky().is_some());
    }

    /// With no forces `dT/dt = nu.(H nu') + nu.H' nu / 2 = -nu.c + nu.H' nu / 2`, so
    /// energy is conserved exactly when `nu.c = nu.H' nu / 2` (`H'` along `q' = S nu`).
    #[test]
    fn bias_does_no_work() {
        let (p, q, nu_) = sample();
        let k = Kinematics::new(&p, &q, &nu_);
        let c = ReducedDynamics::new(&p, &k).c;
        let h = 1e-6;
        let qd = crate::kinematics::coordinate_rates(&p, &q, &nu_);
        let hm = |q: &Coords| ReducedDynamics::new(&p, &Kinematics::new(&p, q, &nu_)).h;
        let hdot = (hm(&(q + h * qd)) - hm(&(q - h * qd))) / (2.0 * h);
        // dT/dt = nu.H nu' + nu.H' nu / 2 and H nu' = Q - c, so with Q = 0 energy is
        // conserved exactly when nu.c = nu.H' nu / 2.
        let lhs = nu_.dot(&c);
        let rhs = 0.5 * nu_.dot(&(hdot * nu_));
        assert!(
            (lhs - rhs).abs() < 1e-7 * (1.0 + lhs.abs()),
            "{lhs} vs {rhs}"
        );
    }

    #[test]
    fn actuation_follows_virtual_work() {
        // Power of the motor torques on their relative joint rates equals E tau . nu.
        let (p, _, nu_) = sample();
        let tau = Torques::new(0.3, -0.2, 0.7, -0.5);
        let (dq1, dq2) = relative_joint_rates(&p, &nu_);
        let direct = tau[0] * nu_[0] + tau[1] * nu_[1] + tau[2] * dq1 + tau[3] * dq2;
        let projected = (actuation_matrix(&p) * tau).dot(&nu_);
        assert!((direct - projected).abs() < 1e-14);
    }
}
