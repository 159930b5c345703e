//! Integration of one communication step: Butcher's seven-stage sixth-order
//! Runge-Kutta method ([`A`], [`B`]) on `(q, nu)` with `q' = S(q) nu` (paper (7))
//! and `nu'` from (10), over equal internal steps no longer than `max_substep`.
//!
//! Accuracy: the local error is O(h^7) per internal step. At the default
//! `max_substep = 1e-3 s`, one step of 7 evaluations per 1 ms communication step,
//! the state error against the public DOP853 reference and on a fast, frictional
//! stress case stays at the rounding level of the references (numbers and commands
//! in docs/conventions.md, section 3): the integrator is never the accuracy
//! bottleneck. Integrating `q` from `S(q) nu` keeps the nonholonomic constraints
//! exact at every instant.

use crate::dynamics::{accelerations_at, ReducedDynamics, Torques};
use crate::kinematics::{angle_sum, q, BaseMotion, Coords, Speeds};
use crate::params::Params;
use nalgebra::Vector2;

/// The mechanical state: configuration and independent velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct State {
    /// the configuration `q` (docs/model.md §1)
    pub q: Coords,
    /// the independent speeds `nu`, the unknowns of (10)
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
    /// the longest internal step [s]; a communication step is split into equal
    /// substeps no longer than this
    pub max_substep: f64,
}

impl Default for Integrator {
    fn default() -> Self {
        Self {
            max_substep: DEFAULT_MAX_SUBSTEP,
        }
    }
}

/// `(q, nu)` or its rate, flat: the stage arithmetic runs on one array. The
/// derivative reads only the angles `phi`, `theta_1`, `theta_2` and `nu`, so they
/// come first ([`DYNAMIC`]) and the stages compute only them; `x_c`, `y_c`,
/// `theta_R`, `theta_L` enter the step's final sum only.
type Flat = [f64; 11];

/// The leading components of a [`Flat`] that the derivative reads.
const DYNAMIC: usize = 7;

/// Where `q[i]` sits in a [`Flat`] (`nu[i]` sits at `3 + i`).
const Q_AT: [usize; 7] = {
    let mut at = [0; 7];
    at[q::PHI] = 0;
    at[q::THETA_1] = 1;
    at[q::THETA_2] = 2;
    at[q::X_C] = 7;
    at[q::Y_C] = 8;
    at[q::THETA_R] = 9;
    at[q::THETA_L] = 10;
    at
};
const NU_AT: usize = 3;

fn flat(q: &Coords, nu: &Speeds) -> Flat {
    let mut x = [0.0; 11];
    Q_AT.iter().zip(q.iter()).for_each(|(&i, v)| x[i] = *v);
    x[NU_AT..NU_AT + 4].copy_from_slice(nu.as_slice());
    x
}

fn state(x: &Flat) -> State {
    State {
        q: Coords::from_fn(|i, _| x[Q_AT[i]]),
        nu: Speeds::from_fn(|i, _| x[NU_AT + i]),
    }
}

pub use crate::kinematics::Angles;

fn angles(x: &Flat) -> [f64; 3] {
    let phi = x[Q_AT[q::PHI]];
    [phi, x[Q_AT[q::THETA_1]] - phi, x[Q_AT[q::THETA_2]] - phi]
}

/// The [`Angles`] at configuration `q`: the three `sin_cos` a step starts with.
/// A model that needs them for its outputs at the end of a step passes them to
/// the next one ([`Integrator::step_from`]) instead of computing them twice.
#[inline]
pub fn angles_at(q_: &Coords) -> Angles {
    let phi = q_[q::PHI];
    [phi, q_[q::THETA_1] - phi, q_[q::THETA_2] - phi].map(f64::sin_cos)
}

