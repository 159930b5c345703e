//! docs/results.md section 7: the case studies on the contact plant
//! (NhwmmContactPlant, MuJoCo) against the ideal plant: a scan of the friction
//! coefficient on case 1's start-up to find where the wheels slip, then cases 1-3
//! with both null-space laws at high friction and at the low friction the scan
//! found, their tracking, their slip, and the figures that show it.

use super::{e, f3, opt_s, track_distance, Section};
use crate::figures::{self, Size};
use nhwmm_studies::coupling::{Boards, Plant, Role};
use nhwmm_studies::error::Result;
use nhwmm_studies::master::FmuPaths;
use nhwmm_studies::scenario::{NullSpace, Sensing};
use nhwmm_studies::study::{self, Outcome, StudyOptions};
use std::fmt::Write;
use std::path::Path;

/// The high friction of the study (the issue's, and the contact plant's default).
pub const HIGH_MU: f64 = 2.0;
/// The friction coefficients scanned on case 1's start-up, high to low.
pub const SCAN_MU: [f64; 8] = [HIGH_MU, 1.8, 1.6, 1.4, 1.2, 1.0, 0.5, 0.1];
/// The scan's stop time [s]: case 1's start-up, where the wheel torques peak.
pub const SCAN_STOP: f64 = 3.0;

/// The options of a study on the contact plant at friction `mu`.
fn options(case: i32, mu: f64, fmus: &FmuPaths, stop: Option<f64>) -> StudyOptions {
    StudyOptions {
        case,
        null_spaces: vec![NullSpace::Kinematic, NullSpace::Dynamic],
        boards: Boards::Ideal,
        plant: Plant::Contact,
        sensing: Some(Sensing::Ideal),
        stop,
        step: None,
        fmus: fmus.clone(),
        emulator: Default::default(),
        overrides: vec![(Role::Plant, "mu".into(), mu.to_string())],
        link: None,
        master: Default::default(),
    }
}

/// `o` with the controller's torque limits on (`limit_torque`: the amplifiers'
/// saturation, docs/model.md).
fn limited(mut o: StudyOptions) -> StudyOptions {
    o.overrides
        .push((Role::Controller, "limit_torque".into(), "true".into()));
    o
}

/// The friction coefficients of the scan with the traction limit, high to low, down
/// to the 0.1.
pub const TRACTION_MU: [f64; 6] = [HIGH_MU, 1.0, 0.5, 0.3, 0.2, 0.1];

/// `o` (at friction `mu`) with the controller's traction limit on at `mu_hat = mu`,
/// and the amplifiers' limits (docs/contact.md §6).
fn traction_limited(o: StudyOptions, mu: f64) -> StudyOptions {
    let mut o = limited(o);
    o.overrides.extend([
        (Role::Controller, "traction_limit".into(), "true".into()),
        (Role::Controller, "mu_hat".into(), mu.to_string()),
    ]);
    o
}

/// Both laws' runs of one study: those that ran to the stop time, and those the
/// contact plant refused part-way (`fmi2Error`: MuJoCo diverged), with the error.
pub struct Group {
    /// the runs that finished
    pub ok: Vec<Outcome>,
    /// the runs that did not: the law and the error's text
    pub failed: Vec<(NullSpace, String)>,
}

impl Group {
    fn ok(&self, ns: NullSpace) -> Option<&Outcome> {
        self.ok.iter().find(|o| o.run.variant.null_space == ns)
    }

    fn failure(&self, ns: NullSpace) -> Option<&str> {
        self.failed
            .iter()
            .find(|(n, _)| *n == ns)
            .map(|(_, m)| m.as_str())
    }

    /// The law's wheels slipped, or its run diverged.
    fn loses_grip(&self, ns: NullSpace) -> bool {
        self.failure(ns).is_some() || self.ok(ns).is_some_and(slips)
    }
}

