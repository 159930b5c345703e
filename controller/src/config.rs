//! The controller FMU's parameters (docs/model.md §2) and their validation.

use crate::rate_estimator::RateEstimator;
use crate::sensing::{Measurements, PoseSource, RateSource};
use crate::trajectory::Case;
use fmi_layer::declare::{Block, POSITIVE};
use fmi_layer::{Interface, Values};
use model_description::VarDecl;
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

/// Every parameter of the controller FMU (docs/model.md §2), with its defaults:
/// the struct is the parameters' declaration (`#[derive(Interface)]`), each
/// field's doc comment its description, each bound its validation rule
/// ([`Self::validate`]). The enumerated Integers are read as their enums.
#[derive(
    Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, fmi_layer::Interface,
)]
pub struct ControllerConfig {
    /// Null-space controller: 1 kinematic (23) with backstepped rate servo, 2 dynamic (Sarkar-Yun-Kumar)
    #[fmi(parameter)]
    pub null_space: NullSpace,
    /// Desired trajectories: 1, 2, 3 the paper's case studies; 0 from the *_ref inputs
    #[fmi(parameter)]
    pub case: Case,
    /// Task stiffness gain of (20), both axes
    #[fmi(parameter, name = "Kp", unit = "1/s2", min = POSITIVE)]
    pub kp: f64,
    /// Task damping gain of (20), both axes
    #[fmi(parameter, name = "Kv", unit = "1/s", min = POSITIVE)]
    pub kv: f64,
    /// Force gain K_F of (20): end-effector acceleration per newton of force error; 0: motion control only
    #[fmi(parameter, name = "K_F", unit = "1/kg", min = 0.0)]
    pub k_f: f64,
    /// Kinematic null space: look-ahead position gain of (23)
    #[fmi(parameter, name = "K_PB", unit = "1/s", min = POSITIVE)]
    pub k_pb: f64,
    /// Kinematic null space: gain of the wheel-rate servo
    #[fmi(parameter, name = "K_VB", unit = "1/s", min = POSITIVE)]
    pub k_vb: f64,
    /// Dynamic null space: look-ahead stiffness gain
    #[fmi(parameter, name = "Kp_B", unit = "1/s2", min = POSITIVE)]
    pub kp_b: f64,
    /// Dynamic null space: look-ahead damping gain
    #[fmi(parameter, name = "Kv_B", unit = "1/s", min = POSITIVE)]
    pub kv_b: f64,
    /// Base pose: 0 wheel odometry from the encoder angles, 1 the x_c, y_c, phi inputs
    #[fmi(parameter)]
    pub pose_source: PoseSource,
    /// Rates: 0 estimated from the encoder angles, 1 the rate inputs
    #[fmi(parameter)]
    pub rate_source: RateSource,
    /// Rate estimator: 0 slope of the parabola through the last three samples (no lag at constant acceleration), 1 backward difference (lag h/2)
    #[fmi(parameter)]
    pub rate_estimator: RateEstimator,
    /// Odometry start: base CM x
    #[fmi(parameter, unit = "m")]
    pub x_c0: f64,
    /// Odometry start: base CM y
    #[fmi(parameter, unit = "m")]
    pub y_c0: f64,
    /// Odometry start: heading
    #[fmi(parameter, unit = "rad")]
    pub phi0: f64,
    /// Clip the torque commands to the limits below
    #[fmi(parameter)]
    pub limit_torque: bool,
    /// Wheel torque limit
    #[fmi(parameter, unit = "N.m", min = POSITIVE)]
    pub tau_max_w: f64,
    /// Joint 1 torque limit
    #[fmi(parameter, unit = "N.m", min = POSITIVE)]
    pub tau_max_1: f64,
    /// Joint 2 torque limit
    #[fmi(parameter, unit = "N.m", min = POSITIVE)]
    pub tau_max_2: f64,
    /// Cap each wheel torque at mu_hat N r, N the wheel's load from the controller's model (caster, g below), and bound the wheel-rate estimates' change per sample by what traction can accelerate
    #[fmi(parameter)]
    pub traction_limit: bool,
    /// Wheel-ground friction coefficient the traction limit assumes
    #[fmi(parameter, min = 0.0, max = 100.0)]
    pub mu_hat: f64,
    /// where the caster stands and gravity, for the wheel loads of the traction
    /// limit (docs/contact.md §6)
    #[fmi(flatten(with = StanceBlock))]
    pub stance: Stance,
    /// The controller's own copy of the model (Table I by default), under the
    /// plant's parameter names
    #[fmi(flatten(with = fmu_common::Robot))]
    pub model: Params,
}

/// The traction limit's stance as declared: [`Stance`] (crate `nhwmm-robot`) under
/// the controller's parameter names, through [`StanceBlock`].
#[derive(Interface, Debug, Clone, Copy, PartialEq)]
pub struct StanceParameters {
    /// Traction limit: caster ground point ahead of the base CM (chassis frame)
    #[fmi(parameter, unit = "m")]
    pub caster_x: f64,
    /// Traction limit: caster ground point left of the base CM (chassis frame)
    #[fmi(parameter, unit = "m")]
    pub caster_y: f64,
    /// Traction limit: gravity, which loads the wheels
    #[fmi(parameter, unit = "m/s2", min = POSITIVE)]
    pub g: f64,
}

impl From<Stance> for StanceParameters {
    fn from(s: Stance) -> Self {
        Self {
            caster_x: s.caster[0],
            caster_y: s.caster[1],
            g: s.g,
        }
    }
}

impl From<StanceParameters> for Stance {
    fn from(s: StanceParameters) -> Self {
        Self {
            caster: [s.caster_x, s.caster_y],
            g: s.g,
        }
    }
}

/// [`Stance`] as a block of [`StanceParameters`] (`flatten(with = StanceBlock)`).
pub struct StanceBlock;

impl Block for StanceBlock {
    type Value = Stance;
    type Vars = StanceParametersVars;
    const COUNT: u32 = StanceParameters::COUNT;

    fn declare(value: &Stance, out: &mut Vec<VarDecl>) {
        StanceParameters::declare(&(*value).into(), out);
    }

    fn read(vars: &Self::Vars, values: &Values) -> Result<Stance, String> {
        StanceParameters::read(vars, values).map(Stance::from)
    }

    fn write(value: &Stance, vars: &Self::Vars, values: &mut Values) {
        StanceParameters::write(&(*value).into(), vars, values);
    }

    fn fmi_name(field: &str) -> Option<&'static str> {
        StanceParameters::fmi_name(field)
    }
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

    /// Checks every parameter; the message names the first bad one: the model copy
    /// by `Params::validate`, then every declared bound (finite and within it, as
    /// `fmi2SetReal` requires of a value set through the FMU).
    pub fn validate(&self) -> Result<(), String> {
        self.model
            .validate()
            .map_err(|e| format!("controller model: {e}"))?;
        fmi_layer::declare::check_declared::<Self>(self)?;
        // the wheels' loads come from the moments about the axle: the caster must not be on it
        if (self.stance.caster[0] + self.model.d).abs() <= 1e-3 {
            return Err(format!(
                "caster_x = {} m puts the caster on the wheel axle (x = -d = {} m): the wheel loads are then undetermined",
                self.stance.caster[0], -self.model.d
            ));
        }
        Ok(())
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
