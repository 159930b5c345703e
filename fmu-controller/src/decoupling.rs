//! Dynamically consistent task/null-space decoupling (paper section III).
//!
//! With `x' = J nu`, `x'' = J nu' + Jdot nu` (8) and the model
//! `H nu' + c = E (tau - friction) + J^T F_E` (10):
//! - `Jbar = H^-1 J^T M` (14), `M = (J H^-1 J^T)^-1` the task inertia (17);
//! - `N = I - Jbar J`, the projector onto motions that leave `x` alone (15 as it
//!   should read: the printed `I - Jbar` has mismatched sizes);
//! - `mu = Jbar^T c - M Jdot nu`, the task bias (17);
//! - the law (18, corrected):
//!   `tau_g = J^T (M u + mu - F_E) + N^T (H a0 + c) + E friction`,
//!   which equals `J^T (M (u - Jdot nu) - F_E) + N^T H a0 + c + E friction` and gives
//!   `nu' = Jbar (u - Jdot nu) + N a0`, hence `x'' = u` exactly whatever `a0` is
//!   (since `J N = 0` and `N^T H = H N`: the null-space input cannot reach the task).
//!
//! Robustness: `J = [J_B, J_M]` always has rank 2 because the look-ahead Jacobian
//! `J_B` (4) has the constant determinant `-r^2 L_d / (2 b) != 0`, so `J H^-1 J^T`
//! is positive definite for every configuration. A Tikhonov term is nevertheless
//! added when its reciprocal condition estimate `det / (trace/2)^2` falls below
//! [`TASK_RCOND_MIN`], so that a wildly mismatched model cannot produce NaN.

use nalgebra::{Matrix2, Matrix2x4, Matrix4, Matrix4x2, Vector2, Vector4};
use nhwmm_robot::{Params, Torques};

/// Below this reciprocal condition estimate of `J H^-1 J^T` the inverse is damped.
pub const TASK_RCOND_MIN: f64 = 1e-10;

/// The decoupling quantities at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSpace {
    /// `Jbar` (14)
    pub jbar: Matrix4x2<f64>,
    /// `N = I - Jbar J`
    pub n: Matrix4<f64>,
    /// `M = (J H^-1 J^T)^-1` (17)
    pub m: Matrix2<f64>,
    /// true if the damped inverse was used
    pub damped: bool,
}

impl TaskSpace {
    /// `None` if `H` is not positive definite, `J` is zero, or either is not finite.
    pub fn new(h: &Matrix4<f64>, j: &Matrix2x4<f64>) -> Option<Self> {
        if !(h.iter().all(|v| v.is_finite()) && j.iter().all(|v| v.is_finite())) {
            return None;
        }
        let h_inv_jt = h.cholesky()?.solve(&j.transpose());
        let a = j * h_inv_jt; // J H^-1 J^T, symmetric positive definite
        let half_trace = 0.5 * a.trace();
        if !(half_trace.is_finite() && half_trace > 0.0) {
            return None;
        }
        let damped = a.determinant() < TASK_RCOND_MIN * half_trace * half_trace;
        let a = if damped {
            a + Matrix2::identity() * (TASK_RCOND_MIN.sqrt() * half_trace)
        } else {
            a
        };
        let m = a.try_inverse()?;
        let jbar = h_inv_jt * m;
        Some(Self {
            jbar,
            n: Matrix4::identity() - jbar * j,
            m,
            damped,
        })
    }

    /// Task bias `mu = Jbar^T c - M Jdot nu` (17).
    pub fn bias(&self, c: &Vector4<f64>, jdot_nu: &Vector2<f64>) -> Vector2<f64> {
        self.jbar.transpose() * c - self.m * jdot_nu
    }
}

/// Everything the law needs at one state.
pub struct LawInputs<'a> {
    pub h: &'a Matrix4<f64>,
    pub c: &'a Vector4<f64>,
    pub j: &'a Matrix2x4<f64>,
    /// `Jdot nu`: the end-effector's velocity-product acceleration
    pub jdot_nu: &'a Vector2<f64>,
    /// measured external end-effector force `F_E`
    pub force: &'a Vector2<f64>,
    /// `E friction`: the model's friction in generalized forces (cancelled)
    pub friction_g: &'a Vector4<f64>,
}

/// Generalized forces `tau_g = S^T Q` that realize `x'' = u` and feed `a0` through `N` (18).
pub fn generalized_command(
    ts: &TaskSpace,
    l: &LawInputs,
    u: &Vector2<f64>,
    a0: &Vector4<f64>,
) -> Vector4<f64> {
    let mu = ts.bias(l.c, l.jdot_nu);
    l.j.transpose() * (ts.m * u + mu - l.force) + ts.n.transpose() * (l.h * a0 + l.c) + l.friction_g
}