// Taylor coefficients of sin (to delta^9) and cos (to delta^8), for Horner in
// `delta^2` with multiplications only: a division by a constant is not rewritten
// as a multiplication, and divisions are the slow operation of a stage.
const S3: f64 = -1.0 / 6.0;
const S5: f64 = 1.0 / 120.0;
const S7: f64 = -1.0 / 5040.0;
const S9: f64 = 1.0 / 362_880.0;
const C2: f64 = -0.5;
const C4: f64 = 1.0 / 24.0;
const C6: f64 = -1.0 / 720.0;
const C8: f64 = 1.0 / 40_320.0;

/// `(sin, cos)` of `a + delta` from those of `a`: by the angle-addition formulas
/// with Taylor polynomials of `delta`, else directly from `a_delta = a + delta`.
/// For `|delta| <= 1/16` (a stage's increment is far smaller) the truncation is
/// below `|delta|^10 / 10! < 3e-19`, under 1/400 of the rounding unit of `cos`.
#[inline(always)]
fn shifted((s, c): (f64, f64), delta: f64, a_delta: f64) -> (f64, f64) {
    if delta.abs() > 0.0625 {
        return a_delta.sin_cos();
    }
    let d2 = delta * delta;
    let sd = delta * (1.0 + d2 * (S3 + d2 * (S5 + d2 * (S7 + d2 * S9))));
    let cd = 1.0 + d2 * (C2 + d2 * (C4 + d2 * (C6 + d2 * C8)));
    angle_sum((s, c), (sd, cd))
}

