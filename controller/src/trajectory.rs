//! Desired trajectories of the case studies (SPEC section 3, paper section VI).
//!
//! Everything is analytic (position, velocity, acceleration), so the feed-forward
//! terms of (20), (23) and the dynamic null-space law carry no differentiation noise.
//! Case 0 takes the same [`Reference`] value from the FMU's inputs instead.

use nalgebra::Vector2;
use std::f64::consts::PI;

/// Desired motion of one point at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Desired {
    /// position
    pub pos: Vector2<f64>,
    /// velocity
    pub vel: Vector2<f64>,
    /// acceleration
    pub acc: Vector2<f64>,
}

impl Desired {
    /// A point held still at `pos`.
    pub fn at_rest(pos: Vector2<f64>) -> Self {
        Self {
            pos,
            ..Default::default()
        }
    }
}

/// Everything the controller is asked to follow at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Reference {
    /// primary task: end-effector `x = (x_e, y_e)` (paper (8), (20))
    pub end_effector: Desired,
    /// secondary task: look-ahead point `x_B = (x_a, y_a)` (paper (3), (23))
    pub look_ahead: Desired,
    /// desired end-effector force `F_E^d` of (20); the paper uses 0
    pub force: Vector2<f64>,
}

/// Which desired trajectories drive the controller (the `case` parameter).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Case {
    /// 0: trajectories come from the FMU's inputs
    FromInputs,
    /// 1: straight end-effector line, sinusoidal look-ahead
    Line,
    /// 2: sinusoidal end-effector, straight look-ahead (with the disturbance on the plant)
    Sinusoid,
    /// 3: concentric circles, clockwise
    Circles,
}

impl Case {
    /// The case of parameter `case`: 0 to 3.
    pub fn from_index(i: i32) -> Option<Self> {
        match i {
            0 => Some(Self::FromInputs),
            1 => Some(Self::Line),
            2 => Some(Self::Sinusoid),
            3 => Some(Self::Circles),
            _ => None,
        }
    }

    /// The value of parameter `case` for this case.
    pub fn index(self) -> i32 {
        match self {
            Self::FromInputs => 0,
            Self::Line => 1,
            Self::Sinusoid => 2,
            Self::Circles => 3,
        }
    }

    /// The stop time of SPEC section 3 (`None` for case 0).
    pub fn stop_time(self) -> Option<f64> {
        match self {
            Self::FromInputs => None,
            Self::Line | Self::Sinusoid => Some(20.0),
            Self::Circles => Some(40.0),
        }
    }

    /// The desired trajectories at time `t` (`None` for case 0).
    pub fn reference(self, t: f64) -> Option<Reference> {
        let (end_effector, look_ahead) = match self {
            Self::FromInputs => return None,
            Self::Line => (
                line(Vector2::new(0.5, 0.3), Vector2::new(0.1, 0.0), t),
                add(
                    line(Vector2::zeros(), Vector2::new(0.1, 0.0), t),
                    sine_y(0.125, 0.2 * PI, t),
                ),
            ),
            Self::Sinusoid => (
                add(
                    line(Vector2::new(0.5, 0.3), Vector2::new(0.1, 0.0), t),
                    sine_y(0.25, 0.2 * PI, t),
                ),
                line(Vector2::zeros(), Vector2::new(0.1, 0.0), t),
            ),
            Self::Circles => (
                clockwise_circle(Vector2::new(0.0, 0.7), 0.3, 0.1 * PI, t),
                clockwise_circle(Vector2::new(0.0, 0.7), 0.7, 0.1 * PI, t),
            ),
        };
        Some(Reference {
            end_effector,
            look_ahead,
            force: Vector2::zeros(),
        })
    }
}

/// Initial configuration of a case (SPEC section 3), all velocities zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialPose {
    /// base CM x
    pub x_c0: f64,
    /// base CM y
    pub y_c0: f64,
    /// base heading
    pub phi0: f64,
    /// absolute link angles (rad)
    pub theta_10: f64,
    /// link 2 absolute angle (rad)
    pub theta_20: f64,
}

impl InitialPose {
    /// Cases 0, 1, 2 share the default (case-1) configuration.
    pub fn of(case: Case) -> Self {
        match case {
            Case::Circles => Self {
                x_c0: -0.10,
                y_c0: 1.55,
                phi0: 0.0,
                theta_10: (-50.4006f64).to_radians(),
                theta_20: (-154.8314f64).to_radians(),
            },
            _ => Self {
                x_c0: -0.10,
                y_c0: -0.05,
                phi0: 0.0,
                theta_10: 60f64.to_radians(),
                theta_20: (-30f64).to_radians(),
            },
        }
    }
}

fn line(start: Vector2<f64>, vel: Vector2<f64>, t: f64) -> Desired {
    Desired {
        pos: start + vel * t,
        vel,
        acc: Vector2::zeros(),
    }
}

/// `y = a sin(w t)`
fn sine_y(a: f64, w: f64, t: f64) -> Desired {
    let (s, c) = (w * t).sin_cos();
    Desired {
        pos: Vector2::new(0.0, a * s),
        vel: Vector2::new(0.0, a * w * c),
        acc: Vector2::new(0.0, -a * w * w * s),
    }
}

/// `center + R (sin(w t), cos(w t))`: starts at the top, turns clockwise.
fn clockwise_circle(center: Vector2<f64>, radius: f64, w: f64, t: f64) -> Desired {
    let (s, c) = (w * t).sin_cos();
    Desired {
        pos: center + radius * Vector2::new(s, c),
        vel: radius * w * Vector2::new(c, -s),
        acc: -radius * w * w * Vector2::new(s, c),
    }
}

fn add(a: Desired, b: Desired) -> Desired {
    Desired {
        pos: a.pos + b.pos,
        vel: a.vel + b.vel,
        acc: a.acc + b.acc,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        // the initial pose puts the end-effector on its nominal start (SPEC section 3)
        let p = nhwmm_robot::Params::default();
        let ip = InitialPose::of(Case::Circles);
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
            assert_eq!(Case::from_index(i).unwrap().index(), i);
        }
        assert!(Case::from_index(4).is_none() && Case::from_index(-1).is_none());
    }
}
