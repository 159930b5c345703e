//! Projected reduced dynamics `H(q) nu' + c(q, nu) = S^T Q` (paper (10)).
//!
//! Built body by body (Kane's form of the projection): for a body whose CM moves
//! as `p' = J nu`, `p'' = J nu' + b`, with yaw rate `w nu`, the kinetic energy
//! `m |p'|^2 / 2 + I (w nu)^2 / 2` contributes `m J^T J + I w^T w` to `H` and
//! `m J^T b` to `c`. Planar rotations have constant rate rows, so they add no
//! bias; a wheel's spin about its axle (`I_w`) and yaw about a vertical diameter
//! (`I_m`) are principal axes, so the axle's turning adds no term in the plane.
//!
//! `J^T J` and `J^T b` do not change when `J` and `b` are rotated together, so the
//! points are taken in the chassis frame `(e, n)` (heading and its left normal):
//! there they depend on the link angles relative to the heading only, and `H`,
//! `c` cost two `sin_cos` and no rotation ([`crate::Kinematics`] builds the same points
//! in the world frame; a test checks that both give the same `H` and `c`).

use crate::kinematics::{base_rate_rows, nu, q, relative_joint_rates, BaseMotion, Coords, Speeds};
use crate::params::Params;
use nalgebra::{Matrix2x4, Matrix4, Vector2, Vector4};

/// Motor torques `[tau_R, tau_L, tau_1, tau_2]`, each acting on its physical joint.
pub type Torques = Vector4<f64>;

/// `H` and `c` of (10) at one state, and the end-effector Jacobian (8) in the chassis frame.
#[derive(Debug, Clone, Copy)]
pub struct ReducedDynamics {
    /// the reduced inertia matrix `H` of (10), symmetric positive definite
    pub h: Matrix4<f64>,
    /// the velocity-product terms `c` of (10)
    pub c: Vector4<f64>,
    /// `J_e` of (8) with rows along the heading `e` and its left normal `n`
    /// (the world-frame `J_e` is `e * row 0 + n * row 1`).
    pub ee_jac_chassis: Matrix2x4<f64>,
}

impl ReducedDynamics {
    /// The Kane sums of the module docs in the chassis frame, in closed form. In
    /// `s = (v, omega, dtheta_1, dtheta_2)` (forward speed, yaw rate, absolute link
    /// rates) a chassis point `a` ahead of and `c` left of the CM moves as
    /// `v e + omega ((d + a) n - c e)` (constraint (1)) with bias
    /// `-omega^2 ((d + a) e + c n) + v omega n`; a point `l` along link `i` adds
    /// `l dtheta_i n_i` and `-l dtheta_i^2 e_i`, with `e_i = cos(a_i) e + sin(a_i) n`,
    /// `a_i = theta_i - phi`. Summed over the chassis CM (`a = c = 0`), the hubs
    /// (`a = -d`, `c = -+b`: their lateral and cross terms cancel), both link CMs and
    /// the rotors, then mapped to `nu` by `v = r (w_R + w_L) / 2`,
    /// `omega = r (w_R - w_L) / (2 b)`.
    #[inline]
    pub fn new(p: &Params, q_: &Coords, nu_: &Speeds) -> Self {
        let link1 = (q_[q::THETA_1] - q_[q::PHI]).sin_cos();
        let link2 = (q_[q::THETA_2] - q_[q::PHI]).sin_cos();
        Self::at_link_angles(p, nu_, link1, link2)
    }

