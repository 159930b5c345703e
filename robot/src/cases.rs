//! The paper's case studies (docs/model.md §3, paper section VI), the one table of
//! them: desired trajectories, initial poses, the case-2 disturbance and the stop
//! times. The controller follows [`CaseStudy::reference`], the masters and the board
//! emulator start from [`CaseStudy::pose`]; the Python tests read the same table as
//! `tests/python/cases.json` (written from [`CASES`], checked current by
//! `robot/tests/cases_json.rs`).
//!
//! Everything is analytic (position, velocity, acceleration), so the feed-forward
//! terms of (20), (23) and the dynamic null-space law carry no differentiation noise.

use crate::{Coords, Speeds, State};
use nalgebra::Vector2;
use std::f64::consts::PI;

/// docs/model.md §2: the communication step of every case [s].
pub const STEP: f64 = 1e-3;

/// Desired motion of one point at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Desired {
    /// position `x^d` [m]
    pub pos: Vector2<f64>,
    /// velocity `dx^d/dt` [m/s], the feed-forward of paper (20), (23)
    pub vel: Vector2<f64>,
    /// acceleration `d²x^d/dt²` [m/s²], the feed-forward of paper (20), (23)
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
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Reference {
    /// primary task: end-effector `x = (x_e, y_e)` (paper (8), (20))
    pub end_effector: Desired,
    /// secondary task: look-ahead point `x_B = (x_a, y_a)` (paper (3), (23))
    pub look_ahead: Desired,
    /// desired end-effector force `F_E^d` of (20); the paper uses 0
    pub force: Vector2<f64>,
}

/// Initial configuration of a case (docs/model.md §3), all velocities zero; the
/// fields are named as the FMUs' start-value parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct InitialPose {
    /// chassis centre `x_c` [m]
    pub x_c0: f64,
    /// chassis centre `y_c` [m]
    pub y_c0: f64,
    /// heading `phi` [rad]
    pub phi0: f64,
    /// absolute angle of link 1 [rad]
    pub theta_10: f64,
    /// absolute angle of link 2 [rad]
    pub theta_20: f64,
}

impl InitialPose {
    /// The robot at rest in this pose, wheel angles zero.
    pub fn state(&self) -> State {
        State {
            q: Coords::from([
                self.x_c0,
                self.y_c0,
                self.phi0,
                0.0,
                0.0,
                self.theta_10,
                self.theta_20,
            ]),
            nu: Speeds::zeros(),
        }
    }
}

/// The disturbance pulse of docs/model.md §2 (`F_dist_x`, `F_dist_y` over
/// `[t_dist, t_dist + T_dist)`): case 2's, and the one NhwmmPlant, NhwmmContactPlant
/// and the board emulator apply (read once, at initialization); serialized under the
/// plant's parameter names.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Pulse {
    /// force on the end effector, `x` [N] (`F_dist_x`)
    #[cfg_attr(feature = "serde", serde(rename = "F_dist_x"))]
    pub f_x: f64,
    /// force on the end effector, `y` [N] (`F_dist_y`)
    #[cfg_attr(feature = "serde", serde(rename = "F_dist_y"))]
    pub f_y: f64,
    /// start time [s] (`t_dist`)
    #[cfg_attr(feature = "serde", serde(rename = "t_dist"))]
    pub t: f64,
    /// length [s] (`T_dist`)
    #[cfg_attr(feature = "serde", serde(rename = "T_dist"))]
    pub duration: f64,
}

impl Pulse {
    /// Whether every number is finite and the duration not negative (parameters, or
    /// a restored FMU state, can hold anything).
    pub fn check(&self) -> Result<(), String> {
        if [self.f_x, self.f_y, self.t, self.duration]
            .iter()
            .all(|x| x.is_finite())
            && self.duration >= 0.0
        {
            Ok(())
        } else {
            Err(format!(
                "the disturbance pulse {self:?} must be finite with a duration >= 0"
            ))
        }
    }

