//! The interface of NhwmmGateway (docs/model.md §2), declared once: the
//! modelDescription and the get/set dispatch are both generated from this table.

use crate::boards::BoardConfig;
use crate::gateway::Mode;
use model_description::ModelInfo;

/// The board constants' starts are [`BoardConfig::default`]'s.
fn b() -> BoardConfig {
    BoardConfig::default()
}

/// The relative joint angles `(q_1, q_2)` of case 1's initial pose (docs/model.md §3),
/// the plant's initial outputs by default: the angle inputs start there, so the
/// encoder outputs an importer reads before it has set any input (libcosim and Ecos
/// read every FMU's outputs in initialization mode before the first exchange) are
/// those of the robot's initial pose, not a folded arm at `q_2 = 0` that the
/// controller refuses.
fn initial_joint_angles() -> (f64, f64) {
    nhwmm_robot::kinematics::relative_joint_angles(&nhwmm_robot::cases::CASES[0].pose.state().q)
}

/// Log categories of this FMU beyond the standard ones (off unless debug logging).
pub const LOG_LINK: (&str, &str) = (
    "logLink",
    "Link events: handshake, rejected frames, resends, late answers",
);
pub const LOG_REAL_TIME: (&str, &str) = ("logRealTime", "Real-time pacing: every overrun");

fmi_layer::variables! {
    pub enum Var {
        // inputs: from the controller, and (emulated mode) from the plant
        tau_R_cmd = input_real("N.m", 0.0, "Torque command for the right wheel motor (controller output tau_R)"),
        tau_L_cmd = input_real("N.m", 0.0, "Torque command for the left wheel motor (controller output tau_L)"),
        tau_1_cmd = input_real("N.m", 0.0, "Torque command for the joint 1 motor (controller output tau_1)"),
        tau_2_cmd = input_real("N.m", 0.0, "Torque command for the joint 2 motor (controller output tau_2)"),
        theta_R = input_real("rad", 0.0, "True right wheel angle, from the plant (emulated mode; unused in link mode)"),
        theta_L = input_real("rad", 0.0, "True left wheel angle, from the plant (emulated mode; unused in link mode)"),
        q_1 = input_real("rad", initial_joint_angles().0, "True joint 1 relative angle, from the plant (emulated mode; unused in link mode); starts at case 1's initial pose"),
        q_2 = input_real("rad", initial_joint_angles().1, "True joint 2 relative angle, from the plant (emulated mode; unused in link mode); starts at case 1's initial pose"),

        // outputs, held over [t_k, t_k + h) after doStep(t_k)
        tau_R = output_real("N.m", "Torque the right wheel amplifier delivers (to the plant)"),
        tau_L = output_real("N.m", "Torque the left wheel amplifier delivers (to the plant)"),
        tau_1 = output_real("N.m", "Torque the joint 1 amplifier delivers (to the plant)"),
        tau_2 = output_real("N.m", "Torque the joint 2 amplifier delivers (to the plant)"),
        theta_R_enc = output_real("rad", "Right wheel angle as the encoder board reports it (to the controller)"),
        theta_L_enc = output_real("rad", "Left wheel angle as the encoder board reports it (to the controller)"),
        q_1_enc = output_real("rad", "Joint 1 angle as the encoder board reports it (to the controller)"),
        q_2_enc = output_real("rad", "Joint 2 angle as the encoder board reports it (to the controller)"),
        count_R = output_integer("Raw 32-bit encoder count, right wheel, as the board's counter holds it"),
        count_L = output_integer("Raw 32-bit encoder count, left wheel"),
        count_1 = output_integer("Raw 32-bit encoder count, joint 1"),
        count_2 = output_integer("Raw 32-bit encoder count, joint 2"),
        duty_R = output_integer("PWM duty code sent for the right wheel, -N..N"),
        duty_L = output_integer("PWM duty code sent for the left wheel, -N..N"),
        duty_1 = output_integer("PWM duty code sent for joint 1, -N..N"),
        duty_2 = output_integer("PWM duty code sent for joint 2, -N..N"),
        overruns = output_integer("Communication steps that ended after their wall-clock slot (real_time)"),
        frame_errors = output_integer("Received frames rejected: corrupted, truncated, duplicated, reordered (link mode)"),
        link_rtt = output_real("s", "Round trip of the last PWM command and its encoder report (link mode; 0 emulated)"),

        // parameters (docs/model.md §2)
        mode = parameter_integer(0, "0 = emulated boards (co-simulation with NhwmmPlant), 1 = boards over the byte link").with_min(f64::from(Mode::MIN)).with_max(f64::from(Mode::MAX)),
        link = parameter_string(crate::transport::DEFAULT_TCP, "Link mode: host:port (TCP) or a serial device path, e.g. the pty the board emulator prints (path@baud for a real port)"),
        k_t = parameter_real("N.m/A", b().k_t, "Motor torque constant").with_min(0.0),
        gear_w = parameter_real("", b().gear[0], "Gear ratio of each wheel motor").with_min(0.0),
        gear_1 = parameter_real("", b().gear[2], "Gear ratio of the joint 1 motor").with_min(0.0),
        gear_2 = parameter_real("", b().gear[3], "Gear ratio of the joint 2 motor").with_min(0.0),
        encoder_lines = parameter_integer(b().encoder_lines, "Encoder lines per motor turn (4 counts per line, quadrature)").with_min(1.0),
        pwm_bits = parameter_integer(b().pwm_bits, "PWM resolution: duty codes -N..N, N = 2^(pwm_bits-1) - 1").with_min(2.0).with_max(16.0),
        encoder_delay = parameter_integer(1, "Emulated mode: the encoder outputs are the sample this many communication steps old").with_min(0.0).with_max(100000.0),
        i_max = parameter_real("A", b().i_max, "Amplifier current at full duty").with_min(0.0),
        real_time = parameter_boolean(false, "Pace every fmi2DoStep to the wall clock at the communication step"),
        timeout = parameter_real("s", 0.1, "Link mode: the longest a handshake or a step waits for the boards").with_min(0.0),
        amp_bandwidth = parameter_real("rad/s", b().amp_bandwidth, "Emulated mode: current-loop bandwidth of the amplifiers (first-order lag); 0 = ideal").with_min(0.0),
        frame_log = parameter_string("", "Link mode: a file recording every frame sent and received; empty = none"),
        rt_priority = parameter_integer(crate::gateway::DEFAULT_RT_PRIORITY, "Link mode with real_time: SCHED_FIFO priority of the thread that steps, and the process's memory locked (best effort, logged once); 0 = normal scheduling").with_min(0.0).with_max(99.0),
        rt_cpu = parameter_integer(-1, "Link mode with real_time: pin the thread that steps to this CPU (best effort, logged once); -1 = any").with_min(-1.0),
        rt_spin = parameter_real("s", crate::realtime::DEFAULT_SPIN.as_secs_f64(), "With real_time: the stepping thread busy-waits, instead of sleeping, the last rt_spin before each slot opens and, in link mode over TCP, up to rt_spin for the boards' report (a sleeping thread wakes late); 0 = always sleep").with_min(0.0).with_max(crate::gateway::MAX_PACED_STEP),
    }
}

