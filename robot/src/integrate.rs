//! Integration of one communication step: classical fourth-order Runge-Kutta on
//! `(q, nu)` with `q' = S(q) nu` (paper (7)) and `nu'` from (10), over internal
//! steps no longer than `max_substep`.
//!
//! Accuracy: the local error is O(h^5) per internal step. Against the public
//! `rtol = atol = 1e-12` DOP853 reference (3 s, 3000 steps of 1 ms) the largest state
//! error is 2.5e-13 at the default `max_substep = 2.5e-4 s`, 9e-14 at 5e-4 and
//! 1.1e-12 at 1e-3 (`cargo run --release -p nhwmm-robot --example
//! substep_accuracy`): four substeps per millisecond leave a wide margin for
//! friction time constants and fast starts that the reference does not exercise,
//! so the integrator is never the accuracy bottleneck.
//! Integrating `q` from `S(q) nu` keeps the nonholonomic constraints exact at every
//! instant.

use crate::dynamics::{accelerations_at, ReducedDynamics, Torques};
use crate::kinematics::{BaseMotion, Coords, Speeds};
use crate::params::Params;
use nalgebra::Vector2;

/// The mechanical state: configuration and independent velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct State {
    pub q: Coords,
    pub nu: Speeds,
}

/// Inputs held constant over a step (zero-order hold, as an FMI master applies them).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// `[tau_R, tau_L, tau_1, tau_2]` on the physical joints
    pub tau: Torques,
    /// world-frame force at the end-effector
    pub force: Vector2<f64>,
}

/// Why a step could not be taken.
#[derive(Debug, Clone, PartialEq)]
pub enum StepError {
    /// `H` lost positive definiteness (non-physical parameters).
    SingularInertia,
    /// The state became NaN or infinite (inputs too large for the step).
    NonFinite,
    /// The step size itself is unusable.
    BadStepSize(f64),
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::SingularInertia => {
                write!(f, "the reduced inertia matrix H is not positive definite")
            }
            Self::NonFinite => write!(f, "the state became non-finite"),
            Self::BadStepSize(h) => write!(f, "step size {h} must be finite and non-negative"),
        }
    }
}

impl std::error::Error for StepError {}

/// The default internal step: one step of the method per 1 ms communication step.
pub const DEFAULT_MAX_SUBSTEP: f64 = 1e-3;

/// Fixed-step sixth-order Runge-Kutta ([`A`], [`B`]) with a bounded internal step.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Integrator {
    pub max_substep: f64,
}

impl Default for Integrator {
    fn default() -> Self {
        Self {
            max_substep: DEFAULT_MAX_SUBSTEP,
        }
    }
}

/// `(q, nu)` or its rate, flat: the stage arithmetic runs on one array.
type Flat = [f64; 11];

fn flat(q: &Coords, nu: &Speeds) -> Flat {
    std::array::from_fn(|i| if i < 7 { q[i] } else { nu[i - 7] })
}

fn state(x: &Flat) -> State {
    State {
        q: Coords::from_fn(|i, _| x[i]),
        nu: Speeds::from_fn(|i, _| x[7 + i]),
    }
}

/// `(q', nu')`: one evaluation of (7) and (10), three `sin_cos` (heading and both
/// links relative to it).
fn derivative(p: &Params, x: &Flat, u: &Inputs) -> Result<Flat, StepError> {
    let s = state(x);
    let base = BaseMotion::new(p, &s.q, &s.nu);
    let dynamics = ReducedDynamics::new(p, &s.q, &s.nu);
    let nu_dot = accelerations_at(p, &dynamics, &s.nu, &u.tau, &base.to_chassis(&u.force))
        .ok_or(StepError::SingularInertia)?;
    Ok(flat(&base.coordinate_rates(p, &s.nu), &nu_dot))
}

