//! From what the robot measures to the controller's `q` and `nu` (docs/model.md §2).
//!
//! Encoders see the wheel angles and the RELATIVE arm angles `q_1 = theta_1 - phi`,
//! `q_2 = theta_2 - theta_1`; the model works in ABSOLUTE link angles (paper (8)),
//! so `theta_1 = phi + q_1`, `theta_2 = theta_1 + q_2` and, with
//! `phi' = r (dtheta_R - dtheta_L) / (2 b)`, `dtheta_1 = phi' + dq_1`,
//! `dtheta_2 = dtheta_1 + dq_2`. The pose comes from odometry or the pose inputs
//! (`pose_source`), the rates from the encoder angles or the rate inputs (`rate_source`).

use crate::odometry::Odometry;
use crate::rate_estimator::{RateEstimator, RateEstimatorState};
use nalgebra::Vector2;
use nhwmm_robot::{Coords, Params, Speeds};

/// The controller's inputs at one sample (names as the FMU's variables).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurements {
    /// encoder angles (rad)
    pub theta_r: f64,
    /// left wheel encoder angle
    pub theta_l: f64,
    /// joint 1 encoder angle
    pub q_1: f64,
    /// joint 2 encoder angle
    pub q_2: f64,
    /// ideal rates (rad/s), used only with `rate_source = 1`
    pub dtheta_r: f64,
    /// ideal left wheel rate
    pub dtheta_l: f64,
    /// ideal joint 1 rate
    pub dq_1: f64,
    /// ideal joint 2 rate
    pub dq_2: f64,
    /// ideal base pose, used only with `pose_source = 1`
    pub x_c: f64,
    /// ideal base `y_c`
    pub y_c: f64,
    /// ideal base heading
    pub phi: f64,
    /// measured end-effector force `F_E` (N) for (18), (20); the prototype has no
    /// force sensor (the paper's disturbance is unknown to it), so normally zero
    pub force: Vector2<f64>,
}

fmi_layer::enumerated! {
    /// Where the base pose comes from (`pose_source`).
    pub enum PoseSource for "pose_source" {
        /// on-board wheel odometry
        Odometry = 0 => "wheel odometry from the encoder angles",
        /// the pose inputs `x_c`, `y_c`, `phi`
        Inputs = 1 => "the x_c, y_c, phi inputs",
    }
}

fmi_layer::enumerated! {
    /// Where the rates come from (`rate_source`).
    pub enum RateSource for "rate_source" {
        /// estimated from the encoder angles
        Estimated = 0 => "estimated from the encoder angles",
        /// the rate inputs
        Inputs = 1 => "the rate inputs",
    }
}

/// Sensing state: odometry and rate-estimator history. Both always run, so that
/// switching a source never starts from a stale state.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sensing {
    /// wheel odometry
    pub odometry: Odometry,
    /// the rate estimator's history
    pub rates: RateEstimatorState,
}

impl Sensing {
    /// Odometry starting at the base pose `(x_c0, y_c0, phi0)`, no rate history.
    pub fn new(p: &Params, x_c0: f64, y_c0: f64, phi0: f64) -> Self {
        Self {
            odometry: Odometry::new(p, x_c0, y_c0, phi0),
            rates: RateEstimatorState::default(),
        }
    }

    /// Starts over from the encoder sample `m` (a confirmed jump, `sample_check`): the
    /// odometry keeps its pose with `m`'s wheel angles as reference, the rate
    /// estimates restart (at zero) from `m`.
    pub fn restart(&mut self, m: &Measurements) {
        self.odometry.rereference(m.theta_r, m.theta_l);
        self.rates = RateEstimatorState::default();
    }

    /// Takes the sample at `t` and returns the controller's `(q, nu)`.
    pub fn update(
        &mut self,
        p: &Params,
        t: f64,
        m: &Measurements,
        pose: PoseSource,
        rate: RateSource,
        estimator: RateEstimator,
    ) -> (Coords, Speeds) {
        self.odometry.update(p, m.theta_r, m.theta_l);
        let est = self
            .rates
            .update(estimator, t, [m.theta_r, m.theta_l, m.q_1, m.q_2]);
        let (x_c, y_c, phi) = match pose {
            PoseSource::Odometry => self.odometry.pose(p),
            PoseSource::Inputs => (m.x_c, m.y_c, m.phi),
        };
        let [dr, dl, dq1, dq2] = match rate {
            RateSource::Estimated => est,
            RateSource::Inputs => [m.dtheta_r, m.dtheta_l, m.dq_1, m.dq_2],
        };
        to_model_coordinates(p, [x_c, y_c, phi], m, [dr, dl, dq1, dq2])
    }
}

