//! Where things are: the workspace root, the target directory, and which workspace
//! crates build an FMU (from `cargo metadata`, so a new FMU crate needs no change here).

use anyhow::{bail, Context, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A workspace crate whose `cdylib` may be an FMU: the library is named after the FMI
/// `modelIdentifier` (e.g. `NhwmmPlant` from crate `fmu-plant`).
#[derive(Debug, Clone)]
pub struct FmuCrate {
    /// The cargo package name, for `cargo build -p`.
    pub package: String,
    /// The library (and so model identifier) name.
    pub lib_name: String,
    /// `[package.metadata.nhwmm] bench-only = true`: packaged only when asked for by name.
    pub bench_only: bool,
}

#[derive(Debug, Clone)]
pub struct Workspace {
    pub root: PathBuf,
    pub target_dir: PathBuf,
    pub fmu_crates: Vec<FmuCrate>,
}

#[derive(Deserialize)]
struct Metadata {
    packages: Vec<Package>,
    workspace_members: Vec<String>,
    workspace_root: PathBuf,
    target_directory: PathBuf,
}

#[derive(Deserialize)]
struct Package {
    id: String,
    name: String,
    targets: Vec<Target>,
    #[serde(default)]
    metadata: Option<serde_json::Value>,
}

#[derive(Deserialize)]
struct Target {
    name: String,
    crate_types: Vec<String>,
}

/// The cargo that runs us (`cargo run` sets `CARGO`), else the one on `PATH`.
pub fn cargo() -> Command {
    Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
}

/// The workspace this binary was built from.
pub fn default_manifest() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../Cargo.toml")
}

impl Workspace {
    /// Reads `cargo metadata` of the workspace that holds `manifest`.
    pub fn discover(manifest: &Path) -> Result<Self> {
        let out = cargo()
            .args([
                "metadata",
                "--no-deps",
                "--format-version",
                "1",
                "--manifest-path",
            ])
            .arg(manifest)
            .output()
            .context("cannot run `cargo metadata`")?;
        if !out.status.success() {
            bail!(
                "`cargo metadata` failed:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        let meta: Metadata =
            serde_json::from_slice(&out.stdout).context("cannot read `cargo metadata` output")?;
        let mut fmu_crates = Vec::new();
        for p in &meta.packages {
            if !meta.workspace_members.contains(&p.id) {
                continue;
            }
            let bench_only = p
                .metadata
                .as_ref()
                .and_then(|m| m.pointer("/nhwmm/bench-only"))
                .and_then(|v| v.as_bool())
                .unwrap_or(false);
            for t in &p.targets {
                if t.crate_types.iter().any(|c| c == "cdylib") {
                    fmu_crates.push(FmuCrate {
                        package: p.name.clone(),
                        lib_name: t.name.clone(),
                        bench_only,
                    });
                }
            }
        }
        fmu_crates.sort_by(|a, b| a.lib_name.cmp(&b.lib_name));
        Ok(Self {
            root: meta.workspace_root,
            target_dir: meta.target_directory,
            fmu_crates,
        })
    }

    /// The release build of library `lib_name`, e.g. `target/release/libNhwmmPlant.so`.
    pub fn release_lib(&self, lib_name: &str) -> PathBuf {
        self.target_dir.join("release").join(format!(
            "{}{lib_name}{}",
            std::env::consts::DLL_PREFIX,
            std::env::consts::DLL_SUFFIX
        ))
    }

    /// The default location of a packaged FMU: `<root>/dist/<id>.fmu`.
    pub fn dist_fmu(&self, id: &str) -> PathBuf {
        self.root.join("dist").join(format!("{id}.fmu"))
    }

    /// The public reference trajectory in this workspace
    /// ([`nhwmm_robot::REFERENCE_TRAJECTORY`], data/reference/README.md).
    pub fn reference_trajectory(&self) -> PathBuf {
        self.root.join(nhwmm_robot::REFERENCE_TRAJECTORY)
    }
}
