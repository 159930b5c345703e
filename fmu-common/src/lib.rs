//! The robot's physical parameters as a block of FMU variables (docs/model.md §1,
//! paper Table I), [`Robot`], declared once for both the plant and the controller's
//! own model copy, so the two FMUs cannot disagree on a name, unit, default or
//! bound; and the default experiment of every FMU of the project ([`model_info`]).
//!
//! An FMU's interface struct flattens the block in:
//! `#[fmi(flatten(with = fmu_common::Robot))] robot: Params`.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

use fmi_layer::declare::{Block, Spec, POSITIVE};
use fmi_layer::{RealVar, Values};
use model_description::{Causality, ModelInfo, VarDecl};
use nhwmm_robot::params::{ParamInfo, PARAMETERS};
use nhwmm_robot::Params;

/// Names of the parameters, in declaration order.
pub fn parameter_names() -> impl Iterator<Item = &'static str> {
    PARAMETERS.iter().map(|info| info.name)
}

/// The block of the 20 fixed Real parameters of [`Params`], from the robot's table
/// [`PARAMETERS`] (names, units, descriptions and the rules of `Params::validate`):
/// a parameter `Params::validate` requires positive declares `min` =
/// [`POSITIVE`], one it requires non-negative `min = 0` (the remaining physical
/// check, `L_a != -d`, is not a bound). A field's Rust name is its FMI name in
/// lower case (`l_a` is `L_a`).
pub struct Robot;

/// The handles of [`Robot`]'s variables: the first one's value reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RobotVars {
    first: u32,
}

impl RobotVars {
    /// The block with its first variable at `first`.
    pub const fn at(first: u32) -> Self {
        Self { first }
    }

    /// The parameters in `values`.
    pub fn read(&self, values: &Values) -> Result<Params, String> {
        Robot::read(self, values)
    }

    /// Writes `p` into `values`.
    pub fn write(&self, values: &mut Values, p: &Params) {
        Robot::write(p, self, values)
    }

    /// The handle of the parameter called `name` (its FMI name).
    pub fn var(&self, name: &str) -> Option<RealVar> {
        let i = PARAMETERS.iter().position(|p| p.name == name)?;
        Some(RealVar::declared_at(self.first + i as u32))
    }

    /// Each parameter's table row with its handle.
    fn rows(&self) -> impl Iterator<Item = (&'static ParamInfo, RealVar)> {
        PARAMETERS
            .iter()
            .zip(self.first..)
            .map(|(info, vr)| (info, RealVar::declared_at(vr)))
    }
}

/// The bound a parameter declares: the rule of `Params::validate` on it.
fn declared_min(info: &ParamInfo) -> Option<f64> {
    if info.positive {
        Some(POSITIVE)
    } else if info.non_negative {
        Some(0.0)
    } else {
        None
    }
}

impl Block for Robot {
    type Value = Params;
    type Vars = RobotVars;
    const COUNT: u32 = PARAMETERS.len() as u32;

    fn declare(value: &Params, out: &mut Vec<VarDecl>) {
        out.extend(PARAMETERS.iter().map(|info| {
            fmi_layer::declare::decl(
                Spec {
                    name: info.name,
                    causality: Causality::Parameter,
                    tunable: false,
                    unit: info.unit,
                    description: info.description,
                    min: declared_min(info),
                    max: None,
                    initial_deps: None,
                    derivative: None,
                },
                &info.value(value),
            )
        }));
    }

    fn read(vars: &RobotVars, values: &Values) -> Result<Params, String> {
        let mut p = Params::default();
        for (info, var) in vars.rows() {
            *(info.field)(&mut p) = values.real(var);
        }
        Ok(p)
    }

    fn write(value: &Params, vars: &RobotVars, values: &mut Values) {
        for (info, var) in vars.rows() {
            values.set_real(var, info.value(value));
        }
    }

    fn fmi_name(field: &str) -> Option<&'static str> {
        PARAMETERS
            .iter()
            .find(|p| p.name.to_ascii_lowercase() == field)
            .map(|p| p.name)
    }
}

/// The declaration of an FMU of the project (NhwmmPlant, NhwmmContactPlant,
/// NhwmmController, NhwmmGateway) with all its `variables` and the default
/// experiment they all share: case 1 at the communication step of the case studies
/// (docs/model.md §3).
pub fn model_info(
    model_identifier: &'static str,
    description: &'static str,
    variables: Vec<VarDecl>,
) -> ModelInfo {
    fmi_layer::model_info(
        model_identifier,
        description,
        variables,
        nhwmm_robot::cases::STEP,
        nhwmm_robot::cases::CASES[0].stop,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi_layer::declare::declarations;

    const VARS: RobotVars = RobotVars::at(0);

    #[test]
    fn declarations_read_back_as_table_one() {
        let info = ModelInfo::new("T", "t", declarations::<Robot>());
        info.validate().unwrap();
        assert_eq!(
            Robot::read(&VARS, &Values::from_starts(&info)),
            Ok(Params::default())
        );
    }

    #[test]
    fn every_field_is_mapped_once_and_named_by_its_rust_field() {
        let info = ModelInfo::new("T", "t", declarations::<Robot>());
        let mut values = Values::from_starts(&info);
        for (k, name) in (0..).zip(parameter_names()) {
            values.set_real(VARS.var(name).unwrap(), 100.0 + f64::from(k));
        }
        let p = Robot::read(&VARS, &values).unwrap();
        let mut seen: Vec<f64> = PARAMETERS.iter().map(|info| info.value(&p)).collect();
        seen.sort_by(f64::total_cmp);
        seen.dedup();
        assert_eq!(seen.len(), 20);
        assert_eq!((p.m_w, p.l_a, p.c_2), (100.0, 112.0, 119.0));
        let mut back = Values::from_starts(&info);
        Robot::write(&p, &VARS, &mut back);
        assert_eq!(back, values);
        assert_eq!(Robot::fmi_name("l_a"), Some("L_a"));
        assert_eq!(Robot::fmi_name("nope"), None);
    }

    #[test]
    fn the_declared_bounds_are_the_rules_of_validate() {
        for d in declarations::<Robot>() {
            let info = PARAMETERS.iter().find(|p| p.name == d.name).unwrap();
            let mut p = Params::default();
            if let Some(min) = d.min {
                *(info.field)(&mut p) = min;
                assert_eq!(p.validate(), Ok(()), "{}", d.name);
                *(info.field)(&mut p) = fmi_layer::declare::ulp_step(min, false);
                assert!(p.validate().is_err(), "{}", d.name);
            } else {
                *(info.field)(&mut p) = -1.0;
                // d and L_a may be negative (L_a != -d is checked on its own)
                assert!(p.validate().is_ok() || d.name == "d", "{}", d.name);
            }
        }
    }
}
