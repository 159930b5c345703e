//! The NhwmmGateway model: the prototype's encoder counter, PWM motor-controller and
//! current-amplifier boards (paper section V.B, docs/model.md §2), emulated in the
//! model or reached over a byte link, and the link protocol both sides speak.
//!
//! Modules: [`boards`] (the formulas of docs/model.md §2), [`protocol`] (the
//! `nhwmm-protocol` crate: frames and the board side, see `protocol/PROTOCOL.md`),
//! [`transport`] (TCP / serial with deadlines), [`link`] (the
//! gateway's side of a session), [`framelog`], [`realtime`] (wall-clock pacing),
//! [`gateway`] (the model), [`variables`] (its declaration).
//!
//! Plain Rust: the exported C ABI is the `hw-gateway` cdylib and the board emulator
//! (the other side of the link) is `nhwmm-board-emulator`. The serial transport
//! (termios, `poll(2)` through `nix`) is unix-only; elsewhere the link is TCP only.

#![forbid(unsafe_code)]
#![deny(missing_docs)]
// No panics on the paths a master reaches: checked in CI by clippy.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod boards;
pub mod framelog;
pub mod gateway;
pub mod link;
pub mod realtime;
pub mod transport;
// The variants are the FMI variable names; each one's description is its declaration.
#[allow(missing_docs)]
pub mod variables;

pub use gateway::Gateway;

/// The link protocol: the `no_std` crate `nhwmm-protocol` (frames, parser, the
/// board-side state machine), shared with the board emulator and a board's
/// firmware, and a host-side helper.
pub mod protocol {
    pub use nhwmm_protocol::*;

    /// Lower-case hex of `bytes`, for frame logs and messages.
    pub fn hex(bytes: &[u8]) -> String {
        Hex(bytes).to_string()
    }
}
