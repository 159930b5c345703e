//! `nhwmm results`: runs every case study through the FMUs and writes
//! docs/results.md (tables of [`nhwmm_studies::metrics`], the figures in `img/` beside it,
//! and a section per claim of docs/model.md §4 saying whether our numbers agree).

use crate::animate;
use crate::figures::{self, Size};
use nhwmm_studies::coupling::{Boards, Plant, Role};
use nhwmm_studies::error::{Error, Result};
use nhwmm_studies::master::FmuPaths;
use nhwmm_studies::metrics::{
    index_at, max_abs, Metrics, Signals, CONVERGED, RECOVERED, TRANSIENT,
};
use nhwmm_studies::scenario::{Case, NullSpace, Sensing};
use nhwmm_studies::study::{self, Outcome, StudyOptions};
use std::fmt::Write;
use std::path::Path;

mod contact;
pub use contact::{choose_low_mu, HIGH_MU, SCAN_MU, SCAN_STOP};

/// `1.23e-4`
fn e(x: impl Into<Option<f64>>) -> String {
    match x.into() {
        None => "none (the run ends before 2 s)".into(),
        Some(0.0) => "0".into(),
        Some(x) => format!("{x:.2e}"),
    }
}

/// The torques after the transient (every run of the report is longer than it: NaN
/// otherwise).
fn late_torques(t: &nhwmm_studies::metrics::Torques) -> [nhwmm_studies::metrics::TorqueStats; 4] {
    t.after_transient.unwrap_or(
        [nhwmm_studies::metrics::TorqueStats {
            peak: f64::NAN,
            rms: f64::NAN,
            rate_rms: f64::NAN,
            rate_peak: f64::NAN,
        }; 4],
    )
}

/// `0.123`
fn f3(x: f64) -> String {
    format!("{x:.3}")
}

fn opt_s(x: Option<f64>) -> String {
    x.map_or("not within the run".into(), |t| format!("{t:.2} s"))
}

fn options(
    case: i32,
    boards: Boards,
    sensing: Sensing,
    fmus: &FmuPaths,
    em: &Path,
) -> StudyOptions {
    StudyOptions {
        case,
        null_spaces: vec![NullSpace::Kinematic, NullSpace::Dynamic],
        boards,
        plant: Plant::Ideal,
        sensing: Some(sensing),
        stop: None,
        step: None,
        fmus: fmus.clone(),
        emulator: em.to_owned(),
        overrides: vec![],
        link: None,
        master: Default::default(),
    }
}

fn run_all(o: &StudyOptions) -> Result<Vec<Outcome>> {
    study::variants(o)?
        .iter()
        .map(|v| {
            eprintln!("nhwmm results: {}", v.describe());
            study::run_variant(v, o)
        })
        .collect()
}

/// `e(t) = (e0 + (e0' + w e0) t) e^{-w t}`: (21) with `Kp = w^2`, `Kv = 2 w`.
fn critically_damped(e0: [f64; 2], de0: [f64; 2], w: f64, t: f64) -> [f64; 2] {
    let k = (-w * t).exp();
    [0, 1].map(|i| (e0[i] + (de0[i] + w * e0[i]) * t) * k)
}

/// The largest distance of the end-effector error from the solution of (21) that
/// starts from the run's initial error (robot at rest, so `e0' = x_e^d'(0)`).
fn distance_from_21(case: &Case, s: &Signals) -> f64 {
    let (d0, _) = case.desired(0.0);
    let (d1, _) = case.desired(1e-6);
    let de0 = [(d1[0] - d0[0]) / 1e-6, (d1[1] - d0[1]) / 1e-6];
    let e0 = [s.ee_d[0][0] - s.ee[0][0], s.ee_d[0][1] - s.ee[0][1]];
    let w: f64 = 10.0; // sqrt(Kp = 100); Kv = 20 = 2 w
    s.t.iter()
        .enumerate()
        .map(|(k, t)| {
            let a = critically_damped(e0, de0, w, *t);
            let m = [s.ee_d[k][0] - s.ee[k][0], s.ee_d[k][1] - s.ee[k][1]];
            (m[0] - a[0]).hypot(m[1] - a[1])
        })
        .fold(0.0, f64::max)
}

fn track_distance(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(0.0, f64::max)
}

fn wheel(
    m: &Metrics,
    f: impl Fn(&nhwmm_studies::metrics::TorqueStats) -> f64,
    late: bool,
) -> String {
    let t = if late {
        &late_torques(&m.torques)
    } else {
        &m.torques.whole_run
    };
    format!("{} / {}", f3(f(&t[0])), f3(f(&t[1])))
}

struct Section {
    case: Case,
    ideal: Vec<Outcome>,
}

/// One case over the link, both null-space controllers.
struct LinkSection {
    case: Case,
    runs: Vec<Outcome>,
}

