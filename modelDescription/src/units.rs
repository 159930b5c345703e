//! Unit definitions in terms of SI base units (FMI 2.0 `UnitDefinitions/Unit/BaseUnit`).

/// A unit: `value_in_base_units = factor * value`, base units `kg^kg m^m s^s A^a rad^rad`.
/// Only nonzero exponents, and `factor` only when it differs from 1, are written to XML.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitDef {
    /// The name variables' `unit` attributes use (`N.m`, `rad/s`).
    pub name: &'static str,
    /// kilogram exponent
    pub kg: i32,
    /// metre exponent
    pub m: i32,
    /// second exponent
    pub s: i32,
    /// ampere exponent
    pub a: i32,
    /// radian exponent
    pub rad: i32,
    /// `value_in_base_units = factor * value`
    pub factor: f64,
}

impl UnitDef {
    /// A coherent SI unit (factor 1) from its base exponents.
    pub const fn si(name: &'static str, kg: i32, m: i32, s: i32, a: i32, rad: i32) -> Self {
        Self {
            name,
            kg,
            m,
            s,
            a,
            rad,
            factor: 1.0,
        }
    }

    /// Sets the factor to the base unit, e.g. `UnitDef::si("deg", 0, 0, 0, 0, 1).scaled(PI / 180.0)`.
    pub const fn scaled(mut self, factor: f64) -> Self {
        self.factor = factor;
        self
    }
}

/// The units this project's FMUs use, under the names the models write (`"N.m"`, ...).
pub const SI_UNITS: &[UnitDef] = &[
    //           name         kg  m   s   A  rad
    UnitDef::si("m", 0, 1, 0, 0, 0),
    UnitDef::si("rad", 0, 0, 0, 0, 1),
    UnitDef::si("rad/s", 0, 0, -1, 0, 1),
    UnitDef::si("rad/s2", 0, 0, -2, 0, 1),
    UnitDef::si("kg", 1, 0, 0, 0, 0),
    UnitDef::si("kg.m2", 1, 2, 0, 0, 0),
    UnitDef::si("N", 1, 1, -2, 0, 0),
    UnitDef::si("N.m", 1, 2, -2, 0, 0),
    UnitDef::si("N.m/A", 1, 2, -2, -1, 0),
    UnitDef::si("N.m.s/rad", 1, 2, -1, 0, -1),
    UnitDef::si("A", 0, 0, 0, 1, 0),
    UnitDef::si("s", 0, 0, 1, 0, 0),
    UnitDef::si("J", 1, 2, -2, 0, 0),
    UnitDef::si("1/s", 0, 0, -1, 0, 0),
    UnitDef::si("1/s2", 0, 0, -2, 0, 0),
    UnitDef::si("m/s", 0, 1, -1, 0, 0),
    UnitDef::si("m/s2", 0, 1, -2, 0, 0),
    UnitDef::si("1/kg", -1, 0, 0, 0, 0),
];

/// [`SI_UNITS`] as the owned list [`crate::ModelInfo::units`] holds.
pub fn si_units() -> Vec<UnitDef> {
    SI_UNITS.to_vec()
}

/// Looks a unit up by name in `units`.
pub fn find_unit<'a>(units: &'a [UnitDef], name: &str) -> Option<&'a UnitDef> {
    units.iter().find(|u| u.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn si_units_cover_the_required_names_once() {
        let required = [
            "m",
            "rad",
            "rad/s",
            "kg",
            "kg.m2",
            "N",
            "N.m",
            "N.m/A",
            "N.m.s/rad",
            "A",
            "s",
            "J",
            "1/s",
            "1/s2",
            "m/s",
            "m/s2",
        ];
        for name in required {
            assert!(find_unit(SI_UNITS, name).is_some(), "missing {name}");
        }
        let mut names: Vec<_> = SI_UNITS.iter().map(|u| u.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), SI_UNITS.len(), "duplicate unit name");
    }

    #[test]
    fn torque_constant_is_newton_metre_per_ampere() {
        let u = find_unit(SI_UNITS, "N.m/A").unwrap();
        assert_eq!(
            (u.kg, u.m, u.s, u.a, u.rad, u.factor),
            (1, 2, -2, -1, 0, 1.0)
        );
    }
}
