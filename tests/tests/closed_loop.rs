//! Closed-loop tests: NhwmmController against NhwmmPlant, both in process through
//! nhwmm-cosim's local backend (the fmi-layer instances, no shared library), wired
//! and started exactly as `nhwmm run` wires and starts the packaged FMUs
//! (`nhwmm_tools::master::system`: the case's start values, the ideal topology),
//! at the 1 ms step of docs/model.md §3, controller first and then plant, torques held over the
//! step (Gauss-Seidel, docs/model.md §2). The case-2 pulse is the plant's own
//! (`F_dist_*`, `t_dist`, `T_dist`). The whole-case runs are ignored in unoptimized
//! builds (minutes there, seconds optimized): use `--release`.

use nalgebra::{Vector2, Vector3};
use nhwmm_controller::config::NullSpace as Law;
use nhwmm_controller::fmu::ControllerFmu;
use nhwmm_controller::trajectory::{Case, Desired, Reference};
use nhwmm_controller::ControllerConfig;
use nhwmm_cosim::local::LocalSlave;
use nhwmm_cosim::{Algorithm, Master, Recorder};
use nhwmm_plant::plant::Plant;
use nhwmm_tools::coupling::{Boards, Role};
use nhwmm_tools::scenario::{self, NullSpace, Sensing, Variant};

const H: f64 = 1e-3;
const PLANT: &str = "NhwmmPlant";
const CONTROLLER: &str = "NhwmmController";

/// The plant's pose at `t`: `x_c, y_c, phi` and the absolute link angles.
#[derive(Clone, Copy)]
struct Pose {
    q: Vector3<f64>,
    theta_1: f64,
    theta_2: f64,
}

/// What the controller did at `t`.
#[derive(Clone, Copy, Debug)]
struct Output {
    tau: nalgebra::Vector4<f64>,
    /// the estimated `x_c, y_c, phi`
    q: Vector3<f64>,
    arm_damped: bool,
}

/// One sample: the plant state at `t` and what the controller did with it.
struct Sample {
    t: f64,
    plant: Pose,
    x_e: Vector2<f64>,
    x_a: Vector2<f64>,
    out: Output,
}

fn variant(case: Case, null_space: i32, sensing: Sensing, t_end: f64) -> Variant {
    let ns = if null_space == 1 {
        NullSpace::Kinematic
    } else {
        NullSpace::Dynamic
    };
    let case = scenario::Case::of(case.index()).expect("a case study");
    Variant {
        stop: t_end,
        ..Variant::new(case, ns, Boards::Ideal, sensing).expect("a valid variant")
    }
}

fn ideal_sensing(case: Case, null_space: i32, t_end: f64) -> Variant {
    variant(case, null_space, Sensing::Ideal, t_end)
}

fn encoders(case: Case, null_space: i32, t_end: f64) -> Variant {
    variant(case, null_space, Sensing::Encoders, t_end)
}

/// The variant's system with in-process models, initialized.
fn master(v: &Variant) -> Master {
    let (system, _) = nhwmm_tools::master::system(v, |role| {
        Ok(match role {
            Role::Controller => Box::new(LocalSlave::<ControllerFmu>::new(v.id(role))?),
            Role::Plant => Box::new(LocalSlave::<Plant>::new(v.id(role))?),
            Role::Gateway => unreachable!("ideal boards"),
        })
    })
    .expect("the ideal topology");
    let mut m = Master::new(system, Algorithm::GaussSeidel, H, v.stop, Recorder::all())
        .expect("a fixed-step master");
    m.initialize().expect("initialization");
    m
}

/// Runs `[0, t_end)` and returns every sample.
fn simulate(v: &Variant) -> Vec<Sample> {
    simulate_with(v, |_| None)
}