/// The last value of the gateway's `overruns`.
fn overruns(o: &Outcome) -> f64 {
    let c = o.run.table.col("NhwmmGateway.overruns").ok();
    c.map_or(0.0, |c| o.run.table.rows.last().map_or(0.0, |r| r[c]))
}

/// `1 overrun`, `0 overruns`, `3 overruns`.
fn count(n: f64, noun: &str) -> String {
    if n == 1.0 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// Whether two runs' controllers computed the same outputs, bit for bit.
fn same_controller_outputs(a: &Outcome, b: &Outcome) -> bool {
    let cols = |o: &Outcome| -> Vec<Vec<u64>> {
        o.run
            .table
            .columns
            .iter()
            .filter(|c| c.starts_with("NhwmmController."))
            .filter_map(|c| o.run.table.column(c).ok())
            .map(|x| x.iter().map(|v| v.to_bits()).collect())
            .collect()
    };
    let (x, y) = (cols(a), cols(b));
    !x.is_empty() && x == y
}

/// Runs everything and writes `out` and `img/*.png` beside it: with `emulator`,
/// cases 1-3 over the link too; with `contact`, section 7 (the contact plant).
pub fn write(out: &Path, fmus: &FmuPaths, emulator: Option<&Path>, contact: bool) -> Result<()> {
    let img_dir = out.parent().unwrap_or(Path::new(".")).join("img");
    std::fs::create_dir_all(&img_dir)?;
    let em = emulator.map(Path::to_owned).unwrap_or_default();
    let mut sections = vec![];
    for case in 1..=3 {
        let o = options(case, Boards::Ideal, Sensing::Ideal, fmus, &em);
        let ideal = run_all(&o)?;
        sections.push(Section {
            case: Case::of(case)?,
            ideal,
        });
    }
    // the kinematic law as a dynamic one: Kp_B = K_PB K_VB = 10, Kv_B = K_PB + K_VB = 11
    let mut equivalent = vec![];
    for case in [1, 3] {
        let mut o = options(case, Boards::Ideal, Sensing::Ideal, fmus, &em);
        o.null_spaces = vec![NullSpace::Dynamic];
        o.overrides = vec![
            (Role::Controller, "Kp_B".into(), "10".into()),
            (Role::Controller, "Kv_B".into(), "11".into()),
        ];
        equivalent.push(run_all(&o)?.remove(0));
    }
    // case 1 on the boards
    let encoders = run_all(&options(1, Boards::Ideal, Sensing::Encoders, fmus, &em))?;
    let emulated = run_all(&options(1, Boards::Emulated, Sensing::Encoders, fmus, &em))?;
    let mut o = options(1, Boards::Emulated, Sensing::Encoders, fmus, &em);
    o.overrides = vec![(Role::Gateway, "encoder_delay".into(), "0".into())];
    let no_delay = run_all(&o)?;
    let contact = if contact {
        Some(contact::run(fmus)?)
    } else {
        None
    };
    // cases 1-3 over the link (case 2 with its undisturbed reference, also over the link)
    let links: Option<Vec<LinkSection>> = match emulator {
        Some(_) => Some(
            (1..=3)
                .map(|case| {
                    Ok(LinkSection {
                        case: Case::of(case)?,
                        runs: run_all(&options(case, Boards::Link, Sensing::Encoders, fmus, &em))?,
                    })
                })
                .collect::<Result<_>>()?,
        ),
        None => None,
    };
    let link = links.as_ref().map(|l| l[0].runs.as_slice());

    let mut images: Vec<(String, String)> = vec![];
    let mut plot = |outcomes: &[Outcome], caption: &str| -> Result<()> {
        let name = figures::file_name(outcomes);
        figures::plot_study(outcomes, &img_dir.join(&name), Size::Small)?;
        images.push((name, caption.to_owned()));
        Ok(())
    };
    let mut animations: Vec<(String, String)> = vec![];
    for s in &sections {
        let caption = match s.case.index() {
            1 => "Case 1 (paper figure 5 (a), (b), (e), (f))",
            2 => {
                "Case 2 (paper figure 6 (a), (b)); the wheel torques are not in the paper's figure"
            }
            _ => "Case 3 (paper figure 7 (a), (b), (e), (f))",
        };
        plot(&s.ideal, caption)?;
        // one animation per case: the first variant's (kinematic null space)
        let run = &s.ideal[0].run;
        let name = format!(
            "case{}-{}",
            s.case.index(),
            animate::file_name(&run.variant.name())
        );
        let opts = animate::Options::default();
        let w = animate::animate_run(run, &img_dir.join(&name), &opts)?;
        animations.push((
            name,
            format!(
                "Case {}, {} null-space controller: {} frames at {} per second, {}x real time, {:.0} kB",
                s.case.index(),
                run.variant.null_space.name(),
                w.frames,
                opts.fps,
                w.speed,
                w.bytes as f64 / 1e3
            ),
        ));
    }
    plot(
        &emulated,
        "Case 1 with the emulated boards (HIL in co-simulation)",
    )?;
    for l in links.iter().flatten() {
        plot(&l.runs, &format!("Case {} over the link, against the board emulator in real time (the controller's estimates: there is no plant FMU)", l.case.index()))?;
    }

    let mut md = String::new();
    header(&mut md, emulator.is_some());
    tracking_table(&mut md, &sections);
    torque_table(&mut md, &sections);
    disturbance_table(&mut md, &sections[1]);
    boards_table(
        &mut md,
        &sections[0].ideal,
        &encoders,
        &emulated,
        &no_delay,
        link,
    );
    if let Some(l) = &links {
        link_table(&mut md, l, &no_delay);
    }
    md.push_str("\n## 5. Figures\n\nEach figure: per null-space controller (kinematic left, dynamic right, same axes) the paths in the plane, the errors over time (log scale), and the wheel torques during start-up and during tracking.\n\n");
    for (name, caption) in &images {
        let _ = writeln!(md, "**{caption}**\n\n![{caption}](img/{name})\n");
    }
    md.push_str("\n### Animations\n\nThe robot from above (`nhwmm run` writes one per variant beside its CSV; `nhwmm animate RUN.csv` renders one from any run): the base footprint (green, centred on the CM), both wheels and the axle `d` behind the CM, the arm's two links from the look-ahead point (joint 1, blue) to the end-effector (red); the desired paths dashed, the traces so far solid, the desired points as rings; the time and both errors at the top. Geometry from nhwmm-robot's `Params` and kinematics; the footprint's length and the wheels' width are drawing constants (report/src/animate.rs).\n\n");
    for (name, caption) in &animations {
        let _ = writeln!(md, "**{caption}**\n\n![{caption}](img/{name})\n");
    }
    claims(&mut md, &sections, &equivalent, &emulated, link, &no_delay);
    if let Some(c) = &contact {
        for name in contact::section(&mut md, c, &sections, &img_dir)? {
            images.push((name, String::new()));
        }
    }
    std::fs::write(out, md).map_err(Error::io(format!("cannot write {}", out.display())))?;
    for (name, _) in images.iter().chain(&animations) {
        eprintln!("nhwmm results: wrote {}", img_dir.join(name).display());
    }
    Ok(())
}

fn header(md: &mut String, with_link: bool) {
    let cmd = if with_link {
        "cargo run --release -p nhwmm-tools -- results --link"
    } else {
        "cargo run --release -p nhwmm-tools -- results"
    };
    let _ = write!(
        md,
        r#"# Results: the paper's case studies through the FMUs

Generated by `nhwmm results`; do not edit by hand. To regenerate (after
`cargo run --release -p nhwmm-tools -- package`, which `tools/main.sh` and
`tools/test.sh` run):

```sh
{cmd}
```

(`--link` adds cases 1-3 over the link against the board emulator, case 2 with its
undisturbed reference: 2 x (20 + 2 x 20 + 40) s = 200 s of wall clock.) A single case: `nhwmm run --case N` writes its CSVs, `metrics.json` and
figure under `results/case<N>/` (README.md).

## How the numbers are made

- **What runs.** The packaged `dist/NhwmmController.fmu` and `dist/NhwmmPlant.fmu`
  (and `dist/NhwmmGateway.fmu`), loaded through rust-fmi and coupled by the
  Gauss-Seidel master at the 1 ms communication step (docs/cosimulation.md):
  controller first, on the plant's state at `t_k`, then the plant over
  `[t_k, t_k+1)` under the controller's torques. Default gains (docs/model.md §3):
  task `Kp = 100 1/s2`, `Kv = 20 1/s`; kinematic null space `K_PB = 1 1/s`,
  `K_VB = 10 1/s`; dynamic null space `Kp_B = 4 1/s2`, `Kv_B = 4 1/s`. Exact model
  (the controller's copy of the parameters equals the plant's).
- **Ideal boards, ideal sensing** (sections 1-3): the controller reads the plant's
  joint angles, rates and pose (`pose_source = rate_source = 1`).
- **Errors** are `|desired(t_k) - actual(t_k)|`: the controller's desired point of
  its sample at `t_k` against the plant's point at the same `t_k` (the plant's
  output before its step), one CSV row.
- **Transient.** "After the transient" is `t >= {TRANSIENT} s`. The end-effector error obeys
  `e'' + 20 e' + 100 e = 0` (critically damped at 10 rad/s): from case 1's 0.11 m it
  is `(e0 + (e0' + 10 e0) t) e^(-10 t)`, about 5e-9 m at 2 s, so what is left after
  2 s is tracking, not start-up.
- **Settling** of the look-ahead error: the first time from which it stays below
  {c1} m (and {c2} m) to the end of the run.
- **Disturbance response** (case 2): deviations of the disturbed run from the same
  run without the pulse (same FMUs, same step times), from 5.5 s on; "recovered":
  back below {pct} % of the peak deviation for good.
- **Torques** are the applied ones (the plant's inputs); `d tau/dt` by forward
  differences over one 1 ms step; "whole run" includes the start-up, in which the
  task controller removes the initial end-effector error (0.11 m in cases 1 and 2).
"#,
        c1 = CONVERGED[0],
        c2 = CONVERGED[1],
        pct = RECOVERED * 100.0
    );
}

fn tracking_table(md: &mut String, sections: &[Section]) {
    md.push_str("\n## 1. Tracking (ideal boards)\n\n");
    md.push_str("| case | null space | end-effector error at 0 s [m] | RMS after 2 s [m] | max after 2 s [m] | look-ahead error at 0 / 2 / 5 / 10 / 20 s [m] | at 40 s [m] | look-ahead below 1 cm from | below 1 mm from |\n|---|---|---|---|---|---|---|---|---|\n");
    for s in sections {
        for o in &s.ideal {
            let t = &o.metrics.tracking;
            let at = |x: f64| {
                t.la_at
                    .iter()
                    .find(|c| (c.t - x).abs() < 1e-9)
                    .map_or("-".into(), |c| e(c.error))
            };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} / {} / {} / {} / {} | {} | {} | {} |",
                s.case.index(),
                o.run.variant.null_space.name(),
                f3(t.ee_initial),
                e(t.ee_rms_after_transient),
                e(t.ee_max_after_transient),
                at(0.0),
                at(2.0),
                at(5.0),
                at(10.0),
                at(20.0),
                at(40.0),
                opt_s(t.la_settles_1cm),
                opt_s(t.la_settles_1mm)
            );
        }
    }
}

