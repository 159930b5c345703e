//! NhwmmController as a co-simulation model: the FMU's values in, one sample of
//! [`Controller`] per communication step, torques out (docs/model.md §2, timing).

use crate::controller::{ControlOutput, Controller};
use crate::sensing::Measurements;
use crate::trajectory::{Desired, Reference};
use crate::variables::{ControllerInputs, ControllerOutputs, VAR};
use fmi_layer::{Logger, Model, ModelError, Values};
use model_description::ModelInfo;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
/// The NhwmmController model: the [`Controller`] behind the FMU's variables.
pub struct ControllerFmu {
    controller: Controller,
}

fn measurements(u: &ControllerInputs) -> Measurements {
    Measurements {
        theta_r: u.theta_R,
        theta_l: u.theta_L,
        q_1: u.q_1,
        q_2: u.q_2,
        dtheta_r: u.dtheta_R,
        dtheta_l: u.dtheta_L,
        dq_1: u.dq_1,
        dq_2: u.dq_2,
        x_c: u.x_c,
        y_c: u.y_c,
        phi: u.phi,
        force: Vector2::new(u.F_x_meas, u.F_y_meas),
    }
}

/// The `*_ref` inputs (used in case 0) and the desired force `F_E^d` (every case).
fn reference(u: &ControllerInputs) -> Reference {
    let point = |p: [f64; 6]| Desired {
        pos: Vector2::new(p[0], p[1]),
        vel: Vector2::new(p[2], p[3]),
        acc: Vector2::new(p[4], p[5]),
    };
    Reference {
        end_effector: point([
            u.x_e_ref,
            u.y_e_ref,
            u.dx_e_ref,
            u.dy_e_ref,
            u.ddx_e_ref,
            u.ddy_e_ref,
        ]),
        look_ahead: point([
            u.x_a_ref,
            u.y_a_ref,
            u.dx_a_ref,
            u.dy_a_ref,
            u.ddx_a_ref,
            u.ddy_a_ref,
        ]),
        force: Vector2::new(u.F_x_d, u.F_y_d),
    }
}

/// The outputs of a sample (zero torques and no limits before the first step:
/// `torques = false`).
fn outputs(out: &ControlOutput, torques: bool) -> ControllerOutputs {
    let (tau, limit) = if torques {
        (out.tau.into(), out.limit_active)
    } else {
        ([0.0; 4], [false; 4])
    };
    ControllerOutputs {
        tau_R: tau[0],
        tau_L: tau[1],
        tau_1: tau[2],
        tau_2: tau[3],
        x_e_d: out.x_e_d.x,
        y_e_d: out.x_e_d.y,
        x_a_d: out.x_a_d.x,
        y_a_d: out.x_a_d.y,
        x_e_est: out.x_e_est.x,
        y_e_est: out.x_e_est.y,
        x_a_est: out.x_a_est.x,
        y_a_est: out.x_a_est.y,
        x_c_est: out.q[0],
        y_c_est: out.q[1],
        phi_est: out.q[2],
        limit_R: limit[0],
        limit_L: limit[1],
        limit_1: limit[2],
        limit_2: limit[3],
        arm_damped: out.arm_damped,
        fault: torques && out.fault,
    }
}

impl Model for ControllerFmu {
    fn model_info() -> ModelInfo {
        crate::variables::model_info()
    }

    /// Validates the configuration and the initial measurement (a stretched or
    /// folded arm is refused); that measurement is the controller's first sample
    /// ([`Controller::prime`]), its estimates the initial outputs, with zero torques
    /// until the first step.
    fn configure(values: &mut Values, start_time: f64, _log: &Logger) -> Result<Self, ModelError> {
        let config = VAR.config.read(values)?;
        let mut controller = Controller::new(config)?;
        let u = VAR.inputs.read(values)?;
        let meas = measurements(&u);
        config.validate_initial_measurement(&meas)?;
        let first = controller.prime(start_time, &meas, Some(&reference(&u)));
        VAR.outputs.write(values, &outputs(&first, false));
        Ok(Self { controller })
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        t: f64,
        h: f64,
        log: &Logger,
    ) -> Result<(), ModelError> {
        let u = VAR.inputs.read(values)?;
        let out = self
            .controller
            .step(t, h, &measurements(&u), Some(&reference(&u)));
        if out.rejected {
            log.warning(&format!(
                "t = {} s: an encoder angle jumped by more than {} rad/s times the time since the last sample acted on; torques set to zero for this sample ({} more samples agreeing with it make it the new reference)",
                fmi_layer::logger::seconds(t),
                crate::sample_check::MAX_PLAUSIBLE_RATE,
                crate::sample_check::CONFIRMATIONS
            ));
        }
        if out.restarted {
            log.warning(&format!(
                "t = {} s: the encoder jump is confirmed; odometry and rate estimates start over from this sample",
                fmi_layer::logger::seconds(t)
            ));
        }
        if out.fault {
            log.warning(&format!(
                "t = {} s: the controller's model broke down at the measured state; torques set to zero for this step",
                fmi_layer::logger::seconds(t)
            ));
        }
        let mut o = outputs(&out, true);
        if out.rejected {
            // a rejected sample has no estimates: the previous ones stay
            o = ControllerOutputs {
                tau_R: o.tau_R,
                tau_L: o.tau_L,
                tau_1: o.tau_1,
                tau_2: o.tau_2,
                limit_R: o.limit_R,
                limit_L: o.limit_L,
                limit_1: o.limit_1,
                limit_2: o.limit_2,
                fault: o.fault,
                ..VAR.outputs.read(values)?
            };
        }
        VAR.outputs.write(values, &o);
        Ok(())
    }
}