/// Runs both laws of `o`, keeping a run the plant refuses as a result.
fn try_all(o: &StudyOptions) -> Result<Group> {
    let mut g = Group {
        ok: vec![],
        failed: vec![],
    };
    for v in study::variants(o)? {
        eprintln!("nhwmm results: {}", v.describe());
        match study::run_variant(&v, o) {
            Ok(r) => g.ok.push(r),
            Err(e) => {
                let text = format!("{e:#}");
                // "... returned Error: fmi2DoStep at t = ..., h = ...: MuJoCo warning ...: <what>; <advice>"
                let short = text
                    .split_once("returned Error: ")
                    .map_or(text.as_str(), |(_, m)| m)
                    .split(';')
                    .next()
                    .unwrap_or_default()
                    .to_owned();
                eprintln!("nhwmm results: failed: {short}");
                g.failed.push((v.null_space, short));
            }
        }
    }
    Ok(g)
}

/// The runs of section 7.
pub struct ContactStudy {
    /// case 1's start-up at each of [`SCAN_MU`]: (mu, both laws)
    pub scan: Vec<(f64, Group)>,
    /// the same with the controller's torque limits on ([`limited`])
    pub scan_limited: Vec<(f64, Group)>,
    /// case 1's start-up at each of [`TRACTION_MU`] with the traction limit too
    /// ([`traction_limited`])
    pub scan_traction: Vec<(f64, Group)>,
    /// the low friction chosen from the scan ([`choose_low_mu`])
    pub low_mu: f64,
    /// cases 1-3 at [`HIGH_MU`] and at `low_mu`: (mu, per case both laws)
    pub cases: Vec<(f64, Vec<Group>)>,
}

fn slips(o: &Outcome) -> bool {
    o.metrics
        .slip
        .as_ref()
        .is_some_and(|s| s.slipping_steps > 0)
}

/// The low friction of the study from the scan's `(mu, kinematic law loses grip,
/// dynamic law loses grip)` (slips or diverges), high to low, below [`HIGH_MU`] (the
/// other friction of 7.2): the highest `mu` at which the kinematic law slips and the
/// dynamic one does not (where the torque claim would matter), else the highest at
/// which either slips, else the lowest scanned.
pub fn choose_low_mu(scan: &[(f64, bool, bool)]) -> f64 {
    let scan: Vec<_> = scan.iter().filter(|(mu, ..)| *mu < HIGH_MU).collect();
    scan.iter()
        .find(|(_, k, d)| *k && !*d)
        .or_else(|| scan.iter().find(|(_, k, d)| *k || *d))
        .or(scan.last())
        .map_or(SCAN_MU[SCAN_MU.len() - 1], |(mu, ..)| *mu)
}

fn slip_table(scan: &[(f64, Group)]) -> Vec<(f64, bool, bool)> {
    scan.iter()
        .map(|(mu, g)| {
            (
                *mu,
                g.loses_grip(NullSpace::Kinematic),
                g.loses_grip(NullSpace::Dynamic),
            )
        })
        .collect()
}

/// Runs the scans and the cases (about 60 runs of the contact plant).
pub fn run(fmus: &FmuPaths) -> Result<ContactStudy> {
    let (mut scan, mut scan_limited) = (vec![], vec![]);
    for mu in SCAN_MU {
        let o = options(1, mu, fmus, Some(SCAN_STOP));
        scan.push((mu, try_all(&o)?));
        scan_limited.push((mu, try_all(&limited(o))?));
    }
    let mut scan_traction = vec![];
    for mu in TRACTION_MU {
        let o = options(1, mu, fmus, Some(SCAN_STOP));
        scan_traction.push((mu, try_all(&traction_limited(o, mu))?));
    }
    let low_mu = choose_low_mu(&slip_table(&scan));
    let mut cases = vec![];
    for mu in [HIGH_MU, low_mu] {
        let mut per_case = vec![];
        for case in 1..=3 {
            per_case.push(try_all(&options(case, mu, fmus, None))?);
        }
        cases.push((mu, per_case));
    }
    Ok(ContactStudy {
        scan,
        scan_limited,
        scan_traction,
        low_mu,
        cases,
    })
}

/// The highest mu of a scan (high to low) at which law `ns` loses grip.
fn first_losing(scan: &[(f64, Group)], ns: NullSpace) -> Option<f64> {
    scan.iter()
        .find(|(_, g)| g.loses_grip(ns))
        .map(|(mu, _)| *mu)
}

