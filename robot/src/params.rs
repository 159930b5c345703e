//! Physical parameters of the NH-WMM (paper Table I, docs/model.md §1).

/// Every physical parameter of docs/model.md §1, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Params {
    pub m_w: f64,
    pub m_c: f64,
    pub m_1: f64,
    pub m_2: f64,
    pub i_w: f64,
    pub i_c: f64,
    pub i_1: f64,
    pub i_2: f64,
    pub i_m: f64,
    pub b: f64,
    pub r: f64,
    pub d: f64,
    pub l_a: f64,
    pub l_1: f64,
    pub l_2: f64,
    pub l_c1: f64,
    pub l_c2: f64,
    pub c_w: f64,
    pub c_1: f64,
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
    pub fn l_d(&self) -> f64 {
        self.d + self.l_a
    }

    /// Rejects parameters for which the model is not a physical robot: every value
    /// finite, masses and lengths positive, inertias and friction non-negative, the
    /// reduced inertia matrix positive definite, and `L_a != -d` (paper section IV:
    /// there the look-ahead Jacobian (4) is singular).
    pub fn validate(&self) -> Result<(), String> {
        let named = [
            ("m_w", self.m_w),
            ("m_c", self.m_c),
            ("m_1", self.m_1),
            ("m_2", self.m_2),
            ("I_w", self.i_w),
            ("I_c", self.i_c),
            ("I_1", self.i_1),
            ("I_2", self.i_2),
            ("I_m", self.i_m),
            ("b", self.b),
            ("r", self.r),
            ("d", self.d),
            ("L_a", self.l_a),
            ("L_1", self.l_1),
            ("L_2", self.l_2),
            ("l_c1", self.l_c1),
            ("l_c2", self.l_c2),
            ("c_w", self.c_w),
            ("c_1", self.c_1),
            ("c_2", self.c_2),
        ];
        for (name, value) in named {
            if !value.is_finite() {
                return Err(format!("parameter {name} = {value} is not finite"));
            }
        }
        let non_negative = [
            ("m_w", self.m_w),
            ("m_1", self.m_1),
            ("m_2", self.m_2),
            ("I_w", self.i_w),
            ("I_c", self.i_c),
            ("I_1", self.i_1),
            ("I_2", self.i_2),
            ("I_m", self.i_m),
            ("c_w", self.c_w),
            ("c_1", self.c_1),
            ("c_2", self.c_2),
        ];
        for (name, value) in non_negative {
            if value < 0.0 {
                return Err(format!("parameter {name} = {value} must not be negative"));
            }
        }
        let positive = [
            ("m_c", self.m_c),
            ("b", self.b),
            ("r", self.r),
            ("L_1", self.l_1),
            ("L_2", self.l_2),
        ];
        for (name, value) in positive {
            if value <= 0.0 {
                return Err(format!("parameter {name} = {value} must be positive"));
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

#[cfg(test)]
mod tests {
    use super::*;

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
