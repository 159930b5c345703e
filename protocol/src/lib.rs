#![doc = include_str!("../PROTOCOL.md")]
//!
//! # This crate
//!
//! `#![no_std]`, no allocation (fixed arrays only), no `unsafe`: the same code runs in
//! the gateway (the host side, `nhwmm-boards`), in the board emulator and in a
//! board's firmware. Modules: [`wire`] (messages, frames, the streaming parser; all
//! re-exported at the crate root) and [`board`] (the board-side state machine).

#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
// No panics on the paths a peer's bytes reach: checked in CI by clippy.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod board;
pub mod wire;

pub use wire::*;
