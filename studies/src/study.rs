//! `nhwmm run`: one case study, for one or both null-space controllers, on one kind
//! of boards: the co-simulations, their metrics, CSVs and the figure.

use crate::board_emulator::BoardEmulator;
use crate::coupling::{Boards, Role};
use crate::error::{Error, Result};
use crate::master::{self, FmuPaths, Run};
use crate::metrics::{Metrics, Signals};
use crate::scenario::{Case, NullSpace, Sensing, Variant};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// What to run.
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// the case study (1, 2 or 3)
    pub case: i32,
    /// one variant per null-space controller
    pub null_spaces: Vec<NullSpace>,
    /// how the controller reaches the robot
    pub boards: Boards,
    /// default: [`Sensing::default_for`] the boards
    pub sensing: Option<Sensing>,
    /// default: the case's stop time
    pub stop: Option<f64>,
    /// where the `.fmu` files are
    pub fmus: FmuPaths,
    /// the board emulator binary, for link mode
    pub emulator: PathBuf,
    /// further start values `(FMU, name, text)` for every variant
    pub overrides: Vec<(Role, String, String)>,
}

/// Parses `--set NhwmmGateway.encoder_delay=0`.
pub fn parse_override(text: &str) -> Result<(Role, String, String)> {
    let (target, value) = text
        .split_once('=')
        .ok_or_else(|| Error::Invalid(format!("--set {text}: expected FMU.NAME=VALUE")))?;
    let (fmu, name) = target.trim().split_once('.').ok_or_else(|| {
        Error::Invalid(format!(
            "--set {text}: expected FMU.NAME=VALUE, e.g. NhwmmController.Kp_B=10"
        ))
    })?;
    let role = Role::from_id(fmu).ok_or_else(|| {
        Error::Invalid(format!(
            "--set {text}: {fmu} is not NhwmmController, NhwmmGateway or NhwmmPlant"
        ))
    })?;
    Ok((role, name.to_owned(), value.trim().to_owned()))
}

/// One variant's result.
pub struct Outcome {
    /// the run
    pub run: Run,
    /// its signals, as the metrics read them
    pub signals: Signals,
    /// its metrics
    pub metrics: Metrics,
    /// case 2: the undisturbed reference run
    pub reference: Option<Run>,
}

/// The variants of a study, in the order of `null_spaces`.
pub fn variants(o: &StudyOptions) -> Result<Vec<Variant>> {
    let case = Case::of(o.case)?;
    let sensing = o.sensing.unwrap_or(Sensing::default_for(o.boards));
    o.null_spaces
        .iter()
        .map(|ns| {
            let mut v = Variant::new(case, *ns, o.boards, sensing)?;
            if let Some(s) = o.stop {
                v.stop = s;
            }
            v.overrides = o.overrides.clone();
            Ok(v)
        })
        .collect()
}

/// Runs one variant (starting the board emulator for link mode) and measures it;
/// a disturbed case also runs without its pulse, as the reference of the response.
pub fn run_variant(v: &Variant, o: &StudyOptions) -> Result<Outcome> {
    let run = if v.boards == Boards::Link {
        let emulator = BoardEmulator::start(&o.emulator, &v.case.pose, Duration::from_secs(10))?;
        let mut linked = v.clone();
        linked.link = Some(emulator.addr.clone());
        let run = master::run(&linked, &o.fmus);
        drop(emulator);
        run?
    } else {
        master::run(v, &o.fmus)?
    };
    let signals = Signals::from_table(&run.table)?;
    let (reference, metrics) = match (v.case.disturbance, v.boards) {
        (Some(d), b) if b != Boards::Link => {
            let r = master::run(&v.without_disturbance(), &o.fmus)?;
            let rs = Signals::from_table(&r.table)?;
            let m = Metrics::of(&signals, Some((&rs, d.t)));
            (Some(r), m)
        }
        _ => (None, Metrics::of(&signals, None)),
    };
    Ok(Outcome {
        run,
        signals,
        metrics,
        reference,
    })
}

/// Writes `<dir>/<variant>.csv` (and the reference run's), `<dir>/metrics.json`.
pub fn write_outputs(outcomes: &[Outcome], dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(Error::io(format!("cannot create {}", dir.display())))?;
    let mut written = vec![];
    for o in outcomes {
        written.push(master::write_csv(&o.run, dir)?);
        if let Some(r) = &o.reference {
            written.push(master::write_csv(r, dir)?);
        }
    }
    let json = dir.join("metrics.json");
    let entries: Vec<(String, &Metrics)> = outcomes
        .iter()
        .map(|o| (o.run.variant.name(), &o.metrics))
        .collect();
    crate::metrics::write_json(&json, &entries)?;
    written.push(json);
    Ok(written)
}
