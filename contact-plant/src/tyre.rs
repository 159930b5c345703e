//! The tyre: Coulomb friction at the two wheels' ground contacts, as one impulse per
//! MuJoCo step (docs/contact.md §1 "Tyre").
//!
//! The unknowns are the two contacts' tangential impulses `P = [P_R, P_L]` (each a
//! horizontal 2-vector, world x and y). With `W` the contacts' tangential Delassus
//! matrix (4×4: how an impulse at one contact changes the slip velocity of each) and
//! `b` the slip velocities the step would end with without any tyre impulse, the slip
//! velocities at the end of the step are `v = b + W P`. Coulomb's law with the
//! maximal-dissipation principle is the convex problem
//!
//! ```text
//! minimise ½ Pᵀ W P + bᵀ P   subject to |P_w| <= c_w = mu N_w dt   (w = R, L)
//! ```
//!
//! whose optimality conditions are, per wheel, either `v_w = 0` with `|P_w| <= c_w`
//! (it rolls), or `|P_w| = c_w` and `v_w = -k P_w` with `k > 0` (it slides, the
//! impulse opposite the slip velocity): stick and slip both exact, with no
//! regularisation and no stiffness, so no explicit stability limit.

use nalgebra::{Matrix2, Matrix4, Vector2, Vector4};

/// Gauss-Seidel sweeps at most when both wheels slide (each sweep solves one wheel
/// exactly with the other held).
const MAX_SWEEPS: usize = 100;

/// A sweep that changes no impulse by more than this fraction of the larger friction
/// bound ends the iteration.
const SWEEP_TOLERANCE: f64 = 1e-13;

/// The regularisation added to `W`'s diagonal, relative to its mean diagonal. The two
/// wheels sit on one rigid axle, so equal and opposite impulses along it move nothing:
/// `W` is singular in that direction and the split of a side force between the wheels
/// is not determined by rigid-body mechanics. The regularisation takes the split of
/// least norm (equal shares while both roll: two equally compliant tyres on a rigid
/// axle), as MuJoCo's soft contacts do (measured: the two wheels' side forces agree
/// in the coasting turn of `engine.rs`'s tests); the slip it leaves is `1e-9` of
/// the impulse's effect, far below any creep of interest.
const REGULARISATION: f64 = 1e-9;

/// The impulses `[P_R, P_L]` (x, y of each) minimising `½ Pᵀ W P + bᵀ P` inside the two
/// friction discs of radii `cap` (module documentation), `W` regularised
/// ([`REGULARISATION`]). `W` must be symmetric positive semi-definite. An active-set
/// solution: both rolling (the unconstrained minimum), else one wheel on its bound
/// (the other eliminated by its Schur complement), else both sliding (block
/// Gauss-Seidel); the first that meets Coulomb's conditions is the minimum (the
/// problem is strictly convex).
pub fn solve(w: &Matrix4<f64>, b: &Vector4<f64>, cap: [f64; 2]) -> Vector4<f64> {
    let w = w + Matrix4::identity() * (REGULARISATION * w.trace() / 4.0);
    let inside = |p: &Vector4<f64>, k: usize| block(p, k).norm() <= cap[k];
    // both rolling: the impulse that stops both slips, if both lie in their discs
    if let Some(chol) = w.cholesky() {
        let p = -chol.solve(b);
        if inside(&p, 0) && inside(&p, 1) {
            return p;
        }
    }
    // one wheel `a` on its bound, the other rolling
    for a in 0..2 {
        let o = 1 - a;
        let (waa, wao, woo) = (sub(&w, a, a), sub(&w, a, o), sub(&w, o, o));
        let Some(inv) = woo.try_inverse() else {
            continue;
        };
        let schur = waa - wao * inv * wao.transpose();
        let schur = (schur + schur.transpose()) * 0.5;
        let g = -(block(b, a) - wao * inv * block(b, o));
        let pa = disc_qp(&schur, &g, cap[a]);
        let po = -inv * (block(b, o) + wao.transpose() * pa);
        if po.norm() <= cap[o] {
            let mut p = Vector4::zeros();
            p.fixed_rows_mut::<2>(2 * a).copy_from(&pa);
            p.fixed_rows_mut::<2>(2 * o).copy_from(&po);
            return p;
        }
    }
    // both sliding: block Gauss-Seidel
    let mut p = Vector4::zeros();
    let scale = cap[0].max(cap[1]);
    for _ in 0..MAX_SWEEPS {
        let mut change = 0.0_f64;
        for (k, &c) in cap.iter().enumerate() {
            let j = 1 - k;
            let g = -(block(b, k) + sub(&w, k, j) * block(&p, j));
            let new = disc_qp(&sub(&w, k, k), &g, c);
            change = change.max((new - block(&p, k)).norm());
            p.fixed_rows_mut::<2>(2 * k).copy_from(&new);
        }
        if change <= SWEEP_TOLERANCE * scale {
            break;
        }
    }
    p
}

