//! The nonholonomic wheeled mobile manipulator of SPEC section 1: parameters,
//! kinematics, projected reduced dynamics (paper (10)) and their integration.
//! Plain Rust: no FFI, no `unsafe`; the plant and the controller FMUs both use it.

pub mod cases;
pub mod dynamics;
pub mod integrate;
pub mod kinematics;
pub mod params;

pub use dynamics::{accelerations, kinetic_energy, ReducedDynamics, Torques};
pub use integrate::{Inputs, Integrator, State};
pub use kinematics::{Coords, Kinematics, Speeds};
pub use params::Params;