/// The end-effector RMS error after the transient above which a run has lost the
/// path [m] (the contact plant at high friction tracks to about 1e-6 m).
const OFF_PATH: f64 = 1e-4;

/// The highest mu of a scan (high to low) at which law `ns` loses the path: its run
/// diverged or its end-effector RMS error after the transient exceeds [`OFF_PATH`].
fn first_off_path(scan: &[(f64, Group)], ns: NullSpace) -> Option<f64> {
    scan.iter()
        .find(|(_, g)| {
            g.failure(ns).is_some()
                || g.ok(ns).is_some_and(|o| {
                    let e = o.metrics.tracking.ee_rms_after_transient;
                    e.is_none_or(|e| e.is_nan() || e > OFF_PATH)
                })
        })
        .map(|(mu, _)| *mu)
}

/// The rows of a scan: mu, law, end-effector RMS over the scan, the slip cells.
fn scan_table(md: &mut String, scan: &[(f64, Group)]) {
    let _ = writeln!(
        md,
        "| mu | null space | end-effector RMS 2-{SCAN_STOP} s [m] | slipping rows | first slip | peak slip speed R / L [m/s] | min normal force R / L [N] | peak wheel torque R / L [N.m] |\n|---|---|---|---|---|---|---|---|"
    );
    for (mu, g) in scan {
        for ns in [NullSpace::Kinematic, NullSpace::Dynamic] {
            let _ = writeln!(
                md,
                "| {mu} | {} | {} |",
                ns.name(),
                law_cells(g, ns, 1, |o| e(o.metrics.tracking.ee_rms_after_transient))
            );
        }
    }
}

fn slip_cells(o: &Outcome) -> String {
    match &o.metrics.slip {
        Some(s) => format!(
            "{} | {} | {} / {} | {} / {}",
            s.slipping_steps,
            s.first_slip.map_or("-".into(), |t| format!("{t:.3} s")),
            e(s.max_slip_velocity[0]),
            e(s.max_slip_velocity[1]),
            f3(s.min_normal_force[0]),
            f3(s.min_normal_force[1])
        ),
        None => "- | - | - | -".into(),
    }
}

fn peak_wheels(o: &Outcome) -> String {
    let w = &o.metrics.torques.whole_run;
    format!("{} / {}", f3(w[0].peak), f3(w[1].peak))
}

/// The cells of one law's row: its slip and torques, or the plant's refusal.
/// `tracking` gives `n` cells.
fn law_cells(g: &Group, ns: NullSpace, n: usize, tracking: impl Fn(&Outcome) -> String) -> String {
    let blank = " |".repeat(n + 4);
    match (g.ok(ns), g.failure(ns)) {
        (Some(o), _) => format!("{} | {} | {}", tracking(o), slip_cells(o), peak_wheels(o)),
        (None, Some(m)) => format!("**run refused by the plant**: {m}{blank}"),
        (None, None) => format!("not run{blank}"),
    }
}