/// The 2×2 block of `w` coupling wheel `i`'s slip to wheel `j`'s impulse.
fn sub(w: &Matrix4<f64>, i: usize, j: usize) -> Matrix2<f64> {
    w.fixed_view::<2, 2>(2 * i, 2 * j).into_owned()
}

/// Rows `2k, 2k + 1` of `x`: wheel `k`'s part.
fn block(x: &Vector4<f64>, k: usize) -> Vector2<f64> {
    x.fixed_rows::<2>(2 * k).into_owned()
}

/// The `p` minimising `½ pᵀ A p - gᵀ p` over `|p| <= c` (`A` 2×2 symmetric positive
/// definite): `A⁻¹ g` if inside, else `(A + k I)⁻¹ g` with `k > 0` such that `|p| = c`
/// (the trust-region secular equation, solved by Newton's method on `1/|p(k)| - 1/c`,
/// which converges monotonically from `k = 0`; Moré and Sorensen 1983).
fn disc_qp(a: &Matrix2<f64>, g: &Vector2<f64>, c: f64) -> Vector2<f64> {
    if c <= 0.0 {
        return Vector2::zeros();
    }
    let eig = a.symmetric_eigen();
    let gt = eig.eigenvectors.transpose() * g;
    let l = eig.eigenvalues;
    let norm = |k: f64| (gt[0] / (l[0] + k)).hypot(gt[1] / (l[1] + k));
    if norm(0.0) <= c {
        return eig.eigenvectors * Vector2::new(gt[0] / l[0], gt[1] / l[1]);
    }
    let mut k = 0.0_f64;
    for _ in 0..60 {
        let n = norm(k);
        let d = (0..2)
            .map(|i| gt[i] * gt[i] / (l[i] + k).powi(3))
            .sum::<f64>()
            / n.powi(3);
        let step = (1.0 / n - 1.0 / c) / d;
        k -= step;
        if step.abs() <= 1e-15 * k.abs() {
            break;
        }
    }
    let p = eig.eigenvectors * Vector2::new(gt[0] / (l[0] + k), gt[1] / (l[1] + k));
    // on the disc's edge exactly, so that the bound holds to rounding
    p * (c / p.norm())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric positive definite 4×4 with strong coupling between the wheels and
    /// anisotropy within each (as the robot's: along and across a wheel differ).
    fn delassus() -> Matrix4<f64> {
        let l = Matrix4::new(
            3.0, 0.0, 0.0, 0.0, //
            0.7, 1.2, 0.0, 0.0, //
            -1.1, 0.4, 2.5, 0.0, //
            0.3, 0.9, -0.6, 0.8,
        );
        l * l.transpose()
    }

    fn slip(w: &Matrix4<f64>, b: &Vector4<f64>, p: &Vector4<f64>) -> Vector4<f64> {
        b + w * p
    }

    #[test]
    fn inside_the_discs_both_slips_stop() {
        let (w, b) = (delassus(), Vector4::new(0.01, -0.02, 0.015, 0.005));
        let p = solve(&w, &b, [10.0, 10.0]);
        assert!(
            slip(&w, &b, &p).norm() < 1e-8 * w.trace() * p.norm(),
            "{}",
            slip(&w, &b, &p)
        );
    }

    /// Coulomb's law at the optimum: a wheel inside its disc has no slip; a wheel on
    /// its edge slides exactly opposite its impulse.
    fn assert_coulomb(w: &Matrix4<f64>, b: &Vector4<f64>, cap: [f64; 2]) -> [bool; 2] {
        let p = solve(w, b, cap);
        let v = slip(w, b, &p);
        std::array::from_fn(|k| {
            let (pk, vk) = (block(&p, k), block(&v, k));
            assert!(
                pk.norm() <= cap[k] * (1.0 + 1e-14),
                "{k}: {pk} over {}",
                cap[k]
            );
            let sliding = pk.norm() >= cap[k] * (1.0 - 1e-12);
            if sliding {
                let cos = pk.dot(&vk) / (pk.norm() * vk.norm());
                assert!(
                    cos < -1.0 + 1e-10,
                    "{k}: impulse {pk} against slip {vk}: cos {cos}"
                );
            } else {
                assert!(
                    vk.norm() < 1e-8 * w.trace() * p.norm(),
                    "{k}: rolls with slip {vk}"
                );
            }
            sliding
        })
    }

    #[test]
    fn on_the_bound_a_wheel_slides_opposite_its_impulse() {
        let w = delassus();
        let b = Vector4::new(1.0, -2.0, 0.5, 3.0);
        // both slide; one slides; neither (each case must occur)
        assert_eq!(assert_coulomb(&w, &b, [0.1, 0.2]), [true, true]);
        assert_eq!(assert_coulomb(&w, &b, [0.1, 100.0]), [true, false]);
        assert_eq!(assert_coulomb(&w, &b, [100.0, 100.0]), [false, false]);
        // no load: no impulse
        assert_eq!(solve(&w, &b, [0.0, 0.0]), Vector4::zeros());
    }

    /// Two contacts on one rigid body whose side slips (rows 1 and 3) are always
    /// equal: `W` is singular, and the side force is split equally while both roll;
    /// when one cannot carry its share, the other takes the rest.
    #[test]
    fn a_rigid_axle_shares_the_side_force() {
        // slip velocities from a body's (forward R, forward L, side) motion
        let j = nalgebra::Matrix4x3::new(
            1.0, 0.0, 0.0, //
            0.0, 0.0, 1.0, //
            0.0, 1.0, 0.0, //
            0.0, 0.0, 1.0,
        );
        let m = nalgebra::Matrix3::new(2.0, 0.3, 0.1, 0.3, 1.5, 0.0, 0.1, 0.0, 0.5);
        let w = j * m * j.transpose();
        let b = j * nalgebra::Vector3::new(0.0, 0.0, 1.0);
        let p = solve(&w, &b, [10.0, 10.0]);
        assert!((p[1] - p[3]).abs() < 1e-6 * p[1].abs(), "{p}");
        assert!(
            slip(&w, &b, &p).norm() < 1e-8 * w.trace() * p.norm(),
            "{}",
            slip(&w, &b, &p)
        );
        // the right wheel carries at most 0.5, the left the rest
        let p = solve(&w, &b, [0.5, 10.0]);
        assert!((block(&p, 0).norm() - 0.5).abs() < 1e-12, "{p}");
        assert!(
            slip(&w, &b, &p).norm() < 1e-8 * w.trace() * p.norm(),
            "{}",
            slip(&w, &b, &p)
        );
    }

    /// The optimum is the constrained minimum: no point of the discs does better.
    #[test]
    fn no_feasible_impulse_does_better() {
        let w = delassus();
        let b = Vector4::new(1.0, -2.0, 0.5, 3.0);
        let cap = [0.1, 0.2];
        let f = |p: &Vector4<f64>| 0.5 * p.dot(&(w * p)) + b.dot(p);
        let best = f(&solve(&w, &b, cap));
        for i in 0..40 {
            for j in 0..40 {
                let (a, c) = (i as f64 * 0.157, j as f64 * 0.157);
                let p = Vector4::new(
                    cap[0] * a.cos(),
                    cap[0] * a.sin(),
                    0.7 * cap[1] * c.cos(),
                    0.7 * cap[1] * c.sin(),
                );
                assert!(f(&p) >= best - 1e-15, "{p}");
            }
        }
    }
}
