//! How the robot stands on the ground: its two wheels and a caster (the contact
//! plant's geometry, docs/contact.md §1), and the loads they carry. The ideal model
//! (docs/model.md §1) needs none of it; the contact plant's defaults and the
//! controller's traction limit (docs/contact.md §6) read the geometry from here.
//!
//! Every body is at hub height `r` (the planar motion happens there), the wheels touch
//! the ground below their hubs at `(-d, -b)` (right) and `(-d, +b)` (left) from the base
//! CM, chassis frame, the caster at `caster`; the caster is massless. Three supports
//! carry the weight `W = M g` statically determinately: the vertical force balance and
//! the two horizontal moment balances about the CM give the three loads. A horizontal
//! acceleration `a` of the robot's centre of mass, at height `r`, needs ground forces
//! whose moment about the CM moves the loads as if the CM sat at `p_cm - (r / g) a`
//! (d'Alembert: the inertial force `-M a` acts at height `r`, the ground forces at 0).

use crate::Params;
use nalgebra::Vector2;

/// The contact plant's default wheel-ground friction coefficient (docs/contact.md §1).
pub const DEFAULT_MU: f64 = 2.0;

/// Where the caster stands and how strong gravity is: the contact plant's parameters
/// `caster_x`, `caster_y`, `g`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Stance {
    /// the caster's ground point in the chassis frame, from the base CM [m]
    pub caster: [f64; 2],
    /// gravity [m/s2]
    pub g: f64,
}

impl Default for Stance {
    /// The contact plant's defaults: the one place they are written.
    fn default() -> Self {
        Self {
            caster: [0.2, 0.0],
            g: 9.81,
        }
    }
}

/// The normal forces of the ground on the supports [N].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Loads {
    /// right wheel
    pub right: f64,
    /// left wheel
    pub left: f64,
    /// caster
    pub caster: f64,
}

/// The robot's mass and the horizontal position of its centre of mass in the chassis
/// frame, from the base CM, with the arm at relative angles `q_1`, `q_2`
/// (docs/model.md §1.2, §1.4: wheels at their hubs, links' CMs at `l_c1`, `l_c2`).
pub fn centre_of_mass(p: &Params, q_1: f64, q_2: f64) -> (f64, Vector2<f64>) {
    let (s1, c1) = q_1.sin_cos();
    let (s12, c12) = (q_1 + q_2).sin_cos();
    let joint_1 = Vector2::new(p.l_a, 0.0);
    let link_1 = joint_1 + p.l_c1 * Vector2::new(c1, s1);
    let link_2 = joint_1 + p.l_1 * Vector2::new(c1, s1) + p.l_c2 * Vector2::new(c12, s12);
    // the two wheels' hubs average to (-d, 0)
    let wheels = Vector2::new(-p.d, 0.0);
    let mass = p.m_c + 2.0 * p.m_w + p.m_1 + p.m_2;
    let moment = 2.0 * p.m_w * wheels + p.m_1 * link_1 + p.m_2 * link_2;
    (mass, moment / mass)
}

/// The loads with the arm at `q_1`, `q_2` and the centre of mass accelerating at
/// `accel` (chassis frame) [m/s2]. A load may come out negative: the robot would tip
/// (the contact plant's support then lifts off); callers take it as zero grip.
pub fn loads(p: &Params, s: &Stance, q_1: f64, q_2: f64, accel: Vector2<f64>) -> Loads {
    let (mass, cm) = centre_of_mass(p, q_1, q_2);
    let weight = mass * s.g;
    // the centre of pressure: where the loads' resultant acts
    let cp = cm - (p.r / s.g) * accel;
    let [x_c, y_c] = s.caster;
    // moments about the line y = 0 through the caster's x: wheels at x = -d
    let wheels = weight * (x_c - cp.x) / (x_c + p.d);
    let caster = weight - wheels;
    // moments about the x axis: b (N_L - N_R) + y_c N_caster = W y_cp
    let left_minus_right = (weight * cp.y - caster * y_c) / p.b;
    Loads {
        right: 0.5 * (wheels - left_minus_right),
        left: 0.5 * (wheels + left_minus_right),
        caster,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    /// The loads from the three balances written out and solved as one linear system.
    fn by_balances(p: &Params, s: &Stance, q_1: f64, q_2: f64, a: Vector2<f64>) -> Vector3<f64> {
        let (mass, cm) = centre_of_mass(p, q_1, q_2);
        let w = mass * s.g;
        let pts = [[-p.d, -p.b], [-p.d, p.b], s.caster];
        // sum N = W; sum N x_i = W x_cm - M r a_x; sum N y_i = W y_cm - M r a_y
        let m = Matrix3::new(
            1.0, 1.0, 1.0, pts[0][0], pts[1][0], pts[2][0], pts[0][1], pts[1][1], pts[2][1],
        );
        let rhs = Vector3::new(w, w * cm.x - mass * p.r * a.x, w * cm.y - mass * p.r * a.y);
        m.lu().solve(&rhs).unwrap()
    }

    #[test]
    fn loads_balance_the_weight_and_its_moments() {
        let p = Params::default();
        for (s, q_1, q_2, a) in [
            (Stance::default(), 1.047, -1.571, Vector2::zeros()),
            (Stance::default(), -0.8, 2.5, Vector2::new(1.5, -0.7)),
            (
                Stance {
                    caster: [0.3, 0.05],
                    g: 3.7,
                },
                0.2,
                -0.4,
                Vector2::new(-2.0, 0.3),
            ),
        ] {
            let l = loads(&p, &s, q_1, q_2, a);
            let n = by_balances(&p, &s, q_1, q_2, a);
            for (got, want) in [l.right, l.left, l.caster].iter().zip(n.iter()) {
                assert!((got - want).abs() < 1e-9, "{l:?} against {n}");
            }
        }
    }

    /// Case 1's pose (the arm out to the left): the left wheel carries the most, the
    /// loads the contact plant settles to (docs/contact.md §1: 24 N, 75 N, 109 N).
    #[test]
    fn case_1_pose_loads_the_left_wheel() {
        let p = Params::default();
        let l = loads(&p, &Stance::default(), 1.047, -1.571, Vector2::zeros());
        let weight = (p.m_c + 2.0 * p.m_w + p.m_1 + p.m_2) * 9.81;
        assert!((l.right + l.left + l.caster - weight).abs() < 1e-9);
        assert!((l.right - 24.0).abs() < 1.0, "{l:?}");
        assert!((l.left - 75.0).abs() < 1.5, "{l:?}");
        assert!((l.caster - 109.0).abs() < 1.5, "{l:?}");
    }

    /// Accelerating forward moves load back, onto the wheels behind the CM: by
    /// `M a r / (x_caster + d)` in all, whatever the arm does.
    #[test]
    fn forward_acceleration_loads_the_wheels() {
        let p = Params::default();
        let s = Stance::default();
        let at_rest = loads(&p, &s, 0.5, -1.0, Vector2::zeros());
        let a = 2.0;
        let moving = loads(&p, &s, 0.5, -1.0, Vector2::new(a, 0.0));
        let (mass, _) = centre_of_mass(&p, 0.5, -1.0);
        let gained = moving.right + moving.left - at_rest.right - at_rest.left;
        assert!((gained - mass * a * p.r / (s.caster[0] + p.d)).abs() < 1e-9);
        assert!((moving.caster - at_rest.caster + gained).abs() < 1e-9);
    }
}
