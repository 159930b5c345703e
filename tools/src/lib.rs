//! The project's tools: the packager of the FMUs and the co-simulation masters that
//! run them through rust-fmi, as an outside tool would.
//!
//! - [`workspace`]: where the workspace, its target directory and its FMU crates are
//! - [`package`], [`portable`], [`describe`], [`docs`], [`ssp`]: `nhwmm package`
//!   (build, strip, check, `.fmu`, `.ssp`); [`model_md`]: `nhwmm docs` (the generated
//!   tables of docs/model.md)
//! - [`fmu`], [`master_log`]: the master's wrapper of a rust-fmi CS instance
//! - [`simulate`], [`table`], [`plot`]: the plant alone, its CSV and its PNG
//! - [`coupling`], [`scenario`], [`master`]: the Gauss-Seidel co-simulation of the
//!   case studies; [`board_emulator`]: the emulator process for link mode
//! - [`metrics`], [`figures`], [`animate`], [`study`], [`results`]: `nhwmm run` and
//!   `nhwmm results` (docs/results.md)

pub mod animate;
pub mod archive;
pub mod board_emulator;
pub mod coupling;
pub mod describe;
pub mod docs;
pub mod figures;
pub mod fmu;
pub mod master;
pub mod master_log;
pub mod metrics;
pub mod model_md;
pub mod package;
pub mod plot;
pub mod portable;
pub mod results;
pub mod scenario;
pub mod simulate;
pub mod ssp;
pub mod study;
pub mod table;
pub mod workspace;
