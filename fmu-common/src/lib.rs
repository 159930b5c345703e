//! The robot's physical parameters as FMU variables (SPEC section 1, paper Table I),
//! declared once for both the plant and the controller's own model copy, so the
//! two FMUs cannot disagree on a name, unit or default.
//!
//! An FMU appends [`parameter_declarations`] after its own table and reads them
//! back with [`read_params`], given the value reference of the first one.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

use fmi_layer::Values;
use model_description::VarDecl;
use nhwmm_robot::Params;

/// Whether a parameter must be non-negative (masses, inertias, friction); the
/// remaining physical checks are `Params::validate` at initialization.
#[derive(Clone, Copy)]
enum Sign {
    NonNegative,
    Any,
}

/// (name, unit, description, sign, field) in declaration order.
type Field = fn(&mut Params) -> &mut f64;
const PARAMETERS: [(&str, &str, &str, Sign, Field); 20] = [
    (
        "m_w",
        "kg",
        "Mass of each wheel, at its hub",
        Sign::NonNegative,
        |p| &mut p.m_w,
    ),
    (
        "m_c",
        "kg",
        "Mass of the mobile base (casters, batteries, motors)",
        Sign::NonNegative,
        |p| &mut p.m_c,
    ),
    ("m_1", "kg", "Mass of link 1", Sign::NonNegative, |p| {
        &mut p.m_1
    }),
    (
        "m_2",
        "kg",
        "Mass of link 2 with the end-effector plate",
        Sign::NonNegative,
        |p| &mut p.m_2,
    ),
    (
        "I_w",
        "kg.m2",
        "Spin inertia of each wheel about its axle",
        Sign::NonNegative,
        |p| &mut p.i_w,
    ),
    (
        "I_c",
        "kg.m2",
        "Inertia of the base about its CM",
        Sign::NonNegative,
        |p| &mut p.i_c,
    ),
    (
        "I_1",
        "kg.m2",
        "Inertia of link 1 about its CM",
        Sign::NonNegative,
        |p| &mut p.i_1,
    ),
    (
        "I_2",
        "kg.m2",
        "Inertia of link 2 about its CM",
        Sign::NonNegative,
        |p| &mut p.i_2,
    ),
    (
        "I_m",
        "kg.m2",
        "Inertia of each wheel about a vertical diameter",
        Sign::NonNegative,
        |p| &mut p.i_m,
    ),
    (
        "b",
        "m",
        "Half the distance between the wheels",
        Sign::Any,
        |p| &mut p.b,
    ),
    ("r", "m", "Wheel radius", Sign::Any, |p| &mut p.r),
    (
        "d",
        "m",
        "Distance of the wheel axle behind the base CM",
        Sign::Any,
        |p| &mut p.d,
    ),
    (
        "L_a",
        "m",
        "Distance of the look-ahead point (joint 1) ahead of the base CM",
        Sign::Any,
        |p| &mut p.l_a,
    ),
    ("L_1", "m", "Length of link 1", Sign::Any, |p| &mut p.l_1),
    (
        "L_2",
        "m",
        "Length of link 2 (joint 2 to end-effector)",
        Sign::Any,
        |p| &mut p.l_2,
    ),
    (
        "l_c1",
        "m",
        "Distance from joint 1 to the CM of link 1",
        Sign::Any,
        |p| &mut p.l_c1,
    ),
    (
        "l_c2",
        "m",
        "Distance from joint 2 to the CM of link 2",
        Sign::Any,
        |p| &mut p.l_c2,
    ),
    (
        "c_w",
        "N.m.s/rad",
        "Viscous friction of each wheel on its spin rate",
        Sign::NonNegative,
        |p| &mut p.c_w,
    ),
    (
        "c_1",
        "N.m.s/rad",
        "Viscous friction of joint 1 on dq_1",
        Sign::NonNegative,
        |p| &mut p.c_1,
    ),
    (
        "c_2",
        "N.m.s/rad",
        "Viscous friction of joint 2 on dq_2",
        Sign::NonNegative,
        |p| &mut p.c_2,
    ),
];

/// Names of the parameters, in declaration order.
pub fn parameter_names() -> impl Iterator<Item = &'static str> {
    PARAMETERS.iter().map(|(name, ..)| *name)
}

/// The 20 fixed Real parameters with Table I defaults.
pub fn parameter_declarations() -> Vec<VarDecl> {
    let mut defaults = Params::default();
    PARAMETERS
        .iter()
        .map(|(name, unit, description, sign, field)| {
            let decl = VarDecl::parameter_real(name, unit, *field(&mut defaults), description);
            match sign {
                Sign::NonNegative => decl.with_min(0.0),
                Sign::Any => decl,
            }
        })
        .collect()
}

/// The parameters stored from value reference `first` on.
pub fn read_params(values: &Values, first: u32) -> Params {
    let mut p = Params::default();
    for ((.., field), vr) in PARAMETERS.iter().zip(first..) {
        *field(&mut p) = values.real(vr);
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_description::ModelInfo;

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
        let mut seen: Vec<f64> = PARAMETERS
            .iter()
            .map(|(.., f)| *f(&mut p.clone()))
            .collect();
        seen.sort_by(f64::total_cmp);
        seen.dedup();
        assert_eq!(seen.len(), 20);
        assert_eq!(p.m_w, 100.0);
        assert_eq!(p.c_2, 119.0);
    }
}
