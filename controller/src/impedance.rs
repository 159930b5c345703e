//! Task-space impedance law (20): the commanded end-effector acceleration `u`.
//!
//! With the decoupling of [`crate::decoupling`] making `x'' = u`, the error
//! `e = x^d - x` obeys (21), `e'' + Kv e' + Kp e = -K_F (F_E^d - F_E)`. Scalar gains
//! act on both axes (docs/model.md §2).

use crate::trajectory::Desired;
use nalgebra::Vector2;

#[derive(Debug, Clone, Copy, PartialEq)]
/// The gains of the task impedance law (20).
pub struct ImpedanceGains {
    /// stiffness `Kp` [1/s^2]
    pub kp: f64,
    /// damping `Kv` [1/s]
    pub kv: f64,
    /// force gain `K_F` [1/kg]
    pub k_f: f64,
}

/// `u = x''^d + Kv (x'^d - x') + Kp (x^d - x) + K_F (F_E^d - F_E)` (20).
pub fn task_acceleration(
    g: &ImpedanceGains,
    desired: &Desired,
    pos: &Vector2<f64>,
    vel: &Vector2<f64>,
    force_desired: &Vector2<f64>,
    force_measured: &Vector2<f64>,
) -> Vector2<f64> {
    desired.acc
        + g.kv * (desired.vel - vel)
        + g.kp * (desired.pos - pos)
        + g.k_f * (force_desired - force_measured)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_term_enters_with_its_gain_and_sign() {
        let g = ImpedanceGains {
            kp: 100.0,
            kv: 20.0,
            k_f: 0.5,
        };
        let d = Desired {
            pos: Vector2::new(1.0, 2.0),
            vel: Vector2::new(0.1, 0.0),
            acc: Vector2::new(0.0, -3.0),
        };
        let u = task_acceleration(
            &g,
            &d,
            &Vector2::new(0.9, 2.0),
            &Vector2::new(0.0, 0.2),
            &Vector2::new(2.0, 0.0),
            &Vector2::new(0.0, 1.0),
        );
        let expect = Vector2::new(
            20.0 * 0.1 + 100.0 * 0.1 + 0.5 * 2.0,
            -3.0 - 20.0 * 0.2 - 0.5,
        );
        assert!((u - expect).norm() < 1e-12, "{u}");
    }
}
