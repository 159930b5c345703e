//! NhwmmPlant as a co-simulation model: reads parameters, inputs and the initial
//! state from the FMU's values, integrates the robot (crate `nhwmm-robot`) over each
//! communication step, writes the outputs. As a Model Exchange model (docs/model.md §2.1,
//! Model Exchange) it gives the importer's solver the same right-hand side
//! ([`nhwmm_robot::integrate::rates`]) on its 11 continuous states `(q, nu)`.

use crate::variables::{check_substeps, Outputs, MIN_SUBSTEP, VAR};
use fmi_layer::{Logger, Model, ModelError, Values};
use model_description::ModelInfo;
use nalgebra::Vector2;
use nhwmm_robot::cases::Pulse;
use nhwmm_robot::dynamics::kinetic_energy_at;
use nhwmm_robot::integrate::{angles_at, rates, Angles};
use nhwmm_robot::kinematics::{q, relative_joint_angles, relative_joint_rates, Kinematics};
use nhwmm_robot::{
    accelerations, kinetic_energy, Coords, Inputs, Integrator, Params, ReducedDynamics, State,
};
use serde::{Deserialize, Serialize};

/// The NhwmmPlant model: the robot's parameters, integrator and state between steps.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Plant {
    params: Params,
    integrator: Integrator,
    pulse: Pulse,
    /// Model Exchange: whether the pulse acts, decided at events (its edges are
    /// time events), so a solver's evaluation at an edge sees the side before it
    pulse_on: bool,
    state: State,
    /// the integrator's [`Angles`] at `state`, from the outputs of the last step
    /// (not part of an FMU state: recomputed after a restore)
    #[serde(skip)]
    angles: Option<AnglesAt>,
}

/// [`angles_at`] of the configuration whose `phi`, `theta_1`, `theta_2` are `at`.
#[derive(Debug, Clone, Copy)]
struct AnglesAt {
    at: [f64; 3],
    trig: Angles,
}

impl AnglesAt {
    fn of(q_: &Coords) -> Self {
        Self {
            at: [q_[q::PHI], q_[q::THETA_1], q_[q::THETA_2]],
            trig: angles_at(q_),
        }
    }

    /// Whether these are the angles at `q_` (bit for bit: `-0.0` is not `0.0` to
    /// `sin`).
    fn fits(&self, q_: &Coords) -> bool {
        let now = [q_[q::PHI], q_[q::THETA_1], q_[q::THETA_2]];
        self.at
            .iter()
            .zip(&now)
            .all(|(a, b)| a.to_bits() == b.to_bits())
    }
}

/// The name of state component `i` (`q`, then `nu`): the first 11 outputs.
fn state_name(i: usize) -> &'static str {
    fmi_layer::declare::declarations::<Outputs>()
        .get(i)
        .map_or("?", |d| d.name)
}
/// A state component this large has overflowed in all but name: the dynamics
/// square the rates, and the squares of 1e154 and more are infinite.
const OVERFLOWING: f64 = 1e100;

/// Refuses parameters and an initial state whose derived quantities are not finite
/// (huge rates or lengths overflow the inertia matrix, the Coriolis terms or the
/// kinetic energy long before any parameter is itself infinite).
fn check_derived(p: &Params, s: &State) -> Result<(), String> {
    let rd = ReducedDynamics::new(p, &s.q, &s.nu);
    if let Some(x) = rd.h.iter().find(|x| !x.is_finite()) {
        return Err(format!(
            "the reduced inertia matrix H has a non-finite entry ({x}): a length or mass is too large"
        ));
    }
    if let Some(x) = rd.c.iter().find(|x| !x.is_finite()) {
        return Err(format!(
            "the velocity terms c of the dynamics are not finite ({x}): the initial rates are too large"
        ));
    }
    let ke = kinetic_energy(p, &s.q, &s.nu);
    if !ke.is_finite() {
        return Err(format!(
            "the initial kinetic energy is {ke}: the initial rates are too large"
        ));
    }
    Ok(())
}

