//! Where things are: the workspace root, the target directory, and which workspace
//! crates build an FMU (from `cargo metadata`, so a new FMU crate needs no change here).

use crate::error::{bail, Error, Result};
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
    /// `[package.metadata.nhwmm] build-with = [...]`: packages built along with this
    /// one (the gateway's board emulator, for link mode).
    pub build_with: Vec<String>,
    /// `[package.metadata.nhwmm] bundle = [...]`: shared libraries (paths from the
    /// workspace root) the FMU carries beside its binary in `binaries/<platform>/`,
    /// which its binary finds through its rpath `$ORIGIN` (the contact plant's MuJoCo).
    pub bundle: Vec<PathBuf>,
    /// `[package.metadata.nhwmm] resources = [...]`: files (paths from the workspace
    /// root) the FMU carries in `resources/`.
    pub resources: Vec<PathBuf>,
    /// `[package.metadata.nhwmm] glibc-floor = "2.27"`: the newest glibc the FMU as a
    /// whole may need, if a bundled library needs more than
    /// [`crate::portable::GLIBC_FLOOR`] (the FMU's own binary is still built and
    /// checked for that floor).
    pub glibc_floor: (u32, u32),
}

/// A cargo workspace as `cargo metadata` describes it.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// The workspace root.
    pub root: PathBuf,
    /// Its target directory.
    pub target_dir: PathBuf,
    /// Its FMU crates.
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

/// The environment variable naming the workspace directory (`--workspace` wins).
pub const WORKSPACE_ENV: &str = "NHWMM_WORKSPACE";

/// The workspace's `Cargo.toml`: in `dir` if given (`nhwmm --workspace DIR`), else in
/// `$NHWMM_WORKSPACE`, else the nearest one at or above the current directory that
/// declares `[workspace]`. Never where the binary was built, so an installed copy
/// (`cargo install --path tools`) works on any checkout.
pub fn find_manifest(dir: Option<&Path>) -> Result<PathBuf> {
    let given = dir
        .map(Path::to_path_buf)
        .or_else(|| std::env::var_os(WORKSPACE_ENV).map(PathBuf::from));
    if let Some(d) = given {
        let m = d.join("Cargo.toml");
        if !m.is_file() {
            bail!(
                "{} has no Cargo.toml: --workspace (or ${WORKSPACE_ENV}) must name the nhwmm-fmi checkout",
                d.display()
            );
        }
        return Ok(m);
    }
    let cwd = std::env::current_dir().map_err(Error::io("cannot read the current directory"))?;
    for d in cwd.ancestors() {
        let m = d.join("Cargo.toml");
        let Ok(text) = std::fs::read_to_string(&m) else {
            continue;
        };
        if text.lines().any(|l| l.trim() == "[workspace]") {
            return Ok(m);
        }
    }
    bail!(
        "no Cargo.toml with [workspace] at or above {}: run nhwmm inside the nhwmm-fmi checkout or give --workspace DIR (or ${WORKSPACE_ENV})",
        cwd.display()
    )
}

/// [`find_manifest`] without a flag (tests, benches, helper binaries run inside the
/// checkout); if nothing is found, `Cargo.toml`, which `cargo metadata` then reports.
pub fn default_manifest() -> PathBuf {
    find_manifest(None).unwrap_or_else(|_| PathBuf::from("Cargo.toml"))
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
            .map_err(Error::io("cannot run `cargo metadata`"))?;
        if !out.status.success() {
            bail!(
                "`cargo metadata` failed:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        let meta: Metadata = serde_json::from_slice(&out.stdout).map_err(|source| Error::Json {
            what: "cannot read `cargo metadata` output".into(),
            source,
        })?;
        let mut fmu_crates = Vec::new();
        for p in &meta.packages {
            if !meta.workspace_members.contains(&p.id) {
                continue;
            }
            let nhwmm = p.metadata.as_ref().and_then(|m| m.get("nhwmm"));
            // `fmu = false`: a cdylib that is not an FMU (the Python extension module)
            if nhwmm.and_then(|m| m.get("fmu")).and_then(|v| v.as_bool()) == Some(false) {
                continue;
            }
            let bench_only = nhwmm
                .and_then(|m| m.get("bench-only"))
                .and_then(|v| v.as_bool())
                .unwrap_or(false);
            let build_with: Vec<String> = nhwmm
                .and_then(|m| m.get("build-with"))
                .and_then(|v| v.as_array())
                .map(|a| {
                    a.iter()
                        .filter_map(|v| v.as_str().map(str::to_owned))
                        .collect()
                })
                .unwrap_or_default();
            let paths = |key: &str| -> Vec<PathBuf> {
                nhwmm
                    .and_then(|m| m.get(key))
                    .and_then(|v| v.as_array())
                    .map(|a| {
                        a.iter()
                            .filter_map(|v| v.as_str().map(PathBuf::from))
                            .collect()
                    })
                    .unwrap_or_default()
            };
            let (bundle, resources) = (paths("bundle"), paths("resources"));
            let glibc_floor = match nhwmm.and_then(|m| m.get("glibc-floor")) {
                None => crate::portable::GLIBC_FLOOR,
                Some(v) => v
                    .as_str()
                    .and_then(crate::portable::parse_version)
                    .ok_or_else(|| {
                        Error::Invalid(format!(
                            "{}: [package.metadata.nhwmm] glibc-floor = {v} is not a version such as \"2.27\"",
                            p.name
                        ))
                    })?,
            };
            for t in &p.targets {
                if t.crate_types.iter().any(|c| c == "cdylib") {
                    fmu_crates.push(FmuCrate {
                        package: p.name.clone(),
                        lib_name: t.name.clone(),
                        bench_only,
                        build_with: build_with.clone(),
                        bundle: bundle.clone(),
                        resources: resources.clone(),
                        glibc_floor,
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
