//! The sampled-data controller (docs/model.md §2): run-time state, one step. The state
//! derives serde, which is how the FMU saves it in its FMU state.
//!
//! `step(t_k, ...)` samples the measurements at `t_k`, evaluates the desired
//! trajectories at `t_k`, and returns torques to be held over `[t_k, t_k + h)`:
//! sensing -> impedance (20) -> null-space `eta_B` and `a0` (section IV) ->
//! decoupling (14)-(18) -> motor torques -> optional limits.
//! No allocation, no panics: a non-finite sample gives zero torques, NaN
//! estimates and `fault = true` and leaves the state untouched; a model that is
//! unusable at the estimated state (H not positive definite) or non-finite
//! torques give zero torques and `fault = true` too.

use crate::config::{measurement_is_finite, ControllerConfig, NullSpace};
use crate::decoupling::{generalized_command, motor_torques, LawInputs, TaskSpace};
use crate::impedance::{task_acceleration, ImpedanceGains};
use crate::null_space::{complete, wheel_acceleration, NullSpaceLaw};
use crate::sample_check::{SampleCheck, Verdict};
use crate::sensing::{Measurements, PoseSource, RateSource, Sensing};
use crate::traction::{wheel_acceleration_bound, wheel_caps, WheelRateGuard};
use crate::trajectory::{Case, Desired, Reference};
use nalgebra::Vector2;
use nhwmm_robot::dynamics::{actuate, friction_torques, ReducedDynamics};
use nhwmm_robot::kinematics::{angle_difference, q, relative_joint_angles};
use nhwmm_robot::{Coords, Kinematics, Speeds, Torques};

/// What one step returns (the FMU's outputs and some diagnostics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// motor torques `[tau_R, tau_L, tau_1, tau_2]`, held over `[t_k, t_k + h)`
    pub tau: Torques,
    /// desired end-effector position
    pub x_e_d: Vector2<f64>,
    /// desired look-ahead point position
    pub x_a_d: Vector2<f64>,
    /// end-effector position from the state estimate
    pub x_e_est: Vector2<f64>,
    /// look-ahead point position from the state estimate
    pub x_a_est: Vector2<f64>,
    /// which torque limit clipped `[tau_R, tau_L, tau_1, tau_2]`
    pub limit_active: [bool; 4],
    /// the damped inverse of `J_M` was used (arm near stretched/folded)
    pub arm_damped: bool,
    /// the damped task inertia was used (never with a physical model)
    pub task_damped: bool,
    /// torques were zeroed: non-finite measurement or unusable model at this state
    pub fault: bool,
    /// the encoder angles jumped (`sample_check`): the sample was not acted on, the
    /// torques are zero, the estimates NaN
    pub rejected: bool,
    /// a jump was confirmed: odometry and rate estimates started over at this sample
    pub restarted: bool,
    /// the controller's state estimate
    pub q: Coords,
    /// the controller's rate estimate
    pub nu: Speeds,
}

/// The controller: configuration plus its run-time state, plain data (`Copy`: the
/// FMI layer's backup of the model before each step is one copy).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Controller {
    config: ControllerConfig,
    case: Case,
    law: NullSpaceLaw,
    pose: PoseSource,
    rate: RateSource,
    sensing: Sensing,
    /// a jump of the encoder angles awaiting confirmation
    check: SampleCheck,
    /// the wheel rates the laws see, with `traction_limit`
    guard: WheelRateGuard,
    /// case 0: the last reference received (held when none arrives)
    held: Option<Reference>,
}

impl Controller {
    /// A controller for `config`, after [`ControllerConfig::validate`].
    pub fn new(config: ControllerConfig) -> Result<Self, String> {
        config.validate()?;
        let p = &config.model;
        let law = match config.null_space {
            NullSpace::Kinematic => NullSpaceLaw::Kinematic {
                k_pb: config.k_pb,
                k_vb: config.k_vb,
            },
            NullSpace::Dynamic => NullSpaceLaw::Dynamic {
                kp_b: config.kp_b,
                kv_b: config.kv_b,
            },
        };
        Ok(Self {
            case: config.case,
            pose: config.pose_source,
            rate: config.rate_source,
            sensing: Sensing::new(p, config.x_c0, config.y_c0, config.phi0),
            check: SampleCheck::default(),
            guard: WheelRateGuard::default(),
            held: None,
            law,
            config,
        })
    }

    /// The configuration it was built with.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// Back to the state right after [`Controller::new`].
    pub fn reset(&mut self) {
        let c = &self.config;
        self.sensing = Sensing::new(&c.model, c.x_c0, c.y_c0, c.phi0);
        self.check = SampleCheck::default();
        self.guard = WheelRateGuard::default();
        self.held = None;
    }

