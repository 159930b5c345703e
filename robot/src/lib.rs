//! The nonholonomic wheeled mobile manipulator of docs/model.md §1: parameters,
//! kinematics, projected reduced dynamics (paper (10)) and their integration.
//! Plain Rust: no FFI, no `unsafe`; the plant and the controller FMUs both use it.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod cases;
pub mod dynamics;
pub mod integrate;
pub mod kinematics;
pub mod params;
pub mod stance;

pub use dynamics::{accelerations, kinetic_energy, ReducedDynamics, Torques};
pub use integrate::{Inputs, Integrator, State};
pub use kinematics::{Coords, Kinematics, Speeds};
pub use params::Params;

/// The public reference trajectory shipped with the repository, relative to the
/// workspace root (data/reference/README.md says where it comes from).
pub const REFERENCE_TRAJECTORY: &str = "data/reference/case_i_const_torque.csv";

/// [`REFERENCE_TRAJECTORY`] in the source tree this crate was built from (for the
/// crate's own tests and examples; tools resolve it against their workspace root).
pub fn reference_trajectory() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(REFERENCE_TRAJECTORY)
}
