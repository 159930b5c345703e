//! NhwmmContactPlant as a co-simulation model: the parameters and initial state of
//! NhwmmPlant's interface plus the contact parameters build the MuJoCo model at
//! `fmi2ExitInitializationMode` ([`Model::configure`]: the parameters are start
//! values, so the model is compiled from the values of that moment), each
//! communication step is split into equal MuJoCo steps no longer than
//! `max_substep`, and the outputs are NhwmmPlant's plus the contacts'.

use crate::engine::{Contacts, Drive, Sim};
use crate::mjcf::Contact;
use crate::variables::{ContactVar, Var, FIRST_PARAMETER};
use fmi_layer::{Logger, Model, Values};
use model_description::ModelInfo;
use nhwmm_plant::variables::{INITIAL_COORDS, INITIAL_SPEEDS, MAX_SUBSTEPS_PER_CALL};
use nhwmm_plant::Pulse;
use nhwmm_robot::Params;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// The NhwmmContactPlant model.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(into = "Saved", try_from = "Saved")]
pub struct ContactPlant {
    params: Params,
    contact: Contact,
    pulse: Pulse,
    /// the heading at the last communication point, unwrapped (MuJoCo's quaternion
    /// knows it only modulo 2 pi)
    phi: f64,
    sim: Sim,
}

/// What an FMU state holds of the model: what built it, and MuJoCo's state vector.
#[derive(Serialize, Deserialize)]
struct Saved {
    params: Params,
    contact: Contact,
    pulse: Pulse,
    phi: f64,
    mujoco: Vec<f64>,
}

impl From<ContactPlant> for Saved {
    fn from(m: ContactPlant) -> Self {
        Self {
            mujoco: m.sim.state(),
            params: m.params,
            contact: m.contact,
            pulse: m.pulse,
            phi: m.phi,
        }
    }
}

impl TryFrom<Saved> for ContactPlant {
    type Error = String;

    /// Rebuilds the MuJoCo model from the saved parameters and restores its state.
    fn try_from(s: Saved) -> Result<Self, String> {
        let mut sim = Sim::new(&s.params, &s.contact)?;
        sim.set_state(&s.mujoco)?;
        Ok(Self {
            params: s.params,
            contact: s.contact,
            pulse: s.pulse,
            phi: s.phi,
            sim,
        })
    }
}

/// The contact parameters in `values`.
fn read_contact(v: &Values) -> Contact {
    Contact {
        mu: v.real(ContactVar::mu),
        solref: [
            v.real(ContactVar::solref_timeconst),
            v.real(ContactVar::solref_dampratio),
        ],
        solimp: [
            v.real(ContactVar::solimp_dmin),
            v.real(ContactVar::solimp_dmax),
            v.real(ContactVar::solimp_width),
        ],
        caster: [v.real(ContactVar::caster_x), v.real(ContactVar::caster_y)],
        caster_r: v.real(ContactVar::caster_r),
        caster_rr: v.real(ContactVar::caster_rr),
        g: v.real(ContactVar::g),
        step: v.real(Var::max_substep),
        slip_tol: v.real(ContactVar::slip_tol),
    }
}

/// `x` moved by a multiple of 2 pi to within pi of `near`.
fn unwrap_near(x: f64, near: f64) -> f64 {
    x + TAU * ((near - x + PI) / TAU).floor()
}

impl ContactPlant {
    /// How many MuJoCo steps a communication step of `h` takes.
    fn steps(&self, h: f64) -> f64 {
        (h / self.contact.step * (1.0 - 1e-12)).ceil().max(1.0)
    }

    fn write_outputs(&mut self, v: &mut Values) {
        let s = self.sim.planar();
        self.phi = unwrap_near(s.yaw, self.phi);
        let theta_1 = self.phi + s.q_1;
        let theta_2 = theta_1 + s.q_2;
        let dtheta_1 = s.yaw_rate + s.dq_1;
        let c = self.sim.contacts(self.params.r);
        let f_caster = if self.contact.caster_rr > 0.0 {
            self.contact.caster_rr * c.normal[2]
        } else {
            0.0
        };
        let pairs = [
            (Var::x_c, s.x_c),
            (Var::y_c, s.y_c),
            (Var::phi, self.phi),
            (Var::theta_R, s.theta_r),
            (Var::theta_L, s.theta_l),
            (Var::theta_1, theta_1),
            (Var::theta_2, theta_2),
            (Var::dtheta_R, s.dtheta_r),
            (Var::dtheta_L, s.dtheta_l),
            (Var::dtheta_1, dtheta_1),
            (Var::dtheta_2, dtheta_1 + s.dq_2),
            (Var::q_1, s.q_1),
            (Var::q_2, s.q_2),
            (Var::x_e, s.end_effector[0]),
            (Var::y_e, s.end_effector[1]),
            (Var::x_a, s.look_ahead[0]),
            (Var::y_a, s.look_ahead[1]),
            (Var::dq_1, s.dq_1),
            (Var::dq_2, s.dq_2),
            (Var::kinetic_energy, s.kinetic_energy),
            (ContactVar::slip_R, c.slip[0]),
            (ContactVar::slip_L, c.slip[1]),
            (ContactVar::N_R, c.normal[0]),
            (ContactVar::N_L, c.normal[1]),
            (ContactVar::N_caster, c.normal[2]),
            (ContactVar::F_caster, f_caster),
        ];
        for (var, x) in pairs {
            v.set_real(var, x);
        }
        let tol = self.contact.slip_tol;
        v.set_boolean(ContactVar::slipping, c.slip[0] > tol || c.slip[1] > tol);
    }

