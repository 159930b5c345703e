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

use crate::dynamics::{accelerations_at, Torques};
use crate::kinematics::{Coords, Kinematics, Speeds};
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

/// The default internal step: four RK4 steps per 1 ms communication step.
pub const DEFAULT_MAX_SUBSTEP: f64 = 2.5e-4;

/// Fixed-step RK4 with a bounded internal step.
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

type Deriv = (Coords, Speeds);

/// `(q', nu')`, building the state's kinematics once for both.
fn derivative(p: &Params, s: &State, u: &Inputs) -> Result<Deriv, StepError> {
    let k = Kinematics::new(p, &s.q, &s.nu);
    let nu_dot =
        accelerations_at(p, &k, &s.nu, &u.tau, &u.force).ok_or(StepError::SingularInertia)?;
    Ok((k.base.coordinate_rates(p, &s.nu), nu_dot))
}

fn advance(s: &State, d: &Deriv, h: f64) -> State {
    State {
        q: s.q + h * d.0,
        nu: s.nu + h * d.1,
    }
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
        let mut x = *s;
        for _ in 0..n {
            let k1 = derivative(p, &x, u)?;
            let k2 = derivative(p, &advance(&x, &k1, dt / 2.0), u)?;
            let k3 = derivative(p, &advance(&x, &k2, dt / 2.0), u)?;
            let k4 = derivative(p, &advance(&x, &k3, dt), u)?;
            x.q += dt / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            x.nu += dt / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        }
        if x.q.iter().chain(x.nu.iter()).all(|v| v.is_finite()) {
            Ok(x)
        } else {
            Err(StepError::NonFinite)
        }
    }
}