/// [`simulate`] with reference inputs (case 0), set before each controller step.
fn simulate_with(v: &Variant, reference: impl Fn(f64) -> Option<Reference>) -> Vec<Sample> {
    let mut m = master(v);
    let ctrl = m.system().find(CONTROLLER).unwrap();
    let ref_names = [
        "x_e_ref",
        "y_e_ref",
        "dx_e_ref",
        "dy_e_ref",
        "ddx_e_ref",
        "ddy_e_ref",
        "x_a_ref",
        "y_a_ref",
        "dx_a_ref",
        "dy_a_ref",
        "ddx_a_ref",
        "ddy_a_ref",
    ];
    let ref_vrs: Vec<u32> = {
        let s = m.system().slave(ctrl).unwrap();
        ref_names.iter().map(|n| s.vr(n).unwrap()).collect()
    };
    let n = m.steps();
    for k in 0..n {
        if let Some(r) = reference(k as f64 * H) {
            let (e, a) = (r.end_effector, r.look_ahead);
            let x = [
                e.pos.x, e.pos.y, e.vel.x, e.vel.y, e.acc.x, e.acc.y, a.pos.x, a.pos.y, a.vel.x,
                a.vel.y, a.acc.x, a.acc.y,
            ];
            let s = m.system_mut().slave_mut(ctrl).unwrap();
            s.set_reals(&ref_vrs, &x).unwrap();
        }
        m.step().unwrap();
    }
    let rec = m.recorder();
    let col = |fmu: &str, v: &str| {
        rec.column(&format!("{fmu}.{v}"))
            .unwrap_or_else(|| panic!("no column {fmu}.{v}"))
    };
    let p = |v| col(PLANT, v);
    let c = |v| col(CONTROLLER, v);
    let (xe, ye, xa, ya) = (p("x_e"), p("y_e"), p("x_a"), p("y_a"));
    let pose = [p("x_c"), p("y_c"), p("phi"), p("theta_1"), p("theta_2")];
    let tau = [c("tau_R"), c("tau_L"), c("tau_1"), c("tau_2")];
    let est = [c("x_c_est"), c("y_c_est"), c("phi_est")];
    let (damped, fault) = (c("arm_damped"), c("fault"));
    rec.rows()
        .take(n)
        .map(|r| {
            let tk = r[0];
            let out = Output {
                tau: nalgebra::Vector4::from_fn(|i, _| r[tau[i]]),
                q: Vector3::from_fn(|i, _| r[est[i]]),
                arm_damped: r[damped] != 0.0,
            };
            assert!(
                r[fault] == 0.0 && out.tau.iter().all(|v| v.is_finite()),
                "t = {tk}: {out:?}"
            );
            Sample {
                t: tk,
                plant: Pose {
                    q: Vector3::from_fn(|i, _| r[pose[i]]),
                    theta_1: r[pose[3]],
                    theta_2: r[pose[4]],
                },
                x_e: Vector2::new(r[xe], r[ye]),
                x_a: Vector2::new(r[xa], r[ya]),
                out,
            }
        })
        .collect()
}

/// `|sin q_2|` of the plant's arm (stretched or folded at 0).
fn sin_q2(s: &Sample) -> f64 {
    (s.plant.theta_2 - s.plant.theta_1).sin().abs()
}

fn max_over(samples: &[Sample], from: f64, f: impl Fn(&Sample) -> f64) -> f64 {
    samples
        .iter()
        .filter(|s| s.t >= from)
        .map(f)
        .fold(0.0, f64::max)
}

mod decoupling {
    use super::*;

    /// `e(t)` of `e'' + 2 w e' + w^2 e = 0` (critically damped, `Kp = w^2`, `Kv = 2 w`).
    fn critically_damped(e0: Vector2<f64>, de0: Vector2<f64>, w: f64, t: f64) -> Vector2<f64> {
        (e0 + (de0 + w * e0) * t) * (-w * t).exp()
    }

    /// The same error law with the feedback `a_k = -(Kv e'_k + Kp e_k)` held over
    /// each step: what a 1 ms zero-order hold does to an exact double integrator
    /// (valid where `x''^d = 0`, i.e. cases 1 and 2 on x, case 1 on y).
    fn zoh_error(
        e0: Vector2<f64>,
        de0: Vector2<f64>,
        kp: f64,
        kv: f64,
        n: usize,
    ) -> Vec<Vector2<f64>> {
        let (mut e, mut de) = (e0, de0);
        (0..n)
            .map(|_| {
                let now = e;
                let a = -(kv * de + kp * e);
                e += H * de + 0.5 * H * H * a;
                de += H * a;
                now
            })
            .collect()
    }

