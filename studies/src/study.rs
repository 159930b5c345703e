//! `nhwmm run`: one case study, for one or both null-space controllers, on one kind
//! of boards: the co-simulations, their metrics, CSVs and the figure.

use crate::board_emulator::BoardEmulator;
use crate::coupling::{Boards, Plant, Role};
use crate::error::{Error, Result};
use crate::master::{self, FmuPaths, Instances, Run};
use crate::metrics::{Metrics, Signals};
use crate::scenario::{Case, MasterAlgorithm, NullSpace, Sensing, Variant};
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
    /// which plant FMU plays the robot
    pub plant: Plant,
    /// default: [`Sensing::default_for`] the boards
    pub sensing: Option<Sensing>,
    /// default: the case's stop time
    pub stop: Option<f64>,
    /// the communication step [s] (default: [`crate::scenario::STEP`], 1 ms); checked
    /// by [`crate::scenario::check_step`]
    pub step: Option<f64>,
    /// where the `.fmu` files are
    pub fmus: FmuPaths,
    /// the board emulator binary, for link mode
    pub emulator: PathBuf,
    /// further start values `(FMU, name, text)` for every variant
    pub overrides: Vec<(Role, String, String)>,
    /// link mode: the boards (or a board emulator started beforehand) at this
    /// `host:port` or serial device, instead of an emulator started for each run
    pub link: Option<String>,
    /// the co-simulation master of every variant
    pub master: MasterAlgorithm,
}