/// Writes section 7 into `md` and its figures into `img_dir`; `ideal` are the
/// ideal-plant sections of cases 1-3.
pub fn section(
    md: &mut String,
    study: &ContactStudy,
    ideal: &[Section],
    img_dir: &Path,
) -> Result<Vec<String>> {
    use NullSpace::{Dynamic, Kinematic};
    let mut written = vec![];
    let low = study.low_mu;
    let runs = (study.scan.len() + study.scan_limited.len() + study.scan_traction.len()) * 2
        + study.cases.iter().map(|(_, c)| c.len() * 2).sum::<usize>();
    md.push_str("\n## 7. The contact plant: wheels on frictional contacts\n\n");
    let _ = writeln!(
        md,
        "The same case studies with `dist/NhwmmContactPlant.fmu` as the robot (`nhwmm run --case N --plant contact --set NhwmmContactPlant.mu=MU`): MuJoCo, each wheel a rigid sphere of radius `r` on the ground (MuJoCo's normal contact) with a tyre that obeys Coulomb's law with coefficient `mu` at its contact point (docs/contact.md §1 \"Tyre\"), the caster without rolling resistance (its default), the FMU's default contact stiffness and MuJoCo step; everything else (controller, gains, ideal boards and sensing, the Gauss-Seidel master) as in sections 1-3. The controller still assumes the ideal model. A row \"slips\" when the plant's `slipping` output is set (a wheel's slip speed `slip_R` or `slip_L`, the horizontal speed of its material point at the contact, above the plant's `slip_tol`, 0.01 m/s by default); normal forces are `N_R`, `N_L` (those of the last MuJoCo step) from the first step on (the robot starts exactly touching the ground, unloaded) (docs/contact.md). A run the plant refuses part-way (MuJoCo diverged: `fmi2Error`, docs/contact.md §3) is a result too: the table gives the plant's message. Without torque limits the controller, which assumes rolling wheels, raises the torque of a slipping wheel step after step through its rate feedback; it stops acting on a sample in which a wheel spun faster than 100 rad/s (zero torques for it, docs/contact.md §6), so a run may complete, but off the path. `nhwmm results` runs this section by default ({runs} runs of the contact plant; `--no-contact` leaves it out).\n"
    );

    // 7.1 the scan
    let _ = writeln!(
        md,
        "### 7.1 Where the wheels slip: case 1's start-up (0 to {SCAN_STOP} s) against mu\n"
    );
    scan_table(md, &study.scan);
    let first = |ns| first_losing(&study.scan, ns);
    let first_fail = |ns| {
        study
            .scan
            .iter()
            .find(|(_, g)| g.failure(ns).is_some())
            .map(|(mu, _)| *mu)
    };
    let say = |m: Option<f64>| {
        m.map_or("at none of the scanned mu".to_owned(), |m| {
            format!("from mu = {m} down")
        })
    };
    let separating: Vec<String> = study
        .scan
        .iter()
        .filter(|(_, g)| g.loses_grip(Kinematic) != g.loses_grip(Dynamic))
        .map(|(mu, g)| {
            let (who, not) = if g.loses_grip(Kinematic) {
                ("kinematic", "dynamic")
            } else {
                ("dynamic", "kinematic")
            };
            format!("at mu = {mu} the {who} law loses grip and the {not} law's wheels roll")
        })
        .collect();
    let torques = match (study.scan[0].1.ok(Kinematic), study.scan[0].1.ok(Dynamic)) {
        (Some(k), Some(d)) => format!(
            " At mu = {HIGH_MU} the dynamic law's start-up wheel torques peak at {} N.m against the kinematic law's {} N.m (right / left).",
            peak_wheels(d),
            peak_wheels(k)
        ),
        _ => String::new(),
    };
    let _ = writeln!(
        md,
        "\nThe kinematic law loses grip (slips, or the run diverges) {}, the dynamic law {}; the plant diverges {} with the kinematic law, {} with the dynamic one. {}{torques} The low friction of 7.2 is mu = {low}: the highest scanned mu below {HIGH_MU} at which the kinematic law loses grip and the dynamic one does not, else the highest at which either does (`report/src/results/contact.rs`).",
        say(first(Kinematic)),
        say(first(Dynamic)),
        say(first_fail(Kinematic)),
        say(first_fail(Dynamic)),
        if separating.is_empty() {
            "No scanned mu separates the two laws: where one loses grip the other does too.".to_owned()
        } else {
            format!(
                "{}: there the dynamic law's lower, smoother start-up torques keep the wheels rolling where the kinematic law's do not (the paper's torque claim, measured where it matters).",
                capitalize(&separating.join("; "))
            )
        },
    );

    // 7.1 again, with the torque limits
    let _ = writeln!(
        md,
        "\nThe same scan with the controller's torque limits on (`--set NhwmmController.limit_torque=true`: each wheel's torque saturates at the amplifiers' limit, docs/model.md), as on the paper's hardware:\n"
    );
    scan_table(md, &study.scan_limited);
    let limited_loses = |ns| first_losing(&study.scan_limited, ns);
    let tracks_alone: Vec<String> = study
        .scan_limited
        .iter()
        .filter(|(_, g)| g.loses_grip(Kinematic) && !g.loses_grip(Dynamic))
        .map(|(mu, _)| mu.to_string())
        .collect();
    let loses_path = |ns| first_off_path(&study.scan_limited, ns);
    let _ = writeln!(
        md,
        "\nWith the limits on, the kinematic law loses grip {}, the dynamic law {}; the kinematic law loses the path (end-effector RMS over 2-{SCAN_STOP} s above {OFF_PATH} m, or the run diverges) {}, the dynamic law {}; {}.",
        say(limited_loses(Kinematic)),
        say(limited_loses(Dynamic)),
        say(loses_path(Kinematic)),
        say(loses_path(Dynamic)),
        if tracks_alone.is_empty() {
            "no scanned mu has the dynamic law rolling where the kinematic law slips".to_owned()
        } else {
            format!(
                "at mu = {} the dynamic law's wheels roll while the kinematic law's slip",
                tracks_alone.join(", ")
            )
        }
    );

    // 7.1 once more, with the traction limit
    let _ = writeln!(
        md,
        "\nAnd with the controller's traction limit as well (`--set NhwmmController.traction_limit=true --set NhwmmController.mu_hat=MU`, the friction the run has: each wheel torque capped at `mu_hat N r` with `N` the wheel's load from the controller's model, and the wheel rates it feeds back bounded by what traction can accelerate, docs/contact.md §6), down to mu = {}:\n",
        TRACTION_MU[TRACTION_MU.len() - 1]
    );
    scan_table(md, &study.scan_traction);
    let traction_off_path = |ns| first_off_path(&study.scan_traction, ns);
    let refused: Vec<String> = study
        .scan_traction
        .iter()
        .flat_map(|(mu, g)| {
            g.failed
                .iter()
                .map(move |(ns, _)| format!("{} at mu = {mu}", ns.name()))
        })
        .collect();
    let _ = writeln!(
        md,
        "\nWith the traction limit the plant refuses {}; the kinematic law loses the path {}, the dynamic law {} (without it, above: {} and {}).",
        if refused.is_empty() {
            "no run".to_owned()
        } else {
            refused.join(", ")
        },
        say(traction_off_path(Kinematic)),
        say(traction_off_path(Dynamic)),
        say(loses_path(Kinematic)),
        say(loses_path(Dynamic)),
    );

    // 7.2 the cases against the ideal plant
    let _ = writeln!(
        md,
        "\n### 7.2 Cases 1-3: ideal plant, contact plant at mu = {HIGH_MU} and at mu = {low}\n\n\"Off ideal\": the largest distance between the end-effector / look-ahead path on the contact plant and on the ideal plant, same case and law.\n\n| case | null space | plant | end-effector RMS after 2 s [m] | look-ahead at the end [m] | end-effector / look-ahead off ideal [m] | slipping rows | first slip | peak slip speed R / L [m/s] | min normal force R / L [N] | peak wheel torque R / L [N.m] |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for (k, s) in ideal.iter().enumerate() {
        for ns in [Kinematic, Dynamic] {
            let i = super::by(&s.ideal, ns);
            let _ = writeln!(
                md,
                "| {} | {} | ideal | {} | {} | - | - | - | - | - | {} |",
                s.case.index(),
                ns.name(),
                e(i.metrics.tracking.ee_rms_after_transient),
                e(i.metrics.tracking.la_final),
                peak_wheels(i)
            );
            for (mu, cases) in &study.cases {
                let cells = law_cells(&cases[k], ns, 3, |o| {
                    format!(
                        "{} | {} | {} / {}",
                        e(o.metrics.tracking.ee_rms_after_transient),
                        e(o.metrics.tracking.la_final),
                        e(track_distance(&o.signals.ee, &i.signals.ee)),
                        e(track_distance(&o.signals.la, &i.signals.la))
                    )
                });
                let _ = writeln!(
                    md,
                    "| {} | {} | contact, mu = {mu} | {cells} |",
                    s.case.index(),
                    ns.name()
                );
            }
        }
    }
    let mut slipping = vec![];
    let mut refused = vec![];
    for (mu, cases) in &study.cases {
        for (k, g) in cases.iter().enumerate() {
            for o in g.ok.iter().filter(|o| slips(o)) {
                let sl = o.metrics.slip.as_ref();
                slipping.push(format!(
                    "case {} {} at mu = {mu} ({} rows, from {})",
                    k + 1,
                    o.run.variant.null_space.name(),
                    sl.map_or(0, |s| s.slipping_steps),
                    opt_s(sl.and_then(|s| s.first_slip))
                ));
            }
            for (ns, _) in &g.failed {
                refused.push(format!("case {} {} at mu = {mu}", k + 1, ns.name()));
            }
        }
    }
    let list = |v: &[String]| {
        if v.is_empty() {
            "none".to_owned()
        } else {
            v.join("; ")
        }
    };
    let _ = writeln!(
        md,
        "\nRuns with slip: {}. Runs the plant refused: {}.",
        list(&slipping),
        list(&refused)
    );

    // figures: case 1's start-up at both mu, slip; case 1 at the low mu
    let slip_runs: Vec<(&Outcome, String)> = study
        .cases
        .iter()
        .flat_map(|(mu, cases)| {
            cases[0]
                .ok
                .iter()
                .map(move |o| (o, format!("{}, mu = {mu}", o.run.variant.null_space.name())))
        })
        .collect();
    if !slip_runs.is_empty() {
        let name = format!("case1-contact-slip-mu{low}.png");
        let title = format!(
            "Case 1 on the contact plant, start-up (0 to {SCAN_STOP} s): slip, normal forces, wheel torques"
        );
        figures::plot_slip(
            &slip_runs,
            0.0..SCAN_STOP,
            &title,
            &img_dir.join(&name),
            Size::Small,
        )?;
        let cols: Vec<&str> = slip_runs.iter().map(|(_, h)| h.as_str()).collect();
        let _ = writeln!(
            md,
            "\n**{title}** (columns: {})\n\n![{title}](img/{name})\n",
            cols.join("; ")
        );
        written.push(name);
    }
    let case1_low = &study.cases[1].1[0].ok;
    if !case1_low.is_empty() {
        let name = format!("case1-contact-mu{low}.png");
        figures::plot_study(case1_low, &img_dir.join(&name), Size::Small)?;
        let caption = format!("Case 1 on the contact plant at mu = {low} (the runs that finished)");
        let _ = writeln!(md, "**{caption}**\n\n![{caption}](img/{name})\n");
        written.push(name);
    }
    Ok(written)
}

