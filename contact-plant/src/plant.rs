//! NhwmmContactPlant as a co-simulation model: the parameters and initial state of
//! NhwmmPlant's interface plus the contact parameters build the MuJoCo model at
//! `fmi2ExitInitializationMode` ([`Model::configure`]: the parameters are start
//! values, so the model is compiled from the values of that moment), each
//! communication step is split into equal MuJoCo steps no longer than
//! `max_substep`, and the outputs are NhwmmPlant's plus the contacts'.

use crate::engine::{Contacts, Drive, Sim, Solved};
use crate::mjcf::Contact;
use crate::variables::{ContactOutputs, VAR};
use fmi_layer::{Logger, Model, ModelError, Status, Values};
use model_description::ModelInfo;
use mujoco_guard::{Level, Message};
use nhwmm_plant::variables::{check_substeps, Outputs};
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
    /// MuJoCo's messages from a call without a logger (restoring an FMU state), for
    /// the next call's logger
    pending: Vec<Message>,
    /// why a restored FMU state is refused ([`Model::check_restored`])
    refused: Option<String>,
}

/// What an FMU state holds of the model: what built it, and MuJoCo's state vector.
#[derive(Serialize, Deserialize)]
struct Saved {
    params: Params,
    contact: Contact,
    pulse: Pulse,
    phi: f64,
    mujoco: Vec<f64>,
    /// what the last constraint solve found (`Sim::solved`)
    solved: Solved,
}

impl From<ContactPlant> for Saved {
    fn from(m: ContactPlant) -> Self {
        Self {
            mujoco: m.sim.state(),
            solved: m.sim.solved(),
            params: m.params,
            contact: m.contact,
            pulse: m.pulse,
            phi: m.phi,
        }
    }
}

impl TryFrom<Saved> for ContactPlant {
    type Error = String;

    /// Checks the saved values with the rules of initialization ([`check`]) before
    /// MuJoCo sees any of them, then rebuilds the MuJoCo model from the saved
    /// parameters and restores its state. A refusal is not an `Err` here, whose text
    /// the FMU state's decoder (postcard) would drop: the plant is made on the
    /// default model, never stepped, and [`Model::check_restored`] refuses the state
    /// with the message.
    fn try_from(s: Saved) -> Result<Self, String> {
        let restored = check(&s.params, &s.contact, &s.pulse)
            .and_then(|()| {
                match std::iter::once(&s.phi)
                    .chain(&s.mujoco)
                    .chain(s.solved.values())
                    .find(|x| !is_moderate(**x))
                {
                    Some(x) => Err(format!(
                        "the saved heading, MuJoCo state and contact forces hold {x}: they must be finite and not huge"
                    )),
                    None => Ok(()),
                }
            })
            .and_then(|()| build(&s.params, &s.contact, |sim| sim.set_state(&s.mujoco, s.solved)));
        let (sim, pending, refused) = match restored {
            Ok((sim, pending)) => (sim, pending, None),
            Err(e) => {
                let (sim, pending) = build(&Params::default(), &Contact::default(), |_| Ok(()))?;
                (sim, pending, Some(e))
            }
        };
        Ok(Self {
            params: s.params,
            contact: s.contact,
            pulse: s.pulse,
            phi: s.phi,
            sim,
            pending,
            refused,
        })
    }
}

/// Compiles the MuJoCo model of `params` and `contact` and runs `then` on it, under
/// [`mujoco_guard::call`]: the model and MuJoCo's messages, or why not.
fn build(
    params: &Params,
    contact: &Contact,
    then: impl FnOnce(&mut Sim) -> Result<(), String>,
) -> Result<(Sim, Vec<Message>), String> {
    let (sim, messages) = mujoco_guard::call(|| -> Result<Sim, String> {
        let mut sim = Sim::new(params, contact)?;
        then(&mut sim)?;
        Ok(sim)
    });
    Ok((sim.map_err(mujoco_error)??, messages))
}

