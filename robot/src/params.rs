//! Physical parameters of the NH-WMM (paper Table I, docs/model.md §1).

/// Every physical parameter of docs/model.md §1, in SI units (units, bounds and the
/// FMU parameter names: [`PARAMETERS`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Params {
    /// `m_w`: mass of each wheel
    pub m_w: f64,
    /// `m_c`: mass of the mobile base
    pub m_c: f64,
    /// `m_1`: mass of link 1
    pub m_1: f64,
    /// `m_2`: mass of link 2
    pub m_2: f64,
    /// `I_w`: spin inertia of each wheel
    pub i_w: f64,
    /// `I_c`: inertia of the base about its CM
    pub i_c: f64,
    /// `I_1`: inertia of link 1 about its CM
    pub i_1: f64,
    /// `I_2`: inertia of link 2 about its CM
    pub i_2: f64,
    /// `I_m`: inertia of each wheel about a vertical diameter
    pub i_m: f64,
    /// `b`: half the wheel track
    pub b: f64,
    /// `r`: wheel radius
    pub r: f64,
    /// `d`: axle behind the base CM
    pub d: f64,
    /// `L_a`: look-ahead point (joint 1) ahead of the base CM
    pub l_a: f64,
    /// `L_1`: length of link 1
    pub l_1: f64,
    /// `L_2`: length of link 2
    pub l_2: f64,
    /// `l_c1`: joint 1 to the CM of link 1
    pub l_c1: f64,
    /// `l_c2`: joint 2 to the CM of link 2
    pub l_c2: f64,
    /// `c_w`: viscous friction of each wheel
    pub c_w: f64,
    /// `c_1`: viscous friction of joint 1
    pub c_1: f64,
    /// `c_2`: viscous friction of joint 2
    pub c_2: f64,
}

impl Default for Params {
    /// Table I of the paper; `l_c1`, `l_c2` at mid-link, `I_m` and friction zero (docs/model.md §1).
    fn default() -> Self {
        Self {
            m_w: 0.159,
            m_c: 17.25,
            m_1: 2.56,
            m_2: 1.07,
            i_w: 0.0002,
            i_c: 0.297,
            i_1: 0.148,
            i_2: 0.0228,
            i_m: 0.0,
            b: 0.182,
            r: 0.0508,
            d: 0.116,
            l_a: 0.100,
            l_1: 0.514,
            l_2: 0.362,
            l_c1: 0.257,
            l_c2: 0.181,
            c_w: 0.0,
            c_1: 0.0,
            c_2: 0.0,
        }
    }
}

impl Params {
    /// `L_d = d + L_a`, the axle-to-look-ahead distance of paper (4).
    #[inline]
    pub fn l_d(&self) -> f64 {
        self.d + self.l_a
    }

    /// `r / (2 b)`: the heading rate per unit of wheel-rate difference, from the
    /// rolling constraints (paper (1)): `phi' = r (dtheta_R - dtheta_L) / (2 b)`.
    #[inline]
    pub fn yaw_per_wheel_rate(&self) -> f64 {
        self.r / (2.0 * self.b)
    }

    /// The heading rate `phi'` of the wheel rates (or angle increments) `(w_r, w_l)`.
    #[inline]
    pub fn yaw_rate(&self, w_r: f64, w_l: f64) -> f64 {
        self.yaw_per_wheel_rate() * (w_r - w_l)
    }

    /// Rejects parameters for which the model is not a physical robot: every value
    /// finite; `m_c`, `b`, `r`, `L_1`, `L_2` positive; the other masses, the inertias
    /// and the friction coefficients non-negative; and `L_a != -d` (paper section IV:
    /// there the look-ahead Jacobian (4) is singular).
    ///
    /// It does not check that the reduced inertia matrix `H` of (10) is positive
    /// definite: that depends on the configuration too (links with neither mass nor
    /// inertia leave it singular everywhere, some mass distributions only at some arm
    /// angles). [`crate::dynamics::ReducedDynamics::solve`] refuses an `H` that is not,
    /// wherever it is evaluated: NhwmmPlant checks the initial state at
    /// initialization, and a step that meets one fails.
    pub fn validate(&self) -> Result<(), String> {
        let named = PARAMETERS.map(|info| (info, info.value(self)));
        for (info, value) in named {
            if !value.is_finite() {
                return Err(format!("parameter {} = {value} is not finite", info.name));
            }
        }
        for (info, value) in named {
            if info.non_negative && !info.positive && value < 0.0 {
                return Err(format!(
                    "parameter {} = {value} must not be negative",
                    info.name
                ));
            }
        }
        // positive: at least the smallest normal double, the `min` the FMUs declare
        for (info, value) in named {
            if info.positive && value < f64::MIN_POSITIVE {
                return Err(format!(
                    "parameter {} = {value} must be positive",
                    info.name
                ));
            }
        }
        let scale = self.d.abs().max(self.l_a.abs()).max(self.b);
        if self.l_d().abs() <= 1e-9 * scale {
            return Err(format!(
                "L_a = {} equals -d = {}: the look-ahead point sits on the wheel axle, where its Jacobian (paper (4)) is singular",
                self.l_a, -self.d
            ));
        }
        Ok(())
    }
}