    /// [`ReducedDynamics::new`] from `(sin, cos)` of `theta_1 - phi` and of
    /// `theta_2 - phi`, all it needs of `q`. Always inlined: a caller that uses
    /// only `H` ([`kinetic_energy_at`]) then computes nothing else (inlining does not
    /// change a floating-point result: no fast-math, no contraction).
    #[inline(always)]
    pub fn at_link_angles(
        p: &Params,
        nu_: &Speeds,
        (s1, c1): (f64, f64),
        (s2, c2): (f64, f64),
    ) -> Self {
        let (dv, domega) = base_rate_rows(p);
        let (a, k) = (dv[nu::R], domega[nu::R]);
        let (v, w) = ((dv * nu_)[0], (domega * nu_)[0]);
        let (w1, w2) = (nu_[nu::ARM_1], nu_[nu::ARM_2]);
        let ld = p.l_d();
        let m_arm = p.m_1 + p.m_2;
        // link moments: m_1 l_c1 + m_2 L_1 about joint 1, m_2 l_c2 about joint 2
        let (g1, g2) = (p.m_1 * p.l_c1 + p.m_2 * p.l_1, p.m_2 * p.l_c2);

        // H in s (its v-omega entry is zero)
        let m_vv = p.m_c + 2.0 * p.m_w + m_arm;
        let m_ww =
            p.m_c * p.d * p.d + 2.0 * p.m_w * p.b * p.b + m_arm * ld * ld + p.i_c + 2.0 * p.i_m;
        let (m_v1, m_w1) = (-g1 * s1, g1 * ld * c1);
        let (m_v2, m_w2) = (-g2 * s2, g2 * ld * c2);
        let m_11 = p.m_1 * p.l_c1 * p.l_c1 + p.m_2 * p.l_1 * p.l_1 + p.i_1;
        let m_12 = g2 * p.l_1 * (c1 * c2 + s1 * s2);
        let m_22 = g2 * p.l_c2 + p.i_2;

        // c in s: chassis CM and both link CMs (the hubs' J^T b vanishes)
        let w_sq = w * w;
        let b1 = p.l_c1 * w1 * w1; // link 1 CM's centripetal term
        let (r1, r2) = (p.l_1 * w1 * w1, p.l_c2 * w2 * w2); // link 2 CM's
        let (be1, bn1) = (-w_sq * ld - b1 * c1, v * w - b1 * s1);
        let (be2, bn2) = (-w_sq * ld - r1 * c1 - r2 * c2, v * w - r1 * s1 - r2 * s2);
        let c_v = -p.m_c * p.d * w_sq + p.m_1 * be1 + p.m_2 * be2;
        let c_w = p.m_c * p.d * v * w + ld * (p.m_1 * bn1 + p.m_2 * bn2);
        let c_1 = p.m_1 * p.l_c1 * (c1 * bn1 - s1 * be1) + p.m_2 * p.l_1 * (c1 * bn2 - s1 * be2);
        let c_2 = g2 * (c2 * bn2 - s2 * be2);

        // to nu
        let (aa, kk) = (a * a * m_vv, k * k * m_ww);
        let (h_r1, h_l1) = (a * m_v1 + k * m_w1, a * m_v1 - k * m_w1);
        let (h_r2, h_l2) = (a * m_v2 + k * m_w2, a * m_v2 - k * m_w2);
        let d_rr = aa + kk + p.i_w;
        let h = Matrix4::new(
            d_rr,
            aa - kk,
            h_r1,
            h_r2, //
            aa - kk,
            d_rr,
            h_l1,
            h_l2, //
            h_r1,
            h_l1,
            m_11,
            m_12, //
            h_r2,
            h_l2,
            m_12,
            m_22,
        );
        let c = Vector4::new(a * c_v + k * c_w, a * c_v - k * c_w, c_1, c_2);
        let (je1, je2) = (-p.l_1 * s1, -p.l_2 * s2);
        let (jn1, jn2) = (p.l_1 * c1, p.l_2 * c2);
        let ee_jac_chassis = Matrix2x4::new(
            a,
            a,
            je1,
            je2, //
            k * ld,
            -k * ld,
            jn1,
            jn2,
        );
        Self {
            h,
            c,
            ee_jac_chassis,
        }
    }