    /// The sample of initialization at `t_0` (the inputs a master set before
    /// `fmi2ExitInitializationMode`, or their starts): the controller's first sample,
    /// so the reference the first `fmi2DoStep`'s sample is checked against
    /// (`sample_check`). Returns its output (the FMU's initial outputs).
    pub fn prime(
        &mut self,
        t_0: f64,
        meas: &Measurements,
        reference_inputs: Option<&Reference>,
    ) -> ControlOutput {
        self.step(t_0, 0.0, meas, reference_inputs)
    }

    /// One sample at `t_k`. `_h` (the hold interval) is not needed by the law,
    /// which is evaluated at `t_k`; rates use the spacing of the sample times.
    /// `reference_inputs` is used only in case 0.
    pub fn step(
        &mut self,
        t_k: f64,
        h: f64,
        meas: &Measurements,
        reference_inputs: Option<&Reference>,
    ) -> ControlOutput {
        if !(t_k.is_finite() && measurement_is_finite(&self.config, meas)) {
            return self.fault_output();
        }
        let angles = [meas.theta_r, meas.theta_l, meas.q_1, meas.q_2];
        let verdict = self
            .check
            .check(self.sensing.rates.last_sample(), t_k, h, &angles);
        match verdict {
            Verdict::Accept => {}
            Verdict::Reject => return self.rejected_output(),
            Verdict::Restart => self.restart(meas),
        }
        // borrowed, not copied (the configuration is most of the controller's bytes)
        let c = &self.config;
        let p = &c.model;
        let (q, mut nu) = self
            .sensing
            .update(p, t_k, meas, self.pose, self.rate, c.rate_estimator);
        if c.traction_limit {
            guard_wheel_rates(c, &mut self.guard, t_k, &mut nu);
        }
        // one sin_cos per angle: the kinematics take phi, theta_1, theta_2, the
        // dynamics the link angles relative to the heading, by the difference formulas
        let heading = q[q::PHI].sin_cos();
        let links = (q[q::THETA_1].sin_cos(), q[q::THETA_2].sin_cos());
        let k = Kinematics::with_angles(p, &q, &nu, heading, links);
        let reference = reference_at(self.case, &mut self.held, t_k, reference_inputs, &k);
        let ee = &k.end_effector;

        // primary task (20)
        let gains = ImpedanceGains {
            kp: c.kp,
            kv: c.kv,
            k_f: c.k_f,
        };
        let u = task_acceleration(
            &gains,
            &reference.end_effector,
            &ee.pos,
            &(ee.jac * nu),
            &reference.force,
            &meas.force,
        );

        // secondary task (section IV), completed so that the wheels get exactly eta_B
        let nu_b = Vector2::new(nu[0], nu[1]);
        let eta_b = wheel_acceleration(
            &self.law,
            p,
            // (sin phi, cos phi), as the kinematics computed them from q[2]
            (k.base.e.y, k.base.e.x),
            k.base.omega,
            &nu_b,
            &k.look_ahead,
            &reference.look_ahead,
        );
        let (a0, arm_damped) = complete(p, &ee.jac, &eta_b, &(u - ee.bias));

        // decoupling (14)-(18)
        let dynamics = ReducedDynamics::at_link_angles(
            p,
            &nu,
            angle_difference(links.0, heading),
            angle_difference(links.1, heading),
        );
        let friction_g = actuate(p, &friction_torques(p, &nu));
        // zero torques and a fault unless H is usable and the torques are finite
        // (matched by reference: moving the task space out of the Option is a copy)
        let (tau, fault, task_damped) = match &TaskSpace::new(&dynamics.h, &ee.jac) {
            None => (Torques::zeros(), true, false),
            Some(ts) => {
                let law = LawInputs {
                    h: &dynamics.h,
                    c: &dynamics.c,
                    j: &ee.jac,
                    jdot_nu: &ee.bias,
                    force: &meas.force,
                    friction_g: &friction_g,
                };
                let tau = motor_torques(p, &generalized_command(ts, &law, &u, &a0));
                match tau.iter().all(|v| v.is_finite()) {
                    true => (tau, false, ts.damped),
                    false => (Torques::zeros(), true, ts.damped),
                }
            }
        };
        // one exit, the output built in place (no copy of it on the way out)
        let mut out = ControlOutput {
            tau,
            x_e_d: reference.end_effector.pos,
            x_a_d: reference.look_ahead.pos,
            x_e_est: ee.pos,
            x_a_est: k.look_ahead.pos,
            limit_active: [false; 4],
            arm_damped,
            task_damped,
            fault,
            rejected: false,
            restarted: verdict == Verdict::Restart,
            q,
            nu,
        };
        if !fault && c.traction_limit {
            let caps = wheel_caps(
                c,
                relative_joint_angles(&q),
                [nu[0], nu[1]],
                [tau[0], tau[1]],
            );
            clip(&mut out, [caps[0], caps[1], f64::INFINITY, f64::INFINITY]);
        }
        if !fault && c.limit_torque {
            clip(
                &mut out,
                [c.tau_max_w, c.tau_max_w, c.tau_max_1, c.tau_max_2],
            );
        }
        out
    }