/// `(q', nu')`: one evaluation of (7) and (10) at `x` with its [`Angles`].
#[inline(always)]
fn derivative(p: &Params, x: &Flat, trig: &Angles, u: &Inputs) -> Result<Flat, StepError> {
    let s = state(x);
    let base = BaseMotion::with_heading(p, &s.q, &s.nu, trig[0]);
    let dynamics = ReducedDynamics::at_link_angles(p, &s.nu, trig[1], trig[2]);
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

/// One step of the method of [`A`], [`B`] from `x` over `dt`, given the
/// [`Angles`] `trig_x` at `x`: the stages' angles by [`shifted`].
fn rk_step(p: &Params, x: &Flat, trig_x: Angles, u: &Inputs, dt: f64) -> Result<Flat, StepError> {
    let at = (x, angles(x), trig_x);
    let mut k = [[0.0; 11]; 7];
    k[0] = derivative(p, x, &trig_x, u)?;
    stage::<1>(p, at, u, dt, &mut k)?;
    stage::<2>(p, at, u, dt, &mut k)?;
    stage::<3>(p, at, u, dt, &mut k)?;
    stage::<4>(p, at, u, dt, &mut k)?;
    stage::<5>(p, at, u, dt, &mut k)?;
    stage::<6>(p, at, u, dt, &mut k)?;
    let mut next = *x;
    for (b, ki) in B.iter().zip(&k) {
        if *b != 0.0 {
            let c = dt * b;
            next.iter_mut().zip(ki).for_each(|(y, d)| *y += c * d);
        }
    }
    Ok(next)
}

/// Stage `I >= 1` of [`rk_step`]: `k[I]` at `x + dt sum_j A[I][j] k[j]`, given `x`,
/// its angles and their [`Angles`]. Generic in `I` so that each stage is compiled
/// with its row of [`A`] as constants: its zeros and the loop over it vanish.
#[inline(always)]
fn stage<const I: usize>(
    p: &Params,
    (x, at_x, trig_x): (&Flat, [f64; 3], Angles),
    u: &Inputs,
    dt: f64,
    k: &mut [Flat; 7],
) -> Result<(), StepError> {
    let mut stage = *x;
    for (a, kj) in A[I][..I].iter().zip(k.iter()) {
        if *a != 0.0 {
            let c = dt * a;
            stage[..DYNAMIC]
                .iter_mut()
                .zip(kj)
                .for_each(|(y, d)| *y += c * d);
        }
    }
    let at_stage = angles(&stage);
    let shift = |n: usize| shifted(trig_x[n], at_stage[n] - at_x[n], at_stage[n]);
    k[I] = derivative(p, &stage, &[shift(0), shift(1), shift(2)], u)?;
    Ok(())
}

/// `(q', nu')` at `s` under the inputs `u`: paper (7) and (10), the right-hand side
/// each stage of [`Integrator::step`] evaluates, as one [`State`] of rates. The
/// reduced ODE of an importer's own solver (Model Exchange, docs/model.md §2.1, Model Exchange).
pub fn rates(p: &Params, s: &State, u: &Inputs) -> Result<State, StepError> {
    derivative(p, &flat(&s.q, &s.nu), &angles_at(&s.q), u).map(|x| state(&x))
}

impl Integrator {
    /// Number of equal internal steps used for a step of length `h`.
    pub fn substeps(&self, h: f64) -> usize {
        ((h / self.max_substep).ceil() as usize).max(1)
    }

    /// Advances `s` by `h` under inputs held constant.
    pub fn step(&self, p: &Params, s: &State, u: &Inputs, h: f64) -> Result<State, StepError> {
        self.step_from(p, s, angles_at(&s.q), u, h)
    }

    /// [`Self::step`], given `trig = angles_at(&s.q)` (the same numbers, so the same
    /// result to the last bit).
    pub fn step_from(
        &self,
        p: &Params,
        s: &State,
        trig: Angles,
        u: &Inputs,
        h: f64,
    ) -> Result<State, StepError> {
        if !h.is_finite() || h < 0.0 {
            return Err(StepError::BadStepSize(h));
        }
        if h == 0.0 {
            return Ok(*s);
        }
        let n = self.substeps(h);
        let dt = h / n as f64;
        let mut x = flat(&s.q, &s.nu);
        x = rk_step(p, &x, trig, u, dt)?;
        for _ in 1..n {
            let at_x = angles(&x).map(f64::sin_cos);
            x = rk_step(p, &x, at_x, u, dt)?;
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

    #[test]
    fn shifted_angles_match_sin_cos_to_rounding() {
        let mut worst = 0.0f64;
        for i in 0..200 {
            let a = -7.0 + 0.07 * i as f64;
            for delta in [0.0, 1e-12, -3e-7, 2e-4, -0.01, 0.0625, -0.0625, 0.07, 1.5] {
                let (s, c) = shifted(a.sin_cos(), delta, a + delta);
                let (s0, c0) = (a + delta).sin_cos();
                worst = worst.max((s - s0).abs()).max((c - c0).abs());
            }
        }
        assert!(worst < 1e-15, "{worst:e}");
    }

    /// Given the angles a step starts with, the step is the same to the last bit,
    /// with one internal step and with several.
    #[test]
    fn a_step_from_given_angles_is_the_same_step() {
        let p = Params::default();
        let s0 = State {
            q: Coords::from([-0.1, -0.05, 0.3, 0.2, -0.1, 1.0, -0.5]),
            nu: Speeds::new(8.0, -3.0, 2.0, -4.0),
        };
        let u = Inputs {
            tau: Torques::new(1.5, -1.0, 2.0, -1.5),
            force: Vector2::new(2.0, -1.0),
        };
        for max_substep in [1e-3, 3e-4] {
            let i = Integrator { max_substep };
            let a = i.step(&p, &s0, &u, 1e-3).unwrap();
            let b = i.step_from(&p, &s0, angles_at(&s0.q), &u, 1e-3).unwrap();
            assert!(a
                .q
                .iter()
                .chain(a.nu.iter())
                .zip(b.q.iter().chain(b.nu.iter()))
                .all(|(x, y)| x.to_bits() == y.to_bits()));
            // and the angles matter: others give another step
            let off = i
                .step_from(&p, &s0, angles_at(&Coords::zeros()), &u, 1e-3)
                .unwrap();
            assert_ne!(a, off);
        }
    }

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
