//! The NhwmmContactPlant model: NhwmmPlant's interface (docs/model.md §2, every
//! input, output and parameter under the same name) on a rigid-body model with
//! frictional contacts in MuJoCo 3.17.0 (through mujoco-rs), where the wheels can
//! slip and a caster carries the base (docs/contact.md). [`mjcf`] writes the MuJoCo
//! model from the robot's `Params`, [`engine`] steps it with the tyre forces of [`tyre`], [`variables`] declares the
//! interface, [`plant`] is the [`fmi_layer::Model`]. Plain Rust with no `unsafe`: the
//! C ABI is the `fmu-contact-plant` cdylib.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod compare;
#[allow(missing_docs)]
pub mod engine;
pub mod mjcf;
pub mod plant;
pub mod tyre;
// The variants are the FMI variable names; each one's description is its declaration.
#[allow(missing_docs)]
pub mod variables;

pub use plant::ContactPlant;
