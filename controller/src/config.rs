//! The controller FMU's parameters (docs/model.md §2) and their validation.

use crate::rate_estimator::RateEstimator;
use crate::sensing::{Measurements, PoseSource, RateSource};
use crate::trajectory::Case;
use nhwmm_robot::stance::{Stance, DEFAULT_MU};
use nhwmm_robot::Params;

/// An initial measurement with `|sin q_2|` below this is rejected: the arm starts
/// stretched or folded, where `J_M` (8) is singular.
pub const SIN_Q2_MIN_INITIAL: f64 = 0.01;

fmi_layer::enumerated! {
    /// The null-space controller (`null_space`).
    pub enum NullSpace for "null_space" {
        /// (23) backstepped through a wheel-rate servo
        Kinematic = 1 => "kinematic",
        /// input-output linearization of the look-ahead point
        Dynamic = 2 => "dynamic",
    }
}

/// Every parameter of the controller FMU (docs/model.md §2), with its defaults.
/// The enumerated Integers are parsed once, where the FMU reads its values.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControllerConfig {
    /// kinematic (23) or dynamic (input-output linearization)
    pub null_space: NullSpace,
    /// 0 trajectories from inputs, 1..3 the case studies
    pub case: Case,
    /// task stiffness `Kp` of (20) [1/s^2]
    pub kp: f64,
    /// task damping `Kv` of (20) [1/s]
    pub kv: f64,
    /// kinematic null-space position gain `k_pb` of (23)
    pub k_pb: f64,
    /// kinematic null-space rate gain `k_vb`
    pub k_vb: f64,
    /// dynamic null-space stiffness `Kp_B`
    pub kp_b: f64,
    /// dynamic null-space damping `Kv_B`
    pub kv_b: f64,
    /// force gain of (20); 0 = pure motion control (default: no force sensor)
    pub k_f: f64,
    /// the controller's own copy of the model (Table I by default)
    pub model: Params,
    /// 0 odometry, 1 pose inputs
    pub pose_source: PoseSource,
    /// 0 estimated from encoder angles, 1 rate inputs
    pub rate_source: RateSource,
    /// how rates are estimated from the encoder angles
    pub rate_estimator: RateEstimator,
    /// odometry start pose
    pub x_c0: f64,
    /// odometry start `y_c`
    pub y_c0: f64,
    /// odometry start heading `phi`
    pub phi0: f64,
    /// clip the motor torques at the limits below
    pub limit_torque: bool,
    /// torque limit of each wheel motor [N.m]
    pub tau_max_w: f64,
    /// torque limit of joint 1 [N.m]
    pub tau_max_1: f64,
    /// torque limit of joint 2 [N.m]
    pub tau_max_2: f64,
    /// cap each wheel torque at what its traction can take (docs/contact.md §6)
    pub traction_limit: bool,
    /// the friction coefficient the traction limit assumes
    pub mu_hat: f64,
    /// where the caster stands and gravity, for the wheel loads of the traction limit
    pub stance: Stance,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        let start = Case::Line.initial_pose();
        Self {
            null_space: NullSpace::Dynamic,
            case: Case::Line,
            kp: 100.0,
            kv: 20.0,
            k_pb: 1.0,
            k_vb: 10.0,
            kp_b: 4.0,
            kv_b: 4.0,
            k_f: 0.0,
            model: Params::default(),
            pose_source: PoseSource::Odometry,
            rate_source: RateSource::Estimated,
            rate_estimator: RateEstimator::default(),
            x_c0: start.x_c0,
            y_c0: start.y_c0,
            phi0: start.phi0,
            limit_torque: false,
            tau_max_w: 2.114,
            tau_max_1: 9.966,
            tau_max_2: 6.493,
            traction_limit: false,
            mu_hat: DEFAULT_MU,
            stance: Stance::default(),
        }
    }
}

impl ControllerConfig {
    /// The configuration for one case study, with the odometry starting from its pose.
    pub fn for_case(case: Case, null_space: NullSpace) -> Self {
        let start = case.initial_pose();
        Self {
            case,
            null_space,
            x_c0: start.x_c0,
            y_c0: start.y_c0,
            phi0: start.phi0,
            ..Default::default()
        }
    }

