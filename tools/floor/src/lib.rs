//! NhwmmFloor: NhwmmPlant's interface with a model that does nothing, for benchmarks.
//!
//! The per-step cost of an FMU seen by a master is the cost of its physics plus the cost
//! of the FMI layer and the master's own calls. This FMU declares exactly NhwmmPlant's
//! variables (it reuses the plant model crate's declaration, `nhwmm_plant::variables`,
//! so the two tables cannot drift apart) but its `do_step` only copies the inputs' sum into one
//! output, so the same master loop run on both FMUs separates the two costs.
//! It depends on the model crate `nhwmm-plant`, not on the `fmu-plant` cdylib, so
//! no other FMU's `fmi2*` symbols end up in this library.

// The library is named after the FMI modelIdentifier, as the .fmu layout requires.
#![allow(non_snake_case)]

use fmi_layer::{Logger, Model, ModelError, Values};
use model_description::ModelInfo;
pub use nhwmm_plant::variables as plant_variables;
use plant_variables::VAR;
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

    fn configure(
        _values: &mut Values,
        _start_time: f64,
        _log: &Logger,
    ) -> Result<Self, ModelError> {
        Ok(Self)
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        _t: f64,
        _h: f64,
        _log: &Logger,
    ) -> Result<(), ModelError> {
        // touch the inputs and one output so the step is not entirely empty
        let sum = values.real(VAR.inputs.tau_R) + values.real(VAR.inputs.tau_L);
        values.set_real(VAR.outputs.kinetic_energy, sum);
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