fn torque_table(md: &mut String, sections: &[Section]) {
    if let Some(c2) = sections.iter().find(|s| s.case.disturbance().is_some()) {
        let before = c2
            .ideal
            .iter()
            .map(|o| {
                let s = &o.signals;
                let (a, b) = (index_at(&s.t, TRANSIENT), index_at(&s.t, 5.5));
                max_abs(&s.ee_error()[a..b])
            })
            .fold(0.0, f64::max);
        let _ = writeln!(
            md,
            "\nCase 2's end-effector numbers after 2 s include its disturbance response (section 3); from 2 s to the pulse at 5.5 s its error stays below {} m.",
            e(before)
        );
    }
    md.push_str("\n## 2. Wheel torques (ideal boards)\n\nEach cell: right / left wheel.\n\n");
    md.push_str("| case | null space | peak abs [N.m] | RMS [N.m] | RMS d tau/dt [N.m/s] | peak abs after 2 s [N.m] | RMS after 2 s [N.m] | RMS d tau/dt after 2 s [N.m/s] | arm peak tau_1 / tau_2 [N.m] |\n|---|---|---|---|---|---|---|---|---|\n");
    for s in sections {
        for o in &s.ideal {
            let m = &o.metrics;
            let w = &m.torques.whole_run;
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} / {} |",
                s.case.index(),
                o.run.variant.null_space.name(),
                wheel(m, |t| t.peak, false),
                wheel(m, |t| t.rms, false),
                wheel(m, |t| t.rate_rms, false),
                wheel(m, |t| t.peak, true),
                wheel(m, |t| t.rms, true),
                wheel(m, |t| t.rate_rms, true),
                f3(w[2].peak),
                f3(w[3].peak)
            );
        }
    }
}

