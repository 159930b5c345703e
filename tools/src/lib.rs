//! The project's tools: the packager of the FMUs and the co-simulation masters that
//! run them through rust-fmi, as an outside tool would.
//!
//! - [`workspace`]: where the workspace, its target directory and its FMU crates are
//! - [`package`], [`describe`], [`docs`]: `nhwmm package` (build, check, `.fmu`)
//! - [`fmu`], [`master_log`]: the master's wrapper of a rust-fmi CS instance
//! - [`simulate`], [`table`], [`plot`]: runs, their CSV and their PNG

pub mod describe;
pub mod docs;
pub mod fmu;
pub mod master_log;
pub mod package;
pub mod plot;
pub mod simulate;
pub mod table;
pub mod workspace;
