//! The project's tools: the co-simulation masters that run the FMUs through rust-fmi,
//! as an outside tool would, the case studies and their report; the packager is the
//! crate `nhwmm-package` (re-exported here as [`workspace`], [`package`], [`portable`],
//! [`describe`], [`docs`], [`archive`]).
//!
//! - [`workspace`], [`package`], [`portable`], [`describe`], [`docs`]: the packager
//!   (`nhwmm-package`: build, strip, check);
//!   [`ssp`]: the `.ssp` systems of `nhwmm package` (from the master's wiring);
//!   [`model_md`]: `nhwmm docs` (the generated tables of docs/model.md)
//! - [`fmu`], [`master_log`]: the master's wrapper of a rust-fmi CS instance
//! - [`simulate`], [`table`], [`plot`]: the plant alone, its CSV and its PNG
//! - [`coupling`], [`scenario`], [`master`]: the Gauss-Seidel co-simulation of the
//!   case studies; [`board_emulator`]: the emulator process for link mode
//! - [`metrics`], [`figures`], [`animate`], [`study`], [`results`]: `nhwmm run` and
//!   `nhwmm results` (docs/results.md)

pub use nhwmm_package::{archive, describe, docs, package, portable, workspace};

pub mod animate;
pub mod board_emulator;
pub mod coupling;
pub mod figures;
pub mod fmu;
pub mod master;
pub mod master_log;
pub mod metrics;
pub mod model_md;
pub mod plot;
pub mod results;
pub mod scenario;
pub mod simulate;
pub mod ssp;
pub mod study;
pub mod table;