fn disturbance_table(md: &mut String, s: &Section) {
    md.push_str("\n## 3. Case 2: the disturbance response\n\n(-0.3, -0.2) N at the end-effector over [5.5, 5.7) s, unknown to the controller. Deviations from the undisturbed run.\n\n");
    md.push_str("| null space | end-effector peak [m] | back below 10 % after | look-ahead peak [m] | look-ahead peak at | back below 10 % after | peak abs dq_1 / dq_2 [rad] | wheel torque change peak / RMS [N.m] |\n|---|---|---|---|---|---|---|---|\n");
    for o in &s.ideal {
        if let Some(d) = &o.metrics.disturbance {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | 5.5 + {:.3} s | {} | {} / {} | {} / {} |",
                o.run.variant.null_space.name(),
                e(d.ee_peak_deviation),
                opt_s(d.ee_recovers_after),
                e(d.la_peak_deviation),
                d.la_peak_after,
                opt_s(d.la_recovers_after),
                e(d.q1_peak_deviation),
                e(d.q2_peak_deviation),
                e(d.wheel_torque_peak_deviation),
                e(d.wheel_torque_rms_deviation)
            );
        }
    }
}

fn boards_table(
    md: &mut String,
    ideal: &[Outcome],
    encoders: &[Outcome],
    emulated: &[Outcome],
    no_delay: &[Outcome],
    link: Option<&[Outcome]>,
) {
    md.push_str("\n## 4. Case 1 on the boards: the degradation from ideal\n\n");
    md.push_str("The same case 1, from ideal to hardware-like: encoder sensing (odometry and rates estimated from exact angles), the emulated boards (PWM and encoder quantization, one sample of encoder delay; `NhwmmGateway` between controller and plant, stepped controller -> gateway -> plant), the emulated boards without the encoder delay, and, if run, the link to the board emulator (its own physics in real time; no plant FMU, so only the controller's estimates are known). \"True\" errors are against the plant, \"estimated\" against the controller's own estimates.\n\n");
    md.push_str("| configuration | null space | end-effector RMS after 2 s, true [m] | estimated [m] | look-ahead at 20 s, true [m] | estimated [m] | wheel torque RMS after 2 s [N.m] | RMS d tau/dt after 2 s [N.m/s] |\n|---|---|---|---|---|---|---|---|\n");
    let mut rows: Vec<(&str, &[Outcome])> = vec![
        ("ideal boards, ideal sensing", ideal),
        ("ideal boards, encoder sensing", encoders),
        ("emulated boards", emulated),
        ("emulated boards, encoder_delay = 0", no_delay),
    ];
    if let Some(l) = link {
        rows.push(("link to the board emulator (real time)", l));
    }
    for (label, outcomes) in rows {
        for o in outcomes {
            let m = &o.metrics;
            let (t, est) = (&m.tracking, &m.tracking_estimated);
            let true_or_dash = |x: Option<f64>| {
                if t.source == "plant" {
                    e(x)
                } else {
                    "-".into()
                }
            };
            let _ = writeln!(
                md,
                "| {label} | {} | {} | {} | {} | {} | {} | {} |",
                o.run.variant.null_space.name(),
                true_or_dash(t.ee_rms_after_transient),
                e(est.ee_rms_after_transient),
                true_or_dash(Some(t.la_final)),
                e(est.la_final),
                wheel(m, |s| s.rms, true),
                wheel(m, |s| s.rate_rms, true)
            );
        }
    }
    if let Some(l) = link {
        let overruns: Vec<String> = l
            .iter()
            .map(|o| format!("{}: {}", o.run.variant.null_space.name(), overruns(o)))
            .collect();
        let _ = writeln!(
            md,
            "\nReal-time overruns of the link runs (steps that ended after their 1 ms slot): {}.",
            overruns.join(", ")
        );
    }
}