    /// Model Exchange (docs/model.md §2.1, Model Exchange): whether the pulse acts at time `t`,
    /// `t_dist <= t < t_dist + T_dist` in continuous time; decided at events only
    /// (its edges are time events: [`Self::next_edge_after`]).
    pub fn active_at(&self, t: f64) -> bool {
        self.duration > 0.0 && t >= self.t && t < self.t + self.duration
    }

    /// The first edge of the pulse after `t` (its start or end), `None` if it has
    /// none left or acts with no force.
    pub fn next_edge_after(&self, t: f64) -> Option<f64> {
        if self.duration <= 0.0 || (self.f_x == 0.0 && self.f_y == 0.0) {
            return None;
        }
        [self.t, self.t + self.duration]
            .into_iter()
            .find(|e| *e > t)
    }

    /// docs/model.md §2: the force over the step starting at `t_k` (length `h`):
    /// `(f_x, f_y)` if `t_dist <= t_k < t_dist + T_dist`, else zero, the edges
    /// compared with a tolerance of `1e-9 h` so that the rounding of `k h` moves no
    /// edge by a step. The plant and the board emulator both apply it.
    pub fn force_at(&self, t_k: f64, h: f64) -> Vector2<f64> {
        let eps = 1e-9 * h;
        if self.duration > 0.0 && t_k >= self.t - eps && t_k < self.t + self.duration - eps {
            Vector2::new(self.f_x, self.f_y)
        } else {
            Vector2::zeros()
        }
    }
}

/// A desired path of one point, analytic in `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Path {
    /// `start + vel t`, plus `(0, a sin(w t))` if `sine_y = Some((a, w))`
    Line {
        /// the point at `t = 0` [m]
        start: [f64; 2],
        /// constant velocity [m/s]
        vel: [f64; 2],
        /// amplitude [m] and angular frequency [rad/s] of a sine added to `y`
        sine_y: Option<(f64, f64)>,
    },
    /// `center + radius (sin(w t), cos(w t))`: starts at the top, turns clockwise
    ClockwiseCircle {
        /// centre [m]
        center: [f64; 2],
        /// radius [m]
        radius: f64,
        /// angular rate [rad/s]
        omega: f64,
    },
}

impl Path {
    /// The desired motion at `t`.
    pub fn at(&self, t: f64) -> Desired {
        match *self {
            Self::Line { start, vel, sine_y } => {
                let l = line(start.into(), vel.into(), t);
                match sine_y {
                    Some((a, w)) => add(l, sine(a, w, t)),
                    None => l,
                }
            }
            Self::ClockwiseCircle {
                center,
                radius,
                omega,
            } => clockwise_circle(center.into(), radius, omega, t),
        }
    }
}

/// One case study of docs/model.md §3.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct CaseStudy {
    /// the controller's `case` parameter
    pub index: i32,
    /// stop time [s]
    pub stop: f64,
    /// where the robot starts, at rest
    pub pose: InitialPose,
    /// the pulse on the plant (case 2 only)
    pub disturbance: Option<Pulse>,
    /// the primary task's path, of the end effector `(x_e, y_e)`
    pub end_effector: Path,
    /// the secondary task's path, of the look-ahead point `(x_a, y_a)`
    pub look_ahead: Path,
}

impl CaseStudy {
    /// The desired trajectories at time `t`.
    pub fn reference(&self, t: f64) -> Reference {
        Reference {
            end_effector: self.end_effector.at(t),
            look_ahead: self.look_ahead.at(t),
            force: Vector2::zeros(),
        }
    }
}

/// The case-1 (and case-2) start: also the FMUs' default initial pose.
const LINE_POSE: InitialPose = InitialPose {
    x_c0: -0.10,
    y_c0: -0.05,
    phi0: 0.0,
    theta_10: 60.0 * (PI / 180.0),
    theta_20: -30.0 * (PI / 180.0),
};

/// The end-effector's straight line of cases 1 and 2 (without case 2's sine).
const EE_START: [f64; 2] = [0.5, 0.3];
const SPEED: [f64; 2] = [0.1, 0.0];

