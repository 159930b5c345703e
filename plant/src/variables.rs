//! The interface of NhwmmPlant (docs/model.md §2), declared once: the modelDescription
//! and the get/set dispatch are both generated from this table.

use model_description::ModelInfo;

/// The default initial pose: case 1 of docs/model.md §3.
const START: nhwmm_robot::cases::InitialPose = nhwmm_robot::cases::CASES[0].pose;
const ALL_POSE: &[&str] = &[
    "x_c0", "y_c0", "phi0", "theta_10", "theta_20", "L_a", "L_1", "L_2",
];

fmi_layer::variables! {
    pub enum Var {
        // inputs, held constant over each communication step
        tau_R = input_real("N.m", 0.0, "Motor torque on the right wheel, between chassis and wheel"),
        tau_L = input_real("N.m", 0.0, "Motor torque on the left wheel, between chassis and wheel"),
        tau_1 = input_real("N.m", 0.0, "Motor torque on joint 1, between chassis and link 1 (acts on q_1)"),
        tau_2 = input_real("N.m", 0.0, "Motor torque on joint 2, between link 1 and link 2 (acts on q_2)"),
        F_x = input_real("N", 0.0, "External force on the end-effector, world x"),
        F_y = input_real("N", 0.0, "External force on the end-effector, world y"),

        // outputs: the state at the communication point
        x_c = output_real("m", "Base CM x").with_initial_deps(&["x_c0"]),
        y_c = output_real("m", "Base CM y").with_initial_deps(&["y_c0"]),
        phi = output_real("rad", "Base heading, from world x, counter-clockwise").with_initial_deps(&["phi0"]),
        theta_R = output_real("rad", "Right wheel spin relative to the chassis, positive forward").with_initial_deps(&["theta_R0"]),
        theta_L = output_real("rad", "Left wheel spin relative to the chassis, positive forward").with_initial_deps(&["theta_L0"]),
        theta_1 = output_real("rad", "Link 1 absolute angle").with_initial_deps(&["theta_10"]),
        theta_2 = output_real("rad", "Link 2 absolute angle").with_initial_deps(&["theta_20"]),
        dtheta_R = output_real("rad/s", "Right wheel spin rate").with_initial_deps(&["dtheta_R0"]),
        dtheta_L = output_real("rad/s", "Left wheel spin rate").with_initial_deps(&["dtheta_L0"]),
        dtheta_1 = output_real("rad/s", "Link 1 absolute angular rate").with_initial_deps(&["dtheta_10"]),
        dtheta_2 = output_real("rad/s", "Link 2 absolute angular rate").with_initial_deps(&["dtheta_20"]),
        q_1 = output_real("rad", "Joint 1 relative angle theta_1 - phi (what its encoder sees)").with_initial_deps(&["phi0", "theta_10"]),
        q_2 = output_real("rad", "Joint 2 relative angle theta_2 - theta_1 (what its encoder sees)").with_initial_deps(&["theta_10", "theta_20"]),
        x_e = output_real("m", "End-effector x").with_initial_deps(ALL_POSE),
        y_e = output_real("m", "End-effector y").with_initial_deps(ALL_POSE),
        x_a = output_real("m", "Look-ahead point x (joint 1)").with_initial_deps(&["x_c0", "phi0", "L_a"]),
        y_a = output_real("m", "Look-ahead point y (joint 1)").with_initial_deps(&["y_c0", "phi0", "L_a"]),
        dq_1 = output_real("rad/s", "Joint 1 relative rate").with_initial_deps(&["dtheta_10", "dtheta_R0", "dtheta_L0", "r", "b"]),
        dq_2 = output_real("rad/s", "Joint 2 relative rate").with_initial_deps(&["dtheta_10", "dtheta_20"]),
        kinetic_energy = output_real("J", "Kinetic energy of all bodies"),

        // initial state (default: case 1 of docs/model.md §3)
        x_c0 = parameter_real("m", START.x_c0, "Initial base CM x"),
        y_c0 = parameter_real("m", START.y_c0, "Initial base CM y"),
        phi0 = parameter_real("rad", START.phi0, "Initial heading"),
        theta_R0 = parameter_real("rad", 0.0, "Initial right wheel angle"),
        theta_L0 = parameter_real("rad", 0.0, "Initial left wheel angle"),
        theta_10 = parameter_real("rad", START.theta_10, "Initial absolute angle of link 1"),
        theta_20 = parameter_real("rad", START.theta_20, "Initial absolute angle of link 2"),
        dtheta_R0 = parameter_real("rad/s", 0.0, "Initial right wheel rate"),
        dtheta_L0 = parameter_real("rad/s", 0.0, "Initial left wheel rate"),
        dtheta_10 = parameter_real("rad/s", 0.0, "Initial link 1 absolute rate"),
        dtheta_20 = parameter_real("rad/s", 0.0, "Initial link 2 absolute rate"),

        // built-in disturbance pulse on the end-effector (docs/model.md §2)
        F_dist_x = parameter_real("N", 0.0, "Disturbance force x, added to F_x during the pulse"),
        F_dist_y = parameter_real("N", 0.0, "Disturbance force y, added to F_y during the pulse"),
        t_dist = parameter_real("s", 0.0, "Start of the pulse: steps whose start time t_k >= t_dist"),
        T_dist = parameter_real("s", 0.0, "Duration of the pulse: steps with t_k < t_dist + T_dist").with_min(0.0),

        // numerics
        max_substep = parameter_real("s", nhwmm_robot::integrate::DEFAULT_MAX_SUBSTEP, "Longest internal Runge-Kutta (sixth-order) step; a communication step is split into equal substeps no longer than this (a bounded number per fmi2DoStep: docs/conventions.md)").with_min(MIN_SUBSTEP),
    }
}

