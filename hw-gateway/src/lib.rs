//! NhwmmGateway: the prototype's encoder counter, PWM motor-controller and
//! current-amplifier boards (paper section V.B, docs/model.md §2) as an FMI 2.0
//! Co-Simulation FMU. The model and its declaration live in `nhwmm-boards`; this
//! crate only exports them.

// The library is named after the FMI modelIdentifier, as the .fmu layout requires.
#![allow(non_snake_case)]

fmi_layer::export_fmu!(nhwmm_boards::Gateway);