    /// Checks every parameter; the message names the first bad one and what to use.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("Kp", self.kp),
            ("Kv", self.kv),
            ("K_PB", self.k_pb),
            ("K_VB", self.k_vb),
            ("Kp_B", self.kp_b),
            ("Kv_B", self.kv_b),
            ("tau_max_w", self.tau_max_w),
            ("tau_max_1", self.tau_max_1),
            ("tau_max_2", self.tau_max_2),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v} must be positive and finite"));
            }
        }
        if !(self.k_f.is_finite() && self.k_f >= 0.0) {
            return Err(format!(
                "K_F = {} must be non-negative and finite",
                self.k_f
            ));
        }
        if !(self.mu_hat.is_finite() && self.mu_hat >= 0.0) {
            return Err(format!(
                "mu_hat = {} must be non-negative and finite",
                self.mu_hat
            ));
        }
        if !(self.stance.g.is_finite() && self.stance.g > 0.0) {
            return Err(format!("g = {} must be positive and finite", self.stance.g));
        }
        for (name, v) in [
            ("caster_x", self.stance.caster[0]),
            ("caster_y", self.stance.caster[1]),
            ("x_c0", self.x_c0),
            ("y_c0", self.y_c0),
            ("phi0", self.phi0),
        ] {
            if !v.is_finite() {
                return Err(format!("{name} = {v} must be finite"));
            }
        }
        // the wheels' loads come from the moments about the axle: the caster must not be on it
        if (self.stance.caster[0] + self.model.d).abs() <= 1e-3 {
            return Err(format!(
                "caster_x = {} m puts the caster on the wheel axle (x = -d = {} m): the wheel loads are then undetermined",
                self.stance.caster[0], -self.model.d
            ));
        }
        self.model
            .validate()
            .map_err(|e| format!("controller model: {e}"))
    }

    /// Checks the first measurement (call when the inputs are known, e.g. at the
    /// end of FMU initialization): finite, and the arm not stretched or folded.
    pub fn validate_initial_measurement(&self, m: &Measurements) -> Result<(), String> {
        if !measurement_is_finite(self, m) {
            return Err(format!("initial measurement is not finite: {m:?}"));
        }
        if m.q_2.sin().abs() < SIN_Q2_MIN_INITIAL {
            return Err(format!(
                "initial arm configuration is singular: q_2 = {} rad (|sin q_2| < {SIN_Q2_MIN_INITIAL}), \
                 the arm is stretched or folded and its Jacobian J_M (paper (8)) cannot be inverted",
                m.q_2
            ));
        }
        Ok(())
    }
}

