//! The master's logger: nhwmm-cosim's ([`nhwmm_cosim::log`]), re-exported.

pub use nhwmm_cosim::log::{init, take_last};