impl Plant {
    /// Why a step failed, in terms a user can act on: replays it one internal step
    /// at a time (on the failure path only) and names the state component that ran
    /// away, rather than the symptom the integrator saw (a non-finite state or an
    /// inertia matrix that is no longer positive definite, both from overflow).
    fn explain_failure(&self, inputs: &Inputs, h: f64, cause: &str) -> String {
        let n = self.integrator.substeps(h);
        let dt = h / n as f64;
        let one = Integrator { max_substep: dt };
        let mut s = self.state;
        let mut failed_at = n;
        for k in 0..n {
            match one.step(&self.params, &s, inputs, dt) {
                Ok(next) => s = next,
                Err(_) => {
                    failed_at = k;
                    break;
                }
            }
        }
        // H depends on the configuration only: if it is fine where the failing
        // internal step starts, the step failed because the state ran away in it
        let Some(acc) = accelerations(&self.params, &s.q, &s.nu, &inputs.tau, &inputs.force) else {
            return cause.to_owned();
        };
        let (i, x) =
            s.q.iter()
                .chain(s.nu.iter())
                .copied()
                .enumerate()
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                .unwrap_or((0, 0.0));
        let what = if x.abs() >= OVERFLOWING {
            format!("{} reached {x:e}", state_name(i))
        } else {
            let (j, dv) = acc
                .iter()
                .map(|a| a * dt)
                .enumerate()
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                .unwrap_or((0, 0.0));
            format!(
                "{} would change by {dv:e} rad/s within one internal step of {dt:e} s",
                state_name(7 + j)
            )
        };
        format!(
            "the state overflowed in internal step {} of {n}: {what}; the torques, forces or friction are too large for max_substep = {} s",
            failed_at + 1,
            self.integrator.max_substep
        )
    }

    /// The outputs at the state; keeps its [`Angles`] for the next step, which
    /// starts there (three `sin_cos` per step fewer, the same numbers).
    fn write_outputs(&mut self, v: &mut Values) {
        let angles = AnglesAt::of(&self.state.q);
        self.angles = Some(angles);
        let [_, link1, link2] = angles.trig;
        let (p, s) = (&self.params, &self.state);
        let k = Kinematics::with_relative_angles(p, &s.q, &s.nu, &angles.trig);
        let (q_1, q_2) = relative_joint_angles(&s.q);
        let (dq_1, dq_2) = relative_joint_rates(p, &s.nu);
        let (q, nu) = (&s.q, &s.nu);
        VAR.outputs.write(
            v,
            &Outputs {
                x_c: q[0],
                y_c: q[1],
                phi: q[2],
                theta_R: q[3],
                theta_L: q[4],
                theta_1: q[5],
                theta_2: q[6],
                dtheta_R: nu[0],
                dtheta_L: nu[1],
                dtheta_1: nu[2],
                dtheta_2: nu[3],
                q_1,
                q_2,
                x_e: k.end_effector.pos.x,
                y_e: k.end_effector.pos.y,
                x_a: k.look_ahead.pos.x,
                y_a: k.look_ahead.pos.y,
                dq_1,
                dq_2,
                kinetic_energy: kinetic_energy_at(p, &s.nu, link1, link2),
            },
        );
    }
}

impl Model for Plant {
    fn model_info() -> ModelInfo {
        crate::variables::model_info()
    }

    fn configure(values: &mut Values, start_time: f64, _log: &Logger) -> Result<Self, ModelError> {
        let params = VAR.robot.read(values)?;
        params.validate()?;
        let state = VAR.initial.read(values)?.state();
        check_derived(&params, &state)?;
        if accelerations(
            &params,
            &state.q,
            &state.nu,
            &Default::default(),
            &Vector2::zeros(),
        )
        .is_none()
        {
            return Err("the reduced inertia matrix H is singular for these parameters (a body with neither mass nor inertia?)".into());
        }
        let pulse: Pulse = VAR.disturbance.read(values)?.into();
        let mut plant = Self {
            params,
            integrator: Integrator {
                max_substep: values.real(VAR.max_substep),
            },
            pulse,
            pulse_on: pulse.active_at(start_time),
            state,
            angles: None,
        };
        plant.write_outputs(values);
        Ok(plant)
    }