    /// `nu'` from `H nu' = rhs`, or `None` where `H` is not positive definite.
    #[inline]
    pub fn solve(&self, rhs: &Vector4<f64>) -> Option<Vector4<f64>> {
        solve_spd4(&self.h, rhs)
    }
}

/// The block `L D L^T` factorization of a symmetric positive definite 4x4 matrix
/// in 2x2 blocks, `h = [[A, B], [B^T, C]] = [[I, 0], [W^T, I]] diag(A, S) [[I, W], [0, I]]`
/// with `W = A^-1 B` and the Schur complement `S = C - B^T W`, written out: no
/// square roots, no loops, no allocation; factor once, solve many.
///
/// Why blocks: in `H` of (10) the wheels' block `A` depends on the parameters
/// only, so the one division it needs is off the stage's dependency chain, and
/// the chain from the link angles to `nu'` holds a single division (`1 / det S`)
/// instead of one per pivot.
#[derive(Debug, Clone, Copy)]
pub struct Ldlt4 {
    /// `A^-1`, symmetric: `[a00, a01, a11]`
    a_inv: [f64; 3],
    /// `B`, row by row: `[b00, b01, b10, b11]`
    b: [f64; 4],
    /// `W = A^-1 B`, row by row
    w: [f64; 4],
    /// `S^-1`, symmetric: `[s00, s01, s11]`
    s_inv: [f64; 3],
}

/// `[[m00, m01], [m01, m11]]^-1` as `[i00, i01, i11]`, `None` unless the matrix is
/// positive definite (`m00 > 0` and the determinant positive) and both the
/// determinant and its inverse finite.
#[inline(always)]
fn inverse_spd2(m00: f64, m01: f64, m11: f64) -> Option<[f64; 3]> {
    let det = m00 * m11 - m01 * m01;
    let inv_det = 1.0 / det;
    let ok = m00 > 0.0 && det > 0.0 && det.is_finite() && inv_det.is_finite();
    ok.then_some([m11 * inv_det, -m01 * inv_det, m00 * inv_det])
}

impl Ldlt4 {
    /// Reads the lower triangle of `h`; `None` unless `A` and `S` are positive
    /// definite, i.e. `h` is, and the factors finite.
    #[inline(always)]
    pub fn new(h: &Matrix4<f64>) -> Option<Self> {
        let a_inv = inverse_spd2(h[(0, 0)], h[(1, 0)], h[(1, 1)])?;
        let [i00, i01, i11] = a_inv;
        // B is rows 0-1, columns 2-3 (the transpose of the lower block read)
        let b = [h[(2, 0)], h[(3, 0)], h[(2, 1)], h[(3, 1)]];
        let w = [
            i00 * b[0] + i01 * b[2],
            i00 * b[1] + i01 * b[3],
            i01 * b[0] + i11 * b[2],
            i01 * b[1] + i11 * b[3],
        ];
        let s00 = h[(2, 2)] - (b[0] * w[0] + b[2] * w[2]);
        let s01 = h[(3, 2)] - (b[0] * w[1] + b[2] * w[3]);
        let s11 = h[(3, 3)] - (b[1] * w[1] + b[3] * w[3]);
        let s_inv = inverse_spd2(s00, s01, s11)?;
        Some(Self { a_inv, b, w, s_inv })
    }

    /// `x` with `h x = b`: `y = A^-1 b_0`, `x_1 = S^-1 (b_1 - B^T y)`,
    /// `x_0 = y - W x_1` (blocks of two).
    #[inline(always)]
    pub fn solve(&self, rhs: &Vector4<f64>) -> Vector4<f64> {
        let [i00, i01, i11] = self.a_inv;
        let [b00, b01, b10, b11] = self.b;
        let [w00, w01, w10, w11] = self.w;
        let [s00, s01, s11] = self.s_inv;
        let (y0, y1) = (i00 * rhs[0] + i01 * rhs[1], i01 * rhs[0] + i11 * rhs[1]);
        let (z0, z1) = (
            rhs[2] - (b00 * y0 + b10 * y1),
            rhs[3] - (b01 * y0 + b11 * y1),
        );
        let (x2, x3) = (s00 * z0 + s01 * z1, s01 * z0 + s11 * z1);
        Vector4::new(
            y0 - (w00 * x2 + w01 * x3),
            y1 - (w10 * x2 + w11 * x3),
            x2,
            x3,
        )
    }
}

