//! NhwmmFloor: NhwmmPlant's interface with a model that does nothing, for benchmarks.
//!
//! The per-step cost of an FMU seen by a master is the cost of its physics plus the cost
//! of the FMI layer and the master's own calls. This FMU declares exactly NhwmmPlant's
//! variables (the plant's declaration file is compiled into this crate, so the two
//! tables cannot drift apart) but its `do_step` only copies the inputs' sum into one
//! output, so the same master loop run on both FMUs separates the two costs.
//!
//! The plant's declaration is included by path rather than by depending on the
//! `fmu-plant` crate: that crate's `export_fmu!` symbols would clash with this one's.

// The library is named after the FMI modelIdentifier, as the .fmu layout requires.
#![allow(non_snake_case)]

#[path = "../../../fmu-plant/src/variables.rs"]
pub mod plant_variables;

use fmi_layer::{Logger, Model, Values};
use model_description::ModelInfo;
use plant_variables::Var;
use serde::{Deserialize, Serialize};

/// The model: no state at all.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Floor;

/// NhwmmPlant's declaration under the identifier `NhwmmFloor`.
pub fn model_info() -> ModelInfo {
    let mut info = plant_variables::model_info();
    info.model_identifier = "NhwmmFloor";
    info.model_name = "NhwmmFloor";
    info.description = "Benchmark floor: NhwmmPlant's interface, physics that do nothing";
    info
}

impl Model for Floor {
    fn model_info() -> ModelInfo {
        model_info()
    }

    fn configure(_values: &mut Values, _start_time: f64, _log: &Logger) -> Result<Self, String> {
        Ok(Self)
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        _t: f64,
        _h: f64,
        _log: &Logger,
    ) -> Result<(), String> {
        // touch the inputs and one output so the step is not entirely empty
        let sum = values.real(Var::tau_R) + values.real(Var::tau_L);
        values.set_real(Var::kinetic_energy, sum);
        Ok(())
    }
}

fmi_layer::export_fmu!(Floor);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_variables_as_the_plant_under_another_identifier() {
        let floor = model_info();
        let plant = plant_variables::model_info();
        floor.validate().unwrap();
        assert_eq!(floor.model_identifier, "NhwmmFloor");
        assert_eq!(floor.variables, plant.variables);
        assert_ne!(floor.guid().unwrap(), plant.guid().unwrap());
    }
}
