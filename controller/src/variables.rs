//! The interface of NhwmmController (docs/model.md §2), declared once: the
//! modelDescription and the get/set dispatch are both generated from this table.
//! Input starts are the case-1 initial measurement (docs/model.md §3); parameter
//! starts are [`ControllerConfig::default`]'s, so the two cannot disagree.

use crate::config::{ControllerConfig, NullSpace};
use crate::rate_estimator::RateEstimator;
use crate::sensing::{PoseSource, RateSource};
use crate::trajectory::Case;
use model_description::ModelInfo;

/// The defaults every parameter start is taken from.
fn d() -> ControllerConfig {
    ControllerConfig::default()
}

/// The case-1 initial measurement (docs/model.md §3), for the input starts.
fn start() -> nhwmm_robot::cases::InitialPose {
    crate::trajectory::Case::Line.initial_pose()
}

fmi_layer::variables! {
    pub enum Var {
        // measurements (encoder angles; ideal rates and pose for ideal-sensing runs)
        theta_R = input_real("rad", 0.0, "Right wheel encoder angle"),
        theta_L = input_real("rad", 0.0, "Left wheel encoder angle"),
        q_1 = input_real("rad", start().theta_10 - start().phi0, "Joint 1 encoder angle, relative to the chassis"),
        q_2 = input_real("rad", start().theta_20 - start().theta_10, "Joint 2 encoder angle, relative to link 1"),
        dtheta_R = input_real("rad/s", 0.0, "Right wheel rate (used with rate_source = 1)"),
        dtheta_L = input_real("rad/s", 0.0, "Left wheel rate (used with rate_source = 1)"),
        dq_1 = input_real("rad/s", 0.0, "Joint 1 relative rate (used with rate_source = 1)"),
        dq_2 = input_real("rad/s", 0.0, "Joint 2 relative rate (used with rate_source = 1)"),
        x_c = input_real("m", start().x_c0, "Base CM x (used with pose_source = 1)"),
        y_c = input_real("m", start().y_c0, "Base CM y (used with pose_source = 1)"),
        phi = input_real("rad", start().phi0, "Base heading (used with pose_source = 1)"),
        // force terms of the impedance law (20)
        F_x_d = input_real("N", 0.0, "Desired end-effector force F_E^d, x"),
        F_y_d = input_real("N", 0.0, "Desired end-effector force F_E^d, y"),
        F_x_meas = input_real("N", 0.0, "Measured end-effector force F_E, x (no sensor on the prototype: 0)"),
        F_y_meas = input_real("N", 0.0, "Measured end-effector force F_E, y (no sensor on the prototype: 0)"),
        // desired trajectories for case = 0
        x_e_ref = input_real("m", 0.0, "case 0: desired end-effector x"),
        y_e_ref = input_real("m", 0.0, "case 0: desired end-effector y"),
        dx_e_ref = input_real("m/s", 0.0, "case 0: desired end-effector x velocity"),
        dy_e_ref = input_real("m/s", 0.0, "case 0: desired end-effector y velocity"),
        ddx_e_ref = input_real("m/s2", 0.0, "case 0: desired end-effector x acceleration"),
        ddy_e_ref = input_real("m/s2", 0.0, "case 0: desired end-effector y acceleration"),
        x_a_ref = input_real("m", 0.0, "case 0: desired look-ahead x"),
        y_a_ref = input_real("m", 0.0, "case 0: desired look-ahead y"),
        dx_a_ref = input_real("m/s", 0.0, "case 0: desired look-ahead x velocity"),
        dy_a_ref = input_real("m/s", 0.0, "case 0: desired look-ahead y velocity"),
        ddx_a_ref = input_real("m/s2", 0.0, "case 0: desired look-ahead x acceleration"),
        ddy_a_ref = input_real("m/s2", 0.0, "case 0: desired look-ahead y acceleration"),

        // outputs: held over [t_k, t_k + h) after fmi2DoStep(t_k, h)
        tau_R = output_real("N.m", "Motor torque command, right wheel (plant convention)").with_initial_deps(&[]),
        tau_L = output_real("N.m", "Motor torque command, left wheel").with_initial_deps(&[]),
        tau_1 = output_real("N.m", "Motor torque command, joint 1 (on q_1)").with_initial_deps(&[]),
        tau_2 = output_real("N.m", "Motor torque command, joint 2 (on q_2)").with_initial_deps(&[]),
        x_e_d = output_real("m", "Desired end-effector x at t_k"),
        y_e_d = output_real("m", "Desired end-effector y at t_k"),
        x_a_d = output_real("m", "Desired look-ahead x at t_k"),
        y_a_d = output_real("m", "Desired look-ahead y at t_k"),
        x_e_est = output_real("m", "Estimated end-effector x at t_k"),
        y_e_est = output_real("m", "Estimated end-effector y at t_k"),
        x_a_est = output_real("m", "Estimated look-ahead x at t_k"),
        y_a_est = output_real("m", "Estimated look-ahead y at t_k"),
        x_c_est = output_real("m", "Estimated base CM x at t_k (odometry or input)"),
        y_c_est = output_real("m", "Estimated base CM y at t_k"),
        phi_est = output_real("rad", "Estimated heading at t_k"),
        limit_R = output_boolean("The right wheel torque limit clipped tau_R").with_initial_deps(&[]),
        limit_L = output_boolean("The left wheel torque limit clipped tau_L").with_initial_deps(&[]),
        limit_1 = output_boolean("The joint 1 torque limit clipped tau_1").with_initial_deps(&[]),
        limit_2 = output_boolean("The joint 2 torque limit clipped tau_2").with_initial_deps(&[]),
        arm_damped = output_boolean("The damped inverse of the arm Jacobian is in use (arm near stretched or folded)"),
        fault = output_boolean("Torques were zeroed this step: the model broke down at this state (logged)").with_initial_deps(&[]),

        // control design
        null_space = parameter_integer(d().null_space.code(), "Null-space controller: 1 kinematic (23) with backstepped rate servo, 2 dynamic (Sarkar-Yun-Kumar)").with_min(f64::from(NullSpace::MIN)).with_max(f64::from(NullSpace::MAX)),
        case = parameter_integer(d().case.code(), "Desired trajectories: 1, 2, 3 the paper's case studies; 0 from the *_ref inputs").with_min(f64::from(Case::MIN)).with_max(f64::from(Case::MAX)),
        Kp = parameter_real("1/s2", d().kp, "Task stiffness gain of (20), both axes"),
        Kv = parameter_real("1/s", d().kv, "Task damping gain of (20), both axes"),
        K_F = parameter_real("1/kg", d().k_f, "Force gain K_F of (20): end-effector acceleration per newton of force error; 0: motion control only").with_min(0.0),
        K_PB = parameter_real("1/s", d().k_pb, "Kinematic null space: look-ahead position gain of (23)"),
        K_VB = parameter_real("1/s", d().k_vb, "Kinematic null space: gain of the wheel-rate servo"),
        Kp_B = parameter_real("1/s2", d().kp_b, "Dynamic null space: look-ahead stiffness gain"),
        Kv_B = parameter_real("1/s", d().kv_b, "Dynamic null space: look-ahead damping gain"),

        // sensing
        pose_source = parameter_integer(d().pose_source.code(), "Base pose: 0 wheel odometry from the encoder angles, 1 the x_c, y_c, phi inputs").with_min(f64::from(PoseSource::MIN)).with_max(f64::from(PoseSource::MAX)),
        rate_source = parameter_integer(d().rate_source.code(), "Rates: 0 estimated from the encoder angles, 1 the rate inputs").with_min(f64::from(RateSource::MIN)).with_max(f64::from(RateSource::MAX)),
        rate_estimator = parameter_integer(d().rate_estimator.code(), "Rate estimator: 0 slope of the parabola through the last three samples (no lag at constant acceleration), 1 backward difference (lag h/2)").with_min(f64::from(RateEstimator::MIN)).with_max(f64::from(RateEstimator::MAX)),
        x_c0 = parameter_real("m", d().x_c0, "Odometry start: base CM x"),
        y_c0 = parameter_real("m", d().y_c0, "Odometry start: base CM y"),
        phi0 = parameter_real("rad", d().phi0, "Odometry start: heading"),

        // torque limits (defaults: what the gateway's default amplifiers deliver, k_t G i_max)
        limit_torque = parameter_boolean(d().limit_torque, "Clip the torque commands to the limits below"),
        tau_max_w = parameter_real("N.m", d().tau_max_w, "Wheel torque limit").with_min(0.0),
        tau_max_1 = parameter_real("N.m", d().tau_max_1, "Joint 1 torque limit").with_min(0.0),
        tau_max_2 = parameter_real("N.m", d().tau_max_2, "Joint 2 torque limit").with_min(0.0),

        // traction limit (docs/contact.md §6; defaults: the contact plant's)
        traction_limit = parameter_boolean(d().traction_limit, "Cap each wheel torque at mu_hat N r, N the wheel's load from the controller's model (caster, g below), and bound the wheel-rate estimates' change per sample by what traction can accelerate"),
        mu_hat = parameter_real("", d().mu_hat, "Wheel-ground friction coefficient the traction limit assumes").with_min(0.0).with_max(100.0),
        caster_x = parameter_real("m", d().stance.caster[0], "Traction limit: caster ground point ahead of the base CM (chassis frame)"),
        caster_y = parameter_real("m", d().stance.caster[1], "Traction limit: caster ground point left of the base CM (chassis frame)"),
        g = parameter_real("m/s2", d().stance.g, "Traction limit: gravity, which loads the wheels").with_min(0.0),
    }
}

/// Value reference of the first model parameter, declared after [`Var`]'s table.
pub const FIRST_PARAMETER: u32 = Var::COUNT;

/// The whole declaration of NhwmmController: its own variables, then its copy of
/// the robot's model parameters under the plant's names.
pub fn model_info() -> ModelInfo {
    let mut variables = Var::declarations();
    variables.extend(fmu_common::parameter_declarations());
    fmu_common::model_info(
        "NhwmmController",
        "Decoupled task/null-space controller of the NH-WMM (White et al., sections III-IV): impedance law in task space, kinematic or dynamic look-ahead control in the dynamically consistent null space; sampled-data, torques held over each step",
        variables,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declaration_is_valid_and_handles_match_positions() {
        Var::check_declaration(&model_info()).unwrap();
    }

    #[test]
    fn the_starts_read_back_as_the_default_config() {
        let v = fmi_layer::Values::from_starts(&model_info());
        assert_eq!(crate::fmu::read_config(&v), Ok(ControllerConfig::default()));
    }
}