/// `x` with `h x = b` for a symmetric positive definite `h` ([`Ldlt4`]), `None` if
/// `h` is not positive definite.
#[inline]
pub fn solve_spd4(h: &Matrix4<f64>, b: &Vector4<f64>) -> Option<Vector4<f64>> {
    Ldlt4::new(h).map(|f| f.solve(b))
}

/// `E`: how motor torques enter the generalized forces on `nu`, `S^T Q = E tau`.
///
/// `tau_1` acts on `q_1 = theta_1 - phi`, so it pushes `theta_1` and reacts on the
/// chassis yaw, which `phi' = r (dtheta_R - dtheta_L) / (2 b)` spreads over the
/// wheels; `tau_2` acts on `q_2 = theta_2 - theta_1` (docs/model.md §1).
pub fn actuation_matrix(p: &Params) -> Matrix4<f64> {
    let column = |j: usize| actuate(p, &Torques::from_fn(|r, _| f64::from(r == j)));
    Matrix4::from_columns(&[column(0), column(1), column(2), column(3)])
}

/// `E tau` of [`actuation_matrix`] without building `E`: `tau_1` reacts on the wheels
/// through `phi' = k (dtheta_R - dtheta_L)`, `k = r / (2 b)`
/// ([`Params::yaw_per_wheel_rate`]), and `tau_2` on link 1.
#[inline(always)]
pub fn actuate(p: &Params, tau: &Torques) -> Vector4<f64> {
    let k = p.yaw_per_wheel_rate();
    Vector4::new(
        tau[0] - k * tau[2],
        tau[1] + k * tau[2],
        tau[2] - tau[3],
        tau[3],
    )
}

/// Viscous friction torques on each joint's relative rate, in the motor-torque
/// convention: they enter as `E (tau - friction)`.
#[inline(always)]
pub fn friction_torques(p: &Params, nu_: &Speeds) -> Torques {
    let (dq1, dq2) = relative_joint_rates(p, nu_);
    Torques::new(
        p.c_w * nu_[nu::R],
        p.c_w * nu_[nu::L],
        p.c_1 * dq1,
        p.c_2 * dq2,
    )
}

/// Generalized forces on `nu`: `S^T Q = E (tau - friction) + J_e^T F` with the
/// force `F` at the end-effector given in the chassis frame (`F = e f.x + n f.y`,
/// [`crate::kinematics::BaseMotion::to_chassis`]).
#[inline(always)]
pub fn generalized_forces(
    p: &Params,
    d: &ReducedDynamics,
    nu_: &Speeds,
    tau: &Torques,
    force_chassis: &Vector2<f64>,
) -> Vector4<f64> {
    actuate(p, &(tau - friction_torques(p, nu_))) + d.ee_jac_chassis.transpose() * force_chassis
}

/// `nu'` from (10) under the world-frame end-effector force `force`, or `None`
/// where `H` is not positive definite.
pub fn accelerations(
    p: &Params,
    q_: &Coords,
    nu_: &Speeds,
    tau: &Torques,
    force: &Vector2<f64>,
) -> Option<Vector4<f64>> {
    let f = BaseMotion::new(p, q_, nu_).to_chassis(force);
    accelerations_at(p, &ReducedDynamics::new(p, q_, nu_), nu_, tau, &f)
}

