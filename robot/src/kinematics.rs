//! Kinematics of the NH-WMM in the independent velocities `nu` (docs/model.md §1).
//!
//! Every point of interest moves as `p' = J(q) nu` and accelerates as
//! `p'' = J(q) nu' + b(q, nu)`, where `b = J' nu` is the velocity-product ("bias")
//! term. Both come from the same closed form, so the dynamics, the look-ahead
//! Jacobian (4) and the end-effector Jacobian (8) cannot disagree.

use crate::params::Params;
use nalgebra::{Matrix2, Matrix2x4, RowVector4, SVector, Vector2, Vector4};

/// Generalized coordinates `q = [x_c, y_c, phi, theta_R, theta_L, theta_1, theta_2]`.
pub type Coords = SVector<f64, 7>;
/// Independent velocities `nu = [dtheta_R, dtheta_L, dtheta_1, dtheta_2]` (paper (7)).
pub type Speeds = Vector4<f64>;

/// Indices into `q`.
pub mod q {
    /// chassis centre `x_c` [m]
    pub const X_C: usize = 0;
    /// chassis centre `y_c` [m]
    pub const Y_C: usize = 1;
    /// heading `phi` [rad]
    pub const PHI: usize = 2;
    /// right wheel angle [rad]
    pub const THETA_R: usize = 3;
    /// left wheel angle [rad]
    pub const THETA_L: usize = 4;
    /// absolute angle of link 1 [rad]
    pub const THETA_1: usize = 5;
    /// absolute angle of link 2 [rad]
    pub const THETA_2: usize = 6;
}

/// Indices into `nu`.
pub mod nu {
    /// right wheel rate `dtheta_R` [rad/s]
    pub const R: usize = 0;
    /// left wheel rate `dtheta_L` [rad/s]
    pub const L: usize = 1;
    /// link 1 absolute rate `dtheta_1` [rad/s]
    pub const ARM_1: usize = 2;
    /// link 2 absolute rate `dtheta_2` [rad/s]
    pub const ARM_2: usize = 3;
}

/// `(sin, cos)` of the heading `phi` and of the links relative to it,
/// `theta_1 - phi` and `theta_2 - phi`: all the dynamics needs of the angles.
pub type Angles = [(f64, f64); 3];

/// `(sin, cos)` of `a + b` from those of `a` and `b` (the angle-addition formulas).
#[inline(always)]
pub fn angle_sum((sa, ca): (f64, f64), (sb, cb): (f64, f64)) -> (f64, f64) {
    (sa * cb + ca * sb, ca * cb - sa * sb)
}

/// `(sin, cos)` of `a - b` from those of `a` and `b` (the difference formulas).
#[inline(always)]
pub fn angle_difference((sa, ca): (f64, f64), (sb, cb): (f64, f64)) -> (f64, f64) {
    (sa * cb - ca * sb, ca * cb + sa * sb)
}

/// A unit vector and its left normal.
type Frame = (Vector2<f64>, Vector2<f64>);

/// The unit vector at angle `a` and its left normal, from `(sin a, cos a)`.
#[inline]
fn unit_at((s, c): (f64, f64)) -> Frame {
    (Vector2::new(c, s), Vector2::new(-s, c))
}

/// Position, Jacobian and bias acceleration of one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMotion {
    /// world-frame position [m]
    pub pos: Vector2<f64>,
    /// `p' = jac nu`
    pub jac: Matrix2x4<f64>,
    /// `p'' = jac nu' + bias`
    pub bias: Vector2<f64>,
}

