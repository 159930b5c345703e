//! NhwmmController: the decoupled task/null-space controller of White, Bhatt,
//! Tang, Krovi (paper sections III-IV) for the NH-WMM of `nhwmm-robot`, as plain
//! Rust (no FFI, no `unsafe`, no allocation per step). The FMI 2.0 layer wraps
//! [`Controller`].
//!
//! - [`trajectory`]: desired trajectories of the case studies, [`Reference`]
//! - [`odometry`], [`rate_estimator`], [`sensing`]: from encoders to `q`, `nu`
//! - [`impedance`]: task law (20)
//! - [`null_space`]: look-ahead controllers (22)-(23) and the dynamic variant
//! - [`decoupling`]: `Jbar`, `N`, `M`, the decoupling law (14)-(18)
//! - [`config`]: parameters with SPEC defaults, validation
//! - [`controller`]: the sampled-data step, outputs, state (serde)

// The library is named after the FMI modelIdentifier, which must be `NhwmmController`.
#![allow(non_snake_case)]

pub mod config;
pub mod controller;
pub mod decoupling;
pub mod fmu;
pub mod impedance;
pub mod null_space;
pub mod odometry;
pub mod rate_estimator;
pub mod sensing;
pub mod trajectory;
pub mod variables;

#[cfg(test)]
mod closed_loop;

pub use config::ControllerConfig;
pub use controller::{ControlOutput, Controller};
pub use rate_estimator::RateEstimator;
pub use sensing::{Measurements, PoseSource, RateSource};
pub use trajectory::{Case, Desired, InitialPose, Reference};

fmi_layer::export_fmu!(fmu::ControllerFmu);