    /// Exact model, ideal sensing, no disturbance: `e'' + Kv e' + Kp e = 0` (21) from
    /// the initial error, for both null-space laws, in case 1 (0.11 m initial error)
    /// and case 3 (no initial position error, initial velocity error).
    ///
    /// Tolerance: the 1 ms hold applies `u(t_k)` over the whole step, which acts
    /// like a half-step delay in the feedback. [`zoh_error`] models exactly that
    /// and differs from the continuous solution by 1.9e-4 m in case 1 (measured);
    /// the simulation matches the ZOH model to ~2e-6 m (what remains: the
    /// configuration changing within a step under constant torques). Asserted:
    /// within 5e-4 m of the continuous law (2.6x the ZOH effect) and within
    /// 1e-5 m of the ZOH model.
    #[test]
    #[cfg_attr(
        debug_assertions,
        ignore = "whole-case closed-loop runs take minutes unoptimized: run with --release"
    )]
    fn end_effector_error_obeys_equation_21_for_both_null_space_laws() {
        for case in [Case::Line, Case::Circles] {
            let mut tracks = Vec::new();
            for ns in [1, 2] {
                let law = if ns == 1 {
                    Law::Kinematic
                } else {
                    Law::Dynamic
                };
                let cfg = ControllerConfig::for_case(case, law);
                let run = simulate(&ideal_sensing(case, ns, case.stop_time().unwrap()));
                let r0 = case.reference(0.0).unwrap().end_effector;
                let e0 = r0.pos - run[0].x_e;
                let de0 = r0.vel; // the robot starts at rest
                let w = cfg.kp.sqrt();
                assert_eq!(cfg.kv, 2.0 * w, "defaults are critically damped");
                let zoh = zoh_error(e0, de0, cfg.kp, cfg.kv, run.len());
                let err = |s: &Sample| case.reference(s.t).unwrap().end_effector.pos - s.x_e;
                let vs_analytic = max_over(&run, 0.0, |s| {
                    (err(s) - critically_damped(e0, de0, w, s.t)).norm()
                });
                let zoh_vs_analytic = run
                    .iter()
                    .zip(&zoh)
                    .map(|(s, z)| (z - critically_damped(e0, de0, w, s.t)).norm())
                    .fold(0.0, f64::max);
                let vs_zoh = run
                    .iter()
                    .zip(&zoh)
                    .map(|(s, z)| (err(s) - z).norm())
                    .fold(0.0, f64::max);
                println!(
                    "case {} null_space {ns}: |e0| = {:.4} m, |e0'| = {:.4} m/s, max |e - e_analytic| = {vs_analytic:.3e} m, \
                     ZOH model vs analytic {zoh_vs_analytic:.3e} m, sim vs ZOH model {vs_zoh:.3e} m, max |e| after 2 s {:.3e} m",
                    case.index(),
                    e0.norm(),
                    de0.norm(),
                    max_over(&run, 2.0, |s| err(s).norm())
                );
                assert!(
                    vs_analytic < 5e-4,
                    "case {case:?} null_space {ns}: {vs_analytic:.3e} m from (21)"
                );
                assert!(
                    vs_zoh < 1e-5,
                    "case {case:?} null_space {ns}: {vs_zoh:.3e} m from the ZOH model"
                );
                tracks.push(run);
            }
            // the task does not see the null-space law (section IV): same end-effector path
            let diff = tracks[0]
                .iter()
                .zip(&tracks[1])
                .map(|(a, b)| (a.x_e - b.x_e).norm())
                .fold(0.0, f64::max);
            let base = tracks[0]
                .iter()
                .zip(&tracks[1])
                .map(|(a, b)| (a.x_a - b.x_a).norm())
                .fold(0.0, f64::max);
            println!("case {}: max |x_e(kinematic) - x_e(dynamic)| = {diff:.3e} m while the bases differ by up to {base:.3e} m", case.index());
            assert!(diff < 5e-6, "case {case:?}: {diff:.3e} m");
            assert!(
                base > 1e-3,
                "the two null-space laws must actually move the base differently"
            );
        }
    }
}

mod null_space_task {
    use super::*;