    /// The contact forces and slip speeds at the last communication point (the
    /// friction force magnitudes are not outputs; the cone tests read them here).
    pub fn contacts(&self) -> Contacts {
        self.sim.contacts(self.params.r)
    }

    /// The contact parameters the model was built with.
    pub fn contact(&self) -> &Contact {
        &self.contact
    }
}

impl Model for ContactPlant {
    fn model_info() -> ModelInfo {
        crate::variables::model_info()
    }

    fn configure(values: &mut Values, start_time: f64, _log: &Logger) -> Result<Self, String> {
        let params = fmu_common::read_params(values, FIRST_PARAMETER);
        params.validate()?;
        let contact = read_contact(values);
        contact.validate(nhwmm_robot::cases::STEP)?;
        let pulse = nhwmm_plant::read_pulse(values);
        pulse.check()?;
        let q = INITIAL_COORDS.map(|v| values.real(v));
        let nu = INITIAL_SPEEDS.map(|v| values.real(v));
        if let Some(x) = q
            .iter()
            .chain(&nu)
            .find(|x| !x.is_finite() || x.abs() > 1e10)
        {
            return Err(format!(
                "the initial state holds {x}: it must be finite and not huge"
            ));
        }
        let mut sim = Sim::new(&params, &contact)?;
        sim.set_planar(&params, &q, &nu, start_time);
        let mut plant = Self {
            params,
            contact,
            pulse,
            phi: q[2],
            sim,
        };
        plant.write_outputs(values);
        Ok(plant)
    }

    /// The step must hold at least one MuJoCo step, and at most
    /// [`MAX_SUBSTEPS_PER_CALL`] of them (bounded work per call, as NhwmmPlant).
    fn check_step(&self, h: f64) -> Result<(), String> {
        let step = self.contact.step;
        if h < step * (1.0 - 1e-9) {
            return Err(format!(
                "the communication step h = {h} s is shorter than MuJoCo's time step max_substep = {step} s: set max_substep <= h"
            ));
        }
        let n = self.steps(h);
        if n <= MAX_SUBSTEPS_PER_CALL {
            return Ok(());
        }
        Err(format!(
            "a step of h = {h} s needs {n:e} MuJoCo steps of max_substep = {step} s; at most {MAX_SUBSTEPS_PER_CALL} are taken per fmi2DoStep, so h may be at most {} s: split the step",
            MAX_SUBSTEPS_PER_CALL * step
        ))
    }

    fn check_restored(&self, _values: &Values) -> Result<(), String> {
        self.params.validate()?;
        self.contact.validate(nhwmm_robot::cases::STEP)?;
        self.pulse.check()?;
        if !self.phi.is_finite() {
            return Err(format!("the heading {} is not finite", self.phi));
        }
        Ok(())
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        t: f64,
        h: f64,
        _log: &Logger,
    ) -> Result<(), String> {
        let pulse = self.pulse.force_at(t, h);
        let drive = Drive {
            tau: [Var::tau_R, Var::tau_L, Var::tau_1, Var::tau_2].map(|v| values.real(v)),
            force: [
                values.real(Var::F_x) + pulse.x,
                values.real(Var::F_y) + pulse.y,
            ],
        };
        let n = self.steps(h);
        // `Model::do_step`: on Err nothing may have changed; the layer restores its
        // backup of the model (the MuJoCo data included) and of the values
        self.sim
            .advance(&self.contact, self.params.r, &drive, t, n as usize, h / n)?;
        self.write_outputs(values);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_declared_defaults_are_the_contact_defaults() {
        let values = Values::from_starts(&crate::variables::model_info());
        assert_eq!(read_contact(&values), Contact::default());
    }

    #[test]
    fn unwrap_keeps_the_heading_continuous() {
        assert!((unwrap_near(-PI + 0.01, PI - 0.01) - (PI + 0.01)).abs() < 1e-12);
        assert!((unwrap_near(0.3, 4.0 * PI) - (4.0 * PI + 0.3)).abs() < 1e-12);
        assert_eq!(unwrap_near(0.3, 0.2), 0.3);
    }
}
