//! Wheel odometry: the base pose from the wheel encoders alone (docs/model.md §1).
//!
//! The rolling constraints (1) make the axle midpoint `P0 = CM - d e(phi)` move
//! along the heading, `P0' = v e(phi)`, with `v = r (dtheta_R + dtheta_L) / 2` and
//! `phi' = r (dtheta_R - dtheta_L) / (2 b)`. Assuming constant wheel rates over a
//! sample, `P0` runs on a circular arc, integrated exactly:
//! `dP0 = ds sinc(dphi / 2) e(phi_k + dphi / 2)`. The heading is a linear function
//! of the wheel angles and so is exact whatever the rates do; the position error
//! per sample is `O(h^3 (omega v' - v omega'))` (measured ~1e-9 m over a whole case).
//! The CM is then `P0 + d e(phi)`.

use nalgebra::Vector2;
use nhwmm_robot::Params;

/// Pose integrated from encoder increments.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Odometry {
    started: bool,
    /// axle midpoint `P0` (the point that moves without side-slip)
    p0: Vector2<f64>,
    phi: f64,
    last_theta_r: f64,
    last_theta_l: f64,
}

/// `sin(x) / x`, accurate through `x = 0`.
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x * x * (1.0 / 6.0)
    } else {
        x.sin() / x
    }
}

fn heading(phi: f64) -> Vector2<f64> {
    Vector2::new(phi.cos(), phi.sin())
}

impl Odometry {
    /// Odometry that will start from the CM pose `(x_c0, y_c0, phi0)` at its first sample.
    pub fn new(p: &Params, x_c0: f64, y_c0: f64, phi0: f64) -> Self {
        Self {
            started: false,
            p0: Vector2::new(x_c0, y_c0) - p.d * heading(phi0),
            phi: phi0,
            last_theta_r: 0.0,
            last_theta_l: 0.0,
        }
    }

    /// Takes one encoder sample. The first sample only sets the angle reference:
    /// the pose given to [`Odometry::new`] is the pose at that sample.
    pub fn update(&mut self, p: &Params, theta_r: f64, theta_l: f64) {
        if self.started {
            let dr = theta_r - self.last_theta_r;
            let dl = theta_l - self.last_theta_l;
            let ds = p.r * (dr + dl) / 2.0;
            let dphi = p.yaw_rate(dr, dl);
            self.p0 += ds * sinc(dphi / 2.0) * heading(self.phi + dphi / 2.0);
            self.phi += dphi;
        }
        self.started = true;
        self.last_theta_r = theta_r;
        self.last_theta_l = theta_l;
    }

    /// Takes the encoder angles as the new reference, keeping the pose: after a jump
    /// of the encoders (`sample_check`), which is not motion.
    pub fn rereference(&mut self, theta_r: f64, theta_l: f64) {
        self.started = true;
        self.last_theta_r = theta_r;
        self.last_theta_l = theta_l;
    }

    /// CM position and heading `(x_c, y_c, phi)`.
    pub fn pose(&self, p: &Params) -> (f64, f64, f64) {
        let cm = self.p0 + p.d * heading(self.phi);
        (cm.x, cm.y, self.phi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Constant wheel rates: the arc is integrated exactly, whatever the step.
    #[test]
    fn constant_rates_are_exact_for_large_steps() {
        let p = Params::default();
        let (wr, wl) = (3.0, 1.0);
        let v = p.r * (wr + wl) / 2.0;
        let omega = p.r * (wr - wl) / (2.0 * p.b);
        let mut odo = Odometry::new(&p, 0.2, -0.1, 0.4);
        // P0 runs on a circle of radius v / omega about this centre
        let p00 = Vector2::new(0.2, -0.1) - p.d * heading(0.4);
        let centre = p00 + v / omega * Vector2::new(-(0.4f64).sin(), 0.4f64.cos());
        let h = 0.25;
        for k in 0..=40 {
            let t = k as f64 * h;
            odo.update(&p, wr * t, wl * t);
            let phi = 0.4 + omega * t;
            let p0 = centre + v / omega * Vector2::new(phi.sin(), -phi.cos());
            let expect = p0 + p.d * heading(phi);
            let (x, y, ph) = odo.pose(&p);
            assert!((Vector2::new(x, y) - expect).norm() < 1e-13, "k = {k}");
            assert!((ph - phi).abs() < 1e-13);
        }
    }

    #[test]
    fn straight_line_and_turn_on_the_spot() {
        let p = Params::default();
        let mut odo = Odometry::new(&p, 0.0, 0.0, 0.0);
        odo.update(&p, 5.0, 5.0); // reference only: no motion
        assert_eq!(odo.pose(&p), (0.0, 0.0, 0.0));
        odo.update(&p, 6.0, 6.0);
        let (x, y, phi) = odo.pose(&p);
        assert!((x - p.r).abs() < 1e-15 && y.abs() < 1e-15 && phi == 0.0);
        // spin on the spot by pi/2: P0 stays, the CM swings round it
        let dth = std::f64::consts::FRAC_PI_2 * p.b / p.r;
        odo.update(&p, 6.0 + dth, 6.0 - dth);
        let (x, y, phi) = odo.pose(&p);
        assert!((phi - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!(
            (x - (p.r - p.d)).abs() < 1e-15 && (y - p.d).abs() < 1e-15,
            "{x} {y}"
        );
        // a new reference moves nothing, and motion continues from it
        let before = odo.pose(&p);
        odo.rereference(100.0, -3.0);
        odo.update(&p, 100.0, -3.0);
        assert_eq!(odo.pose(&p), before);
    }
}