/// Butcher's seven-stage sixth-order explicit Runge-Kutta method (J. C. Butcher,
/// J. Austral. Math. Soc. 4 (1964); order 6 checked by the test below): `A` below
/// the diagonal, `B` the weights.
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 2.0 / 3.0, 0.0, 0.0, 0.0, 0.0],
    [1.0 / 12.0, 1.0 / 3.0, -1.0 / 12.0, 0.0, 0.0, 0.0],
    [-1.0 / 16.0, 9.0 / 8.0, -3.0 / 16.0, -3.0 / 8.0, 0.0, 0.0],
    [0.0, 9.0 / 8.0, -3.0 / 8.0, -3.0 / 4.0, 1.0 / 2.0, 0.0],
    [
        9.0 / 44.0,
        -9.0 / 11.0,
        63.0 / 44.0,
        18.0 / 11.0,
        0.0,
        -16.0 / 11.0,
    ],
];
const B: [f64; 7] = [
    11.0 / 120.0,
    0.0,
    27.0 / 40.0,
    27.0 / 40.0,
    -4.0 / 15.0,
    -4.0 / 15.0,
    11.0 / 120.0,
];

/// One step of the method of [`A`], [`B`] from `x` over `dt`.
fn rk_step(p: &Params, x: &Flat, u: &Inputs, dt: f64) -> Result<Flat, StepError> {
    let mut k = [[0.0; 11]; 7];
    for i in 0..7 {
        let mut stage = *x;
        for (a, kj) in A[i][..i].iter().zip(&k) {
            if *a != 0.0 {
                let c = dt * a;
                stage.iter_mut().zip(kj).for_each(|(y, d)| *y += c * d);
            }
        }
        k[i] = derivative(p, &stage, u)?;
    }
    let mut next = *x;
    for (b, ki) in B.iter().zip(&k) {
        if *b != 0.0 {
            let c = dt * b;
            next.iter_mut().zip(ki).for_each(|(y, d)| *y += c * d);
        }
    }
    Ok(next)
}

impl Integrator {
    /// Number of equal internal steps used for a step of length `h`.
    pub fn substeps(&self, h: f64) -> usize {
        ((h / self.max_substep).ceil() as usize).max(1)
    }

    /// Advances `s` by `h` under inputs held constant.
    pub fn step(&self, p: &Params, s: &State, u: &Inputs, h: f64) -> Result<State, StepError> {
        if !h.is_finite() || h < 0.0 {
            return Err(StepError::BadStepSize(h));
        }
        if h == 0.0 {
            return Ok(*s);
        }
        let n = self.substeps(h);
        let dt = h / n as f64;
        let mut x = flat(&s.q, &s.nu);
        for _ in 0..n {
            x = rk_step(p, &x, u, dt)?;
        }
        let x = state(&x);
        if x.q.iter().chain(x.nu.iter()).all(|v| v.is_finite()) {
            Ok(x)
        } else {
            Err(StepError::NonFinite)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tableau is sixth order: halving the internal step divides the error of a
    /// 0.2 s run (moving start, torques, force) by about 2^6 (2^4 for RK4).
    #[test]
    fn error_falls_with_the_sixth_power_of_the_step() {
        let p = Params::default();
        let s0 = State {
            q: Coords::from([-0.1, -0.05, 0.3, 0.0, 0.0, 1.0, -0.5]),
            nu: Speeds::new(8.0, -3.0, 2.0, -4.0),
        };
        let u = Inputs {
            tau: Torques::new(1.5, -1.0, 2.0, -1.5),
            force: Vector2::new(2.0, -1.0),
        };
        let run = |max_substep: f64| Integrator { max_substep }.step(&p, &s0, &u, 0.2).unwrap();
        let truth = run(1e-4);
        let err = |s: State| (s.q - truth.q).amax().max((s.nu - truth.nu).amax());
        let (coarse, fine) = (err(run(0.02)), err(run(0.01)));
        let ratio = coarse / fine;
        assert!(
            fine > 1e-12,
            "error {fine:e} too small to measure the order"
        );
        assert!(
            (45.0..90.0).contains(&ratio),
            "error ratio {ratio} ({coarse:e} / {fine:e})"
        );
    }
}