/// The base's motion: forward speed `v`, yaw rate `omega` as rows acting on `nu`
/// (the rolling constraints (1)), and the heading frame.
#[derive(Debug, Clone, Copy)]
pub struct BaseMotion {
    /// `v = dv nu = r (dtheta_R + dtheta_L) / 2`
    pub dv: RowVector4<f64>,
    /// `phi' = domega nu = r (dtheta_R - dtheta_L) / (2 b)`
    pub domega: RowVector4<f64>,
    /// forward speed `v` [m/s]
    pub v: f64,
    /// yaw rate `omega = phi'` [rad/s]
    pub omega: f64,
    /// heading `(cos phi, sin phi)`
    pub e: Vector2<f64>,
    /// the heading's left normal `(-sin phi, cos phi)`
    pub n: Vector2<f64>,
    /// chassis centre `(x_c, y_c)` [m]
    pub cm: Vector2<f64>,
}

/// The rows `dv`, `domega` of [`BaseMotion`]: `v = r (dtheta_R + dtheta_L) / 2`,
/// `phi' = r (dtheta_R - dtheta_L) / (2 b)` (rolling constraints (1)).
#[inline]
pub fn base_rate_rows(p: &Params) -> (RowVector4<f64>, RowVector4<f64>) {
    let k = p.yaw_per_wheel_rate();
    (
        RowVector4::new(p.r / 2.0, p.r / 2.0, 0.0, 0.0),
        RowVector4::new(k, -k, 0.0, 0.0),
    )
}

impl BaseMotion {
    /// The base's rates and heading frame at `(q, nu)`.
    #[inline]
    pub fn new(p: &Params, q: &Coords, nu: &Speeds) -> Self {
        Self::with_heading(p, q, nu, q[q::PHI].sin_cos())
    }

    /// [`BaseMotion::new`] with `(sin phi, cos phi)` given.
    #[inline]
    pub fn with_heading(p: &Params, q: &Coords, nu: &Speeds, (s, c): (f64, f64)) -> Self {
        let (dv, domega) = base_rate_rows(p);
        let (e, n) = (Vector2::new(c, s), Vector2::new(-s, c));
        Self {
            dv,
            domega,
            v: (dv * nu)[0],
            omega: (domega * nu)[0],
            e,
            n,
            cm: Vector2::new(q[q::X_C], q[q::Y_C]),
        }
    }

    /// `qdot = S(q) nu` (paper (7)) at the state this motion was built for.
    #[inline]
    pub fn coordinate_rates(&self, p: &Params, nu: &Speeds) -> Coords {
        // CM velocity: forward v along the heading, lateral d phi' (constraint 1).
        let cm = self.v * self.e + p.d * self.omega * self.n;
        Coords::from([
            cm.x,
            cm.y,
            self.omega,
            nu[nu::R],
            nu[nu::L],
            nu[nu::ARM_1],
            nu[nu::ARM_2],
        ])
    }

    /// A world-frame vector `f` in the chassis frame: `(f . e, f . n)`.
    #[inline]
    pub fn to_chassis(&self, f: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(self.e.dot(f), self.n.dot(f))
    }

    /// A point fixed on the chassis at `a` ahead of and `c` left of the CM.
    ///
    /// The CM moves laterally at `d phi'` (first constraint of (1)), so a point at
    /// `(a, c)` moves as `v e + omega ((d + a) n - c e)`.
    #[inline]
    pub fn chassis_point(&self, p: &Params, a: f64, c: f64) -> PointMotion {
        let lever = (p.d + a) * self.n - c * self.e;
        let jac = self.e * self.dv + lever * self.domega;
        // d/dt of e is omega n and of n is -omega e, at constant nu.
        let bias = self.v * self.omega * self.n
            - self.omega * self.omega * ((p.d + a) * self.e + c * self.n);
        PointMotion {
            pos: self.cm + a * self.e + c * self.n,
            jac,
            bias,
        }
    }
}

/// A point at distance `len` along a link whose unit vector and its left normal are
/// `frame` (absolute angle `theta`, [`unit_at`]), whose joint is at `base` and whose
/// angular rate is `nu[col]`.
#[inline]
fn along_link(base: &PointMotion, (e, n): Frame, rate: f64, col: usize, len: f64) -> PointMotion {
    let mut jac = base.jac;
    jac.set_column(col, &(jac.column(col) + len * n));
    PointMotion {
        pos: base.pos + len * e,
        jac,
        bias: base.bias - len * rate * rate * e,
    }
}

