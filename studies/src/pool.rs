//! FMUs kept for the life of the process and instances kept for reuse, for callers
//! that run many variants in one process (the Python package `nhwmm`, sweeps):
//! [`crate::master::Instances::Pooled`].
//!
//! - Each `.fmu` is unzipped and read once per process: a map by path (and the
//!   file's size and modification time, so a repackaged FMU is loaded anew) behind
//!   a `Mutex`, shared by every thread ([`Fmu`] is `Send + Sync`).
//! - Instances are kept per thread, by (`.fmu`, role): a rust-fmi instance holds the
//!   FMU's raw component pointer and is not `Send`, and runs on parallel threads
//!   need instances of their own anyway. After a run each instance gets `fmi2Reset`
//!   (FMI 2.0 section 2.1.6: back to the state right after `fmi2Instantiate`) and
//!   waits for the next run on its thread; one whose reset fails is freed.

use crate::coupling::Role;
use crate::error::{bail, Error, Result};
use crate::fmu::{Fmu, Slave};
use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::SystemTime;

/// Which file a loaded FMU came from: its canonical path, size and modification time.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct FileKey {
    path: PathBuf,
    len: u64,
    modified: Option<SystemTime>,
}

impl FileKey {
    fn of(path: &Path) -> Result<Self> {
        if !path.exists() {
            bail!(
                "{} does not exist: run `nhwmm package` first",
                path.display()
            );
        }
        let canonical = path
            .canonicalize()
            .map_err(Error::io(format!("cannot resolve {}", path.display())))?;
        let meta = std::fs::metadata(&canonical)
            .map_err(Error::io(format!("cannot read {}", canonical.display())))?;
        Ok(Self {
            path: canonical,
            len: meta.len(),
            modified: meta.modified().ok(),
        })
    }
}

fn loaded() -> &'static Mutex<HashMap<FileKey, Fmu>> {
    static LOADED: OnceLock<Mutex<HashMap<FileKey, Fmu>>> = OnceLock::new();
    LOADED.get_or_init(Default::default)
}

static LOADS: AtomicUsize = AtomicUsize::new(0);
static INSTANTIATIONS: AtomicUsize = AtomicUsize::new(0);
static REUSES: AtomicUsize = AtomicUsize::new(0);

/// An idle instance: what it instantiates, and for which role.
type IdleKey = (FileKey, Role);

thread_local! {
    static IDLE: RefCell<HashMap<IdleKey, Vec<Box<dyn Slave>>>> = RefCell::new(HashMap::new());
}

/// What the pool did so far in this process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counts {
    /// `.fmu` files unzipped and read (`Fmu::load`)
    pub loads: usize,
    /// instances created (`fmi2Instantiate`)
    pub instantiations: usize,
    /// runs that got an instance back after its `fmi2Reset`, instead of a new one
    pub reuses: usize,
}

/// The counters of this process.
pub fn counts() -> Counts {
    Counts {
        loads: LOADS.load(Ordering::Relaxed),
        instantiations: INSTANTIATIONS.load(Ordering::Relaxed),
        reuses: REUSES.load(Ordering::Relaxed),
    }
}

/// An FMU of the pool, and which file it came from.
#[derive(Clone)]
pub struct Loaded {
    file: FileKey,
    fmu: Fmu,
}

impl Loaded {
    /// The FMU.
    pub fn fmu(&self) -> &Fmu {
        &self.fmu
    }
}

/// The FMU at `path`, loaded on first use in this process.
pub fn fmu(path: &Path) -> Result<Loaded> {
    let file = FileKey::of(path)?;
    // the lock is held while loading, so two threads never unzip the same file twice
    let mut map = loaded()
        .lock()
        .map_err(|_| Error::Invalid("the FMU cache is poisoned (a thread panicked)".into()))?;
    if let Some(fmu) = map.get(&file) {
        return Ok(Loaded {
            file,
            fmu: fmu.clone(),
        });
    }
    let fmu = Fmu::load(path)?;
    LOADS.fetch_add(1, Ordering::Relaxed);
    // a repackaged file replaces the old entry (instances of it keep it alive)
    map.retain(|k, _| k.path != file.path);
    map.insert(file.clone(), fmu.clone());
    Ok(Loaded { file, fmu })
}

/// An instance of `loaded` (the model `id`) for `role`, ready for
/// `fmi2SetupExperiment`: an idle one of this thread, else a new one, named by
/// [`crate::master::instance_name`].
pub fn take(loaded: &Loaded, role: Role, id: &str) -> Result<Box<dyn Slave>> {
    let key = (loaded.file.clone(), role);
    if let Some(s) = IDLE.with(|idle| idle.borrow_mut().get_mut(&key).and_then(Vec::pop)) {
        REUSES.fetch_add(1, Ordering::Relaxed);
        return Ok(s);
    }
    let s = loaded
        .fmu
        .instantiate(&crate::master::instance_name(id), false)?;
    INSTANTIATIONS.fetch_add(1, Ordering::Relaxed);
    Ok(Box::new(s))
}

/// Gives back an instance of `loaded` taken for `role`: `fmi2Reset`, then kept idle
/// on this thread; freed if the reset fails (the FMU stays loaded).
pub fn give_back(loaded: &Loaded, role: Role, mut slave: Box<dyn Slave>) {
    if slave.reset().is_ok() {
        IDLE.with(|idle| {
            idle.borrow_mut()
                .entry((loaded.file.clone(), role))
                .or_default()
                .push(slave)
        });
    }
}

/// Frees this thread's idle instances and forgets the loaded FMUs (their unzipped
/// directories go when the last instance of them does): at exit, or to reload.
pub fn clear() {
    IDLE.with(|idle| idle.borrow_mut().clear());
    if let Ok(mut map) = loaded().lock() {
        map.clear();
    }
}