/// The parameters of the initial coordinates `q` (docs/model.md §1.1), in order.
pub const INITIAL_COORDS: [fmi_layer::RealVar; 7] = [
    Var::x_c0,
    Var::y_c0,
    Var::phi0,
    Var::theta_R0,
    Var::theta_L0,
    Var::theta_10,
    Var::theta_20,
];

/// The parameters of the initial speeds `nu` (docs/model.md §1.1), in order.
pub const INITIAL_SPEEDS: [fmi_layer::RealVar; 4] = [
    Var::dtheta_R0,
    Var::dtheta_L0,
    Var::dtheta_10,
    Var::dtheta_20,
];

/// The shortest internal step `max_substep` may be: 1 µs, 1000 internal steps per
/// 1 ms communication step.
pub const MIN_SUBSTEP: f64 = 1e-6;

/// The most internal steps one `fmi2DoStep` may take; a longer step is refused at
/// once, so no call blocks the master for long (`cargo run --release -p nhwmm-plant
/// --example longest_step`, docs/conventions.md). At the default `max_substep`
/// (1 ms) it allows steps up to 20 s.
pub const MAX_SUBSTEPS_PER_CALL: f64 = 20_000.0;

/// Refuses a communication step `h` that needs `n` internal steps of at most
/// `max_substep` when `n` exceeds [`MAX_SUBSTEPS_PER_CALL`] (`what` names the steps
/// in the message: "internal" here, "MuJoCo" in NhwmmContactPlant).
pub fn check_substeps(h: f64, n: f64, max_substep: f64, what: &str) -> Result<(), String> {
    if n <= MAX_SUBSTEPS_PER_CALL {
        return Ok(());
    }
    Err(format!(
        "a step of h = {h} s needs {n:e} {what} steps of max_substep = {max_substep} s; at most {MAX_SUBSTEPS_PER_CALL} are taken per fmi2DoStep, so h may be at most {} s: split the step",
        MAX_SUBSTEPS_PER_CALL * max_substep
    ))
}

/// Value reference of the first physical parameter, declared after [`Var`]'s table.
pub const FIRST_PARAMETER: u32 = Var::COUNT;

/// Value reference of the first derivative, after the physical parameters.
pub const FIRST_DERIVATIVE: u32 = FIRST_PARAMETER + nhwmm_robot::params::PARAMETERS.len() as u32;

fmi_layer::variables! {
    /// The time derivatives of the 11 continuous states `(q, nu)` (Model Exchange,
    /// docs/model.md §2.1, Model Exchange), in the states' order ([`crate::plant`]'s `COORDS`, then
    /// `SPEEDS`); last in the declaration, after the physical parameters, so the
    /// value references of Co-Simulation are those from before Model Exchange.
    pub enum Der: FIRST_DERIVATIVE {
        der_x_c = derivative_real("m/s", "x_c", "Time derivative of x_c (the state x_c)"),
        der_y_c = derivative_real("m/s", "y_c", "Time derivative of y_c (the state y_c)"),
        der_phi = derivative_real("rad/s", "phi", "Time derivative of phi (the state phi)"),
        der_theta_R = derivative_real("rad/s", "theta_R", "Time derivative of theta_R (the state theta_R)"),
        der_theta_L = derivative_real("rad/s", "theta_L", "Time derivative of theta_L (the state theta_L)"),
        der_theta_1 = derivative_real("rad/s", "theta_1", "Time derivative of theta_1 (the state theta_1)"),
        der_theta_2 = derivative_real("rad/s", "theta_2", "Time derivative of theta_2 (the state theta_2)"),
        der_dtheta_R = derivative_real("rad/s2", "dtheta_R", "Time derivative of dtheta_R (the state dtheta_R)"),
        der_dtheta_L = derivative_real("rad/s2", "dtheta_L", "Time derivative of dtheta_L (the state dtheta_L)"),
        der_dtheta_1 = derivative_real("rad/s2", "dtheta_1", "Time derivative of dtheta_1 (the state dtheta_1)"),
        der_dtheta_2 = derivative_real("rad/s2", "dtheta_2", "Time derivative of dtheta_2 (the state dtheta_2)"),
    }
}

/// The whole declaration of NhwmmPlant: its own variables, then the robot's
/// physical parameters (paper Table I) shared with the controller.
pub fn model_info() -> ModelInfo {
    let mut variables = Var::declarations();
    variables.extend(fmu_common::parameter_declarations());
    variables.extend(Der::declarations());
    let mut info = fmu_common::model_info(
        "NhwmmPlant",
        "Nonholonomic wheeled mobile manipulator (two-wheeled base, two-link planar arm): projected reduced dynamics, White et al. (10), sixth-order Runge-Kutta with bounded internal steps",
        variables,
    );
    // FMI 2.0 §3: the same binary, the importer's solver on the reduced ODE
    let cs = info.capabilities;
    info.model_exchange = Some(model_description::MeCapabilities {
        completed_integrator_step_not_needed: true,
        can_not_use_memory_management_functions: cs.can_not_use_memory_management_functions,
        can_get_and_set_fmu_state: cs.can_get_and_set_fmu_state,
        can_serialize_fmu_state: cs.can_serialize_fmu_state,
        ..Default::default()
    });
    info
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declaration_is_valid_and_handles_match_positions() {
        Var::check_declaration(&model_info()).unwrap();
        Der::check_declaration(&model_info()).unwrap();
    }
}