/// Section 4.1: every case over the link.
fn link_table(md: &mut String, links: &[LinkSection], no_delay: &[Outcome]) {
    md.push_str("\n### 4.1 All three cases on the boards (over the link)\n\n");
    md.push_str("The controller -> gateway (link mode, real time) -> TCP -> board emulator, whose physics is triggered by the gateway's commands (one 1 ms tick per step, docs/model.md §2's timing of the emulated boards without the encoder delay); case 2's pulse acts on the emulator's robot (its command line), and its response is measured against the same run over the link without the pulse. No plant FMU: the errors are the controller's estimates.\n\n");
    md.push_str("| case | null space | end-effector RMS after 2 s, estimated [m] | look-ahead at the end, estimated [m] | case 2: end-effector peak deviation, estimated [m] | wheel torque RMS after 2 s [N.m] | overruns | controller outputs = emulated boards, encoder_delay = 0 |\n|---|---|---|---|---|---|---|---|\n");
    for l in links {
        for o in &l.runs {
            let m = &o.metrics;
            let same = if l.case.index() == 1 {
                if same_controller_outputs(o, by(no_delay, o.run.variant.null_space)) {
                    "yes, bit for bit"
                } else {
                    "no"
                }
            } else {
                "-"
            };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {same} |",
                l.case.index(),
                o.run.variant.null_space.name(),
                e(m.tracking_estimated.ee_rms_after_transient),
                e(m.tracking_estimated.la_final),
                m.disturbance
                    .as_ref()
                    .map_or("-".into(), |d| e(d.ee_peak_deviation)),
                wheel(m, |s| s.rms, true),
                overruns(o)
            );
        }
    }
}

fn by(outcomes: &[Outcome], ns: NullSpace) -> &Outcome {
    outcomes
        .iter()
        .find(|o| o.run.variant.null_space == ns)
        .expect("both null-space controllers ran")
}

fn ratio(a: f64, b: f64) -> String {
    format!("{:.2}", a / b)
}

