//! docs/results.md section 7: the case studies on the contact plant
//! (NhwmmContactPlant, MuJoCo) against the ideal plant: a scan of the friction
//! coefficient on case 1's start-up to find where the wheels slip, then cases 1-3
//! with both null-space laws at high friction and at the low friction the scan
//! found, their tracking, their slip, and the figures that show it.

use super::{e, f3, opt_s, track_distance, Section};
use crate::coupling::{Boards, Plant, Role};
use crate::figures::{self, Size};
use crate::master::FmuPaths;
use crate::scenario::{NullSpace, Sensing};
use crate::study::{Outcome, StudyOptions};
use anyhow::Result;
use std::fmt::Write;
use std::path::Path;

/// The high friction of the study (the issue's, and the contact plant's default).
pub const HIGH_MU: f64 = 2.0;
/// The friction coefficients scanned on case 1's start-up, high to low.
pub const SCAN_MU: [f64; 6] = [HIGH_MU, 1.0, 0.5, 0.3, 0.2, 0.1];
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
        fmus: fmus.clone(),
        emulator: Default::default(),
        overrides: vec![(Role::Plant, "mu".into(), mu.to_string())],
    }
}

/// The runs of section 7.
pub struct ContactStudy {
    /// case 1's start-up at each of [`SCAN_MU`]: (mu, both laws)
    pub scan: Vec<(f64, Vec<Outcome>)>,
    /// the low friction chosen from the scan ([`choose_low_mu`])
    pub low_mu: f64,
    /// cases 1-3 at [`HIGH_MU`] and at `low_mu`: (mu, per case both laws)
    pub cases: Vec<(f64, Vec<Vec<Outcome>>)>,
}

fn slips(o: &Outcome) -> bool {
    o.metrics
        .slip
        .as_ref()
        .is_some_and(|s| s.slipping_steps > 0)
}

fn by(outcomes: &[Outcome], ns: NullSpace) -> &Outcome {
    super::by(outcomes, ns)
}

/// The low friction of the study from the scan's `(mu, kinematic slips, dynamic
/// slips)`, high to low: the highest `mu` at which the kinematic law slips and the
/// dynamic one does not (where the torque claim would matter), else the highest at
/// which either slips, else the lowest scanned.
pub fn choose_low_mu(scan: &[(f64, bool, bool)]) -> f64 {
    scan.iter()
        .find(|(_, k, d)| *k && !*d)
        .or_else(|| scan.iter().find(|(_, k, d)| *k || *d))
        .or(scan.last())
        .map_or(SCAN_MU[SCAN_MU.len() - 1], |(mu, ..)| *mu)
}

fn slip_table(scan: &[(f64, Vec<Outcome>)]) -> Vec<(f64, bool, bool)> {
    scan.iter()
        .map(|(mu, o)| {
            (
                *mu,
                slips(by(o, NullSpace::Kinematic)),
                slips(by(o, NullSpace::Dynamic)),
            )
        })
        .collect()
}