    /// A sample not acted on (`sample_check`): zero torques, no estimates (NaN; the
    /// FMU keeps its previous outputs).
    fn rejected_output(&self) -> ControlOutput {
        ControlOutput {
            fault: false,
            rejected: true,
            ..self.fault_output()
        }
    }

    /// Sensing starts over from `meas` (a confirmed jump, `sample_check`).
    fn restart(&mut self, meas: &Measurements) {
        self.sensing.restart(meas);
        self.guard = WheelRateGuard::default();
    }

    fn fault_output(&self) -> ControlOutput {
        let (x, y, phi) = self.sensing.odometry.pose(&self.config.model);
        let q = Coords::from([x, y, phi, f64::NAN, f64::NAN, f64::NAN, f64::NAN]);
        let nan = Vector2::repeat(f64::NAN);
        ControlOutput {
            tau: Torques::zeros(),
            x_e_d: nan,
            x_a_d: nan,
            x_e_est: nan,
            x_a_est: nan,
            limit_active: [false; 4],
            arm_damped: false,
            task_damped: false,
            fault: true,
            rejected: false,
            restarted: false,
            q,
            nu: Speeds::repeat(f64::NAN),
        }
    }
}

/// Clips the torques of `out` to `max`, flagging each that was clipped (a flag, once
/// set by one limit, stays).
fn clip(out: &mut ControlOutput, max: [f64; 4]) {
    for ((tau, active), max) in out.tau.iter_mut().zip(&mut out.limit_active).zip(max) {
        let clipped = tau.clamp(-max, max);
        *active |= clipped != *tau;
        *tau = clipped;
    }
}

/// Bounds the wheel rates of `nu` by the traction's acceleration
/// (`traction::WheelRateGuard`), and the absolute link rates with them: they are the
/// measured relative rates plus the yaw rate the wheels give (`sensing`).
fn guard_wheel_rates(c: &ControllerConfig, guard: &mut WheelRateGuard, t: f64, nu: &mut Speeds) {
    let p = &c.model;
    let seen = guard.update(wheel_acceleration_bound(c), t, [nu[0], nu[1]]);
    let yaw_change = p.yaw_rate(seen[0] - nu[0], seen[1] - nu[1]);
    nu[0] = seen[0];
    nu[1] = seen[1];
    nu[2] += yaw_change;
    nu[3] += yaw_change;
}