    fn report(case: Case, ns: i32, sensing: &str, run: &[Sample]) {
        let la_err = |s: &Sample| (case.reference(s.t).unwrap().look_ahead.pos - s.x_a).norm();
        let ee_err = |s: &Sample| (case.reference(s.t).unwrap().end_effector.pos - s.x_e).norm();
        let windows: Vec<String> = (0..)
            .map(|i| 5.0 * i as f64)
            .take_while(|t| *t < run.len() as f64 * H)
            .map(|t0| {
                format!(
                    "{:.2e}",
                    run.iter()
                        .filter(|s| s.t >= t0 && s.t < t0 + 5.0)
                        .map(la_err)
                        .fold(0.0, f64::max)
                )
            })
            .collect();
        let peak_w = max_over(run, 0.0, |s| s.out.tau[0].abs().max(s.out.tau[1].abs()));
        let peak_a = max_over(run, 0.0, |s| s.out.tau[2].abs().max(s.out.tau[3].abs()));
        let min_sin_q2 = run.iter().map(sin_q2).fold(1.0, f64::min);
        assert!(
            run.iter().all(|s| !s.out.arm_damped),
            "the cases never need the damped arm inverse"
        );
        println!(
            "case {} ns {ns} {sensing}: min |sin q_2| {min_sin_q2:.3}, look-ahead |e0| {:.3e}, max per 5 s window [{}], end {:.2e}; ee max after 2 s {:.2e}; peak |tau| wheels {peak_w:.3}, arm {peak_a:.3}",
            case.index(),
            la_err(&run[0]),
            windows.join(", "),
            la_err(run.last().unwrap()),
            max_over(run, 2.0, ee_err),
        );
    }

    /// Look-ahead error against the plant's true look-ahead point.
    fn look_ahead_error(case: Case, s: &Sample) -> f64 {
        (case.reference(s.t).unwrap().look_ahead.pos - s.x_a).norm()
    }

    /// Cases 1 and 2 (the look-ahead trajectory is compatible with the end-effector's):
    /// after 15 s the look-ahead error is far below its initial 0.05 m, with the
    /// default encoder-based sensing (odometry, estimated rates).
    #[test]
    #[cfg_attr(
        debug_assertions,
        ignore = "whole-case closed-loop runs take minutes unoptimized: run with --release"
    )]
    fn look_ahead_converges_in_cases_1_and_2() {
        for case in [Case::Line, Case::Sinusoid] {
            for ns in [1, 2] {
                // case 2 carries its disturbance pulse, the plant's own (docs/model.md §3)
                let run = simulate(&encoders(case, ns, 20.0));
                report(case, ns, "encoders", &run);
                if case == Case::Sinusoid {
                    let before = max_over(&run, 5.0, |s| {
                        if s.t < 5.5 {
                            look_ahead_error(case, s)
                        } else {
                            0.0
                        }
                    });
                    let after = max_over(&run, 5.5, |s| {
                        if s.t < 10.0 {
                            look_ahead_error(case, s)
                        } else {
                            0.0
                        }
                    });
                    let ee = max_over(&run, 5.5, |s| {
                        (case.reference(s.t).unwrap().end_effector.pos - s.x_e).norm()
                    });
                    let settle = run
                        .iter()
                        .rev()
                        .find(|s| look_ahead_error(case, s) > 1e-4)
                        .map_or(0.0, |s| s.t);
                    println!(
                        "  disturbance: look-ahead max {before:.2e} m in [5, 5.5), {after:.2e} m in [5.5, 10); \
                         end-effector max {ee:.2e} m; look-ahead error last above 0.1 mm at t = {settle:.3} s"
                    );
                }
                let e0 = look_ahead_error(case, &run[0]);
                let late = max_over(&run, 15.0, |s| look_ahead_error(case, s));
                assert!((e0 - 0.05).abs() < 1e-12);
                assert!(
                    late < 2e-5,
                    "case {case:?}, null_space {ns}: {late:.3e} m after 15 s"
                );
            }
        }
    }

    /// Case 3: 0.15 m radial offset, converged within one traversal (20 s).
    #[test]
    #[cfg_attr(
        debug_assertions,
        ignore = "whole-case closed-loop runs take minutes unoptimized: run with --release"
    )]
    fn look_ahead_converges_within_one_circle_in_case_3() {
        for ns in [1, 2] {
            let run = simulate(&encoders(Case::Circles, ns, 40.0));
            report(Case::Circles, ns, "encoders", &run);
            let e0 = look_ahead_error(Case::Circles, &run[0]);
            let second_lap = max_over(&run, 20.0, |s| look_ahead_error(Case::Circles, s));
            assert!((e0 - 0.15).abs() < 1e-5, "{e0}");
            assert!(
                second_lap < 1e-6,
                "null_space {ns}: {second_lap:.3e} m over the second lap"
            );
        }
    }
}

mod odometry {
    use super::*;