/// Every body point the dynamics and the controller need.
#[derive(Debug, Clone, Copy)]
pub struct Kinematics {
    /// the base's rates and heading frame
    pub base: BaseMotion,
    /// chassis centre of mass
    pub cm: PointMotion,
    /// right wheel hub
    pub hub_right: PointMotion,
    /// left wheel hub
    pub hub_left: PointMotion,
    /// look-ahead point `P_a` (3), where joint 1 sits
    pub look_ahead: PointMotion,
    /// centre of mass of link 1
    pub link1_cm: PointMotion,
    /// joint 2, at the end of link 1
    pub elbow: PointMotion,
    /// centre of mass of link 2
    pub link2_cm: PointMotion,
    /// end-effector `P_e` (8)
    pub end_effector: PointMotion,
}

impl Kinematics {
    /// Every point's motion at `(q, nu)` (docs/model.md §1).
    #[inline]
    pub fn new(p: &Params, q: &Coords, nu: &Speeds) -> Self {
        Self::with_heading(p, q, nu, q[q::PHI].sin_cos())
    }

    /// [`Kinematics::new`] with `(sin phi, cos phi)` given.
    #[inline]
    pub fn with_heading(p: &Params, q: &Coords, nu: &Speeds, heading: (f64, f64)) -> Self {
        let links = (q[q::THETA_1].sin_cos(), q[q::THETA_2].sin_cos());
        Self::with_angles(p, q, nu, heading, links)
    }

    /// [`Kinematics::new`] from `(sin, cos)` of `phi`, `theta_1 - phi` and
    /// `theta_2 - phi` ([`crate::integrate::angles_at`]): the links' absolute
    /// angles by angle addition onto the heading, no `sin_cos` (within an ulp or
    /// two of [`Kinematics::with_heading`]).
    #[inline]
    pub fn with_relative_angles(p: &Params, q: &Coords, nu: &Speeds, trig: &Angles) -> Self {
        let [heading, link1, link2] = *trig;
        let absolute = |link| angle_sum(heading, link);
        Self::with_angles(p, q, nu, heading, (absolute(link1), absolute(link2)))
    }

    /// [`Kinematics::new`] with `(sin, cos)` of `phi` and of the link angles
    /// `(theta_1, theta_2)` given (a caller that needs them too computes them once).
    #[inline]
    pub fn with_angles(
        p: &Params,
        q: &Coords,
        nu: &Speeds,
        heading: (f64, f64),
        (link1, link2): ((f64, f64), (f64, f64)),
    ) -> Self {
        let base = BaseMotion::with_heading(p, q, nu, heading);
        let look_ahead = base.chassis_point(p, p.l_a, 0.0);
        let (t1, t2) = (unit_at(link1), unit_at(link2));
        let (w1, w2) = (nu[nu::ARM_1], nu[nu::ARM_2]);
        let elbow = along_link(&look_ahead, t1, w1, nu::ARM_1, p.l_1);
        Self {
            cm: base.chassis_point(p, 0.0, 0.0),
            hub_right: base.chassis_point(p, -p.d, -p.b),
            hub_left: base.chassis_point(p, -p.d, p.b),
            link1_cm: along_link(&look_ahead, t1, w1, nu::ARM_1, p.l_c1),
            link2_cm: along_link(&elbow, t2, w2, nu::ARM_2, p.l_c2),
            end_effector: along_link(&elbow, t2, w2, nu::ARM_2, p.l_2),
            look_ahead,
            elbow,
            base,
        }
    }
}

/// `qdot = S(q) nu` (paper (7)), with `S` from the rolling constraints (1).
pub fn coordinate_rates(p: &Params, q: &Coords, nu: &Speeds) -> Coords {
    BaseMotion::new(p, q, nu).coordinate_rates(p, nu)
}

