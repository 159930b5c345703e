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

/// Gauss-Seidel sweeps over the two wheels at most, when one slides (each sweep solves
/// one wheel exactly with the other held; they converge in a few).
const MAX_SWEEPS: usize = 50;

/// A sweep that changes no impulse by more than this fraction of the larger friction
/// bound ends the iteration.
const SWEEP_TOLERANCE: f64 = 1e-13;

/// The impulses `[P_R, P_L]` (x, y of each) minimising `½ Pᵀ W P + bᵀ P` inside the two
/// friction discs of radii `cap` (module documentation). `W` must be symmetric
/// positive definite.
pub fn solve(w: &Matrix4<f64>, b: &Vector4<f64>, cap: [f64; 2]) -> Vector4<f64> {
    // both rolling: the impulse that stops both slips, if both lie in their discs
    if let Some(chol) = w.cholesky() {
        let p = -chol.solve(b);
        if (0..2).all(|k| block(&p, k).norm() <= cap[k]) {
            return p;
        }
    }
    // one or both sliding: block Gauss-Seidel from the projected start
    let mut p = Vector4::zeros();
    let scale = cap[0].max(cap[1]);
    for _ in 0..MAX_SWEEPS {
        let mut change = 0.0_f64;
        for k in 0..2 {
            let j = 1 - k;
            let a = w.fixed_view::<2, 2>(2 * k, 2 * k).into_owned();
            let g = -(block(b, k) + w.fixed_view::<2, 2>(2 * k, 2 * j) * block(&p, j));
            let new = disc_qp(&a, &g, cap[k]);
            change = change.max((new - block(&p, k)).norm());
            p.fixed_rows_mut::<2>(2 * k).copy_from(&new);
        }
        if change <= SWEEP_TOLERANCE * scale {
            break;
        }
    }
    p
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
        assert!(slip(&w, &b, &p).norm() < 1e-15, "{}", slip(&w, &b, &p));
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
                assert!(vk.norm() < 1e-12, "{k}: rolls with slip {vk}");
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
