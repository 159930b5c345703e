//! The NhwmmPlant model: the NH-WMM dynamics of docs/model.md §1 (in `nhwmm-robot`)
//! behind the FMU's interface. [`variables`] declares the interface once (the
//! modelDescription and the get/set dispatch come from it); [`plant`] maps it onto
//! the physics as an [`fmi_layer::Model`]. Plain Rust: the exported C ABI is the
//! `fmu-plant` cdylib, so this crate can forbid `unsafe` and be linked by tests,
//! benches and other FMUs (the floor) without their `fmi2*` symbols.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod plant;
// The fields are the FMI variables; each one's doc comment is its description.
#[allow(missing_docs)]
pub mod variables;

pub use nhwmm_robot::cases::Pulse;
pub use plant::Plant;
