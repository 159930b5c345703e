//! Null-space input `a0` (paper section IV): the look-ahead point `P_a` follows
//! its own trajectory through the base's internal motion.
//!
//! Both variants produce a desired wheel acceleration `eta_B`:
//! - kinematic (22)-(23), backstepped: `nu_B^d = J_B^-1 (x_a'^d + K_PB (x_a^d - x_a))`
//!   tracked by a rate servo with feed-forward,
//!   `eta_B = d/dt(nu_B^d) + K_VB (nu_B^d - nu_B)`; `d/dt(nu_B^d)` is analytic since
//!   `J_B(phi) = R(phi) J_B(0)` gives `d/dt J_B^-1 = -phi' J_B^-1 Omega`;
//! - dynamic (Sarkar-Yun-Kumar input-output linearization of `P_a`):
//!   `xi = x_a''^d + Kv_B (x_a'^d - x_a') + Kp_B (x_a^d - x_a)`,
//!   `eta_B = J_B^-1 (xi - Jdot_B nu_B)`, so that `x_a'' = xi`.
//!
//! Multiplying the kinematic law by `J_B` gives
//! `x_a'' = x_a''^d + (K_PB + K_VB) e_a' + K_PB K_VB e_a - phi' Omega (e_a' + K_PB e_a)`:
//! the dynamic law with `Kp_B = K_PB K_VB`, `Kv_B = K_PB + K_VB` plus a term that is
//! small where the base turns slowly (docs/model.md §3).
//!
//! Completion of `a0`: `a0 = [eta_B; a_arm]` with
//! `a_arm = J_M^-1 (u - Jdot nu - J_B eta_B)`, so that `J a0 = u - Jdot nu`. Then
//! `Jbar J a0 = Jbar (u - Jdot nu)` and the decoupled law gives `nu' = a0`
//! exactly: the wheels get `eta_B` and the task `x'' = u` is untouched. With
//! `a_arm = 0` instead, `N a0 = a0 - Jbar J a0` would change the wheel
//! accelerations by `-(Jbar J a0)_B`, an inertia-dependent distortion of `eta_B`.
//! (The end-effector columns on the wheels equal `J_B` because the arm angles are
//! absolute: turning the base at fixed `theta_1, theta_2` only translates the arm.)
//! Near a stretched or folded arm `J_M^-1` is replaced by a damped inverse
//! ([`damped_arm_inverse`]); the task stays exact through `N`, only `eta_B` degrades.

use crate::trajectory::Desired;
use nalgebra::{Matrix2, Matrix2x4, Vector2, Vector4};
use nhwmm_robot::kinematics::PointMotion;
use nhwmm_robot::Params;

/// Damping of `J_M^-1` starts when `|sin q_2|` falls below this.
pub const ARM_SIN_Q2_DAMPING: f64 = 0.2;
/// Largest damping factor `lambda` (m) of the damped arm inverse (reached at `q_2 = 0, pi`).
pub const ARM_LAMBDA_MAX: f64 = 0.04;

/// The null-space controller and its gains.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum NullSpaceLaw {
    /// [`NullSpace::Kinematic`](crate::config::NullSpace): (23) backstepped through a rate servo
    Kinematic {
        /// position gain `k_pb`
        k_pb: f64,
        /// rate-servo gain `k_vb`
        k_vb: f64,
    },
    /// [`NullSpace::Dynamic`](crate::config::NullSpace): input-output linearization of the look-ahead point
    Dynamic {
        /// stiffness `Kp_B`
        kp_b: f64,
        /// damping `Kv_B`
        kv_b: f64,
    },
}

/// `J_B^-1(phi) = (1/r) [[1, b/L_d], [1, -b/L_d]] R(-phi)` (inverse of (4)):
/// forward speed `v` drives both wheels, lateral speed `L_d phi'` their difference.
pub fn look_ahead_jacobian_inverse(p: &Params, phi: f64) -> Matrix2<f64> {
    look_ahead_jacobian_inverse_at(p, phi.sin_cos())
}

