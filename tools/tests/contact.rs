//! `nhwmm run --plant contact` on the packaged `dist/NhwmmContactPlant.fmu` (or
//! `$NHWMM_DIST`, which `tools/test.sh` writes with `nhwmm package`): the run end
//! to end, the `--set` prefix of the plant in the run, the slip metrics on a
//! low-friction start-up against the same start-up at mu = 2, and case 1 down to
//! mu = 0.1 with the traction limit. Short stops.

use nhwmm_tools::coupling::{Boards, Plant, Role};
use nhwmm_tools::master::FmuPaths;
use nhwmm_tools::metrics::Slip;
use nhwmm_tools::scenario::NullSpace;
use nhwmm_tools::study::{self, StudyOptions};
use std::path::PathBuf;
use std::process::Command;

fn dist() -> PathBuf {
    nhwmm_test_support::packaged_dist(&["NhwmmController", "NhwmmContactPlant", "NhwmmGateway"])
}

fn nhwmm(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_nhwmm"))
        .args(args)
        .output()
        .expect("nhwmm runs")
}

#[test]
fn run_on_the_contact_plant_end_to_end() {
    let dist = dist();
    let out = tempfile::tempdir().unwrap();
    let (d, o) = (dist.to_str().unwrap(), out.path().to_str().unwrap());
    let r = nhwmm(&[
        "run", "--case", "1", "--plant", "contact", "--stop", "0.2", "--dist", d, "--out", o,
    ]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        r.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(stdout.contains("slip:"), "{stdout}");
    let csv = out.path().join("dynamic-contact-stop0.2.csv");
    let (table, comments) = nhwmm_tools::table::Table::read_csv(&csv).unwrap();
    assert_eq!(table.rows.len(), 201);
    assert!(comments
        .iter()
        .any(|c| c.contains("NhwmmController -> NhwmmContactPlant")));
    for c in ["x_e", "tau_R", "slipping"] {
        table.col(&format!("NhwmmContactPlant.{c}")).unwrap();
    }
    assert!(table.col("NhwmmPlant.x_e").is_err());
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.path().join("metrics-contact-stop0.2.json")).unwrap(),
    )
    .unwrap();
    for v in ["kinematic-contact-stop0.2", "dynamic-contact-stop0.2"] {
        assert!(json[v]["slip"]["slipping_steps"].is_number(), "{v}: {json}");
        assert!(json[v]["tracking"]["ee_initial"].as_f64().unwrap() > 0.1);
    }
    assert!(out.path().join("case1-contact-stop0.2.png").exists());
    assert!(out.path().join("dynamic-contact-stop0.2.gif").exists());
    // the emulated boards drive the contact plant too
    let r = nhwmm(&[
        "run",
        "--case",
        "1",
        "--plant",
        "contact",
        "--boards",
        "emulated",
        "--null-space",
        "dynamic",
        "--stop",
        "0.1",
        "--dist",
        d,
        "--no-output",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stdout).contains("dynamic-emulated-contact"));
}

#[test]
fn overrides_name_the_plant_in_the_run() {
    let dist = dist();
    let d = dist.to_str().unwrap();
    let run = |plant: &str, set: &str| {
        nhwmm(&[
            "run",
            "--case",
            "1",
            "--null-space",
            "dynamic",
            "--plant",
            plant,
            "--stop",
            "0.01",
            "--dist",
            d,
            "--no-output",
            "--set",
            set,
        ])
    };
    let r = run("contact", "NhwmmPlant.mu=0.5");
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("this run's plant is NhwmmContactPlant"),
        "{err}"
    );
    let r = run("ideal", "NhwmmContactPlant.mu=0.5");
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("--plant contact"));
    let r = run("contact", "NhwmmContactPlant.mu=1.5");
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stdout).contains("dynamic-contact-mu1.5"));
    // the link's robot is the emulator's: no plant FMU to choose
    let r = nhwmm(&[
        "run", "--case", "1", "--boards", "link", "--plant", "contact",
    ]);
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("--boards ideal or emulated"));
}