/// Parses `--set NhwmmGateway.encoder_delay=0` for a run on `plant`. The prefix is
/// the model identifier of an FMU in the run, so the contact plant's parameters are
/// `NhwmmContactPlant.mu=0.5` (as its CSV columns and its SSP component are named),
/// and `NhwmmPlant.*` is refused on the contact plant (and the reverse).
pub fn parse_override(text: &str, plant: Plant) -> Result<(Role, String, String)> {
    let (target, value) = text
        .split_once('=')
        .ok_or_else(|| Error::Invalid(format!("--set {text}: expected FMU.NAME=VALUE")))?;
    let (fmu, name) = target.trim().split_once('.').ok_or_else(|| {
        Error::Invalid(format!(
            "--set {text}: expected FMU.NAME=VALUE, e.g. NhwmmController.Kp_B=10"
        ))
    })?;
    let role = Role::from_id(fmu, plant).ok_or_else(|| {
        let other = Plant::ALL
            .into_iter()
            .find(|p| p.id() == fmu)
            .map_or(String::new(), |p| {
                format!(
                    " ({fmu} is the plant of --plant {}; this run's plant is {})",
                    p.name(),
                    plant.id()
                )
            });
        Error::Invalid(format!(
            "--set {text}: {fmu} is not NhwmmController, NhwmmGateway or {}{other}",
            plant.id()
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

/// The variants of a study, in the order of `null_spaces`. Refuses the gateway's
/// `mode` and `link` as `--set` values: `--boards` sets the mode and `--link` the
/// link, and a mode that disagrees with the boards would run something else than
/// the run says (emulated boards in link mode report a robot nobody simulated).
pub fn variants(o: &StudyOptions) -> Result<Vec<Variant>> {
    let case = Case::of(o.case)?;
    for (role, name, value) in &o.overrides {
        if *role != Role::Gateway {
            continue;
        }
        match name.as_str() {
            "mode" => {
                return Err(Error::Invalid(format!(
                    "--set NhwmmGateway.mode={value}: the gateway's mode is set by --boards (emulated: 0, link: 1); this run has --boards {}",
                    o.boards.name()
                )))
            }
            "link" => {
                return Err(Error::Invalid(format!(
                    "--set NhwmmGateway.link={value}: give the boards' address as --link {value} (with --boards link)"
                )))
            }
            _ => {}
        }
    }
    if let (Some(link), false) = (&o.link, o.boards == Boards::Link) {
        return Err(Error::Invalid(format!(
            "--link {link} needs --boards link (this run has --boards {})",
            o.boards.name()
        )));
    }
    let sensing = o.sensing.unwrap_or(Sensing::default_for(o.boards));
    o.null_spaces
        .iter()
        .map(|ns| {
            let mut v = Variant::new(case, *ns, o.boards, sensing)?.with_plant(o.plant)?;
            if let Some(s) = o.stop {
                v.stop = s;
            }
            if let Some(h) = o.step {
                v = v.with_step(h)?;
            }
            v.overrides = o.overrides.clone();
            v.master = o.master;
            Ok(v)
        })
        .collect()
}

/// Runs `v`: over the link, against a board emulator started for it (with the
/// variant's pulse), on a thread of its own, which the gateway may make
/// `SCHED_FIFO` (the treatment ends with the thread, not with the caller's).
fn run_one(v: &Variant, o: &StudyOptions, instances: Instances) -> Result<Run> {
    if v.boards != Boards::Link {
        return master::run_with(v, &o.fmus, instances);
    }
    if let Some(link) = &o.link {
        let mut linked = v.clone();
        linked.link = Some(link.clone());
        return on_own_thread(&linked, o, instances);
    }
    let pulse = v.pulse();
    // one physics tick per command: the emulator's tick is the run's step
    let emulator = BoardEmulator::start_stepped(
        &o.emulator,
        v.case.pose(),
        pulse.as_ref(),
        v.step,
        Duration::from_secs(10),
    )?;
    let mut linked = v.clone();
    linked.link = Some(emulator.addr.clone());
    let run = on_own_thread(&linked, o, instances);
    drop(emulator);
    run
}

/// A link run on a thread of its own (see [`run_one`]).
fn on_own_thread(linked: &Variant, o: &StudyOptions, instances: Instances) -> Result<Run> {
    std::thread::scope(|s| {
        s.spawn(|| master::run_with(linked, &o.fmus, instances))
            .join()
            .unwrap_or_else(|_| Err(Error::Invalid("the link run panicked".into())))
    })
}

/// Runs `v` recording nothing (`nhwmm run --no-output`): its timing, in memory that
/// does not grow with the stop time; no metrics, no reference run.
pub fn time_variant(v: &Variant, o: &StudyOptions) -> Result<Run> {
    let v = Variant {
        record: false,
        ..v.clone()
    };
    run_one(&v, o, Instances::Fresh)
}

/// The suffix of a run's shared outputs (`metrics<suffix>.json`,
/// `case<N><suffix>.png`): [`Variant::setup`] of its variants (they share it),
/// after `-<null space>` if it ran one null-space controller only, so that no two
/// runs that differ write the same file: "" for `nhwmm run --case N`, `-contact`,
/// `-Kp_B10`, `-dynamic-stop20`.
pub fn run_suffix(variants: &[&Variant]) -> String {
    match variants {
        [] => String::new(),
        [v] => format!("-{}{}", v.null_space.name(), v.setup()),
        [v, ..] => v.setup(),
    }
}

/// Runs one variant (starting the board emulator for link mode) and measures it;
/// a disturbed case also runs without its pulse, as the reference of the response.
pub fn run_variant(v: &Variant, o: &StudyOptions) -> Result<Outcome> {
    run_variant_with(v, o, Instances::Fresh)
}

/// [`run_variant`], with the FMU instances from `instances`.
pub fn run_variant_with(v: &Variant, o: &StudyOptions, instances: Instances) -> Result<Outcome> {
    let run = run_one(v, o, instances)?;
    let signals = Signals::from_table(&run.table)?;
    let (reference, metrics) = match v.pulse() {
        Some(d) => {
            let r = run_one(&v.without_disturbance(), o, instances)?;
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

/// Writes `<dir>/<variant>.csv` (and the reference run's) and
/// `<dir>/metrics<suffix>.json` ([`run_suffix`]).
pub fn write_outputs(outcomes: &[Outcome], dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(Error::io(format!("cannot create {}", dir.display())))?;
    let mut written = vec![];
    for o in outcomes {
        written.push(master::write_csv(&o.run, dir)?);
        if let Some(r) = &o.reference {
            written.push(master::write_csv(r, dir)?);
        }
    }
    let variants: Vec<&Variant> = outcomes.iter().map(|o| &o.run.variant).collect();
    let json = dir.join(format!("metrics{}.json", run_suffix(&variants)));
    let entries: Vec<(String, &Metrics)> = outcomes
        .iter()
        .map(|o| (o.run.variant.name(), &o.metrics))
        .collect();
    crate::metrics::write_json(&json, &entries)?;
    written.push(json);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options(boards: Boards, set: &[&str]) -> StudyOptions {
        StudyOptions {
            case: 1,
            null_spaces: vec![NullSpace::Kinematic, NullSpace::Dynamic],
            boards,
            plant: Plant::Ideal,
            sensing: None,
            stop: None,
            step: None,
            fmus: FmuPaths {
                dist: "dist".into(),
            },
            emulator: PathBuf::new(),
            overrides: set
                .iter()
                .map(|s| parse_override(s, Plant::Ideal).unwrap())
                .collect(),
            link: None,
            master: MasterAlgorithm::GaussSeidel,
        }
    }

    #[test]
    fn the_gateway_mode_and_link_come_from_boards_and_link_only() {
        let e = variants(&options(Boards::Emulated, &["NhwmmGateway.mode=1"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("the gateway's mode is set by --boards"), "{e}");
        let e = variants(&options(
            Boards::Link,
            &["NhwmmGateway.link=127.0.0.1:5555"],
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("--link 127.0.0.1:5555"), "{e}");
        let mut o = options(Boards::Emulated, &[]);
        o.link = Some("127.0.0.1:5555".into());
        let e = variants(&o).unwrap_err().to_string();
        assert!(e.contains("needs --boards link"), "{e}");
        o.boards = Boards::Link;
        assert_eq!(variants(&o).unwrap().len(), 2);
        assert!(variants(&options(
            Boards::Emulated,
            &["NhwmmGateway.encoder_delay=0"]
        ))
        .is_ok());
    }

    #[test]
    fn every_run_names_its_outputs_apart() {
        let name = |o: &StudyOptions| {
            let vs = variants(o).unwrap();
            let refs: Vec<&Variant> = vs.iter().collect();
            (
                run_suffix(&refs),
                vs.iter().map(Variant::name).collect::<Vec<_>>(),
            )
        };
        let main = options(Boards::Ideal, &[]);
        assert_eq!(
            name(&main),
            (String::new(), vec!["kinematic".into(), "dynamic".into()])
        );
        let gains = options(Boards::Ideal, &["NhwmmController.Kp_B=10"]);
        assert_eq!(name(&gains).0, "-Kp_B10");
        let mut one = options(Boards::Ideal, &[]);
        one.null_spaces = vec![NullSpace::Dynamic];
        one.stop = Some(5.0);
        assert_eq!(
            name(&one),
            ("-dynamic-stop5".into(), vec!["dynamic-stop5".into()])
        );
        let mut contact = options(Boards::Ideal, &[]);
        contact.plant = Plant::Contact;
        assert_eq!(name(&contact).0, "-contact");
        // no ':' or '/' from a value in a file name
        let odd = options(Boards::Ideal, &["NhwmmController.x=a:b/c"]);
        assert_eq!(name(&odd).0, "-xa_b_c");
    }

    #[test]
    fn overrides_are_prefixed_by_the_model_identifier_in_the_run() {
        let (r, n, x) = parse_override("NhwmmContactPlant.mu = 0.5", Plant::Contact).unwrap();
        assert_eq!((r, n.as_str(), x.as_str()), (Role::Plant, "mu", "0.5"));
        let (r, ..) = parse_override("NhwmmPlant.m_c=20", Plant::Ideal).unwrap();
        assert_eq!(r, Role::Plant);
        let (r, ..) = parse_override("NhwmmController.Kp_B=10", Plant::Contact).unwrap();
        assert_eq!(r, Role::Controller);
        let e = parse_override("NhwmmPlant.mu=0.5", Plant::Contact).unwrap_err();
        assert!(e.to_string().contains("--plant ideal"), "{e}");
        let e = parse_override("NhwmmContactPlant.mu=0.5", Plant::Ideal).unwrap_err();
        assert!(e.to_string().contains("--plant contact"), "{e}");
        assert!(parse_override("mu=0.5", Plant::Contact).is_err());
        assert!(parse_override("NhwmmContactPlant.mu", Plant::Contact).is_err());
    }
}