fn capitalize(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map_or(String::new(), |f| f.to_uppercase().chain(c).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_low_friction_is_where_only_the_kinematic_law_slips() {
        assert!(SCAN_MU.windows(2).all(|w| w[0] > w[1]));
        assert_eq!(SCAN_MU[0], HIGH_MU);
        let scan = |v: &[(bool, bool)]| -> Vec<(f64, bool, bool)> {
            SCAN_MU
                .iter()
                .zip(v)
                .map(|(m, (k, d))| (*m, *k, *d))
                .collect()
        };
        let (n, k, b) = ((false, false), (true, false), (true, true));
        assert_eq!(SCAN_MU[2..4], [1.6, 1.4]);
        assert_eq!(choose_low_mu(&scan(&[n, n, n, k, b, b, b, b])), 1.4);
        // both lose grip from 1.6: the highest mu at which one does
        assert_eq!(choose_low_mu(&scan(&[n, n, b, b, b, b, b, b])), 1.6);
        // only the dynamic law loses grip: still the highest such mu
        assert_eq!(
            choose_low_mu(&scan(&[n, n, n, (false, true), b, b, b, b])),
            1.4
        );
        assert_eq!(choose_low_mu(&scan(&[n; 8])), 0.1);
        // the kinematic law slipping already at HIGH_MU: the low friction lies below it
        assert_eq!(choose_low_mu(&scan(&[k, k, n, b, b, b, b, b])), 1.8);
        assert_eq!(capitalize("at mu"), "At mu");
    }
}
