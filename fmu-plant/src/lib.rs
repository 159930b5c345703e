//! NhwmmPlant: the NH-WMM dynamics of SPEC section 1 as an FMI 2.0 Co-Simulation FMU.
//! The physics lives in `nhwmm-robot`; this crate declares the interface and maps it.

// The library is named after the FMI modelIdentifier, as the .fmu layout requires.
#![allow(non_snake_case)]

pub mod plant;
pub mod variables;

pub use plant::Plant;

fmi_layer::export_fmu!(plant::Plant);