/// Only the inputs the configured sources actually use must be finite.
pub(crate) fn measurement_is_finite(c: &ControllerConfig, m: &Measurements) -> bool {
    let base = [m.theta_r, m.theta_l, m.q_1, m.q_2, m.force.x, m.force.y];
    let pose = [m.x_c, m.y_c, m.phi];
    let rates = [m.dtheta_r, m.dtheta_l, m.dq_1, m.dq_2];
    base.iter().all(|v| v.is_finite())
        && (c.pose_source != PoseSource::Inputs || pose.iter().all(|v| v.is_finite()))
        && (c.rate_source != RateSource::Inputs || rates.iter().all(|v| v.is_finite()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::Controller;
    use crate::sensing::moving_sample as moving;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn defaults_follow_the_spec_and_validate() {
        let c = ControllerConfig::default();
        assert_eq!(
            (c.null_space, c.case, c.pose_source, c.rate_source),
            (
                NullSpace::Dynamic,
                Case::Line,
                PoseSource::Odometry,
                RateSource::Estimated
            )
        );
        assert_eq!(
            (c.kp, c.kv, c.k_pb, c.k_vb, c.kp_b, c.kv_b),
            (100.0, 20.0, 1.0, 10.0, 4.0, 4.0)
        );
        assert_eq!((c.x_c0, c.y_c0, c.phi0), (-0.10, -0.05, 0.0));
        assert_eq!(
            (c.limit_torque, c.tau_max_w, c.tau_max_1, c.tau_max_2),
            (false, 2.114, 9.966, 6.493)
        );
        // the traction limit is off; its model is the contact plant's defaults
        assert_eq!(
            (c.traction_limit, c.mu_hat, c.stance),
            (false, DEFAULT_MU, Stance::default())
        );
        assert_eq!(c.validate(), Ok(()));
        for case in [Case::FromInputs, Case::Line, Case::Sinusoid, Case::Circles] {
            assert_eq!(
                ControllerConfig::for_case(case, NullSpace::Kinematic).validate(),
                Ok(())
            );
        }
    }

    #[test]
    fn enumerated_codes_outside_their_sets_are_refused_by_name() {
        assert!(Case::try_from(4).unwrap_err().starts_with("case = 4"));
        assert!(NullSpace::try_from(0)
            .unwrap_err()
            .contains("null_space = 0 is not one of its values: 1 (kinematic), 2 (dynamic)"));
        assert!(PoseSource::try_from(2)
            .unwrap_err()
            .starts_with("pose_source = 2"));
        assert!(RateSource::try_from(-1)
            .unwrap_err()
            .starts_with("rate_source = -1"));
        assert!(RateEstimator::try_from(2)
            .unwrap_err()
            .starts_with("rate_estimator = 2"));
    }

    #[test]
    fn bad_configs_are_rejected_with_messages() {
        let d = ControllerConfig::default();
        let bad = [
            (ControllerConfig { kp: 0.0, ..d }, "Kp = 0"),
            (ControllerConfig { kv: -20.0, ..d }, "Kv = -20"),
            (
                ControllerConfig {
                    k_pb: f64::NAN,
                    ..d
                },
                "K_PB = NaN",
            ),
            (ControllerConfig { k_vb: 0.0, ..d }, "K_VB"),
            (ControllerConfig { kp_b: -1.0, ..d }, "Kp_B"),
            (
                ControllerConfig {
                    kv_b: f64::INFINITY,
                    ..d
                },
                "Kv_B",
            ),
            (ControllerConfig { k_f: -0.1, ..d }, "K_F"),
            (ControllerConfig { mu_hat: -0.1, ..d }, "mu_hat = -0.1"),
            (
                ControllerConfig {
                    stance: Stance { g: 0.0, ..d.stance },
                    ..d
                },
                "g = 0",
            ),
            (
                ControllerConfig {
                    stance: Stance {
                        caster: [-d.model.d, 0.0],
                        ..d.stance
                    },
                    ..d
                },
                "on the wheel axle",
            ),
            (
                ControllerConfig {
                    tau_max_1: 0.0,
                    ..d
                },
                "tau_max_1",
            ),
            (
                ControllerConfig {
                    phi0: f64::NAN,
                    ..d
                },
                "phi0",
            ),
            (
                ControllerConfig {
                    model: Params {
                        m_c: -1.0,
                        ..d.model
                    },
                    ..d
                },
                "controller model: parameter m_c",
            ),
            (
                ControllerConfig {
                    model: Params {
                        l_a: -d.model.d,
                        ..d.model
                    },
                    ..d
                },
                "singular",
            ),
        ];
        for (cfg, expect) in bad {
            let err = Controller::new(cfg).expect_err(expect);
            assert!(err.contains(expect), "{err:?} should mention {expect:?}");
        }
    }

    #[test]
    fn singular_initial_arm_is_rejected() {
        let c = ControllerConfig::default();
        for q_2 in [
            0.0,
            1e-4,
            -std::f64::consts::PI,
            std::f64::consts::PI - 1e-3,
        ] {
            let err = c
                .validate_initial_measurement(&moving(q_2))
                .expect_err("singular");
            assert!(
                err.contains("singular") && err.contains("stretched or folded"),
                "{err}"
            );
        }
        assert!(c
            .validate_initial_measurement(&Measurements {
                q_2: f64::NAN,
                ..moving(1.0)
            })
            .is_err());
        assert_eq!(c.validate_initial_measurement(&moving(-FRAC_PI_2)), Ok(()));
        // pose inputs are ignored by odometry runs, so NaN there is fine
        assert_eq!(
            c.validate_initial_measurement(&Measurements {
                x_c: f64::NAN,
                ..moving(1.0)
            }),
            Ok(())
        );
    }
}