/// Relative (encoder) angles and rates to the model's absolute `q`, `nu`.
pub fn to_model_coordinates(
    p: &Params,
    [x_c, y_c, phi]: [f64; 3],
    m: &Measurements,
    [dr, dl, dq1, dq2]: [f64; 4],
) -> (Coords, Speeds) {
    let theta_1 = phi + m.q_1;
    let theta_2 = theta_1 + m.q_2;
    let phi_dot = p.yaw_rate(dr, dl);
    let dtheta_1 = phi_dot + dq1;
    let dtheta_2 = dtheta_1 + dq2;
    (
        Coords::from([x_c, y_c, phi, m.theta_r, m.theta_l, theta_1, theta_2]),
        Speeds::new(dr, dl, dtheta_1, dtheta_2),
    )
}

/// What ideal sensors would report for the plant state `(q, nu)` (tests, tools).
pub fn ideal_measurements(p: &Params, q: &Coords, nu: &Speeds) -> Measurements {
    use nhwmm_robot::kinematics::{relative_joint_angles, relative_joint_rates};
    let (q_1, q_2) = relative_joint_angles(q);
    let (dq_1, dq_2) = relative_joint_rates(p, nu);
    Measurements {
        theta_r: q[3],
        theta_l: q[4],
        q_1,
        q_2,
        dtheta_r: nu[0],
        dtheta_l: nu[1],
        dq_1,
        dq_2,
        x_c: q[0],
        y_c: q[1],
        phi: q[2],
        force: Vector2::zeros(),
    }
}

/// Ideal measurements of a moving case-1-like state with arm angle `q_2` (tests).
#[cfg(test)]
pub(crate) fn moving_sample(q_2: f64) -> Measurements {
    let p = Params::default();
    let q = Coords::from([-0.1, -0.05, 0.1, 0.3, 0.2, 1.0, 1.0 + q_2]);
    let nu = Speeds::new(1.5, 0.8, -0.3, 0.6);
    ideal_measurements(&p, &q, &nu)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ideal_measurements_map_back_to_the_plant_state() {
        let p = Params::default();
        let q = Coords::from([0.3, -0.2, 0.7, 1.0, -2.0, 1.1, -0.4]);
        let nu = Speeds::new(1.3, -0.4, 0.5, -0.9);
        let m = ideal_measurements(&p, &q, &nu);
        let (q2, nu2) = to_model_coordinates(
            &p,
            [m.x_c, m.y_c, m.phi],
            &m,
            [m.dtheta_r, m.dtheta_l, m.dq_1, m.dq_2],
        );
        assert!(
            (q2 - q).norm() < 1e-15 && (nu2 - nu).norm() < 1e-15,
            "{q2} {nu2}"
        );
    }

    #[test]
    fn sources_select_inputs_or_estimates() {
        let p = Params::default();
        let mut m = Measurements {
            x_c: 9.0,
            y_c: 8.0,
            phi: 0.5,
            dtheta_r: 7.0,
            ..Default::default()
        };
        let mut s = Sensing::new(&p, 1.0, 2.0, 0.0);
        let (q, nu) = s.update(
            &p,
            0.0,
            &m,
            PoseSource::Odometry,
            RateSource::Estimated,
            RateEstimator::SecondOrder,
        );
        assert_eq!((q[0], q[1], q[2]), (1.0, 2.0, 0.0));
        assert_eq!(nu, Speeds::zeros());
        m.q_1 = 0.001;
        let (q, nu) = s.update(
            &p,
            0.001,
            &m,
            PoseSource::Inputs,
            RateSource::Inputs,
            RateEstimator::SecondOrder,
        );
        assert_eq!((q[0], q[1], q[2]), (9.0, 8.0, 0.5));
        assert_eq!(nu[0], 7.0);
        // estimated dq_1 = 1 rad/s (backward difference at the second sample)
        let (_, nu) = s.update(
            &p,
            0.001 + 1e-15,
            &m,
            PoseSource::Odometry,
            RateSource::Estimated,
            RateEstimator::SecondOrder,
        );
        assert!((nu[2] - 1.0).abs() < 1e-12, "{nu}");
    }
}
