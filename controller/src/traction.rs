//! The traction limit (`traction_limit`, docs/contact.md §6): the controller assumes
//! rolling wheels (docs/model.md §1.3); on a floor that can slip it must neither ask a
//! wheel for more torque than its grip transmits nor feed a spinning wheel's rate back
//! as if the whole robot moved with it.
//!
//! - **The cap**: each wheel's torque at `mu_hat N r`, Coulomb's bound on the traction
//!   torque of a wheel with load `N` (the wheel's own spin inertia, `I_w` against the
//!   robot's, is left out: the cap is conservative when the wheel speeds up). `N` are
//!   the loads of the controller's model standing on its wheels and caster
//!   ([`nhwmm_robot::stance::loads`]), with the load transfer of the robot's
//!   acceleration: forward, the capped torques' traction `(tau_R + tau_L) / r` over the
//!   robot's mass (it moves load onto the wheels behind the CM when speeding up, off
//!   them when braking: 1.6 N per wheel and N.m of total torque at Table I), sideways
//!   the base's centripetal `v phi'`. The loads depend on the capped torques, so the cap
//!   is a fixed point, reached in [`CAP_PASSES`] passes.
//! - **The wheel-rate guard**: the wheel rates the laws see change by at most
//!   `RATE_GUARD_MARGIN mu_hat g / r` rad/s² times the time since the last sample, a
//!   bound on what a rolling wheel does: traction accelerates the robot's centre of mass
//!   by at most `mu_hat g`. A slipping wheel spins up on its own inertia, hundreds of
//!   times faster; fed back at full gain it makes the sampled loop unstable (docs/
//!   contact.md §1 "What the closed loop does on it"). The guard follows it at the
//!   rolling bound instead, which is the gain of a rolling robot.

use crate::config::ControllerConfig;
use nalgebra::Vector2;
use nhwmm_robot::stance::loads;

/// Passes of the cap's fixed point after the loads without forward traction: the load
/// transfer changes a wheel's cap by about `0.08 mu_hat` per N.m of total torque at
/// Table I, a contraction for `mu_hat < 6` (test: within 1 % of the fixed point at
/// `mu_hat = 1` after these passes).
pub const CAP_PASSES: usize = 2;

/// The guard's bound over `mu_hat g / r`, what traction alone can do to the robot's
/// CM: room for the arm's reaction on the base. Chosen by runs (docs/contact.md §6):
/// case 1 at mu = 0.1-0.5 slips in the fewest rows at 2 (1 and 5 tried).
pub const RATE_GUARD_MARGIN: f64 = 2.0;

/// The largest torque each wheel's traction takes, `[right, left]` [N.m], for the
/// torques `tau` the law asks for, with the arm at relative angles `q_1`, `q_2` and
/// the wheels turning at `rates`.
pub fn wheel_caps(
    c: &ControllerConfig,
    (q_1, q_2): (f64, f64),
    rates: [f64; 2],
    tau: [f64; 2],
) -> [f64; 2] {
    let p = &c.model;
    let mass = p.m_c + 2.0 * p.m_w + p.m_1 + p.m_2;
    let speed = 0.5 * p.r * (rates[0] + rates[1]);
    let lateral = speed * p.yaw_rate(rates[0], rates[1]);
    let caps_at = |traction: f64| {
        let n = loads(
            p,
            &c.stance,
            q_1,
            q_2,
            Vector2::new(traction / mass, lateral),
        );
        [n.right, n.left].map(|n| c.mu_hat * n.max(0.0) * p.r)
    };
    // from the loads without forward traction, then the loads of the capped torques
    let mut caps = caps_at(0.0);
    for _ in 0..CAP_PASSES {
        let traction: f64 = tau
            .iter()
            .zip(caps)
            .map(|(t, cap)| t.clamp(-cap, cap))
            .sum::<f64>()
            / p.r;
        caps = caps_at(traction);
    }
    caps
}

/// The bound on a rolling wheel's angular acceleration the guard applies [rad/s²].
pub fn wheel_acceleration_bound(c: &ControllerConfig) -> f64 {
    RATE_GUARD_MARGIN * c.mu_hat * c.stance.g / c.model.r
}

/// The wheel rates the laws saw last and when.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct WheelRateGuard {
    last: Option<(f64, [f64; 2])>,
}