    /// The controller's odometry (pose_source = 0) against the plant's pose, over a
    /// whole case, from the wheel angles alone.
    #[test]
    #[cfg_attr(
        debug_assertions,
        ignore = "whole-case closed-loop runs take minutes unoptimized: run with --release"
    )]
    fn odometry_reproduces_the_plant_pose_over_cases_1_and_3() {
        for case in [Case::Line, Case::Circles] {
            let run = simulate(&encoders(case, 2, case.stop_time().unwrap()));
            let pos = max_over(&run, 0.0, |s| {
                ((s.out.q - s.plant.q).fixed_rows::<2>(0)).norm()
            });
            let heading = max_over(&run, 0.0, |s| (s.out.q[2] - s.plant.q[2]).abs());
            let travelled: f64 = run
                .windows(2)
                .map(|w| (w[1].plant.q.fixed_rows::<2>(0) - w[0].plant.q.fixed_rows::<2>(0)).norm())
                .sum();
            let at = |t: f64| {
                let s = &run[(t / H) as usize];
                format!("{:.1e}", (s.out.q - s.plant.q).fixed_rows::<2>(0).norm())
            };
            let marks = [0.5, 1.0, 2.0, 5.0, 10.0, 19.9].map(at);
            println!(
                "odometry case {}: position error at 0.5, 1, 2, 5, 10, 19.9 s: {marks:?}",
                case.index()
            );
            println!("odometry case {}: max position error {pos:.2e} m over {travelled:.2} m travelled, max heading error {heading:.2e} rad", case.index());
            assert!(pos < 5e-8, "case {case:?}: {pos:.3e} m");
            assert!(heading < 1e-9, "case {case:?}: {heading:.3e} rad");
        }
    }
}

mod degraded {
    use super::*;

    /// Case 0: the end-effector is sent 1.0 m from the look-ahead point, which is
    /// held still: beyond the arm's reach (0.876 m), so the arm stretches (J_M
    /// singular) and the task can only be met by moving the base against the
    /// null-space task. Torques must stay finite; the task keeps priority.
    #[test]
    fn stretching_the_arm_keeps_torques_finite_and_the_task_first() {
        let mut v = ideal_sensing(Case::Line, 2, 6.0);
        v.overrides
            .push((Role::Controller, "case".into(), "0".into()));
        let (pa, pe0) = {
            let mut m = master(&v);
            let plant = m.system().find(PLANT).unwrap();
            let s = m.system_mut().slave_mut(plant).unwrap();
            let mut at =
                |x: &str, y: &str| Vector2::new(s.get_real(x).unwrap(), s.get_real(y).unwrap());
            (at("x_a", "y_a"), at("x_e", "y_e"))
        };
        let target = pa + 1.0 * (pe0 - pa).normalize();
        let reference = |t: f64| {
            // smooth 3 s move: s(t) = 3 t^2 / T^2 - 2 t^3 / T^3
            let tt = 3.0;
            let x = (t / tt).min(1.0);
            let (s, ds, dds) = if t < tt {
                (
                    3.0 * x * x - 2.0 * x * x * x,
                    (6.0 * x - 6.0 * x * x) / tt,
                    (6.0 - 12.0 * x) / (tt * tt),
                )
            } else {
                (1.0, 0.0, 0.0)
            };
            let d = target - pe0;
            Some(Reference {
                end_effector: Desired {
                    pos: pe0 + s * d,
                    vel: ds * d,
                    acc: dds * d,
                },
                look_ahead: Desired::at_rest(pa),
                force: Vector2::zeros(),
            })
        };
        let run = simulate_with(&v, reference);
        let damped = run.iter().filter(|s| s.out.arm_damped).count();
        let min_sin = run.iter().map(sin_q2).fold(1.0, f64::min);
        let ee = max_over(&run, 0.0, |s| {
            (reference(s.t).unwrap().end_effector.pos - s.x_e).norm()
        });
        let base_moved = (run.last().unwrap().x_a - pa).norm();
        let peak = max_over(&run, 0.0, |s| s.out.tau.abs().max());
        println!(
            "stretched arm: damped on {damped} of {} samples, min |sin q_2| {min_sin:.2e}, max end-effector error {ee:.2e} m, \
             look-ahead pushed {base_moved:.3} m, peak |tau| {peak:.2} N m",
            run.len()
        );
        assert!(damped > 0, "the arm must reach the damped zone");
        assert!(ee < 1e-3, "the task keeps priority: {ee:.3e} m");
        assert!(base_moved > 0.1, "the base gives way: {base_moved:.3} m");
    }
}