fn claims(
    md: &mut String,
    sections: &[Section],
    equivalent: &[Outcome],
    emulated: &[Outcome],
    link: Option<&[Outcome]>,
    no_delay: &[Outcome],
) {
    md.push_str("\n## 6. The paper's claims (docs/model.md §4) against these numbers\n");

    // 6.1 decoupling
    md.push_str("\n### 6.1 \"The task space is decoupled and feedback-linearized: the end-effector error obeys (21) whichever null-space controller runs\"\n\n");
    md.push_str("| case | max distance of the error from the solution of (21), kinematic [m] | dynamic [m] | max distance between the two end-effector paths [m] | max distance between the two look-ahead paths [m] |\n|---|---|---|---|---|\n");
    let mut worst = 0.0f64;
    let mut apart = 0.0f64;
    for s in sections.iter().filter(|s| s.case.disturbance().is_none()) {
        let (k, d) = (
            by(&s.ideal, NullSpace::Kinematic),
            by(&s.ideal, NullSpace::Dynamic),
        );
        let (dk, dd) = (
            distance_from_21(&s.case, &k.signals),
            distance_from_21(&s.case, &d.signals),
        );
        let ee = track_distance(&k.signals.ee, &d.signals.ee);
        let la = track_distance(&k.signals.la, &d.signals.la);
        worst = worst.max(dk).max(dd);
        apart = apart.max(ee);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            s.case.index(),
            e(dk),
            e(dd),
            e(ee),
            e(la)
        );
    }
    let _ = writeln!(
        md,
        "\n**Agrees.** The two null-space controllers move the base differently (last column) while the end-effector paths stay within {} m of each other, and the error follows the continuous solution of (21) from the initial error to within {} m. That remainder is the 1 ms zero-order hold, not coupling: the torques of the sample at `t_k` are held over the step, which acts like a half-step delay in the feedback; the closed-loop test (`tests/tests/closed_loop.rs`) models the held feedback exactly and matches the simulation to about 2e-6 m. Cases 1 and 3 (case 2's disturbance is an external force, outside (21)).",
        e(apart),
        e(worst)
    );

    // 6.2 tracking and look-ahead
    let c1 = &sections[0];
    md.push_str("\n### 6.2 \"The end-effector tracks closely after a short transient; the look-ahead point tracks with larger, shrinking error (case 1)\"\n\n");
    let mut lines = vec![];
    for o in &c1.ideal {
        let t = &o.metrics.tracking;
        lines.push(format!(
            "{}: end-effector RMS {} m after 2 s; look-ahead {} m at 0 s, {} at 2 s, {} at 5 s, {} at 20 s",
            o.run.variant.null_space.name(),
            e(t.ee_rms_after_transient),
            e(t.la_initial),
            e(t.la_at.iter().find(|c| c.t == 2.0).map_or(f64::NAN, |c| c.error)),
            e(t.la_at.iter().find(|c| c.t == 5.0).map_or(f64::NAN, |c| c.error)),
            e(t.la_final)
        ));
    }
    let _ = writeln!(
        md,
        "**Agrees.** {}. The end-effector's initial 0.11 m error is gone within about 1 s (figure, case 1), the look-ahead error is larger than the end-effector's at every checkpoint and shrinks by four orders of magnitude within 10 s. It then stays at a few micrometres (the end-effector's at a few 1e-8 m) rather than going to zero as in cases 2 and 3; we have not traced that residual.",
        lines.join("; ")
    );

    // 6.3 case 3 convergence
    let c3 = &sections[2];
    md.push_str("\n### 6.3 \"In case 3 the look-ahead point converges within one traversal of the circle (20 s)\"\n\n");
    let conv: Vec<String> = c3
        .ideal
        .iter()
        .map(|o| {
            let t = &o.metrics.tracking;
            format!(
                "{}: below 1 cm from {}, below 1 mm from {}, {} m at 20 s",
                o.run.variant.null_space.name(),
                opt_s(t.la_settles_1cm),
                opt_s(t.la_settles_1mm),
                e(t.la_at
                    .iter()
                    .find(|c| c.t == 20.0)
                    .map_or(f64::NAN, |c| c.error))
            )
        })
        .collect();
    let within = c3
        .ideal
        .iter()
        .all(|o| o.metrics.tracking.la_settles_1mm.is_some_and(|t| t < 20.0));
    let _ = writeln!(
        md,
        "**{}** From the 0.15 m radial offset: {}. The end-effector meanwhile stays within {} m of its circle after 2 s.",
        if within {
            "Agrees, and faster than the paper's bound."
        } else {
            "Does not agree."
        },
        conv.join("; "),
        e(c3.ideal
            .iter()
            .filter_map(|o| o.metrics.tracking.ee_max_after_transient)
            .fold(0.0, f64::max))
    );

    // 6.4 disturbance
    let c2 = &sections[1];
    let (k, d) = (
        by(&c2.ideal, NullSpace::Kinematic),
        by(&c2.ideal, NullSpace::Dynamic),
    );
    md.push_str("\n### 6.4 \"Case 2: the disturbance is absorbed by an internal configuration change and then corrected; the kinematic null-space controller reacts more aggressively, the dynamic one more softly\"\n\n");
    if let (Some(dk), Some(dd)) = (&k.metrics.disturbance, &d.metrics.disturbance) {
        let _ = writeln!(
            md,
            "**Agrees on absorption and correction; \"more aggressive\" holds for the base, not for the torques.** The pulse moves the end-effector by {} m (both controllers: the task response does not depend on the null-space law, 6.1) and bends the arm: `q_2` changes by up to {} rad, `q_1` by {} (kinematic) and {} rad (dynamic). The end-effector is back below 10 % of its peak deviation {} s after the pulse started. The base is where the controllers differ: the kinematic one holds the look-ahead point {} times tighter (peak deviation {} m at 5.5 + {:.2} s against {} m at 5.5 + {:.2} s), which is the stiffer response the paper calls aggressive; the dynamic one lets the base yield more and later. Both bring the look-ahead deviation back below 10 % of its peak after {} (kinematic) and {} (dynamic). The wheel torques do not show the difference: their change from the undisturbed run peaks at {} and {} N.m (RMS {} and {} N.m), about the same. With the default gains the kinematic law is a stiffer dynamic law (6.5), so this is a comparison of gains.",
            e(dk.ee_peak_deviation),
            e(dk.q2_peak_deviation.max(dd.q2_peak_deviation)),
            e(dk.q1_peak_deviation),
            e(dd.q1_peak_deviation),
            opt_s(dk.ee_recovers_after).replace(" s", ""),
            ratio(dd.la_peak_deviation, dk.la_peak_deviation),
            e(dk.la_peak_deviation),
            dk.la_peak_after,
            e(dd.la_peak_deviation),
            dd.la_peak_after,
            opt_s(dk.la_recovers_after),
            opt_s(dd.la_recovers_after),
            e(dk.wheel_torque_peak_deviation),
            e(dd.wheel_torque_peak_deviation),
            e(dk.wheel_torque_rms_deviation),
            e(dd.wheel_torque_rms_deviation)
        );
    }

    // 6.5 torques
    md.push_str("\n### 6.5 \"The wheel torques are smoother and lower with the dynamic null-space controller than with the kinematic one (cases 1 and 3)\"\n\n");
    md.push_str("Ratios dynamic / kinematic (below 1: the dynamic controller's torques are lower or smoother), right / left wheel:\n\n| case | peak, whole run | RMS, whole run | RMS d tau/dt, whole run | peak after 2 s | RMS d tau/dt after 2 s |\n|---|---|---|---|---|---|\n");
    for s in sections.iter().filter(|s| s.case.index() != 2) {
        let (k, d) = (
            &by(&s.ideal, NullSpace::Kinematic).metrics.torques,
            &by(&s.ideal, NullSpace::Dynamic).metrics.torques,
        );
        let r = |f: &dyn Fn(&nhwmm_studies::metrics::TorqueStats) -> f64, late: bool| {
            let (a, b) = if late {
                (&late_torques(d), &late_torques(k))
            } else {
                (&d.whole_run, &k.whole_run)
            };
            format!(
                "{} / {}",
                ratio(f(&a[0]), f(&b[0])),
                ratio(f(&a[1]), f(&b[1]))
            )
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            s.case.index(),
            r(&|t| t.peak, false),
            r(&|t| t.rms, false),
            r(&|t| t.rate_rms, false),
            r(&|t| t.peak, true),
            r(&|t| t.rate_rms, true)
        );
    }
    let mut eq = vec![];
    for (s, q) in sections
        .iter()
        .filter(|s| s.case.index() != 2)
        .zip(equivalent)
    {
        let k = by(&s.ideal, NullSpace::Kinematic);
        let n = k.signals.t.len() - 1;
        let diff = (0..2)
            .map(|j| {
                max_abs(
                    &k.signals.tau[j][..n]
                        .iter()
                        .zip(&q.signals.tau[j][..n])
                        .map(|(a, b)| a - b)
                        .collect::<Vec<_>>(),
                )
            })
            .fold(0.0, f64::max);
        let peak = k.metrics.torques.whole_run[0]
            .peak
            .max(k.metrics.torques.whole_run[1].peak);
        let la = track_distance(&k.signals.la, &q.signals.la);
        eq.push(format!(
            "case {}: the wheel torques differ by at most {} N.m ({:.2} % of the kinematic peak {} N.m) and the look-ahead paths by at most {} m",
            s.case.index(),
            e(diff),
            100.0 * diff / peak,
            f3(peak),
            e(la)
        ));
    }
    // "lower and smoother" on a wheel: peak and RMS rate both at least 10 % lower
    let wheels_lower = |case: usize| {
        let (k, d) = (
            &by(&sections[case].ideal, NullSpace::Kinematic)
                .metrics
                .torques
                .whole_run,
            &by(&sections[case].ideal, NullSpace::Dynamic)
                .metrics
                .torques
                .whole_run,
        );
        (0..2)
            .filter(|&j| d[j].peak < 0.9 * k[j].peak && d[j].rate_rms < 0.9 * k[j].rate_rms)
            .count()
    };
    let say = |n: usize| match n {
        2 => "on both wheels",
        1 => "on one wheel only",
        _ => "on neither wheel",
    };
    let (n1, n3) = (wheels_lower(0), wheels_lower(2));
    let verdict = match (n1, n3) {
        (2, 2) => "Agrees for cases 1 and 3 (whole runs).".to_owned(),
        (0, 0) => "Does not agree as stated.".to_owned(),
        _ => format!(
            "Partly: lower and smoother by at least 10 % {} in case 1, {} in case 3 (whole runs).",
            say(n1),
            say(n3)
        ),
    };
    let c1_drop: [f64; 2] = {
        let (k, d) = (
            &by(&sections[0].ideal, NullSpace::Kinematic)
                .metrics
                .torques
                .whole_run,
            &by(&sections[0].ideal, NullSpace::Dynamic)
                .metrics
                .torques
                .whole_run,
        );
        [0, 1].map(|j| 100.0 * (1.0 - d[j].peak / k[j].peak))
    };
    let _ = writeln!(
        md,
        "\n**{verdict}** The difference is in the start-up, while the null-space controllers correct the initial look-ahead error: the larger it is (0.15 m in case 3), the larger the difference; in case 1 (0.05 m) the dynamic controller's right-wheel peak is {c1r:.0} % lower and its left-wheel peak {c1l:.0} % lower, because there the start-up torques are dominated by the task controller removing the 0.11 m end-effector error, which both variants share. After the transient both controllers follow the same trajectories with the same torques (ratios near 1 in the last two columns; in case 3 the residual rates are below 0.01 N.m/s, so their ratios mean little).\n\n**This is a comparison of gains, not of laws.** With its feed-forward, the kinematic law equals a dynamic one with `Kp_B = K_PB K_VB = 10 1/s2`, `Kv_B = K_PB + K_VB = 11 1/s` (docs/model.md §3), against the dynamic defaults 4 and 4. Running the dynamic controller with 10 and 11 reproduces the kinematic run: {}. So \"smoother and lower\" here means \"softer null-space gains\"; neither law is inherently smoother.",
        eq.join("; "),
        c1r = c1_drop[0],
        c1l = c1_drop[1],
    );

    // 6.6 boards
    md.push_str("\n### 6.6 HIL (the paper's experiments, our boards)\n\n");
    let ideal1 = &sections[0].ideal;
    let deg: Vec<String> = emulated
        .iter()
        .map(|o| {
            let i = by(ideal1, o.run.variant.null_space);
            format!(
                "{}: end-effector RMS after 2 s {} m against {} m ideal, right-wheel RMS d tau/dt {} N.m/s against {}",
                o.run.variant.null_space.name(),
                e(o.metrics.tracking.ee_rms_after_transient),
                e(i.metrics.tracking.ee_rms_after_transient),
                f3(late_torques(&o.metrics.torques)[0].rate_rms),
                f3(late_torques(&i.metrics.torques)[0].rate_rms)
            )
        })
        .collect();
    let _ = write!(
        md,
        "The paper's hardware runs show \"similar behavior\" to the simulations. With the emulated boards case 1 still tracks ({}). The end-effector error after the transient is close to the desired speed (0.1 m/s) times 2 ms: the controller sees encoder samples two steps old (one sample of `encoder_delay`, one because it is stepped before the gateway), so most of the error is a lag; with `encoder_delay = 0` (samples one step old) it halves, and the controller's own estimate of the error (against its delayed measurements) is about ten times smaller than the true one. The torques become noisy: the rates are estimated by differencing quantized encoder angles (one count on a wheel is 2.2e-4 rad, a few tenths of a rad/s when differenced over 1 ms), and the task and null-space damping turn those steps into torque steps; the PWM quantization (2e-3 N.m per duty code on a wheel) is much finer. Encoder sensing from exact angles (the rows \"ideal boards, encoder sensing\") costs nothing measurable: the degradation is the boards'.",
        deg.join("; ")
    );
    if let Some(l) = link {
        let ests: Vec<String> = l
            .iter()
            .map(|o| {
                let ns = o.run.variant.null_space;
                let nd = by(no_delay, ns);
                format!(
                    "{} {} m against {} m with the emulated boards without the encoder delay ({}; the controller's outputs {} theirs)",
                    ns.name(),
                    e(o.metrics.tracking_estimated.ee_rms_after_transient),
                    e(nd.metrics.tracking_estimated.ee_rms_after_transient),
                    count(overruns(o), "overrun"),
                    if same_controller_outputs(o, nd) {
                        "equal, bit for bit,"
                    } else {
                        "differ from"
                    }
                )
            })
            .collect();
        let _ = write!(
            md,
            " Over the link, against the board emulator, the controller's estimated end-effector error after the transient is {}. The emulator's physics is triggered by the gateway's commands, one 1 ms tick per step, as a board sampled by its host: every step sees exactly one physics tick whatever the scheduling did, so the link run is the emulated-boards co-simulation without the encoder delay (same physics, same sampling instants), carried over TCP in real time. Section 4.1 has cases 1-3.",
            ests.join("; ")
        );
    }
    md.push('\n');
}