/// The rules of initialization for the parameters, contact parameters and pulse,
/// also for a restored FMU state: the declared ranges (the layer checks them on
/// `fmi2SetReal`; a restored state's own copies are checked here), then the physical
/// checks.
fn check(params: &Params, contact: &Contact, pulse: &Pulse) -> Result<(), String> {
    // the declaration built once per process (not rebuilt per configure and restore)
    let info = &fmi_layer::local::described::<ContactPlant>()?.info;
    let named = nhwmm_robot::params::PARAMETERS
        .iter()
        .map(|p| (p.name, p.value(params)))
        .chain(contact.named());
    for (name, x) in named {
        if let Some(d) = info.variables.iter().find(|d| d.name == name) {
            fmi_layer::values::check_bounds(d, x)?;
        }
    }
    params.validate()?;
    contact.validate(nhwmm_robot::cases::STEP)?;
    pulse.check()
}

/// Whether `x` is finite and at most 1e10 in magnitude: the initial state's rule
/// (positions in m and rad, speeds in m/s and rad/s).
fn is_moderate(x: f64) -> bool {
    x.is_finite() && x.abs() <= 1e10
}

/// A MuJoCo error's text as the FMU reports it.
fn mujoco_error(e: String) -> String {
    format!("MuJoCo error: {e}")
}

/// Passes MuJoCo's messages to the instance's logger: warnings as FMI warnings, info
/// and debug messages under `logAll`.
fn log_messages(log: &Logger, messages: &[Message]) {
    for m in messages {
        let status = match m.level {
            Level::Warning => Status::Warning,
            Level::Info | Level::Debug => Status::Ok,
        };
        log.status(status, &format!("MuJoCo: {}", m.text));
    }
}

/// The contact parameters in `values`.
fn read_contact(v: &Values) -> Result<Contact, String> {
    Ok(VAR.contact.read(v)?.contact(v.real(VAR.max_substep)))
}

/// Relative tolerance on `h / max_substep` when counting MuJoCo steps: masters pass
/// `h` with rounding (libcosim's difference of nanosecond times converted to seconds
/// is up to 3.6e-15 s off 1e-3 at 20 s; an accumulated time is further off), and a
/// step 1e-12 longer than ten MuJoCo steps must not take eleven. The MuJoCo step is
/// then at most this much longer than `max_substep`. The same tolerance as the
/// pulse's (docs/model.md §2: 1e-9 h).
const STEP_COUNT_TOLERANCE: f64 = 1e-9;

/// `x` moved by a multiple of 2 pi to within pi of `near`.
fn unwrap_near(x: f64, near: f64) -> f64 {
    x + TAU * ((near - x + PI) / TAU).floor()
}

impl ContactPlant {
    /// How many MuJoCo steps a communication step of `h` takes: at least one, so a
    /// step shorter than `max_substep` is one MuJoCo step of length `h`. A step within
    /// [`STEP_COUNT_TOLERANCE`] of a whole number of MuJoCo steps takes that number.
    fn steps(&self, h: f64) -> f64 {
        (h / self.contact.step * (1.0 - STEP_COUNT_TOLERANCE))
            .ceil()
            .max(1.0)
    }

    /// Runs `f` (MuJoCo calls) under [`mujoco_guard::call`]: MuJoCo's messages, with
    /// those pending from a restore, go to `log`; a MuJoCo error is an `Err` with its
    /// text, after which MuJoCo's data is marked for discarding (the FMI layer then
    /// restores its backup or drops the model).
    fn guarded<R>(
        &mut self,
        log: &Logger,
        f: impl FnOnce(&mut Self) -> Result<R, String>,
    ) -> Result<R, String> {
        log_messages(log, &std::mem::take(&mut self.pending));
        let (result, messages) = mujoco_guard::call(|| f(self));
        log_messages(log, &messages);
        match result {
            Ok(r) => r,
            Err(e) => {
                self.sim.discard();
                Err(mujoco_error(e))
            }
        }
    }

