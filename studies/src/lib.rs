//! The case studies' runner, on the FMUs as an outside tool runs them (rust-fmi,
//! through nhwmm-cosim): what `nhwmm run`, the Python package's `nhwmm.run` and the
//! sweeps need. Its report (figures, animations, docs/results.md) is nhwmm-report's;
//! the `nhwmm` CLI (crate nhwmm-tools) is a thin layer on both.
//!
//! - [`fmu`]: the master's wrapper of a rust-fmi CS instance
//! - [`simulate`], [`table`]: the plant alone and its CSV
//! - [`coupling`], [`scenario`], [`master`]: the Gauss-Seidel co-simulation of the
//!   case studies; [`board_emulator`]: the emulator process for link mode
//! - [`metrics`], [`study`]: `nhwmm run`'s runs, their metrics and CSVs
//! - [`pool`]: FMUs loaded once per process and instances reset and reused, for
//!   many runs in one process (the Python package `nhwmm`, python/)
//! - [`error`]: the crate's [`Error`]

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod board_emulator;
pub mod coupling;
pub mod error;
pub mod fmu;
pub mod master;
pub mod metrics;
pub mod pool;
pub mod scenario;
pub mod simulate;
pub mod study;
pub mod table;

pub use error::{Error, Result};