impl WheelRateGuard {
    /// The wheel rates for the laws at `t`: `measured`, moved from the last ones by at
    /// most `bound` times the time between (the first sample passes as it is; a
    /// second sample at the same time gets the first's).
    pub fn update(&mut self, bound: f64, t: f64, measured: [f64; 2]) -> [f64; 2] {
        let rates = match self.last {
            None => measured,
            Some((t_last, last)) => {
                let step = bound * (t - t_last).max(0.0);
                [0, 1].map(|i| measured[i].clamp(last[i] - step, last[i] + step))
            }
        };
        self.last = Some((t, rates));
        rates
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nhwmm_robot::stance::Stance;

    fn config(mu_hat: f64) -> ControllerConfig {
        ControllerConfig {
            traction_limit: true,
            mu_hat,
            ..Default::default()
        }
    }

    /// At rest and with no torque the caps are `mu_hat r` times the static loads of
    /// the three supports (written out here from the force and moment balances).
    #[test]
    fn the_caps_at_rest_are_mu_n_r_of_the_static_loads() {
        let c = config(0.3);
        let p = &c.model;
        let (q_1, q_2) = (1.047, -1.571);
        let caps = wheel_caps(&c, (q_1, q_2), [0.0; 2], [0.0; 2]);
        // first principles: the CM, then moments about the caster's line and the x axis
        let (m1, m2, mw, mc) = (p.m_1, p.m_2, p.m_w, p.m_c);
        let mass = mc + 2.0 * mw + m1 + m2;
        let x = (2.0 * mw * -p.d
            + m1 * (p.l_a + p.l_c1 * q_1.cos())
            + m2 * (p.l_a + p.l_1 * q_1.cos() + p.l_c2 * (q_1 + q_2).cos()))
            / mass;
        let y = (m1 * p.l_c1 * q_1.sin() + m2 * (p.l_1 * q_1.sin() + p.l_c2 * (q_1 + q_2).sin()))
            / mass;
        let w = mass * 9.81;
        let [x_c, y_c] = Stance::default().caster;
        let wheels = w * (x_c - x) / (x_c + p.d);
        let diff = (w * y - (w - wheels) * y_c) / p.b;
        let (n_r, n_l) = ((wheels - diff) / 2.0, (wheels + diff) / 2.0);
        assert!((caps[0] - 0.3 * n_r * p.r).abs() < 1e-12, "{caps:?} {n_r}");
        assert!((caps[1] - 0.3 * n_l * p.r).abs() < 1e-12, "{caps:?} {n_l}");
        // case 1's pose: about 24 N on the right wheel, 75 N on the left
        assert!((n_r - 24.0).abs() < 1.0 && (n_l - 75.0).abs() < 1.5);
    }

    /// Driving forward loads the wheels (behind the CM), braking unloads them; the
    /// cap's fixed point: each cap is `mu_hat N r` of the loads its own capped torques
    /// cause.
    #[test]
    fn the_caps_follow_the_load_transfer_of_the_capped_torques() {
        let c = config(1.0);
        let arm = (0.5, -1.2);
        let rest = wheel_caps(&c, arm, [0.0; 2], [0.0; 2]);
        let drive = wheel_caps(&c, arm, [0.0; 2], [5.0, 5.0]);
        let brake = wheel_caps(&c, arm, [0.0; 2], [-5.0, -5.0]);
        assert!(
            drive[0] > rest[0] && drive[1] > rest[1],
            "{rest:?} {drive:?}"
        );
        assert!(
            brake[0] < rest[0] && brake[1] < rest[1],
            "{rest:?} {brake:?}"
        );
        // asking for far more than the grip: the torques are the caps themselves
        let p = &c.model;
        let mass = p.m_c + 2.0 * p.m_w + p.m_1 + p.m_2;
        let fixed = |caps: [f64; 2]| {
            let a = (caps[0] + caps[1]) / p.r / mass;
            let n = loads(p, &c.stance, arm.0, arm.1, Vector2::new(a, 0.0));
            [n.right, n.left].map(|n| c.mu_hat * n * p.r)
        };
        let again = fixed(drive);
        for i in 0..2 {
            assert!(
                (again[i] - drive[i]).abs() < 1e-2 * drive[i],
                "{drive:?} {again:?}"
            );
        }
        // a torque below its cap does not move the other's beyond its own transfer
        let small = wheel_caps(&c, arm, [0.0; 2], [0.01, 0.0]);
        assert!((small[0] - rest[0]).abs() < 1e-3, "{rest:?} {small:?}");
    }

    #[test]
    fn zero_friction_takes_no_torque() {
        let caps = wheel_caps(&config(0.0), (1.0, -1.0), [1.0, 2.0], [3.0, -3.0]);
        assert_eq!(caps, [0.0, 0.0]);
    }

    /// A spinning wheel reaches the laws at the rolling bound; a rolling wheel (below
    /// it) passes unchanged.
    #[test]
    fn the_guard_passes_rolling_wheels_and_slows_spinning_ones() {
        let c = config(0.3);
        let bound = wheel_acceleration_bound(&c);
        assert!((bound - 2.0 * 0.3 * 9.81 / 0.0508).abs() < 1e-9, "{bound}");
        let mut g = WheelRateGuard::default();
        let h = 1e-3;
        assert_eq!(g.update(bound, 0.0, [1.0, -1.0]), [1.0, -1.0]);
        // rolling: 0.5 bound
        let rolling = [1.0 + 0.5 * bound * h, -1.0];
        assert_eq!(g.update(bound, h, rolling), rolling);
        // spinning: 2000 rad/s² on the right wheel for 5 samples
        let mut spin = rolling;
        for k in 2..7 {
            spin[0] += 2000.0 * h;
            let seen = g.update(bound, k as f64 * h, spin);
            let expected = rolling[0] + (k - 1) as f64 * bound * h;
            assert!((seen[0] - expected).abs() < 1e-12, "{seen:?} {expected}");
            assert_eq!(seen[1], -1.0);
        }
        // a repeated sample at the same time changes nothing
        let last = g.update(bound, 6.0 * h, [50.0, 50.0]);
        assert_eq!(g.update(bound, 6.0 * h, [0.0, 0.0]), last);
    }
}
