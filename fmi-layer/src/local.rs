//! Instances of a [`Model`] in this process, without a shared library: the same
//! [`Instance`] (state machine, checks, get/set dispatch, FMU state) that the C ABI
//! drives, created from safe Rust. For masters that run a model in-process
//! (`nhwmm-cosim`'s local backend, tests, benchmarks).

use crate::instance::Instance;
use crate::logger::{Logger, Sink};
use crate::model::{Described, Model};

/// `M`'s validated declaration, built once per process and type: the entry of
/// [`crate::model::described`], the registry the C ABI of an exported model reads too.
pub fn described<M: Model>() -> Result<&'static Described, String> {
    crate::model::described::<M>()
        .as_ref()
        .map_err(Clone::clone)
}

/// A new instance called `name` of `M`, logging to `sink` (every category if
/// `debug`, else warnings and errors), as `fmi2Instantiate` would make it.
pub fn instantiate<M: Model>(name: &str, sink: Sink, debug: bool) -> Result<Instance<M>, String> {
    if name.is_empty() {
        return Err("the instance name is empty".into());
    }
    let described = described::<M>()?;
    Ok(Instance::new(
        described,
        Logger::with_sink(sink, name, described.log_category_names(), debug),
    ))
}