/// One field of [`Params`] as the outside world names it (docs/model.md §1): the
/// FMUs declare their parameters from this table, [`Params::validate`] names them.
#[derive(Debug, Clone, Copy)]
pub struct ParamInfo {
    /// the FMU variable name (docs/model.md §1)
    pub name: &'static str,
    /// the SI unit, as the modelDescription's `UnitDefinitions` name it
    pub unit: &'static str,
    /// one line for the modelDescription and docs/model.md's Table I
    pub description: &'static str,
    /// masses, inertias and friction: declared with `min = 0`
    pub non_negative: bool,
    /// rejected at `<= 0` by [`Params::validate`]
    pub positive: bool,
    /// the field
    pub field: fn(&mut Params) -> &mut f64,
}

impl ParamInfo {
    /// The field's value in `p`.
    pub fn value(&self, p: &Params) -> f64 {
        let mut p = *p;
        *(self.field)(&mut p)
    }
}

const fn info(
    name: &'static str,
    unit: &'static str,
    (non_negative, positive): (bool, bool),
    field: fn(&mut Params) -> &mut f64,
    description: &'static str,
) -> ParamInfo {
    ParamInfo {
        name,
        unit,
        description,
        non_negative,
        positive,
        field,
    }
}

/// `(non_negative, positive)` of [`ParamInfo`]
const NON_NEGATIVE: (bool, bool) = (true, false);
const POSITIVE_MIN_ZERO: (bool, bool) = (true, true);
const POSITIVE: (bool, bool) = (false, true);
const ANY: (bool, bool) = (false, false);

/// Every field of [`Params`], in the FMUs' declaration order.
#[rustfmt::skip]
pub const PARAMETERS: [ParamInfo; 20] = [
    info("m_w", "kg", NON_NEGATIVE, |p| &mut p.m_w, "Mass of each wheel, at its hub"),
    info("m_c", "kg", POSITIVE_MIN_ZERO, |p| &mut p.m_c, "Mass of the mobile base (casters, batteries, motors)"),
    info("m_1", "kg", NON_NEGATIVE, |p| &mut p.m_1, "Mass of link 1"),
    info("m_2", "kg", NON_NEGATIVE, |p| &mut p.m_2, "Mass of link 2 with the end-effector plate"),
    info("I_w", "kg.m2", NON_NEGATIVE, |p| &mut p.i_w, "Spin inertia of each wheel about its axle"),
    info("I_c", "kg.m2", NON_NEGATIVE, |p| &mut p.i_c, "Inertia of the base about its CM"),
    info("I_1", "kg.m2", NON_NEGATIVE, |p| &mut p.i_1, "Inertia of link 1 about its CM"),
    info("I_2", "kg.m2", NON_NEGATIVE, |p| &mut p.i_2, "Inertia of link 2 about its CM"),
    info("I_m", "kg.m2", NON_NEGATIVE, |p| &mut p.i_m, "Inertia of each wheel about a vertical diameter"),
    info("b", "m", POSITIVE, |p| &mut p.b, "Half the distance between the wheels"),
    info("r", "m", POSITIVE, |p| &mut p.r, "Wheel radius"),
    info("d", "m", ANY, |p| &mut p.d, "Distance of the wheel axle behind the base CM"),
    info("L_a", "m", ANY, |p| &mut p.l_a, "Distance of the look-ahead point (joint 1) ahead of the base CM"),
    info("L_1", "m", POSITIVE, |p| &mut p.l_1, "Length of link 1"),
    info("L_2", "m", POSITIVE, |p| &mut p.l_2, "Length of link 2 (joint 2 to end-effector)"),
    info("l_c1", "m", ANY, |p| &mut p.l_c1, "Distance from joint 1 to the CM of link 1"),
    info("l_c2", "m", ANY, |p| &mut p.l_c2, "Distance from joint 2 to the CM of link 2"),
    info("c_w", "N.m.s/rad", NON_NEGATIVE, |p| &mut p.c_w, "Viscous friction of each wheel on its spin rate"),
    info("c_1", "N.m.s/rad", NON_NEGATIVE, |p| &mut p.c_1, "Viscous friction of joint 1 on dq_1"),
    info("c_2", "N.m.s/rad", NON_NEGATIVE, |p| &mut p.c_2, "Viscous friction of joint 2 on dq_2"),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_names_every_field_once() {
        let mut p = Params::default();
        for (info, k) in PARAMETERS.iter().zip(1..) {
            *(info.field)(&mut p) = f64::from(k);
        }
        for (info, k) in PARAMETERS.iter().zip(1..) {
            assert_eq!(info.value(&p), f64::from(k), "{}", info.name);
        }
        let mut names: Vec<_> = PARAMETERS.iter().map(|i| i.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), PARAMETERS.len());
    }

    #[test]
    fn table_one_is_valid() {
        assert_eq!(Params::default().validate(), Ok(()));
    }

    #[test]
    fn rejects_non_physical_values() {
        let bad = [
            Params {
                m_c: -1.0,
                ..Default::default()
            },
            Params {
                i_1: -0.1,
                ..Default::default()
            },
            Params {
                r: 0.0,
                ..Default::default()
            },
            Params {
                b: f64::NAN,
                ..Default::default()
            },
            Params {
                c_w: -1e-3,
                ..Default::default()
            },
            Params {
                l_a: -0.116,
                ..Default::default()
            },
        ];
        for p in bad {
            assert!(p.validate().is_err(), "accepted {p:?}");
        }
    }

    #[test]
    fn singular_look_ahead_message_names_the_cause() {
        let p = Params {
            l_a: -0.116,
            ..Default::default()
        };
        assert!(p.validate().unwrap_err().contains("singular"));
    }
}
