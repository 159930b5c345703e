//! The master's view of an FMU: nhwmm-cosim's rust-fmi backend
//! ([`nhwmm_cosim::fmu`]), re-exported for the tools, and how values are shown.

pub use nhwmm_cosim::fmu::{Fmu, FmuSlave};
pub use nhwmm_cosim::{Causality, Kind, Slave, Value, Variable};

/// A value as text: numbers in their shortest exact form, strings quoted.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::Real(x) => crate::table::fmt_f64(*x),
        Value::Integer(x) => x.to_string(),
        Value::Boolean(x) => x.to_string(),
        Value::String(x) => format!("{x:?}"),
    }
}