    fn write_outputs(&mut self, v: &mut Values) {
        let s = self.sim.planar();
        self.phi = unwrap_near(s.yaw, self.phi);
        let theta_1 = self.phi + s.q_1;
        let theta_2 = theta_1 + s.q_2;
        let dtheta_1 = s.yaw_rate + s.dq_1;
        let c = self.sim.contacts();
        let f_caster = if self.contact.caster_rr > 0.0 {
            self.contact.caster_rr * c.normal[2]
        } else {
            0.0
        };
        VAR.outputs.write(
            v,
            &Outputs {
                x_c: s.x_c,
                y_c: s.y_c,
                phi: self.phi,
                theta_R: s.theta_r,
                theta_L: s.theta_l,
                theta_1,
                theta_2,
                dtheta_R: s.dtheta_r,
                dtheta_L: s.dtheta_l,
                dtheta_1,
                dtheta_2: dtheta_1 + s.dq_2,
                q_1: s.q_1,
                q_2: s.q_2,
                x_e: s.end_effector[0],
                y_e: s.end_effector[1],
                x_a: s.look_ahead[0],
                y_a: s.look_ahead[1],
                dq_1: s.dq_1,
                dq_2: s.dq_2,
                kinetic_energy: s.kinetic_energy,
            },
        );
        let tol = self.contact.slip_tol;
        VAR.contact_outputs.write(
            v,
            &ContactOutputs {
                slip_R: c.slip[0],
                slip_L: c.slip[1],
                N_R: c.normal[0],
                N_L: c.normal[1],
                N_caster: c.normal[2],
                F_caster: f_caster,
                slipping: c.slip[0] > tol || c.slip[1] > tol,
            },
        );
    }

    /// The contact forces and slip speeds at the last communication point (the tyre
    /// forces and their bounds are not outputs; the tests read them here).
    pub fn contacts(&self) -> Contacts {
        self.sim.contacts()
    }

    /// `n` plain MuJoCo steps (`mj_step`) of `max_substep` on this instance's MuJoCo
    /// model under the motor torques `tau`, no tyre and no outputs (the cost
    /// benchmark's reference, docs/benchmarks.md §7); the instance is not for
    /// stepping afterwards.
    pub fn raw_steps(&mut self, n: usize, tau: [f64; 4]) -> Result<(), String> {
        self.sim.data.model_opt_mut().timestep = self.contact.step;
        self.sim.raw_steps(n, tau)
    }

