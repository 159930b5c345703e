//! NhwmmController: the decoupled task/null-space controller of the paper as an FMI
//! 2.0 Co-Simulation FMU. The model and its declaration live in `nhwmm-controller`;
//! this crate only exports them.

// The library is named after the FMI modelIdentifier, which must be `NhwmmController`.
#![allow(non_snake_case)]

fmi_layer::export_fmu!(nhwmm_controller::fmu::ControllerFmu);
