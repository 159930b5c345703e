//! NhwmmController as a co-simulation model: the FMU's values in, one sample of
//! [`Controller`] per communication step, torques out (docs/model.md §2, timing).

use crate::config::{ControllerConfig, NullSpace};
use crate::controller::{ControlOutput, Controller};
use crate::rate_estimator::RateEstimator;
use crate::sensing::{Measurements, PoseSource, RateSource};
use crate::trajectory::{Case, Desired, Reference};
use crate::variables::{Var, FIRST_PARAMETER};
use fmi_layer::{BoolVar, Logger, Model, RealVar, Values};
use model_description::ModelInfo;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
/// The NhwmmController model: the [`Controller`] behind the FMU's variables.
pub struct ControllerFmu {
    controller: Controller,
}

/// The configuration, with every enumerated Integer parsed (once, here) into its
/// enum; an undeclared code is refused naming the variable and its values.
pub(crate) fn read_config(v: &Values) -> Result<ControllerConfig, String> {
    Ok(ControllerConfig {
        null_space: NullSpace::try_from(v.integer(Var::null_space))?,
        case: Case::try_from(v.integer(Var::case))?,
        kp: v.real(Var::Kp),
        kv: v.real(Var::Kv),
        k_pb: v.real(Var::K_PB),
        k_vb: v.real(Var::K_VB),
        kp_b: v.real(Var::Kp_B),
        kv_b: v.real(Var::Kv_B),
        k_f: v.real(Var::K_F),
        model: fmu_common::read_params(v, FIRST_PARAMETER),
        pose_source: PoseSource::try_from(v.integer(Var::pose_source))?,
        rate_source: RateSource::try_from(v.integer(Var::rate_source))?,
        rate_estimator: RateEstimator::try_from(v.integer(Var::rate_estimator))?,
        x_c0: v.real(Var::x_c0),
        y_c0: v.real(Var::y_c0),
        phi0: v.real(Var::phi0),
        limit_torque: v.boolean(Var::limit_torque),
        tau_max_w: v.real(Var::tau_max_w),
        tau_max_1: v.real(Var::tau_max_1),
        tau_max_2: v.real(Var::tau_max_2),
        traction_limit: v.boolean(Var::traction_limit),
        mu_hat: v.real(Var::mu_hat),
        stance: nhwmm_robot::stance::Stance {
            caster: [v.real(Var::caster_x), v.real(Var::caster_y)],
            g: v.real(Var::g),
        },
    })
}

fn read_measurements(v: &Values) -> Measurements {
    Measurements {
        theta_r: v.real(Var::theta_R),
        theta_l: v.real(Var::theta_L),
        q_1: v.real(Var::q_1),
        q_2: v.real(Var::q_2),
        dtheta_r: v.real(Var::dtheta_R),
        dtheta_l: v.real(Var::dtheta_L),
        dq_1: v.real(Var::dq_1),
        dq_2: v.real(Var::dq_2),
        x_c: v.real(Var::x_c),
        y_c: v.real(Var::y_c),
        phi: v.real(Var::phi),
        force: Vector2::new(v.real(Var::F_x_meas), v.real(Var::F_y_meas)),
    }
}

/// The `*_ref` inputs (used in case 0) and the desired force `F_E^d` (every case).
fn read_reference(v: &Values) -> Reference {
    let point = |p: [RealVar; 6]| Desired {
        pos: Vector2::new(v.real(p[0]), v.real(p[1])),
        vel: Vector2::new(v.real(p[2]), v.real(p[3])),
        acc: Vector2::new(v.real(p[4]), v.real(p[5])),
    };
    Reference {
        end_effector: point([
            Var::x_e_ref,
            Var::y_e_ref,
            Var::dx_e_ref,
            Var::dy_e_ref,
            Var::ddx_e_ref,
            Var::ddy_e_ref,
        ]),
        look_ahead: point([
            Var::x_a_ref,
            Var::y_a_ref,
            Var::dx_a_ref,
            Var::dy_a_ref,
            Var::ddx_a_ref,
            Var::ddy_a_ref,
        ]),
        force: Vector2::new(v.real(Var::F_x_d), v.real(Var::F_y_d)),
    }
}

/// Writes everything but the torques and limit flags.
fn write_estimates(v: &mut Values, out: &ControlOutput) {
    let pairs = [
        (Var::x_e_d, out.x_e_d.x),
        (Var::y_e_d, out.x_e_d.y),
        (Var::x_a_d, out.x_a_d.x),
        (Var::y_a_d, out.x_a_d.y),
        (Var::x_e_est, out.x_e_est.x),
        (Var::y_e_est, out.x_e_est.y),
        (Var::x_a_est, out.x_a_est.x),
        (Var::y_a_est, out.x_a_est.y),
        (Var::x_c_est, out.q[0]),
        (Var::y_c_est, out.q[1]),
        (Var::phi_est, out.q[2]),
    ];
    for (var, x) in pairs {
        v.set_real(var, x);
    }
    v.set_boolean(Var::arm_damped, out.arm_damped);
}

const TORQUES: [RealVar; 4] = [Var::tau_R, Var::tau_L, Var::tau_1, Var::tau_2];
const LIMITS: [BoolVar; 4] = [Var::limit_R, Var::limit_L, Var::limit_1, Var::limit_2];

impl Model for ControllerFmu {
    fn model_info() -> ModelInfo {
        crate::variables::model_info()
    }

    /// Validates the configuration and the initial measurement (a stretched or
    /// folded arm is refused); that measurement is the controller's first sample
    /// ([`Controller::prime`]), its estimates the initial outputs, with zero torques
    /// until the first step.
    fn configure(values: &mut Values, start_time: f64, _log: &Logger) -> Result<Self, String> {
        let config = read_config(values)?;
        let mut controller = Controller::new(config)?;
        let meas = read_measurements(values);
        config.validate_initial_measurement(&meas)?;
        let first = controller.prime(start_time, &meas, Some(&read_reference(values)));
        write_estimates(values, &first);
        for (t, l) in TORQUES.iter().zip(LIMITS) {
            values.set_real(*t, 0.0);
            values.set_boolean(l, false);
        }
        values.set_boolean(Var::fault, false);
        Ok(Self { controller })
    }

    fn do_step(&mut self, values: &mut Values, t: f64, h: f64, log: &Logger) -> Result<(), String> {
        let out = self.controller.step(
            t,
            h,
            &read_measurements(values),
            Some(&read_reference(values)),
        );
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
        // a rejected sample has no estimates: the previous ones stay
        if !out.rejected {
            write_estimates(values, &out);
        }
        for i in 0..4 {
            values.set_real(TORQUES[i], out.tau[i]);
            values.set_boolean(LIMITS[i], out.limit_active[i]);
        }
        values.set_boolean(Var::fault, out.fault);
        Ok(())
    }
}