/// The desired motion at `t`: the case's, or in case 0 the inputs (`held`: the last
/// reference received, kept when none arrives).
fn reference_at(
    case: Case,
    held: &mut Option<Reference>,
    t: f64,
    inputs: Option<&Reference>,
    k: &Kinematics,
) -> Reference {
    if let Some(mut r) = case.reference(t) {
        // the case fixes the motion; a desired force may still come from the inputs
        if let Some(i) = inputs {
            r.force = i.force;
        }
        return r;
    }
    // case 0: the inputs; without any yet, hold both points where they are
    let r = inputs.copied().or(*held).unwrap_or(Reference {
        end_effector: Desired::at_rest(k.end_effector.pos),
        look_ahead: Desired::at_rest(k.look_ahead.pos),
        force: Vector2::zeros(),
    });
    *held = Some(r);
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensing::moving_sample as moving;
    use nhwmm_robot::Params;

    fn ideal() -> ControllerConfig {
        ControllerConfig {
            pose_source: PoseSource::Inputs,
            rate_source: RateSource::Inputs,
            ..Default::default()
        }
    }

    #[test]
    fn stretched_and_folded_arm_give_finite_torques() {
        for q_2 in [0.0, 1e-12, 1e-6, -0.01, std::f64::consts::PI] {
            for ns in [NullSpace::Kinematic, NullSpace::Dynamic] {
                let mut ctrl = Controller::new(ControllerConfig {
                    null_space: ns,
                    ..ideal()
                })
                .unwrap();
                let out = ctrl.step(0.3, 1e-3, &moving(q_2), None);
                assert!(!out.fault && out.arm_damped, "q_2 = {q_2}");
                assert!(
                    out.tau.iter().all(|v| v.is_finite()),
                    "q_2 = {q_2}: {}",
                    out.tau
                );
                assert!(out.tau.norm() < 1e3, "q_2 = {q_2}: {}", out.tau);
            }
        }
    }

    #[test]
    fn non_finite_measurement_gives_zero_torque_and_keeps_state() {
        let mut ctrl = Controller::new(ControllerConfig::default()).unwrap();
        ctrl.step(0.0, 1e-3, &moving(1.0), None);
        let before = ctrl;
        let out = ctrl.step(
            1e-3,
            1e-3,
            &Measurements {
                theta_r: f64::NAN,
                ..moving(1.0)
            },
            None,
        );
        assert!(out.fault && out.tau == Torques::zeros());
        assert_eq!(ctrl, before);
        let out = ctrl.step(f64::NAN, 1e-3, &moving(1.0), None);
        assert!(out.fault && ctrl == before);
        // rate inputs are only checked when used
        let mut ideal_rates = Controller::new(ControllerConfig {
            rate_source: RateSource::Inputs,
            ..Default::default()
        })
        .unwrap();
        assert!(
            ideal_rates
                .step(
                    0.0,
                    1e-3,
                    &Measurements {
                        dq_2: f64::INFINITY,
                        ..moving(1.0)
                    },
                    None
                )
                .fault
        );
        assert!(
            !ctrl
                .step(
                    1e-3,
                    1e-3,
                    &Measurements {
                        dq_2: f64::INFINITY,
                        ..moving(1.0)
                    },
                    None
                )
                .fault
        );
    }

    #[test]
    fn non_physical_model_state_faults_instead_of_nan() {
        // a controller model with every mass and inertia zero but the base: H singular
        let model = Params {
            m_c: 1e-300,
            m_w: 0.0,
            m_1: 0.0,
            m_2: 0.0,
            i_w: 0.0,
            i_c: 0.0,
            i_1: 0.0,
            i_2: 0.0,
            ..Default::default()
        };
        let mut ctrl = Controller::new(ControllerConfig { model, ..ideal() }).unwrap();
        let out = ctrl.step(0.0, 1e-3, &moving(1.0), None);
        assert!(out.fault && out.tau == Torques::zeros(), "{out:?}");
    }

    /// Sampled data (docs/model.md §2): the torques at `t_k` use the sample at `t_k`
    /// and the desired trajectory at `t_k`.
    #[test]
    fn step_uses_the_current_sample_and_the_trajectory_at_t_k() {
        let mut a = Controller::new(ideal()).unwrap();
        let mut b = a;
        let t = 2.345;
        let out_a = a.step(t, 1e-3, &moving(1.0), None);
        let out_b = b.step(
            t,
            1e-3,
            &Measurements {
                dq_1: 0.7,
                ..moving(1.0)
            },
            None,
        );
        let r = Case::Line.reference(t).unwrap();
        assert_eq!(
            (out_a.x_e_d, out_a.x_a_d),
            (r.end_effector.pos, r.look_ahead.pos)
        );
        assert!(
            (out_a.tau - out_b.tau).norm() > 1e-3,
            "the current sample must act at once"
        );
    }

    #[test]
    fn case_0_with_case_1_references_matches_case_1() {
        let mut one = Controller::new(ideal()).unwrap();
        let mut zero = Controller::new(ControllerConfig {
            case: Case::FromInputs,
            ..ideal()
        })
        .unwrap();
        for k in 0..5 {
            let t = 0.4 + k as f64 * 1e-3;
            let m = moving(1.0 + 0.01 * k as f64);
            let r = Case::Line.reference(t).unwrap();
            let (a, b) = (
                one.step(t, 1e-3, &m, None),
                zero.step(t, 1e-3, &m, Some(&r)),
            );
            assert_eq!(a.tau, b.tau);
        }
        // without new inputs case 0 holds the last reference
        let held = zero.step(1.0, 1e-3, &moving(1.0), None);
        assert_eq!(
            held.x_e_d,
            Case::Line.reference(0.404).unwrap().end_effector.pos
        );
        // and before any, it holds the points where they are
        let mut fresh = Controller::new(ControllerConfig {
            case: Case::FromInputs,
            ..ideal()
        })
        .unwrap();
        let out = fresh.step(0.0, 1e-3, &moving(1.0), None);
        assert_eq!((out.x_e_d, out.x_a_d), (out.x_e_est, out.x_a_est));
    }

    #[test]
    fn torque_limits_clip_and_flag() {
        let cfg = ControllerConfig {
            limit_torque: true,
            tau_max_w: 1e-3,
            tau_max_1: 1e3,
            tau_max_2: 1e-3,
            ..ideal()
        };
        let mut free = Controller::new(ControllerConfig {
            limit_torque: false,
            ..cfg
        })
        .unwrap();
        let mut lim = Controller::new(cfg).unwrap();
        let m = moving(1.0);
        let (f, l) = (
            free.step(0.1, 1e-3, &m, None),
            lim.step(0.1, 1e-3, &m, None),
        );
        let max = [1e-3, 1e-3, 1e3, 1e-3];
        for (i, max) in max.into_iter().enumerate() {
            assert_eq!(l.limit_active[i], f.tau[i].abs() > max, "joint {i}");
            assert_eq!(l.tau[i], f.tau[i].clamp(-max, max));
        }
        assert!(l.limit_active[0] && !l.limit_active[2], "{:?}", f.tau);
        assert_eq!(f.limit_active, [false; 4]);
    }

    /// fmpy's first step: every input 0.0 (a stretched arm at the origin) after an
    /// initialization at the real pose. The sample is not acted on; the next one,
    /// which agrees with initialization's, is, as if the zeros had never come.
    #[test]
    fn zeros_before_the_first_real_sample_give_zero_torque() {
        let real = moving(-1.2);
        let mut fed = Controller::new(ideal()).unwrap();
        let mut clean = fed;
        fed.prime(0.0, &real, None);
        clean.prime(0.0, &real, None);
        let before = fed;
        let zeros = fed.step(0.0, 1e-3, &Measurements::default(), None);
        assert!(zeros.rejected && !zeros.fault && zeros.tau == Torques::zeros());
        assert_eq!(fed.sensing, before.sensing, "nothing learnt from it");
        let next = fed.step(1e-3, 1e-3, &real, None);
        assert!(!next.rejected && !next.restarted);
        assert_eq!(next.tau, clean.step(1e-3, 1e-3, &real, None).tau);
    }

    /// With `traction_limit` the wheel torques stay within `mu_hat N r` and are
    /// flagged; the arm's are untouched.
    #[test]
    fn the_traction_limit_caps_the_wheel_torques() {
        let cfg = ControllerConfig {
            traction_limit: true,
            mu_hat: 0.05,
            ..ideal()
        };
        let m = moving(1.0);
        let free = Controller::new(ideal()).unwrap().step(0.1, 1e-3, &m, None);
        let mut lim = Controller::new(cfg).unwrap();
        let out = lim.step(0.1, 1e-3, &m, None);
        let caps = crate::traction::wheel_caps(
            &cfg,
            relative_joint_angles(&out.q),
            [out.nu[0], out.nu[1]],
            [free.tau[0], free.tau[1]],
        );
        for i in 0..2 {
            assert!(out.tau[i].abs() <= caps[i] + 1e-12, "{} {caps:?}", out.tau);
            assert_eq!(out.limit_active[i], free.tau[i].abs() > caps[i]);
        }
        assert!(out.limit_active[0] || out.limit_active[1], "{}", free.tau);
        assert_eq!((out.tau[2], out.tau[3]), (free.tau[2], free.tau[3]));
    }

    /// Not an assertion: ns per step for the report (meaningful with `--release`).
    #[test]
    fn time_per_step() {
        for (name, cfg) in [
            ("encoders, dynamic", ControllerConfig::default()),
            (
                "ideal, kinematic",
                ControllerConfig {
                    null_space: NullSpace::Kinematic,
                    ..ideal()
                },
            ),
        ] {
            let mut ctrl = Controller::new(cfg).unwrap();
            let n = if cfg!(debug_assertions) {
                2_000
            } else {
                200_000
            };
            let start = std::time::Instant::now();
            let mut sink = 0.0;
            for k in 0..n {
                let t = k as f64 * 1e-3;
                let m = Measurements {
                    theta_r: 0.5 * t,
                    theta_l: 0.4 * t,
                    ..moving(1.0 + 1e-6 * k as f64)
                };
                sink += ctrl.step(t, 1e-3, &m, None).tau[0];
            }
            let ns = start.elapsed().as_nanos() as f64 / n as f64;
            println!("Controller::step ({name}): {ns:.0} ns/step (checksum {sink:.3e})");
        }
    }
}