/// Motor torques from generalized forces: `tau = E^-1 tau_g`.
///
/// `E` (`nhwmm_robot::dynamics::actuation_matrix`) is unit upper triangular, so
/// the back substitution is exact and never singular.
pub fn motor_torques(p: &Params, g: &Vector4<f64>) -> Torques {
    let k = p.yaw_per_wheel_rate();
    let tau_2 = g[3];
    let tau_1 = g[2] + tau_2;
    Torques::new(g[0] + k * tau_1, g[1] - k * tau_1, tau_1, tau_2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nhwmm_robot::dynamics::{
        accelerations, actuation_matrix, friction_torques, ReducedDynamics,
    };
    use nhwmm_robot::{Coords, Kinematics, Speeds};

    fn sample() -> (Params, Coords, Speeds) {
        let p = Params {
            c_w: 0.01,
            c_1: 0.2,
            c_2: 0.1,
            i_m: 0.001,
            ..Default::default()
        };
        let q = Coords::from([0.3, -0.2, 0.7, 1.0, -2.0, 1.1, -0.4]);
        let nu = Speeds::new(1.3, -0.4, 0.5, -0.9);
        (p, q, nu)
    }

    #[test]
    fn projector_properties() {
        let (p, q, nu) = sample();
        let k = Kinematics::new(&p, &q, &nu);
        let d = ReducedDynamics::new(&p, &k);
        let j = k.end_effector.jac;
        let ts = TaskSpace::new(&d.h, &j).unwrap();
        assert!(!ts.damped);
        assert!(
            (j * ts.jbar - Matrix2::identity()).norm() < 1e-12,
            "J Jbar = I"
        );
        assert!((j * ts.n).norm() < 1e-12, "J N = 0");
        assert!((ts.n * ts.n - ts.n).norm() < 1e-12, "N idempotent");
        assert!(
            (ts.n.transpose() * d.h - d.h * ts.n).norm() < 1e-12,
            "N^T H = H N"
        );
        assert!(
            (ts.jbar.transpose() * d.h * ts.n).norm() < 1e-12,
            "cross term of (16) vanishes"
        );
        assert!(
            (ts.jbar.transpose() * d.h * ts.jbar - ts.m).norm() < 1e-9,
            "M = Jbar^T H Jbar (17)"
        );
    }

    /// The law, fed to the plant model, gives `x'' = u` and `nu' = Jbar (u - Jdot nu) + N a0`,
    /// with friction and a measured external force cancelled.
    #[test]
    fn law_realizes_commanded_task_acceleration() {
        let (p, q, nu) = sample();
        let k = Kinematics::new(&p, &q, &nu);
        let d = ReducedDynamics::new(&p, &k);
        let j = k.end_effector.jac;
        let ts = TaskSpace::new(&d.h, &j).unwrap();
        let force = Vector2::new(0.7, -1.1);
        let fric = actuation_matrix(&p) * friction_torques(&p, &nu);
        let l = LawInputs {
            h: &d.h,
            c: &d.c,
            j: &j,
            jdot_nu: &k.end_effector.bias,
            force: &force,
            friction_g: &fric,
        };
        let u = Vector2::new(0.4, -2.0);
        let a0 = Vector4::new(3.0, -1.0, 0.5, 2.0);
        let tau = motor_torques(&p, &generalized_command(&ts, &l, &u, &a0));
        let nu_dot = accelerations(&p, &q, &nu, &tau, &force).unwrap();
        assert!((j * nu_dot + k.end_effector.bias - u).norm() < 1e-11);
        let expect = ts.jbar * (u - k.end_effector.bias) + ts.n * a0;
        assert!((nu_dot - expect).norm() < 1e-10, "{nu_dot} vs {expect}");
    }

    #[test]
    fn motor_torques_invert_the_actuation_matrix() {
        let p = Params::default();
        let g = Vector4::new(0.3, -0.2, 1.5, -0.7);
        assert!((actuation_matrix(&p) * motor_torques(&p, &g) - g).norm() < 1e-15);
    }

    #[test]
    fn degenerate_inputs_give_none_or_damping_not_nan() {
        let h = Matrix4::identity();
        assert!(TaskSpace::new(&(-h), &Matrix2x4::zeros()).is_none());
        assert!(TaskSpace::new(&h, &Matrix2x4::zeros()).is_none());
        let mut j = Matrix2x4::zeros();
        j[(0, 0)] = 1.0; // rank 1
        let ts = TaskSpace::new(&h, &j).unwrap();
        assert!(ts.damped && ts.m.iter().all(|v| v.is_finite()));
        let mut nan = h;
        nan[(1, 1)] = f64::NAN;
        assert!(TaskSpace::new(&nan, &j).is_none());
        let mut jnan = j;
        jnan[(1, 3)] = f64::INFINITY;
        assert!(TaskSpace::new(&h, &jnan).is_none());
    }
}
