//! NhwmmController: the decoupled task/null-space controller of White, Bhatt,
//! Tang, Krovi (paper sections III-IV) for the NH-WMM of `nhwmm-robot`, as plain
//! Rust (no FFI, no `unsafe`, no allocation per step). The FMI 2.0 layer wraps
//! [`Controller`].
//!
//! - [`trajectory`]: desired trajectories of the case studies, [`Reference`]
//! - [`odometry`], [`rate_estimator`], [`sensing`]: from encoders to `q`, `nu`;
//!   [`sample_check`]: which samples it acts on
//! - [`traction`]: the traction limit (wheel torque caps, wheel-rate guard)
//! - [`impedance`]: task law (20)
//! - [`null_space`]: look-ahead controllers (22)-(23) and the dynamic variant
//! - [`decoupling`]: `Jbar`, `N`, `M`, the decoupling law (14)-(18)
//! - [`config`]: parameters with the defaults of docs/model.md §2, validation
//! - [`controller`]: the sampled-data step, outputs, state (serde)
//! - [`variables`], [`fmu`]: the FMU's declaration and its [`fmi_layer::Model`]
//!
//! This crate is the model; the exported C ABI is the `fmu-controller` cdylib.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod config;
pub mod controller;
pub mod decoupling;
pub mod fmu;
pub mod impedance;
pub mod null_space;
pub mod odometry;
pub mod rate_estimator;
pub mod sample_check;
pub mod sensing;
pub mod traction;
pub mod trajectory;
// The variants are the FMI variable names; each one's description is its declaration.
#[allow(missing_docs)]
pub mod variables;

pub use config::ControllerConfig;
pub use controller::{ControlOutput, Controller};
pub use rate_estimator::RateEstimator;
pub use sensing::{Measurements, PoseSource, RateSource};
pub use trajectory::{Case, Desired, InitialPose, Reference};