/// [`look_ahead_jacobian_inverse`] from `(sin phi, cos phi)`.
#[inline]
pub fn look_ahead_jacobian_inverse_at(p: &Params, (s, c): (f64, f64)) -> Matrix2<f64> {
    let k = p.b / p.l_d();
    let rot_t = Matrix2::new(c, s, -s, c);
    // times 1 / r: one division, not one per entry
    Matrix2::new(1.0, k, 1.0, -k) * rot_t * (1.0 / p.r)
}

/// `Omega = [[0, -1], [1, 0]]` applied to `v`: `v` turned by +90 degrees.
fn omega_times(v: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

/// Desired wheel accelerations `eta_B`.
///
/// `look_ahead` is the look-ahead point's motion at the estimated state; `nu_b`
/// and `phi_dot` the estimated wheel rates and yaw rate; `heading` is
/// `(sin phi, cos phi)` of the estimated heading (the kinematics have it already:
/// no second `sin_cos` per sample).
pub fn wheel_acceleration(
    law: &NullSpaceLaw,
    p: &Params,
    heading: (f64, f64),
    phi_dot: f64,
    nu_b: &Vector2<f64>,
    look_ahead: &PointMotion,
    desired: &Desired,
) -> Vector2<f64> {
    let jb_inv = look_ahead_jacobian_inverse_at(p, heading);
    let pos_err = desired.pos - look_ahead.pos;
    let vel = look_ahead.jac.fixed_view::<2, 2>(0, 0) * nu_b;
    let vel_err = desired.vel - vel;
    match *law {
        NullSpaceLaw::Kinematic { k_pb, k_vb } => {
            let w = desired.vel + k_pb * pos_err; // (23) in Cartesian terms
            let w_dot = desired.acc + k_pb * vel_err;
            let nu_d = jb_inv * w;
            let nu_d_dot = jb_inv * (w_dot - phi_dot * omega_times(&w));
            nu_d_dot + k_vb * (nu_d - nu_b)
        }
        NullSpaceLaw::Dynamic { kp_b, kv_b } => {
            let xi = desired.acc + kv_b * vel_err + kp_b * pos_err;
            jb_inv * (xi - look_ahead.bias) // bias = Jdot_B nu_B
        }
    }
}

/// Inverse of the arm Jacobian `J_M` (8), damped near `sin q_2 = 0`.
///
/// `det J_M = L_1 L_2 sin(theta_2 - theta_1)`. For `|sin q_2| >= ARM_SIN_Q2_DAMPING`
/// the exact inverse; below, the damped least-squares inverse
/// `J_M^T (J_M J_M^T + lambda^2 I)^-1` with `lambda^2 = ARM_LAMBDA_MAX^2 (1 - (s/s0)^2)`
/// (continuous at the threshold, gain bounded by `1 / (2 lambda)` at the singularity).
/// Returns the inverse and whether damping was active.
pub fn damped_arm_inverse(p: &Params, jm: &Matrix2<f64>) -> (Matrix2<f64>, bool) {
    let s = (jm.determinant() / (p.l_1 * p.l_2)).abs();
    if s >= ARM_SIN_Q2_DAMPING {
        if let Some(inv) = jm.try_inverse() {
            return (inv, false);
        }
    }
    let ratio = (s * (1.0 / ARM_SIN_Q2_DAMPING)).min(1.0);
    let lambda2 = ARM_LAMBDA_MAX * ARM_LAMBDA_MAX * (1.0 - ratio * ratio);
    let a = jm * jm.transpose() + Matrix2::identity() * lambda2;
    let inv = a
        .try_inverse()
        .map_or_else(Matrix2::zeros, |ai| jm.transpose() * ai);
    (inv, true)
}

/// `a0 = [eta_B; J_M^-1 (task_acc - J_B eta_B)]` with `task_acc = u - Jdot nu`.
/// Returns `a0` and whether the arm inverse was damped.
pub fn complete(
    p: &Params,
    j: &Matrix2x4<f64>,
    eta_b: &Vector2<f64>,
    task_acc: &Vector2<f64>,
) -> (Vector4<f64>, bool) {
    let jb = j.fixed_view::<2, 2>(0, 0);
    let jm = j.fixed_view::<2, 2>(0, 2).into_owned();
    let (jm_inv, damped) = damped_arm_inverse(p, &jm);
    let a_arm = jm_inv * (task_acc - jb * eta_b);
    (Vector4::new(eta_b.x, eta_b.y, a_arm.x, a_arm.y), damped)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nhwmm_robot::kinematics::look_ahead_jacobian;
    use nhwmm_robot::{Coords, Kinematics, Speeds};

    fn sample() -> (Params, Coords, Speeds) {
        let p = Params::default();
        let q = Coords::from([0.3, -0.2, 0.7, 1.0, -2.0, 1.1, -0.4]);
        let nu = Speeds::new(1.3, -0.4, 0.5, -0.9);
        (p, q, nu)
    }

    fn desired() -> Desired {
        Desired {
            pos: Vector2::new(0.35, -0.1),
            vel: Vector2::new(0.1, 0.05),
            acc: Vector2::new(-0.2, 0.3),
        }
    }

    /// `eta_B` of `law` at the sample's state.
    fn eta_at(
        law: &NullSpaceLaw,
        p: &Params,
        q: &Coords,
        k: &Kinematics,
        nu_b: &Vector2<f64>,
        d: &Desired,
    ) -> Vector2<f64> {
        wheel_acceleration(law, p, q[2].sin_cos(), k.base.omega, nu_b, &k.look_ahead, d)
    }

    #[test]
    fn inverse_of_paper_equation_4() {
        let p = Params::default();
        for phi in [0.0, 0.7, -2.5] {
            let prod = look_ahead_jacobian(&p, phi) * look_ahead_jacobian_inverse(&p, phi);
            assert!((prod - Matrix2::identity()).norm() < 1e-13);
        }
    }

    /// The dynamic law makes `x_a'' = xi` when the wheels get `eta_B`.
    #[test]
    fn dynamic_law_linearizes_the_look_ahead_point() {
        let (p, q, nu) = sample();
        let k = Kinematics::new(&p, &q, &nu);
        let law = NullSpaceLaw::Dynamic {
            kp_b: 4.0,
            kv_b: 4.0,
        };
        let nu_b = Vector2::new(nu[0], nu[1]);
        let d = desired();
        let eta = eta_at(&law, &p, &q, &k, &nu_b, &d);
        let acc = look_ahead_jacobian(&p, q[2]) * eta + k.look_ahead.bias;
        let vel = look_ahead_jacobian(&p, q[2]) * nu_b;
        let xi = d.acc + 4.0 * (d.vel - vel) + 4.0 * (d.pos - k.look_ahead.pos);
        assert!((acc - xi).norm() < 1e-12);
    }

    /// docs/model.md §3: kinematic = dynamic with `Kp_B = K_PB K_VB`, `Kv_B = K_PB + K_VB`,
    /// plus exactly `-phi' Omega (e_a' + K_PB e_a)`.
    #[test]
    fn kinematic_law_is_dynamic_law_plus_turning_term() {
        let (p, q, nu) = sample();
        let k = Kinematics::new(&p, &q, &nu);
        let (k_pb, k_vb) = (1.0, 10.0);
        let nu_b = Vector2::new(nu[0], nu[1]);
        let d = desired();
        let phi_dot = k.base.omega;
        let kin = wheel_acceleration(
            &NullSpaceLaw::Kinematic { k_pb, k_vb },
            &p,
            q[2].sin_cos(),
            phi_dot,
            &nu_b,
            &k.look_ahead,
            &d,
        );
        let dynm = NullSpaceLaw::Dynamic {
            kp_b: k_pb * k_vb,
            kv_b: k_pb + k_vb,
        };
        let dy = wheel_acceleration(&dynm, &p, q[2].sin_cos(), phi_dot, &nu_b, &k.look_ahead, &d);
        let vel = look_ahead_jacobian(&p, q[2]) * nu_b;
        let extra = -phi_dot * omega_times(&(d.vel - vel + k_pb * (d.pos - k.look_ahead.pos)));
        let jb = look_ahead_jacobian(&p, q[2]);
        assert!(
            (jb * (kin - dy) - extra).norm() < 1e-12,
            "{}",
            jb * (kin - dy) - extra
        );
        assert!(extra.norm() > 1e-3, "the test state must turn");
    }

    /// `d/dt(nu_B^d)` against a numerical derivative along the motion.
    #[test]
    fn kinematic_feed_forward_is_the_derivative_of_the_rate_set_point() {
        let (p, q, nu) = sample();
        let d = desired();
        let k_pb = 1.0;
        let set_point = |t: f64| {
            let qt = q + t * nhwmm_robot::kinematics::coordinate_rates(&p, &q, &nu);
            let k = Kinematics::new(&p, &qt, &nu);
            let dt = Desired {
                pos: d.pos + t * d.vel,
                vel: d.vel + t * d.acc,
                acc: d.acc,
            };
            look_ahead_jacobian_inverse(&p, qt[2]) * (dt.vel + k_pb * (dt.pos - k.look_ahead.pos))
        };
        let dt = 1e-6;
        let numeric = (set_point(dt) - set_point(-dt)) / (2.0 * dt);
        // eta_B minus the servo term is the analytic feed-forward d/dt(nu_B^d)
        let k = Kinematics::new(&p, &q, &nu);
        let nu_b = Vector2::new(nu[0], nu[1]);
        let law = NullSpaceLaw::Kinematic { k_pb, k_vb: 10.0 };
        let eta = eta_at(&law, &p, &q, &k, &nu_b, &d);
        let feed_forward = eta - 10.0 * (set_point(0.0) - nu_b);
        assert!(
            (feed_forward - numeric).norm() < 1e-6,
            "{feed_forward} vs {numeric}"
        );
    }

    #[test]
    fn completion_meets_the_task_and_keeps_eta() {
        let (p, q, nu) = sample();
        let k = Kinematics::new(&p, &q, &nu);
        let j = k.end_effector.jac;
        assert!((j.fixed_view::<2, 2>(0, 0) - look_ahead_jacobian(&p, q[2])).norm() < 1e-15);
        let eta = Vector2::new(0.5, -1.0);
        let task = Vector2::new(0.2, 0.1);
        let (a0, damped) = complete(&p, &j, &eta, &task);
        assert!(!damped);
        assert!((j * a0 - task).norm() < 1e-12);
        assert_eq!((a0[0], a0[1]), (eta.x, eta.y));
    }

    #[test]
    fn arm_inverse_is_damped_continuously_and_stays_finite() {
        let p = Params::default();
        let jm = |q2: f64| {
            let (t1, t2) = (0.4, 0.4 + q2);
            Matrix2::new(
                -p.l_1 * f64::sin(t1),
                -p.l_2 * f64::sin(t2),
                p.l_1 * f64::cos(t1),
                p.l_2 * f64::cos(t2),
            )
        };
        let (exact, d0) = damped_arm_inverse(&p, &jm(0.3));
        assert!(!d0 && (exact * jm(0.3) - Matrix2::identity()).norm() < 1e-12);
        for q2 in [0.0, 1e-9, 1e-3, 0.03, std::f64::consts::PI] {
            let (inv, damped) = damped_arm_inverse(&p, &jm(q2));
            assert!(damped && inv.iter().all(|v| v.is_finite()));
            assert!(
                inv.norm() <= 1.0 / ARM_LAMBDA_MAX,
                "q2 = {q2}: {}",
                inv.norm()
            );
        }
        // continuity at the threshold
        let s0 = ARM_SIN_Q2_DAMPING.asin();
        let (a, _) = damped_arm_inverse(&p, &jm(s0 + 1e-9));
        let (b, _) = damped_arm_inverse(&p, &jm(s0 - 1e-9));
        assert!((a - b).norm() < 1e-5 * a.norm(), "{}", (a - b).norm());
    }
}
