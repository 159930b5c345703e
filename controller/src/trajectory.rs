//! Which desired trajectories drive the controller: the case studies of
//! `nhwmm_robot::cases` (docs/model.md §3, paper section VI), or, in case 0, the same
//! [`Reference`] value from the FMU's inputs.

use nhwmm_robot::cases::{case, CaseStudy};
pub use nhwmm_robot::cases::{Desired, InitialPose, Reference};

fmi_layer::enumerated! {
    /// Which desired trajectories drive the controller (the `case` parameter).
    pub enum Case for "case" {
        /// trajectories come from the FMU's inputs
        FromInputs = 0 => "the *_ref inputs",
        /// straight end-effector line, sinusoidal look-ahead
        Line = 1 => "case 1",
        /// sinusoidal end-effector, straight look-ahead (with the disturbance on the plant)
        Sinusoid = 2 => "case 2",
        /// concentric circles, clockwise
        Circles = 3 => "case 3",
    }
}

impl Case {
    /// The `case` code (0 inputs, 1..3 the paper's case studies).
    pub fn index(self) -> i32 {
        self.code()
    }

    /// The case study of docs/model.md §3 (`None` for case 0).
    pub fn study(self) -> Option<&'static CaseStudy> {
        case(self.index())
    }

    /// The stop time of docs/model.md §3 (`None` for case 0).
    pub fn stop_time(self) -> Option<f64> {
        self.study().map(|c| c.stop)
    }

    /// The desired trajectories at time `t` (`None` for case 0).
    pub fn reference(self, t: f64) -> Option<Reference> {
        self.study().map(|c| c.reference(t))
    }

    /// Initial configuration (docs/model.md §3): case 0 starts where case 1 does.
    pub fn initial_pose(self) -> InitialPose {
        self.study().unwrap_or(&nhwmm_robot::cases::CASES[0]).pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;
    use std::f64::consts::PI;

    const CASES: [Case; 3] = [Case::Line, Case::Sinusoid, Case::Circles];

    #[test]
    fn matches_spec_table_at_sample_times() {
        let t = 1.7;
        let w = 0.2 * PI * t;
        let r1 = Case::Line.reference(t).unwrap();
        assert!((r1.end_effector.pos - Vector2::new(0.1 * t + 0.5, 0.3)).norm() < 1e-15);
        assert!((r1.look_ahead.pos - Vector2::new(0.1 * t, 0.125 * w.sin())).norm() < 1e-15);
        let r2 = Case::Sinusoid.reference(t).unwrap();
        assert!(
            (r2.end_effector.pos - Vector2::new(0.1 * t + 0.5, 0.3 + 0.25 * w.sin())).norm()
                < 1e-15
        );
        assert!((r2.look_ahead.pos - Vector2::new(0.1 * t, 0.0)).norm() < 1e-15);
        let a = 0.1 * PI * t;
        let r3 = Case::Circles.reference(t).unwrap();
        assert!(
            (r3.end_effector.pos - Vector2::new(0.3 * a.sin(), 0.7 + 0.3 * a.cos())).norm() < 1e-15
        );
        assert!(
            (r3.look_ahead.pos - Vector2::new(0.7 * a.sin(), 0.7 * (1.0 + a.cos()))).norm() < 1e-15
        );
        assert!(Case::FromInputs.reference(t).is_none());
    }

    #[test]
    fn velocities_and_accelerations_are_derivatives() {
        let dt = 1e-5;
        for case in CASES {
            for t in [0.0, 0.3, 2.9, 13.1] {
                let r = |t| case.reference(t).unwrap();
                for pick in [|r: Reference| r.end_effector, |r: Reference| r.look_ahead] {
                    let (m, p, z) = (pick(r(t - dt)), pick(r(t + dt)), pick(r(t)));
                    assert!(
                        ((p.pos - m.pos) / (2.0 * dt) - z.vel).norm() < 1e-8,
                        "{case:?} vel"
                    );
                    assert!(
                        ((p.vel - m.vel) / (2.0 * dt) - z.acc).norm() < 1e-8,
                        "{case:?} acc"
                    );
                }
            }
        }
    }

    #[test]
    fn case_three_starts_at_nominal_points_and_pose_fits() {
        let r = Case::Circles.reference(0.0).unwrap();
        assert!((r.end_effector.pos - Vector2::new(0.0, 1.0)).norm() < 1e-15);
        assert!((r.look_ahead.pos - Vector2::new(0.0, 1.4)).norm() < 1e-15);
        // the initial pose puts the end-effector on its nominal start (docs/model.md §3)
        let p = nhwmm_robot::Params::default();
        let ip = Case::Circles.initial_pose();
        let pa = Vector2::new(ip.x_c0 + p.l_a, ip.y_c0);
        let pe = pa
            + p.l_1 * Vector2::new(ip.theta_10.cos(), ip.theta_10.sin())
            + p.l_2 * Vector2::new(ip.theta_20.cos(), ip.theta_20.sin());
        assert!((pa - Vector2::new(0.0, 1.55)).norm() < 1e-12);
        assert!((pe - Vector2::new(0.0, 1.0)).norm() < 1e-5, "{pe}");
    }

    #[test]
    fn indices_round_trip() {
        for i in 0..4 {
            assert_eq!(Case::try_from(i).unwrap().index(), i);
        }
        assert!(Case::try_from(4).unwrap_err().contains("case = 4"));
        assert!(Case::try_from(-1).is_err());
    }
}