/// Runs the scan and the cases (about 40 runs of the contact plant).
pub fn run(fmus: &FmuPaths) -> Result<ContactStudy> {
    let mut scan = vec![];
    for mu in SCAN_MU {
        scan.push((mu, super::run_all(&options(1, mu, fmus, Some(SCAN_STOP)))?));
    }
    let low_mu = choose_low_mu(&slip_table(&scan));
    let mut cases = vec![];
    for mu in [HIGH_MU, low_mu] {
        let mut per_case = vec![];
        for case in 1..=3 {
            per_case.push(super::run_all(&options(case, mu, fmus, None))?);
        }
        cases.push((mu, per_case));
    }
    Ok(ContactStudy {
        scan,
        low_mu,
        cases,
    })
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

/// Writes section 7 into `md` and its figures into `img_dir`; `ideal` are the
/// ideal-plant sections of cases 1-3.
pub fn section(
    md: &mut String,
    study: &ContactStudy,
    ideal: &[Section],
    img_dir: &Path,
) -> Result<Vec<String>> {
    let mut written = vec![];
    let low = study.low_mu;
    md.push_str("\n## 7. The contact plant: wheels on frictional contacts\n\n");
    let _ = writeln!(
        md,
        "The same case studies with `dist/NhwmmContactPlant.fmu` as the robot (`nhwmm run --case N --plant contact --set NhwmmContactPlant.mu=MU`): MuJoCo, each wheel a sphere of radius `r` on the ground with friction coefficient `mu`, the caster without rolling resistance (its default), the MuJoCo step of the FMU's default; everything else (controller, gains, ideal boards and sensing, the Gauss-Seidel master) as in sections 1-3. The controller still assumes the ideal model. A row \"slips\" when the plant's `slipping` output is set; slip speed is each wheel's contact-point slip velocity, the normal force each wheel's ground reaction (docs/model.md, NhwmmContactPlant). `nhwmm results` runs this section by default ({} runs of the contact plant).\n",
        study.scan.iter().map(|(_, o)| o.len()).sum::<usize>()
            + study
                .cases
                .iter()
                .flat_map(|(_, c)| c.iter().map(Vec::len))
                .sum::<usize>()
    );

    // 7.1 the scan
    let _ = writeln!(
        md,
        "### 7.1 Where the wheels slip: case 1's start-up (0 to {SCAN_STOP} s) against mu\n\n| mu | null space | slipping rows | first slip | peak slip speed R / L [m/s] | min normal force R / L [N] | peak wheel torque R / L [N.m] | end-effector RMS 2-3 s [m] |\n|---|---|---|---|---|---|---|---|"
    );
    for (mu, outcomes) in &study.scan {
        for o in outcomes {
            let _ = writeln!(
                md,
                "| {mu} | {} | {} | {} | {} |",
                o.run.variant.null_space.name(),
                slip_cells(o),
                peak_wheels(o),
                e(o.metrics.tracking.ee_rms_after_transient)
            );
        }
    }
    let first = |ns| {
        study
            .scan
            .iter()
            .find(|(_, o)| slips(by(o, ns)))
            .map(|(mu, _)| *mu)
    };
    let (fk, fd) = (first(NullSpace::Kinematic), first(NullSpace::Dynamic));
    let say = |m: Option<f64>| {
        m.map_or("at none of the scanned mu".to_owned(), |m| {
            format!("from mu = {m} down")
        })
    };
    let separating: Vec<String> = study
        .scan
        .iter()
        .filter(|(_, o)| slips(by(o, NullSpace::Kinematic)) != slips(by(o, NullSpace::Dynamic)))
        .map(|(mu, o)| {
            let (who, not) = if slips(by(o, NullSpace::Kinematic)) {
                ("kinematic", "dynamic")
            } else {
                ("dynamic", "kinematic")
            };
            format!("at mu = {mu} the {who} law's wheels slip and the {not} law's do not")
        })
        .collect();
    let high = &study.scan[0].1;
    let (kh, dh) = (
        &by(high, NullSpace::Kinematic).metrics.torques.whole_run,
        &by(high, NullSpace::Dynamic).metrics.torques.whole_run,
    );
    let _ = writeln!(
        md,
        "\nThe kinematic law's wheels slip {}, the dynamic law's {}. {} The dynamic law's start-up wheel torques peak at {} / {} N.m against the kinematic law's {} / {} N.m (right / left, mu = {HIGH_MU}). The low friction of 7.2 is mu = {low}: the highest scanned mu at which the kinematic law slips and the dynamic one does not, else the highest at which either slips (`studies/src/results/contact.rs`).",
        say(fk),
        say(fd),
        if separating.is_empty() {
            "No scanned mu separates the two laws: where one slips the other does too, so the dynamic law's lower start-up torques do not keep its wheels from slipping in this scan.".to_owned()
        } else {
            format!("{}: there the dynamic law's lower, smoother torques keep the wheels on the ground where the kinematic law's do not.", capitalize(&separating.join("; ")))
        },
        f3(dh[0].peak),
        f3(dh[1].peak),
        f3(kh[0].peak),
        f3(kh[1].peak),
    );

    // 7.2 the cases against the ideal plant
    let _ = writeln!(
        md,
        "\n### 7.2 Cases 1-3: ideal plant, contact plant at mu = {HIGH_MU} and at mu = {low}\n\n\"Off ideal\": the largest distance between the end-effector (look-ahead) path on the contact plant and on the ideal plant, same case and law.\n\n| case | null space | plant | end-effector RMS after 2 s [m] | max after 2 s [m] | look-ahead at the end [m] | look-ahead below 1 cm from | end-effector / look-ahead off ideal [m] | slipping rows | first slip | peak slip speed R / L [m/s] | min normal force R / L [N] | peak wheel torque R / L [N.m] |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for (k, s) in ideal.iter().enumerate() {
        for ns in [NullSpace::Kinematic, NullSpace::Dynamic] {
            let i = by(&s.ideal, ns);
            let mut rows: Vec<(String, &Outcome)> = vec![("ideal".into(), i)];
            for (mu, cases) in &study.cases {
                rows.push((format!("contact, mu = {mu}"), by(&cases[k], ns)));
            }
            for (label, o) in rows {
                let t = &o.metrics.tracking;
                let off = if std::ptr::eq(o, i) {
                    "-".to_owned()
                } else {
                    format!(
                        "{} / {}",
                        e(track_distance(&o.signals.ee, &i.signals.ee)),
                        e(track_distance(&o.signals.la, &i.signals.la))
                    )
                };
                let _ = writeln!(
                    md,
                    "| {} | {} | {label} | {} | {} | {} | {} | {off} | {} | {} |",
                    s.case.index,
                    ns.name(),
                    e(t.ee_rms_after_transient),
                    e(t.ee_max_after_transient),
                    e(t.la_final),
                    opt_s(t.la_settles_1cm),
                    slip_cells(o),
                    peak_wheels(o)
                );
            }
        }
    }
    let slipping_cases: Vec<String> = study
        .cases
        .iter()
        .flat_map(|(mu, cases)| {
            cases.iter().flat_map(move |c| {
                c.iter().filter(|o| slips(o)).map(move |o| {
                    format!(
                        "case {} {} at mu = {mu} ({} rows from {})",
                        o.run.variant.case.index,
                        o.run.variant.null_space.name(),
                        o.metrics.slip.as_ref().map_or(0, |s| s.slipping_steps),
                        o.metrics
                            .slip
                            .as_ref()
                            .and_then(|s| s.first_slip)
                            .map_or("-".into(), |t| format!("{t:.3} s"))
                    )
                })
            })
        })
        .collect();
    let _ = writeln!(
        md,
        "\nRuns with slip: {}.",
        if slipping_cases.is_empty() {
            "none".to_owned()
        } else {
            slipping_cases.join("; ")
        }
    );

    // figures: case 1 at the low mu, the usual figure and the slip figure
    let case1_low = &study.cases[1].1[0];
    let name = format!("case1-contact-mu{low}.png");
    figures::plot_study(case1_low, &img_dir.join(&name), Size::Small)?;
    let caption = format!("Case 1 on the contact plant at mu = {low}");
    let _ = writeln!(md, "\n**{caption}**\n\n![{caption}](img/{name})\n");
    written.push(name);
    let slip_runs: Vec<(&Outcome, String)> = [HIGH_MU, low]
        .iter()
        .zip(&study.cases)
        .flat_map(|(mu, (_, cases))| {
            cases[0]
                .iter()
                .map(move |o| (o, format!("{}, mu = {mu}", o.run.variant.null_space.name())))
        })
        .collect();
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
    let _ = writeln!(
        md,
        "**{title}** (columns: kinematic and dynamic law at mu = {HIGH_MU}, then at mu = {low})\n\n![{title}](img/{name})\n"
    );
    written.push(name);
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
        assert_eq!(choose_low_mu(&scan(&[n, n, n, k, b, b])), 0.3);
        // both slip from 0.5: the highest mu with slip
        assert_eq!(choose_low_mu(&scan(&[n, n, b, b, b, b])), 0.5);
        // only the dynamic law slips: still the highest mu with slip
        assert_eq!(choose_low_mu(&scan(&[n, n, n, (false, true), b, b])), 0.3);
        assert_eq!(choose_low_mu(&scan(&[n; 6])), 0.1);
        assert_eq!(capitalize("at mu"), "At mu");
    }
}
