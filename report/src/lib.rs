//! The case studies' report, over the runs of nhwmm-studies: what links the
//! plotting stack (plotters, png, gif), kept out of the runner so that the Python
//! extension does not link it.
//!
//! - [`plot`]: the plant alone's PNG ([`nhwmm_studies::simulate`])
//! - [`figures`], [`animate`]: a run's figure and its GIF (`nhwmm run`)
//! - [`results`]: `nhwmm results` (docs/results.md)

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod animate;
pub mod figures;
pub mod plot;
pub mod results;
