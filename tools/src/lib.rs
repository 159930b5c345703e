//! The project's tools behind the `nhwmm` CLI: what needs both the packager
//! (`nhwmm-package`) and the case studies (`nhwmm-studies`, `nhwmm-report`), all re-exported, so
//! that `nhwmm_tools::<module>` names every module of the CLI.
//!
//! - [`ssp`]: the `.ssp` systems of `nhwmm package` (the studies' wiring, the
//!   packager's zip)
//! - [`model_md`]: `nhwmm docs` (the generated tables of docs/model.md)
//! - [`error`]: the library's [`Error`] (the binary alone uses anyhow)
//! - re-exported from nhwmm-package: [`workspace`], [`package`], [`portable`],
//!   [`describe`], [`docs`], [`archive`] (build, strip, check)
//! - re-exported from nhwmm-studies (the runner): [`fmu`], [`simulate`], [`table`],
//!   [`coupling`], [`scenario`], [`master`], [`board_emulator`], [`metrics`],
//!   [`study`]
//! - re-exported from nhwmm-report: [`plot`], [`figures`], [`animate`], [`results`]

#![deny(missing_docs)]

pub use nhwmm_package::{archive, describe, docs, package, portable, workspace};
pub use nhwmm_report::{animate, figures, plot, results};
pub use nhwmm_studies::{
    board_emulator, coupling, fmu, master, metrics, scenario, simulate, study, table,
};

pub mod error;
pub mod model_md;
pub mod ssp;

pub use error::{Error, Result};