    /// The robot's horizontal linear momentum at the last communication point (for
    /// the momentum balance of the tyre tests).
    pub fn momentum(&self) -> [f64; 2] {
        self.sim.momentum()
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

    fn configure(values: &mut Values, start_time: f64, log: &Logger) -> Result<Self, ModelError> {
        let params = VAR.robot.read(values)?;
        let contact = read_contact(values)?;
        let pulse = VAR.disturbance.read(values)?.into();
        check(&params, &contact, &pulse)?;
        let initial = VAR.initial.read(values)?;
        let (q, nu) = (initial.q(), initial.nu());
        if let Some(x) = q.iter().chain(&nu).find(|x| !is_moderate(**x)) {
            return Err(
                format!("the initial state holds {x}: it must be finite and not huge").into(),
            );
        }
        let (sim, pending) = build(&params, &contact, |sim| {
            sim.set_planar(&params, &q, &nu, start_time);
            Ok(())
        })?;
        let mut plant = Self {
            params,
            contact,
            pulse,
            phi: q[2],
            sim,
            pending,
            refused: None,
        };
        plant.guarded(log, |p| {
            p.write_outputs(values);
            Ok(())
        })?;
        Ok(plant)
    }

    /// Bounded work per call, as NhwmmPlant (any `h > 0` takes at least one MuJoCo
    /// step, [`Self::steps`]).
    fn check_step(&self, h: f64) -> Result<(), ModelError> {
        Ok(check_substeps(
            h,
            self.steps(h),
            self.contact.step,
            "MuJoCo",
        )?)
    }

    /// A restored state is checked when it is decoded, before MuJoCo is built from
    /// it (`TryFrom<Saved>`); this reports what that found.
    fn check_restored(&self, _values: &Values) -> Result<(), ModelError> {
        self.refused.clone().map_or(Ok(()), |e| Err(e.into()))
    }

    /// A step MuJoCo could not complete (a MuJoCo warning: NaN, Inf or a huge value
    /// in the state or the accelerations; a state that ran away; a MuJoCo error) is
    /// `fmi2Discard`: the layer restores the model and the values from before the
    /// step, and a master may retry from there with smaller steps (FMI 2.0 section
    /// 4.2.3; docs/contact.md §5).
    fn do_step(
        &mut self,
        values: &mut Values,
        t: f64,
        h: f64,
        log: &Logger,
    ) -> Result<(), ModelError> {
        let pulse = self.pulse.force_at(t, h);
        let u = VAR.inputs.read(values)?;
        let drive = Drive {
            tau: [u.tau_R, u.tau_L, u.tau_1, u.tau_2],
            force: [u.F_x + pulse.x, u.F_y + pulse.y],
        };
        let n = self.steps(h);
        // `Model::do_step`: on Err nothing may have changed; the layer restores its
        // backup of the model (the MuJoCo data included) and of the values
        self.guarded(log, |p| {
            p.sim
                .advance(&p.contact, p.params.r, &drive, t, n as usize, h / n)?;
            p.write_outputs(values);
            Ok(())
        })
        .map_err(ModelError::Discard)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_declared_defaults_are_the_contact_defaults() {
        let values = Values::from_starts(&crate::variables::model_info());
        assert_eq!(read_contact(&values), Ok(Contact::default()));
    }

    #[test]
    fn a_step_rounded_by_the_master_takes_the_whole_number_of_mujoco_steps() {
        let mut values = Values::from_starts(&crate::variables::model_info());
        let plant = ContactPlant::configure(&mut values, 0.0, &Logger::silent()).unwrap();
        // libcosim's h at t = 19.996 s (its nanoseconds as seconds)
        assert_eq!(plant.steps(0.0010000000000012221), 10.0);
        assert_eq!(plant.steps(1e-3), 10.0);
        assert_eq!(plant.steps(1e-3 * (1.0 + 1e-6)), 11.0);
        assert_eq!(plant.steps(1e-13), 1.0);
    }

    /// An FMU state encoded and decoded (what `fmi2SerializeFMUstate` and a restore in
    /// another process do) continues bit for bit as the original, damped joints
    /// included: what the next MuJoCo step uses and MuJoCo's state does not hold (the
    /// last solve's loads and generalized contact force) is saved with it.
    #[test]
    fn a_decoded_state_continues_bit_for_bit() {
        let info = crate::variables::model_info();
        let mut values = Values::from_starts(&info);
        let c_1 = fmi_layer::declare::find::<f64>(&info, "c_1").unwrap();
        values.set_real(c_1, 0.02);
        let log = Logger::silent();
        let mut plant = ContactPlant::configure(&mut values, 0.0, &log).unwrap();
        let drive = |values: &mut Values, k: usize| {
            let w = (k as f64 * 0.01).sin();
            values.set_real(VAR.inputs.tau_R, 0.3 * w);
            values.set_real(VAR.inputs.tau_L, -0.2 * w);
            values.set_real(VAR.inputs.tau_1, 0.05 * w);
        };
        for k in 0..300 {
            drive(&mut values, k);
            plant
                .do_step(&mut values, k as f64 * 1e-3, 1e-3, &log)
                .unwrap();
        }
        let blob = fmi_layer::snapshot::encode("NhwmmContactPlant", "guid", &plant).unwrap();
        let mut restored: ContactPlant =
            fmi_layer::snapshot::decode("NhwmmContactPlant", "guid", &blob).unwrap();
        let mut other = values.clone();
        for k in 300..400 {
            drive(&mut values, k);
            drive(&mut other, k);
            let t = k as f64 * 1e-3;
            plant.do_step(&mut values, t, 1e-3, &log).unwrap();
            restored.do_step(&mut other, t, 1e-3, &log).unwrap();
            let o = VAR.outputs;
            for v in [o.x_c, o.y_c, o.phi, o.theta_R, o.x_e] {
                assert_eq!(values.real(v).to_bits(), other.real(v).to_bits(), "k = {k}");
            }
            for v in [VAR.contact_outputs.N_R, VAR.contact_outputs.slip_L] {
                assert_eq!(values.real(v).to_bits(), other.real(v).to_bits(), "k = {k}");
            }
        }
    }

    #[test]
    fn unwrap_keeps_the_heading_continuous() {
        assert!((unwrap_near(-PI + 0.01, PI - 0.01) - (PI + 0.01)).abs() < 1e-12);
        assert!((unwrap_near(0.3, 4.0 * PI) - (4.0 * PI + 0.3)).abs() < 1e-12);
        assert_eq!(unwrap_near(0.3, 0.2), 0.3);
    }
}

#[cfg(test)]
mod guard_tests {
    use super::*;

    /// A MuJoCo error (`mju_error`) while the initial state is computed: here MuJoCo's
    /// arena overflowing (a 16 kB arena, the model's collision needs more; a caster of
    /// radius 1e200 m, which raised "mju_makeFrame: xaxis of contact frame undefined"
    /// against the tyre bodies of the model before its tyre, touches no other geom
    /// now). It is an `Err` with MuJoCo's text, not MuJoCo's `exit`, and MuJoCo goes on
    /// working.
    #[test]
    fn a_mujoco_error_is_an_err_not_an_exit() {
        let p = Params::default();
        let c = Contact::default();
        let (e, _) = mujoco_guard::call(|| {
            let mut sim = Sim::with_arena(&p, &c, "16K").unwrap();
            sim.set_planar(&p, &[0.0; 7], &[0.0; 4], 0.0);
        });
        let e = e.unwrap_err();
        assert!(e.contains("mj_stackAlloc: out of memory"), "{e}");
        build(&p, &Contact::default(), |_| Ok(())).unwrap();
    }

    /// A MuJoCo error inside `fmi2DoStep`'s MuJoCo steps: the step returns `Err` with
    /// MuJoCo's text, the data is marked for discarding, and a copy of the model from
    /// before the step (the FMI layer's backup) steps on.
    #[test]
    fn a_mujoco_error_in_a_step_is_an_err_and_the_backup_steps_on() {
        let mut values = Values::from_starts(&crate::variables::model_info());
        let mut plant = ContactPlant::configure(&mut values, 0.0, &Logger::silent()).unwrap();
        let backup = plant.clone();
        // an arena too small for the step's collision
        let (small, _) =
            mujoco_guard::call(|| Sim::with_arena(&plant.params, &plant.contact, "16K"));
        plant.sim = small.unwrap().unwrap();
        let log = Logger::silent();
        let e = plant.do_step(&mut values, 0.0, 1e-3, &log).unwrap_err();
        assert!(
            matches!(&e, ModelError::Discard(m) if m.starts_with("MuJoCo error: mj_stackAlloc")),
            "{e:?}"
        );
        assert!(plant.sim.broken);
        let mut plant = backup.clone();
        plant.do_step(&mut values, 0.0, 1e-3, &log).unwrap();
    }

    /// The same values are refused by the checks of initialization, before MuJoCo.
    #[test]
    fn huge_geometry_is_refused_before_mujoco() {
        let mut values = Values::from_starts(&crate::variables::model_info());
        values.set_real(VAR.contact.caster_r, 1e200);
        let e = ContactPlant::configure(&mut values, 0.0, &Logger::silent()).unwrap_err();
        assert!(
            e.message()
                .contains("caster_r = 1e200 lies outside its declared range"),
            "{e}"
        );
    }
}