/// Case 1's start-up with the kinematic law (the larger wheel torques) at `mu`.
fn start_up_slip(mu: f64) -> Slip {
    let opts = StudyOptions {
        case: 1,
        null_spaces: vec![NullSpace::Kinematic],
        boards: Boards::Ideal,
        plant: Plant::Contact,
        sensing: None,
        stop: Some(START_UP),
        step: None,
        fmus: FmuPaths { dist: dist() },
        emulator: PathBuf::new(),
        overrides: vec![(Role::Plant, "mu".into(), mu.to_string())],
        link: None,
        master: Default::default(),
    };
    let v = &study::variants(&opts).unwrap()[0];
    let o = study::run_variant(v, &opts).unwrap();
    o.metrics.slip.expect("the contact plant's slip outputs")
}

/// The start-up the slip test runs [s]: the kinematic law's wheels slip in its
/// first 10 ms at mu = 1.6 (docs/results.md section 7.1).
const START_UP: f64 = 0.05;
/// A friction coefficient at which case 1's start-up slips.
const LOW_MU: f64 = 1.6;
/// One at which it does not: the kinematic law's first torque (2.67 N.m on the right
/// wheel, which carries about 26 N) needs mu above 2.0 (docs/results.md section 7.1).
const HIGH_MU: f64 = 3.0;

#[test]
fn slip_appears_at_low_friction_and_not_at_high() {
    let high = start_up_slip(HIGH_MU);
    assert_eq!(high.slipping_steps, 0, "{high:?}");
    assert_eq!(high.first_slip, None);
    let low = start_up_slip(LOW_MU);
    assert!(low.slipping_steps > 0, "{low:?}");
    assert!(low.first_slip.is_some_and(|t| t <= START_UP));
    let peak = |s: &Slip| s.max_slip_velocity[0].max(s.max_slip_velocity[1]);
    assert!(peak(&low) > 10.0 * peak(&high), "{low:?} {high:?}");
    // at high friction both wheels stay loaded
    assert!(high.min_normal_force.iter().all(|n| *n > 10.0), "{high:?}");
}

/// Case 1 for [`TRACTION_STOP`] s on the contact plant at `mu`, both laws, with the
/// controller's traction limit at `mu_hat = mu` and the amplifiers' limits
/// (docs/contact.md §6), ideal sensing: the metrics of each law.
fn with_traction_limit(mu: f64) -> Vec<(NullSpace, nhwmm_tools::metrics::Metrics)> {
    let set = |role, name: &str, value: String| (role, name.to_owned(), value);
    let opts = StudyOptions {
        case: 1,
        null_spaces: vec![NullSpace::Kinematic, NullSpace::Dynamic],
        boards: Boards::Ideal,
        plant: Plant::Contact,
        sensing: Some(nhwmm_tools::scenario::Sensing::Ideal),
        stop: Some(TRACTION_STOP),
        step: None,
        fmus: FmuPaths { dist: dist() },
        emulator: PathBuf::new(),
        overrides: vec![
            set(Role::Plant, "mu", mu.to_string()),
            set(Role::Controller, "traction_limit", "true".into()),
            set(Role::Controller, "mu_hat", mu.to_string()),
            set(Role::Controller, "limit_torque", "true".into()),
        ],
        link: None,
        master: Default::default(),
    };
    study::variants(&opts)
        .unwrap()
        .iter()
        .map(|v| {
            let o = study::run_variant(v, &opts)
                .unwrap_or_else(|e| panic!("mu = {mu}, {}: {e:#}", v.describe()));
            (v.null_space, o.metrics)
        })
        .collect()
}

/// Long enough for a window after the 2 s transient; the slips start in the first
/// 10 ms and recur through the start-up.
const TRACTION_STOP: f64 = 2.5;

/// Without the traction limit the loop diverges from mu = 1.4 down (kinematic law,
/// docs/results.md section 7.1) or, with the amplifiers' limits alone, leaves the
/// path from mu = 1; with it every run completes and the end-effector stays on its
/// path (ideal sensing: measured at most 8e-6 m RMS over 2-3 s at mu = 0.1).
#[test]
fn case_1_completes_down_to_mu_0_1_with_the_traction_limit() {
    for mu in [1.0, 0.3, 0.1] {
        for (ns, m) in with_traction_limit(mu) {
            let slip = m.slip.expect("slip outputs");
            let ee = m.tracking.ee_rms_after_transient.unwrap();
            assert!(ee < 1e-4, "mu = {mu}, {}: {ee}", ns.name());
            // the wheels slip at times (the cap is the grip's edge), never for long
            assert!(
                slip.slipping_steps < 2000,
                "mu = {mu}, {}: {slip:?}",
                ns.name()
            );
        }
    }
}