/// Cases 1, 2 and 3, in order (`CASES[i - 1].index == i`).
pub const CASES: [CaseStudy; 3] = [
    CaseStudy {
        index: 1,
        stop: 20.0,
        pose: LINE_POSE,
        disturbance: None,
        // straight end-effector line, sinusoidal look-ahead
        end_effector: Path::Line {
            start: EE_START,
            vel: SPEED,
            sine_y: None,
        },
        look_ahead: Path::Line {
            start: [0.0, 0.0],
            vel: SPEED,
            sine_y: Some((0.125, 0.2 * PI)),
        },
    },
    CaseStudy {
        index: 2,
        stop: 20.0,
        pose: LINE_POSE,
        disturbance: Some(Pulse {
            f_x: -0.3,
            f_y: -0.2,
            t: 5.5,
            duration: 0.2,
        }),
        // sinusoidal end-effector, straight look-ahead
        end_effector: Path::Line {
            start: EE_START,
            vel: SPEED,
            sine_y: Some((0.25, 0.2 * PI)),
        },
        look_ahead: Path::Line {
            start: [0.0, 0.0],
            vel: SPEED,
            sine_y: None,
        },
    },
    CaseStudy {
        index: 3,
        stop: 40.0,
        pose: InitialPose {
            x_c0: -0.10,
            y_c0: 1.55,
            phi0: 0.0,
            theta_10: -50.4006 * (PI / 180.0),
            theta_20: -154.8314 * (PI / 180.0),
        },
        disturbance: None,
        // concentric circles, clockwise
        end_effector: Path::ClockwiseCircle {
            center: [0.0, 0.7],
            radius: 0.3,
            omega: 0.1 * PI,
        },
        look_ahead: Path::ClockwiseCircle {
            center: [0.0, 0.7],
            radius: 0.7,
            omega: 0.1 * PI,
        },
    },
];

/// Case `index` (1, 2 or 3).
pub fn case(index: i32) -> Option<&'static CaseStudy> {
    CASES.iter().find(|c| c.index == index)
}

fn line(start: Vector2<f64>, vel: Vector2<f64>, t: f64) -> Desired {
    Desired {
        pos: start + vel * t,
        vel,
        acc: Vector2::zeros(),
    }
}

/// `y = a sin(w t)`
fn sine(a: f64, w: f64, t: f64) -> Desired {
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

    #[test]
    fn pulse_edges_tolerate_rounding() {
        let p = Pulse {
            f_x: 1.0,
            f_y: 0.0,
            t: 5.5,
            duration: 0.2,
        };
        let h = 1e-3;
        let active: Vec<usize> = (0..10_000)
            .filter(|k| p.force_at(*k as f64 * h, h).x != 0.0)
            .collect();
        assert_eq!(active.first(), Some(&5500));
        assert_eq!(active.last(), Some(&5699));
        assert_eq!(active.len(), 200);
        // a time accumulated by summing h rounds differently but hits the same steps
        let mut t = 0.0;
        let mut n = 0;
        for _ in 0..10_000 {
            if p.force_at(t, h).x != 0.0 {
                n += 1;
            }
            t += h;
        }
        assert_eq!(n, 200);
    }

    #[test]
    fn indices_and_poses_match_the_spec_table() {
        for (c, i) in CASES.iter().zip(1..) {
            assert_eq!(c.index, i);
            assert_eq!(case(i), Some(c));
        }
        assert!(case(0).is_none() && case(4).is_none());
        // the degrees of docs/model.md §3, as `to_radians` gives them
        assert_eq!(LINE_POSE.theta_10, 60f64.to_radians());
        assert_eq!(LINE_POSE.theta_20, (-30f64).to_radians());
        assert_eq!(CASES[2].pose.theta_10, (-50.4006f64).to_radians());
        assert_eq!(CASES[2].pose.theta_20, (-154.8314f64).to_radians());
        let s = CASES[2].pose.state();
        assert_eq!(s.q[1], 1.55);
        assert_eq!(s.q[6], CASES[2].pose.theta_20);
        assert_eq!(s.nu, Speeds::zeros());
    }
}