    /// Bounded work per call: a step needing more than
    /// [`crate::variables::MAX_SUBSTEPS_PER_CALL`]
    /// internal steps is refused before anything runs.
    #[inline]
    fn check_step(&self, h: f64) -> Result<(), ModelError> {
        let m = self.integrator.max_substep;
        Ok(check_substeps(h, (h / m).ceil(), m, "internal")?)
    }

    fn check_restored(&self, _values: &Values) -> Result<(), ModelError> {
        self.params.validate()?;
        let m = self.integrator.max_substep;
        if !(m.is_finite() && m >= MIN_SUBSTEP) {
            return Err(format!("max_substep = {m} s: it must be at least {MIN_SUBSTEP} s").into());
        }
        self.pulse.check()?;
        if let Some(x) = self
            .state
            .q
            .iter()
            .chain(self.state.nu.iter())
            .find(|x| !x.is_finite())
        {
            return Err(format!("the robot's state holds a non-finite value ({x})").into());
        }
        Ok(check_derived(&self.params, &self.state)?)
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        t: f64,
        h: f64,
        _log: &Logger,
    ) -> Result<(), ModelError> {
        let u = VAR.inputs.read(values)?;
        let inputs = Inputs {
            tau: [u.tau_R, u.tau_L, u.tau_1, u.tau_2].into(),
            force: Vector2::new(u.F_x, u.F_y) + self.pulse.force_at(t, h),
        };
        let trig = match self.angles {
            Some(a) if a.fits(&self.state.q) => a.trig,
            _ => angles_at(&self.state.q),
        };
        self.state = self
            .integrator
            .step_from(&self.params, &self.state, trig, &inputs, h)
            .map_err(|e| self.explain_failure(&inputs, h, &e.to_string()))?;
        self.write_outputs(values);
        Ok(())
    }

    fn continuous_states(&self, x: &mut [f64]) {
        let all = self.state.q.iter().chain(self.state.nu.iter());
        x.iter_mut().zip(all).for_each(|(x, s)| *x = *s);
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        let (q_, nu) = x.split_at(self.state.q.len().min(x.len()));
        self.state.q.iter_mut().zip(q_).for_each(|(s, x)| *s = *x);
        self.state.nu.iter_mut().zip(nu).for_each(|(s, x)| *s = *x);
    }

    /// `(q', nu')`: the right-hand side of the Co-Simulation step's stages, with the
    /// inputs held as set and the pulse as decided at the last event.
    fn derivatives(&self, values: &Values, _t: f64, dx: &mut [f64]) -> Result<(), ModelError> {
        let pulse = if self.pulse_on {
            Vector2::new(self.pulse.f_x, self.pulse.f_y)
        } else {
            Vector2::zeros()
        };
        let u = VAR.inputs.read(values)?;
        let inputs = Inputs {
            tau: [u.tau_R, u.tau_L, u.tau_1, u.tau_2].into(),
            force: Vector2::new(u.F_x, u.F_y) + pulse,
        };
        let d = rates(&self.params, &self.state, &inputs).map_err(|e| e.to_string())?;
        let all = d.q.iter().chain(d.nu.iter());
        dx.iter_mut().zip(all).for_each(|(x, s)| *x = *s);
        Ok(())
    }

    fn update_outputs(&mut self, values: &mut Values, _t: f64) -> Result<(), ModelError> {
        self.write_outputs(values);
        Ok(())
    }

    /// The pulse switches at its edges only (docs/model.md §2.1, Model Exchange).
    fn update_discrete_states(&mut self, t: f64) -> Option<f64> {
        self.pulse_on = self.pulse.active_at(t);
        self.pulse.next_edge_after(t)
    }
}
