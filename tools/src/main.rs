//! `nhwmm`: package the FMUs, run them.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use nhwmm_tools::simulate::{self, PlantRunOptions, Profile};
use nhwmm_tools::table::Table;
use nhwmm_tools::workspace::{default_manifest, Workspace};
use nhwmm_tools::{master_log, package, plot};
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "nhwmm", version, about = "Package and run the NH-WMM FMUs")]
struct Cli {
    /// Echo the FMUs' info messages and the master's debug output to stderr.
    #[arg(short, long, global = true)]
    verbose: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build the FMU crates (cargo build --release) and write dist/<Id>.fmu for each.
    Package {
        /// Output directory [default: <workspace>/dist].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Package only this model identifier (repeatable), e.g. NhwmmPlant.
        #[arg(long = "fmu", value_name = "ID")]
        fmus: Vec<String>,
        /// Use the binaries already built in target/release.
        #[arg(long)]
        no_build: bool,
    },
    /// Run NhwmmPlant alone under a torque profile; write a CSV and a PNG.
    SimulatePlant {
        /// The FMU [default: <workspace>/dist/NhwmmPlant.fmu].
        #[arg(long)]
        fmu: Option<PathBuf>,
        /// Stop time [s].
        #[arg(long, default_value_t = 3.0)]
        stop: f64,
        /// Communication step [s].
        #[arg(long, default_value_t = 1e-3)]
        step: f64,
        /// Input signals.
        #[arg(long, value_enum, default_value_t = Profile::Reference)]
        profile: Profile,
        /// Start value NAME=VALUE set before initialization (repeatable), e.g. m_c=18.
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// Output directory [default: <workspace>/results/plant].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Reference trajectory to compare the states with [default with --profile
        /// reference: $NHWMM_SHARED/reference/case_i_const_torque.csv, if it exists].
        #[arg(long)]
        compare: Option<PathBuf>,
    },
}

fn main() {
    let cli = Cli::parse();
    master_log::init(if cli.verbose {
        log::LevelFilter::Info
    } else {
        log::LevelFilter::Warn
    });
    if let Err(e) = run(cli) {
        eprintln!("nhwmm: error: {e:#}");
        std::process::exit(1);
    }
}

fn parse_set(set: &[String]) -> Result<Vec<(String, String)>> {
    set.iter()
        .map(|s| {
            s.split_once('=')
                .map(|(n, v)| (n.trim().to_owned(), v.trim().to_owned()))
                .with_context(|| format!("--set {s}: expected NAME=VALUE"))
        })
        .collect()
}

fn run(cli: Cli) -> Result<()> {
    let ws = Workspace::discover(&default_manifest())?;
    match cli.command {
        Command::Package {
            out,
            fmus,
            no_build,
        } => {
            let opts = package::PackageOptions {
                out: out.unwrap_or_else(|| ws.root.join("dist")),
                only: fmus,
                no_build,
            };
            let done = package::run(&ws, &opts)?;
            if done.is_empty() {
                bail!("no FMU was packaged");
            }
            for p in &done {
                println!("{} {} ({} variables)", p.id, p.path.display(), p.variables);
            }
        }
        Command::SimulatePlant {
            fmu,
            stop,
            step,
            profile,
            set,
            out,
            compare,
        } => {
            let fmu = fmu.unwrap_or_else(|| ws.dist_fmu("NhwmmPlant"));
            if !fmu.exists() {
                bail!(
                    "{} does not exist: run `nhwmm package` first",
                    fmu.display()
                );
            }
            let out = out.unwrap_or_else(|| ws.root.join("results/plant"));
            let opts = PlantRunOptions {
                fmu,
                stop,
                step,
                profile,
                set: parse_set(&set)?,
                logging_on: cli.verbose,
            };
            let started = std::time::Instant::now();
            let run = simulate::run_plant(&opts)?;
            let elapsed = started.elapsed();
            let csv = out.join("plant.csv");
            let png = out.join("plant.png");
            run.table.write_csv(&csv, &run.comments)?;
            let title = format!(
                "NhwmmPlant, {} profile, {} s at {} ms steps",
                match profile {
                    Profile::Reference => "reference (constant torque)",
                    Profile::Smooth => "smooth",
                },
                stop,
                step * 1e3
            );
            plot::plot_plant(&run.table, &run.geometry, &png, &title)?;
            let n = run.table.rows.len() - 1;
            println!(
                "simulated {n} steps in {:.3} s ({:.2} us per step incl. recording)",
                elapsed.as_secs_f64(),
                elapsed.as_secs_f64() * 1e6 / n as f64
            );
            let last = run.table.rows.last().expect("rows");
            let show =
                |c: &str| -> Result<String> { Ok(format!("{c} = {:.6}", last[run.table.col(c)?])) };
            println!(
                "final: {}, {}, {}, {}, {}",
                show("x_c")?,
                show("y_c")?,
                show("phi")?,
                show("x_e")?,
                show("y_e")?
            );
            let reference = compare.or_else(|| {
                let p = ws.shared_dir().join("reference/case_i_const_torque.csv");
                (profile == Profile::Reference && set.is_empty() && step == 1e-3 && p.exists())
                    .then_some(p)
            });
            if let Some(r) = reference {
                let r = r.canonicalize().unwrap_or(r);
                let (table, _) = Table::read_csv(&r)?;
                let (e, c, t, rows) = simulate::compare(&run.table, &table)?;
                println!(
                    "reference {}: max |error| over the 11 states and {rows} rows = {e:.3e} ({c} at t = {t})",
                    r.display()
                );
            }
            println!("wrote {}", csv.display());
            println!("wrote {}", png.display());
        }
    }
    Ok(())
}
