//! The case studies and their report, on the FMUs as an outside tool runs them
//! (rust-fmi, through nhwmm-cosim). The `nhwmm` CLI (crate nhwmm-tools) is a thin
//! layer on top.
//!
//! - [`fmu`], [`master_log`]: the master's wrapper of a rust-fmi CS instance
//! - [`simulate`], [`table`], [`plot`]: the plant alone, its CSV and its PNG
//! - [`coupling`], [`scenario`], [`master`]: the Gauss-Seidel co-simulation of the
//!   case studies; [`board_emulator`]: the emulator process for link mode
//! - [`metrics`], [`figures`], [`animate`], [`study`], [`results`]: `nhwmm run` and
//!   `nhwmm results` (docs/results.md)
//! - [`pool`]: FMUs loaded once per process and instances reset and reused, for
//!   many runs in one process (the Python package `nhwmm`, python/)
//! - [`error`]: the crate's [`Error`]

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod animate;
pub mod board_emulator;
pub mod coupling;
pub mod error;
pub mod figures;
pub mod fmu;
pub mod master;
pub mod master_log;
pub mod metrics;
pub mod plot;
pub mod pool;
pub mod results;
pub mod scenario;
pub mod simulate;
pub mod study;
pub mod table;

pub use error::{Error, Result};