/// [`accelerations`] with `H`, `c` of the state already built and the force in
/// the chassis frame.
#[inline(always)]
pub fn accelerations_at(
    p: &Params,
    d: &ReducedDynamics,
    nu_: &Speeds,
    tau: &Torques,
    force_chassis: &Vector2<f64>,
) -> Option<Vector4<f64>> {
    d.solve(&(generalized_forces(p, d, nu_, tau, force_chassis) - d.c))
}

/// Kinetic energy of all bodies, `nu^T H nu / 2`.
#[inline]
pub fn kinetic_energy(p: &Params, q_: &Coords, nu_: &Speeds) -> f64 {
    let link1 = (q_[q::THETA_1] - q_[q::PHI]).sin_cos();
    let link2 = (q_[q::THETA_2] - q_[q::PHI]).sin_cos();
    kinetic_energy_at(p, nu_, link1, link2)
}

/// [`kinetic_energy`] from `(sin, cos)` of `theta_1 - phi` and of `theta_2 - phi`
/// (as [`ReducedDynamics::at_link_angles`]; inlined whole, so that only `H` of it
/// is computed: the plant's outputs call it every step).
#[inline(always)]
pub fn kinetic_energy_at(p: &Params, nu_: &Speeds, link1: (f64, f64), link2: (f64, f64)) -> f64 {
    0.5 * nu_.dot(&(ReducedDynamics::at_link_angles(p, nu_, link1, link2).h * nu_))
}

