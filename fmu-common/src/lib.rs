//! The robot's physical parameters as FMU variables (docs/model.md §1, paper Table I),
//! declared once for both the plant and the controller's own model copy, so the
//! two FMUs cannot disagree on a name, unit or default; and the default experiment
//! of every FMU of the project ([`model_info`]).
//!
//! An FMU appends [`parameter_declarations`] after its own table and reads them
//! back with [`read_params`], given the value reference of the first one.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

use fmi_layer::Values;
use model_description::{ModelInfo, VarDecl};
use nhwmm_robot::params::PARAMETERS;
use nhwmm_robot::Params;

/// Names of the parameters, in declaration order.
pub fn parameter_names() -> impl Iterator<Item = &'static str> {
    PARAMETERS.iter().map(|info| info.name)
}

/// The 20 fixed Real parameters with Table I defaults; masses, inertias and
/// friction declare `min = 0` (the remaining physical checks are
/// `Params::validate` at initialization).
pub fn parameter_declarations() -> Vec<VarDecl> {
    let defaults = Params::default();
    PARAMETERS
        .iter()
        .map(|info| {
            let decl = VarDecl::parameter_real(
                info.name,
                info.unit,
                info.value(&defaults),
                info.description,
            );
            if info.non_negative {
                decl.with_min(0.0)
            } else {
                decl
            }
        })
        .collect()
}

/// The declaration of an FMU of the project (NhwmmPlant, NhwmmContactPlant,
/// NhwmmController, NhwmmGateway) with all its `variables` (the robot FMUs'
/// [`parameter_declarations`] among them) and the default experiment they all share:
/// case 1 at the communication step of the case studies (docs/model.md §3).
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

/// The parameters stored from value reference `first` on.
pub fn read_params(values: &Values, first: u32) -> Params {
    let mut p = Params::default();
    for (info, vr) in PARAMETERS.iter().zip(first..) {
        *(info.field)(&mut p) = values.real(vr);
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declarations_read_back_as_table_one() {
        let info = ModelInfo::new("T", "t", parameter_declarations());
        info.validate().unwrap();
        assert_eq!(
            read_params(&Values::from_starts(&info), 0),
            Params::default()
        );
    }

    #[test]
    fn every_field_is_mapped_once() {
        let info = ModelInfo::new("T", "t", parameter_declarations());
        let mut values = Values::from_starts(&info);
        for vr in 0..20u32 {
            values.set_real(vr, 100.0 + f64::from(vr));
        }
        let p = read_params(&values, 0);
        let mut seen: Vec<f64> = PARAMETERS.iter().map(|info| info.value(&p)).collect();
        seen.sort_by(f64::total_cmp);
        seen.dedup();
        assert_eq!(seen.len(), 20);
        assert_eq!(p.m_w, 100.0);
        assert_eq!(p.c_2, 119.0);
    }
}
