//! The packager of the project's FMUs (`nhwmm package`), apart from the studies and
//! the co-simulation masters.
//!
//! - [`workspace`]: where the workspace, its target directory and its FMU crates are
//!   (`--workspace DIR`, `$NHWMM_WORKSPACE` or the current directory)
//! - [`package`]: build, probe the binaries, write `dist/<Id>.fmu`
//! - [`portable`]: the glibc-2.17 build with cargo-zigbuild, stripping, the binary check
//! - [`describe`]: the modelDescription read back for the documentation
//! - [`docs`]: writes `documentation/index.html`
//! - [`archive`]: the deterministic zip writer of the `.fmu` and `.ssp` archives
//! - [`error`]: the packager's [`Error`]

#![deny(missing_docs)]

pub mod archive;
pub mod describe;
pub mod docs;
pub mod error;
pub mod package;
pub mod portable;
pub mod workspace;

pub use error::{Error, Result};