/// Power delivered by the motors and the world-frame end-effector force, net of friction.
pub fn input_power(
    p: &Params,
    q_: &Coords,
    nu_: &Speeds,
    tau: &Torques,
    force: &Vector2<f64>,
) -> f64 {
    let f = BaseMotion::new(p, q_, nu_).to_chassis(force);
    generalized_forces(p, &ReducedDynamics::new(p, q_, nu_), nu_, tau, &f).dot(nu_)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Kinematics, PointMotion};
    use nalgebra::RowVector4;

    fn sample() -> (Params, Coords, Speeds) {
        let p = Params {
            i_m: 0.003,
            l_c1: 0.2,
            ..Default::default()
        };
        let q = Coords::from([0.3, -0.2, 0.7, 1.0, -2.0, 1.1, -0.4]);
        let nu_ = Speeds::new(1.3, -0.4, 0.5, -0.9);
        (p, q, nu_)
    }

    /// `H`, `c` and the world-frame `J_e^T F` summed body by body over the world-frame
    /// points of [`Kinematics`] (the Kane sums of the module docs, written out).
    fn kane_sums(
        p: &Params,
        k: &Kinematics,
        force: &Vector2<f64>,
    ) -> (Matrix4<f64>, Vector4<f64>, Vector4<f64>) {
        let mut h = Matrix4::zeros();
        let mut c = Vector4::zeros();
        let points: [(f64, &PointMotion); 5] = [
            (p.m_c, &k.cm),
            (p.m_w, &k.hub_right),
            (p.m_w, &k.hub_left),
            (p.m_1, &k.link1_cm),
            (p.m_2, &k.link2_cm),
        ];
        for (m, pm) in points {
            h += m * pm.jac.transpose() * pm.jac;
            c += m * pm.jac.transpose() * pm.bias;
        }
        let unit = |i: usize| {
            let mut r = RowVector4::zeros();
            r[i] = 1.0;
            r
        };
        let rotors = [
            (p.i_c + 2.0 * p.i_m, k.base.domega),
            (p.i_w, unit(nu::R)),
            (p.i_w, unit(nu::L)),
            (p.i_1, unit(nu::ARM_1)),
            (p.i_2, unit(nu::ARM_2)),
        ];
        for (inertia, rate) in rotors {
            h += inertia * rate.transpose() * rate;
        }
        (h, c, k.end_effector.jac.transpose() * force)
    }

    #[test]
    fn chassis_frame_sums_equal_world_frame_kane_sums() {
        let (p, q, nu_) = sample();
        let force = Vector2::new(0.7, -1.9);
        for phi in [-2.5, 0.0, 0.7, 3.0] {
            let mut q = q;
            q[q::PHI] = phi;
            let k = Kinematics::new(&p, &q, &nu_);
            let (h, c, jtf) = kane_sums(&p, &k, &force);
            let d = ReducedDynamics::new(&p, &q, &nu_);
            let f = k.base.to_chassis(&force);
            assert!((d.h - h).amax() < 1e-15 * h.amax(), "{} vs {h}", d.h);
            assert!((d.c - c).amax() < 1e-14 * c.amax(), "{} vs {c}", d.c);
            let ours = d.ee_jac_chassis.transpose() * f;
            assert!((ours - jtf).amax() < 1e-14 * jtf.amax(), "{ours} vs {jtf}");
        }
    }

    #[test]
    fn ldlt_solve_matches_cholesky_and_refuses_indefinite() {
        let (p, q, nu_) = sample();
        let d = ReducedDynamics::new(&p, &q, &nu_);
        let b = Vector4::new(0.3, -1.0, 2.0, 0.5);
        let x = d.solve(&b).unwrap();
        let y = d.h.cholesky().unwrap().solve(&b);
        assert!((x - y).amax() < 1e-12 * y.amax(), "{x} vs {y}");
        assert!((d.h * x - b).amax() < 1e-13);
        let mut bad = d.h;
        bad[(2, 2)] = -1.0;
        assert!(solve_spd4(&bad, &b).is_none());
        bad[(2, 2)] = f64::NAN;
        assert!(solve_spd4(&bad, &b).is_none());
        assert!(solve_spd4(&Matrix4::zeros(), &b).is_none());
    }

    #[test]
    fn inertia_matrix_is_symmetric_positive_definite() {
        let (p, q, nu_) = sample();
        let d = ReducedDynamics::new(&p, &q, &nu_);
        assert!((d.h - d.h.transpose()).norm() < 1e-15);
        assert!(d.h.cholesky().is_some());
    }

    /// With no forces `dT/dt = nu.(H nu') + nu.H' nu / 2 = -nu.c + nu.H' nu / 2`, so
    /// energy is conserved exactly when `nu.c = nu.H' nu / 2` (`H'` along `q' = S nu`).
    #[test]
    fn bias_does_no_work() {
        let (p, q, nu_) = sample();
        let c = ReducedDynamics::new(&p, &q, &nu_).c;
        let h = 1e-6;
        let qd = crate::kinematics::coordinate_rates(&p, &q, &nu_);
        let hm = |q: &Coords| ReducedDynamics::new(&p, q, &nu_).h;
        let hdot = (hm(&(q + h * qd)) - hm(&(q - h * qd))) / (2.0 * h);
        // dT/dt = nu.H nu' + nu.H' nu / 2 and H nu' = Q - c, so with Q = 0 energy is
        // conserved exactly when nu.c = nu.H' nu / 2.
        let lhs = nu_.dot(&c);
        let rhs = 0.5 * nu_.dot(&(hdot * nu_));
        assert!(
            (lhs - rhs).abs() < 1e-7 * (1.0 + lhs.abs()),
            "{lhs} vs {rhs}"
        );
    }

    #[test]
    fn actuation_follows_virtual_work() {
        // Power of the motor torques on their relative joint rates equals E tau . nu.
        let (p, _, nu_) = sample();
        let tau = Torques::new(0.3, -0.2, 0.7, -0.5);
        let (dq1, dq2) = relative_joint_rates(&p, &nu_);
        let direct = tau[0] * nu_[0] + tau[1] * nu_[1] + tau[2] * dq1 + tau[3] * dq2;
        let projected = (actuation_matrix(&p) * tau).dot(&nu_);
        assert!((direct - projected).abs() < 1e-14);
    }
}