/// The whole declaration of NhwmmGateway.
pub fn model_info() -> ModelInfo {
    let mut info = fmu_common::model_info(
        "NhwmmGateway",
        "The NH-WMM prototype's encoder counter, PWM motor-controller and current-amplifier boards: emulated (co-simulation with NhwmmPlant) or reached over a byte link (TCP or serial, hardware or the board emulator)",
        Var::declarations(),
    );
    info.log_categories.push(LOG_LINK);
    info.log_categories.push(LOG_REAL_TIME);
    info
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declaration_is_valid_and_handles_match_positions() {
        Var::check_declaration(&model_info()).unwrap();
    }

    #[test]
    fn the_starts_read_back_as_the_default_boards() {
        let v = fmi_layer::Values::from_starts(&model_info());
        assert_eq!(crate::gateway::read_boards(&v), BoardConfig::default());
    }

    #[test]
    fn spec_names_exist() {
        let info = model_info();
        for name in [
            "tau_R_cmd",
            "tau_L_cmd",
            "tau_1_cmd",
            "tau_2_cmd",
            "theta_R",
            "theta_L",
            "q_1",
            "q_2",
            "tau_R",
            "tau_L",
            "tau_1",
            "tau_2",
            "theta_R_enc",
            "theta_L_enc",
            "q_1_enc",
            "q_2_enc",
            "count_R",
            "count_L",
            "count_1",
            "count_2",
            "duty_R",
            "duty_L",
            "duty_1",
            "duty_2",
            "overruns",
            "frame_errors",
            "mode",
            "link",
            "k_t",
            "gear_w",
            "gear_1",
            "gear_2",
            "encoder_lines",
            "pwm_bits",
            "encoder_delay",
            "i_max",
            "real_time",
            "timeout",
            "rt_priority",
            "rt_cpu",
            "rt_spin",
        ] {
            assert!(info.find(name).is_some(), "{name} missing");
        }
        let xml = info.to_xml().unwrap();
        assert!(xml.contains("logLink"));
    }
}