/// The look-ahead Jacobian `J_B` of paper (4): `(x_a', y_a') = J_B (dtheta_R, dtheta_L)`.
pub fn look_ahead_jacobian(p: &Params, phi: f64) -> Matrix2<f64> {
    let (s, c) = phi.sin_cos();
    let (b, ld) = (p.b, p.l_d());
    p.yaw_per_wheel_rate()
        * Matrix2::new(
            b * c - ld * s,
            b * c + ld * s,
            b * s + ld * c,
            b * s - ld * c,
        )
}

/// Relative joint angles `q_1 = theta_1 - phi`, `q_2 = theta_2 - theta_1` (docs/model.md §1).
#[inline]
pub fn relative_joint_angles(q: &Coords) -> (f64, f64) {
    (q[q::THETA_1] - q[q::PHI], q[q::THETA_2] - q[q::THETA_1])
}

/// Rates of the relative joint angles.
#[inline]
pub fn relative_joint_rates(p: &Params, nu: &Speeds) -> (f64, f64) {
    let omega = p.yaw_rate(nu[nu::R], nu[nu::L]);
    (nu[nu::ARM_1] - omega, nu[nu::ARM_2] - nu[nu::ARM_1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (Params, Coords, Speeds) {
        let p = Params {
            l_c1: 0.2,
            l_c2: 0.15,
            ..Default::default()
        };
        let q = Coords::from([0.3, -0.2, 0.7, 1.0, -2.0, 1.1, -0.4]);
        let nu = Speeds::new(1.3, -0.4, 0.5, -0.9);
        (p, q, nu)
    }

    /// Central differences of a point's position along the motion `q' = S nu`.
    fn numeric_velocity(
        p: &Params,
        q: &Coords,
        nu: &Speeds,
        f: impl Fn(&Kinematics) -> Vector2<f64>,
    ) -> Vector2<f64> {
        let h = 1e-6;
        let qd = coordinate_rates(p, q, nu);
        let plus = f(&Kinematics::new(p, &(q + h * qd), nu));
        let minus = f(&Kinematics::new(p, &(q - h * qd), nu));
        (plus - minus) / (2.0 * h)
    }

    #[test]
    fn angle_sums_and_differences_match_sin_cos() {
        for (a, b) in [(0.3, -1.2), (2.9, -2.9), (1e-9, 0.0), (-0.7, -0.7 + 1e-12)] {
            let (x, y) = (f64::sin_cos(a), f64::sin_cos(b));
            let ((s, c), (s0, c0)) = (angle_difference(x, y), f64::sin_cos(a - b));
            assert!(
                (s - s0).abs() < 1e-15 && (c - c0).abs() < 1e-15,
                "{a} - {b}"
            );
            let ((s, c), (s0, c0)) = (angle_sum(x, y), f64::sin_cos(a + b));
            assert!(
                (s - s0).abs() < 1e-15 && (c - c0).abs() < 1e-15,
                "{a} + {b}"
            );
        }
    }

    /// The link frames by angle addition give every point within rounding of
    /// the frames from `sin_cos` of the absolute angles.
    #[test]
    fn kinematics_from_relative_angles_match_absolute_ones() {
        let (p, mut q, nu) = sample();
        for (phi, t1, t2) in [(0.7, 1.1, -0.4), (-3.0, 2.9, 0.1), (12.0, -7.5, 40.0)] {
            (q[q::PHI], q[q::THETA_1], q[q::THETA_2]) = (phi, t1, t2);
            let trig = [phi, t1 - phi, t2 - phi].map(f64::sin_cos);
            let a = Kinematics::with_relative_angles(&p, &q, &nu, &trig);
            let b = Kinematics::new(&p, &q, &nu);
            for (x, y) in [
                (a.end_effector, b.end_effector),
                (a.elbow, b.elbow),
                (a.link2_cm, b.link2_cm),
                (a.look_ahead, b.look_ahead),
            ] {
                assert!((x.pos - y.pos).amax() < 1e-14, "{} vs {}", x.pos, y.pos);
                assert!((x.jac - y.jac).amax() < 1e-14);
                assert!((x.bias - y.bias).amax() < 1e-14);
            }
        }
    }

    #[test]
    fn jacobians_match_numerical_derivatives_of_positions() {
        let (p, q, nu) = sample();
        let k = Kinematics::new(&p, &q, &nu);
        let pick: [fn(&Kinematics) -> PointMotion; 8] = [
            |k| k.cm,
            |k| k.hub_right,
            |k| k.hub_left,
            |k| k.look_ahead,
            |k| k.link1_cm,
            |k| k.elbow,
            |k| k.link2_cm,
            |k| k.end_effector,
        ];
        for f in pick {
            let analytic = f(&k).jac * nu;
            let numeric = numeric_velocity(&p, &q, &nu, |k| f(k).pos);
            assert!(
                (analytic - numeric).norm() < 1e-8,
                "{analytic} vs {numeric}"
            );
            // bias = J' nu: derivative of (J nu) along the motion at constant nu
            let bias = numeric_velocity(&p, &q, &nu, |k| f(k).jac * nu);
            assert!(
                (f(&k).bias - bias).norm() < 1e-7,
                "{} vs {bias}",
                f(&k).bias
            );
        }
    }

    #[test]
    fn rolling_constraints_hold() {
        let (p, q, nu) = sample();
        let qd = coordinate_rates(&p, &q, &nu);
        let (s, c) = q[q::PHI].sin_cos();
        let fwd = qd[0] * c + qd[1] * s;
        assert!((-qd[0] * s + qd[1] * c - p.d * qd[2]).abs() < 1e-15);
        assert!((fwd + p.b * qd[2] - p.r * nu[nu::R]).abs() < 1e-15);
        assert!((fwd - p.b * qd[2] - p.r * nu[nu::L]).abs() < 1e-15);
    }

    #[test]
    fn hubs_roll_without_skidding() {
        let (p, q, nu) = sample();
        let k = Kinematics::new(&p, &q, &nu);
        let e = k.base.e;
        let n = k.base.n;
        for (hub, w) in [(k.hub_right, nu[nu::R]), (k.hub_left, nu[nu::L])] {
            let vel = hub.jac * nu;
            assert!((vel.dot(&e) - p.r * w).abs() < 1e-14);
            assert!(vel.dot(&n).abs() < 1e-14);
        }
    }

    #[test]
    fn look_ahead_jacobian_is_paper_equation_4() {
        let (p, q, nu) = sample();
        let k = Kinematics::new(&p, &q, &nu);
        let jb = look_ahead_jacobian(&p, q[q::PHI]);
        let full = k.look_ahead.jac.fixed_view::<2, 2>(0, 0).into_owned();
        assert!((jb - full).norm() < 1e-15);
        assert!(k.look_ahead.jac.fixed_view::<2, 2>(0, 2).norm() == 0.0);
    }

    #[test]
    fn positions_follow_spec_geometry() {
        let (p, q, nu) = sample();
        let k = Kinematics::new(&p, &q, &nu);
        let (e, n) = unit_at(q[q::PHI].sin_cos());
        let cm = Vector2::new(q[0], q[1]);
        let p0 = cm - p.d * e;
        assert!((k.hub_left.pos - (p0 + p.b * n)).norm() < 1e-15);
        assert!((k.hub_right.pos - (p0 - p.b * n)).norm() < 1e-15);
        let pa = cm + p.l_a * e;
        let pe = pa + p.l_1 * unit_at(q[5].sin_cos()).0 + p.l_2 * unit_at(q[6].sin_cos()).0;
        assert!((k.end_effector.pos - pe).norm() < 1e-15);
    }
}
