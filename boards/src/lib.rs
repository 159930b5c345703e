//! NhwmmGateway: the prototype's encoder counter, PWM motor-controller and
//! current-amplifier boards (paper section V.B, SPEC section 2) as an FMI 2.0
//! Co-Simulation FMU, emulated in the FMU or reached over a byte link; and the
//! board emulator that serves that link with the NH-WMM physics in real time.
//!
//! Modules: [`boards`] (the SPEC formulas), [`protocol`] (frames, see
//! `PROTOCOL.md`), [`transport`] (TCP / serial with deadlines), [`link`] (the
//! gateway's side of a session), [`framelog`], [`realtime`] (wall-clock pacing),
//! [`gateway`] (the model), [`variables`] (its declaration), [`emulator`] (the
//! board emulator's side).

// The library is named after the FMI modelIdentifier, as the .fmu layout requires.
#![allow(non_snake_case)]
// No panics on the paths a master reaches: checked in CI by clippy.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod boards;
pub mod emulator;
pub mod framelog;
pub mod gateway;
pub mod link;
pub mod protocol;
pub mod realtime;
pub mod transport;
pub mod variables;

pub use gateway::Gateway;

fmi_layer::export_fmu!(gateway::Gateway);
