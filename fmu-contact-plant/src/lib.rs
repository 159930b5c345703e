//! NhwmmContactPlant: NhwmmPlant's interface on MuJoCo contact physics, as an FMI 2.0
//! Co-Simulation FMU. The model and its declaration live in `nhwmm-contact-plant`;
//! this crate only exports them.

// The library is named after the FMI modelIdentifier, as the .fmu layout requires.
#![allow(non_snake_case)]

fmi_layer::export_fmu!(nhwmm_contact_plant::ContactPlant);
