//! Figures of merit of a run (docs/results.md): tracking errors, convergence, the
//! case-2 disturbance response, torque levels and rates.
//!
//! Errors compare the controller's desired point at `t_k` (`x_e_d`, `x_a_d`, output
//! of `doStep(t_k)`) with the plant's point at the same `t_k` (the plant output
//! before its step): one CSV row. Without a plant (link mode) the controller's own
//! estimates (`x_e_est`, `x_a_est`, from odometry and encoders) stand in for it.

use crate::coupling::Plant;
use crate::error::{Error, Result};
use crate::table::Table;
use serde::Serialize;

/// End of the initial transient [s]. The task error obeys
/// `e'' + 20 e' + 100 e = 0` (docs/model.md §4, critically damped at 10 rad/s): from
/// case 1's 0.11 m it decays as `(e0 + (e0' + 10 e0) t) e^{-10 t}`, 5e-9 m at 2 s,
/// so what remains after 2 s is tracking, not start-up.
pub const TRANSIENT: f64 = 2.0;
/// Look-ahead convergence thresholds [m] (case 3).
pub const CONVERGED: [f64; 2] = [1e-2, 1e-3];
/// A disturbance is recovered from when the deviation from the undisturbed run
/// stays below this fraction of its peak (relative, because the two null-space
/// controllers deviate by amounts an order of magnitude apart).
pub const RECOVERED: f64 = 0.1;
/// Look-ahead error checkpoints [s] (those past the stop time are left out).
pub const CHECKPOINTS: [f64; 9] = [0.0, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 40.0];

/// Root mean square (0 for no samples).
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Largest `|x|` (0 for no samples).
pub fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Forward differences `(x[k+1] - x[k]) / h`.
pub fn rate(x: &[f64], h: f64) -> Vec<f64> {
    x.windows(2).map(|w| (w[1] - w[0]) / h).collect()
}

/// The first time from which `e` stays below `threshold` to the end: `t[0]` if it
/// always is, `None` if the last sample is not.
pub fn settles_below(t: &[f64], e: &[f64], threshold: f64) -> Option<f64> {
    // NaN counts as not below
    match e
        .iter()
        .rposition(|v| v.partial_cmp(&threshold) != Some(std::cmp::Ordering::Less))
    {
        None => t.first().copied(),
        Some(i) if i + 1 < e.len() => Some(t[i + 1]),
        Some(_) => None,
    }
}

/// The first row with `t >= from` (rows are in time order).
pub fn index_at(t: &[f64], from: f64) -> usize {
    t.partition_point(|x| *x < from - 1e-9)
}

/// `|a - b|` of two planar tracks.
fn distance(a: &[[f64; 2]], b: &[[f64; 2]]) -> Vec<f64> {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .collect()
}

/// The signals the metrics use, taken from a run's CSV columns.
#[derive(Debug, Clone)]
pub struct Signals {
    /// the times [s]
    pub t: Vec<f64>,
    /// the communication step [s]
    pub h: f64,
    /// the end-effector's desired path
    pub ee_d: Vec<[f64; 2]>,
    /// the look-ahead point's desired path
    pub la_d: Vec<[f64; 2]>,
    /// the plant's points, or the controller's estimates without a plant
    pub ee: Vec<[f64; 2]>,
    /// the look-ahead point, from the same source
    pub la: Vec<[f64; 2]>,
    /// `"plant"` or `"estimate"`
    pub source: &'static str,
    /// the controller's estimates (always there)
    pub ee_est: Vec<[f64; 2]>,
    /// the controller's look-ahead estimate
    pub la_est: Vec<[f64; 2]>,
    /// relative arm angles (the internal configuration)
    pub q: [Vec<f64>; 2],
    /// applied torques R, L, 1, 2: what the plant (or the link's amplifiers) got
    pub tau: [Vec<f64>; 4],
    /// the contact plant's slip outputs (`None` on the ideal plant)
    pub contact: Option<ContactSignals>,
}

/// The contact plant's outputs that [`Slip`] measures (NhwmmContactPlant,
/// docs/model.md): the `slipping` flag, each wheel's slip velocity and normal force.
pub const CONTACT_OUTPUTS: ContactOutputs = ContactOutputs {
    slipping: "slipping",
    slip_velocity: ["slip_R", "slip_L"],
    normal_force: ["N_R", "N_L"],
};

/// Names of the contact plant's outputs (see [`CONTACT_OUTPUTS`]).
#[derive(Debug, Clone, Copy)]
pub struct ContactOutputs {
    /// Boolean: a wheel slips (its slip speed above the plant's `slip_tol`)
    pub slipping: &'static str,
    /// right, left wheel: slip speed of the wheel's material point at its contact [m/s]
    pub slip_velocity: [&'static str; 2],
    /// right, left wheel: normal force [N]
    pub normal_force: [&'static str; 2],
}

/// The contact plant's slip signals, one sample per row.
#[derive(Debug, Clone)]
pub struct ContactSignals {
    /// `slipping` (0/1 in the CSV)
    pub slipping: Vec<bool>,
    /// slip velocity, right and left wheel [m/s]
    pub slip_velocity: [Vec<f64>; 2],
    /// normal force, right and left wheel [N]
    pub normal_force: [Vec<f64>; 2],
}

impl ContactSignals {
    /// From the columns `<prefix>.<output>`; `None` if the run has no `slipping`
    /// column (the ideal plant), an error if it has it but not the others.
    fn from_table(t: &Table, prefix: &str) -> Result<Option<Self>> {
        let o = CONTACT_OUTPUTS;
        let col = |n: &str| t.column(&format!("{prefix}.{n}"));
        if t.col(&format!("{prefix}.{}", o.slipping)).is_err() {
            return Ok(None);
        }
        let [a, b] = o.slip_velocity.map(col);
        let [c, d] = o.normal_force.map(col);
        Ok(Some(Self {
            slipping: col(o.slipping)?.into_iter().map(|x| x != 0.0).collect(),
            slip_velocity: [a?, b?],
            normal_force: [c?, d?],
        }))
    }
}

fn pairs(t: &Table, x: &str, y: &str) -> Result<Vec<[f64; 2]>> {
    let (a, b) = (t.column(x)?, t.column(y)?);
    Ok(a.into_iter().zip(b).map(|(a, b)| [a, b]).collect())
}

impl Signals {
    /// The signals of a run's columns; an error names a missing column.
    pub fn from_table(t: &Table) -> Result<Self> {
        let has = |c: &str| t.col(c).is_ok();
        let ctrl = |n: &str| format!("NhwmmController.{n}");
        let time = t.column("time")?;
        // the run's own step (`nhwmm run --step`), so rates are per its samples
        let h = if time.len() > 1 {
            time[1] - time[0]
        } else {
            crate::scenario::STEP
        };
        let ee_est = pairs(t, &ctrl("x_e_est"), &ctrl("y_e_est"))?;
        let la_est = pairs(t, &ctrl("x_a_est"), &ctrl("y_a_est"))?;
        let plant = Plant::of_columns(has).map(Plant::id);
        let (ee, la, q, source) = if let Some(id) = plant {
            let p = |n: &str| format!("{id}.{n}");
            (
                pairs(t, &p("x_e"), &p("y_e"))?,
                pairs(t, &p("x_a"), &p("y_a"))?,
                [t.column(&p("q_1"))?, t.column(&p("q_2"))?],
                "plant",
            )
        } else {
            (
                ee_est.clone(),
                la_est.clone(),
                [t.column(&ctrl("q_1"))?, t.column(&ctrl("q_2"))?],
                "estimate",
            )
        };
        let torque_prefix = if let Some(id) = plant.filter(|id| has(&format!("{id}.tau_R"))) {
            id
        } else if has("NhwmmGateway.tau_R") {
            "NhwmmGateway"
        } else {
            "NhwmmController"
        };
        let tau =
            ["tau_R", "tau_L", "tau_1", "tau_2"].map(|n| t.column(&format!("{torque_prefix}.{n}")));
        let [a, b, c, d] = tau;
        Ok(Self {
            h,
            ee_d: pairs(t, &ctrl("x_e_d"), &ctrl("y_e_d"))?,
            la_d: pairs(t, &ctrl("x_a_d"), &ctrl("y_a_d"))?,
            t: time,
            ee,
            la,
            source,
            ee_est,
            la_est,
            q,
            tau: [a?, b?, c?, d?],
            contact: match plant {
                Some(id) => ContactSignals::from_table(t, id)?,
                None => None,
            },
        })
    }

    /// The end-effector's tracking error `|x_e_d - x_e|` [m].
    pub fn ee_error(&self) -> Vec<f64> {
        distance(&self.ee_d, &self.ee)
    }

    /// The look-ahead point's tracking error `|x_a_d - x_a|` [m].
    pub fn la_error(&self) -> Vec<f64> {
        distance(&self.la_d, &self.la)
    }
}

/// The look-ahead error at one of the [`CHECKPOINTS`].
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Checkpoint {
    /// the time [s]
    pub t: f64,
    /// the error [m]
    pub error: f64,
}

/// Tracking of the end-effector (primary task) and the look-ahead point (secondary).
#[derive(Debug, Clone, Serialize)]
pub struct Tracking {
    /// `"plant"` (true points) or `"estimate"` (the controller's estimates)
    pub source: &'static str,
    /// end-effector error at t = 0 [m]
    pub ee_initial: f64,
    /// over `t >= TRANSIENT`; `None` (JSON `null`) for a run that ends before
    /// [`TRANSIENT`]: there is no such window
    pub ee_rms_after_transient: Option<f64>,
    /// over `t >= TRANSIENT`; `None` (JSON `null`) for a run that ends before
    /// [`TRANSIENT`]: there is no such window
    pub ee_max_after_transient: Option<f64>,
    /// look-ahead error at t = 0 [m]
    pub la_initial: f64,
    /// look-ahead error at the stop time [m]
    pub la_final: f64,
    /// over `t >= TRANSIENT`; `None` (JSON `null`) for a run that ends before
    /// [`TRANSIENT`]: there is no such window
    pub la_rms_after_transient: Option<f64>,
    /// over `t >= TRANSIENT`; `None` (JSON `null`) for a run that ends before
    /// [`TRANSIENT`]: there is no such window
    pub la_max_after_transient: Option<f64>,
    /// at the [`CHECKPOINTS`] up to the stop time
    pub la_at: Vec<Checkpoint>,
    /// first time from which the look-ahead error stays below 1 cm, 1 mm
    pub la_settles_1cm: Option<f64>,
    /// see `la_settles_1cm`
    pub la_settles_1mm: Option<f64>,
}

impl Tracking {
    fn of(t: &[f64], ee: &[f64], la: &[f64], source: &'static str) -> Self {
        let i = index_at(t, TRANSIENT);
        let last = t.last().copied().unwrap_or(0.0);
        // the window after the transient, if the run reaches it
        let after = |x: &[f64], f: fn(&[f64]) -> f64| (i < x.len()).then(|| f(&x[i..]));
        Self {
            source,
            ee_initial: ee[0],
            ee_rms_after_transient: after(ee, rms),
            ee_max_after_transient: after(ee, max_abs),
            la_initial: la[0],
            la_final: *la.last().unwrap_or(&0.0),
            la_rms_after_transient: after(la, rms),
            la_max_after_transient: after(la, max_abs),
            la_at: CHECKPOINTS
                .iter()
                .filter(|c| **c <= last + 1e-9)
                .map(|&c| Checkpoint {
                    t: c,
                    error: la[index_at(t, c).min(la.len() - 1)],
                })
                .collect(),
            la_settles_1cm: settles_below(t, la, CONVERGED[0]),
            la_settles_1mm: settles_below(t, la, CONVERGED[1]),
        }
    }
}

/// One torque channel.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TorqueStats {
    /// largest `|tau|` [N.m]
    pub peak: f64,
    /// RMS [N.m]
    pub rms: f64,
    /// of `d tau / dt` by forward differences over one step [N.m/s]
    pub rate_rms: f64,
    /// largest `|d tau / dt|` [N.m/s]
    pub rate_peak: f64,
}

impl TorqueStats {
    /// The statistics of `tau` sampled every `h` [s].
    pub fn of(tau: &[f64], h: f64) -> Self {
        let r = rate(tau, h);
        Self {
            peak: max_abs(tau),
            rms: rms(tau),
            rate_rms: rms(&r),
            rate_peak: max_abs(&r),
        }
    }
}

/// Torques over the whole run and after the transient, per joint R, L, 1, 2.
#[derive(Debug, Clone, Serialize)]
pub struct Torques {
    /// from t = 0
    pub whole_run: [TorqueStats; 4],
    /// from `TRANSIENT`; `None` (JSON `null`) if no applied torque lies there (a
    /// run that ends by [`TRANSIENT`])
    pub after_transient: Option<[TorqueStats; 4]>,
}

/// The case-2 response: deviations of the disturbed run from the undisturbed one.
#[derive(Debug, Clone, Serialize)]
pub struct Disturbance {
    /// the pulse's start [s]
    pub t_start: f64,
    /// peak end-effector deviation [m]
    pub ee_peak_deviation: f64,
    /// peak look-ahead deviation [m]
    pub la_peak_deviation: f64,
    /// the internal configuration change: peak |delta q_1|, |delta q_2| [rad]
    pub q1_peak_deviation: f64,
    /// see `q1_peak_deviation`
    pub q2_peak_deviation: f64,
    /// time after `t_start` of the largest look-ahead deviation
    pub la_peak_after: f64,
    /// seconds after `t_start` until the deviation stays below [`RECOVERED`] of its peak
    pub ee_recovers_after: Option<f64>,
    /// the same for the look-ahead point
    pub la_recovers_after: Option<f64>,
    /// wheel torque change from the undisturbed run, both wheels, from `t_start`
    /// to the end: peak and RMS [N.m]
    pub wheel_torque_peak_deviation: f64,
    /// see `wheel_torque_peak_deviation`
    pub wheel_torque_rms_deviation: f64,
}

impl Disturbance {
    /// The deviations of `run` from `reference` after `t_start`.
    pub fn of(run: &Signals, reference: &Signals, t_start: f64) -> Self {
        let n = run.t.len().min(reference.t.len());
        // a run that stops before the pulse has nothing after it (all zero, no recovery)
        let i = index_at(&run.t, t_start).min(n);
        let t = &run.t[i..n];
        let ee = distance(&run.ee[i..n], &reference.ee[i..n]);
        let la = distance(&run.la[i..n], &reference.la[i..n]);
        let dq = |j: usize| -> Vec<f64> {
            run.q[j][i..n]
                .iter()
                .zip(&reference.q[j][i..n])
                .map(|(a, b)| a - b)
                .collect()
        };
        let dtau: Vec<f64> = (0..2)
            .flat_map(|j| {
                let m = n.saturating_sub(1).max(i);
                run.tau[j][i..m]
                    .iter()
                    .zip(&reference.tau[j][i..m])
                    .map(|(a, b)| a - b)
            })
            .collect();
        let la_peak = la
            .iter()
            .enumerate()
            .fold((0, 0.0), |m, (k, v)| if *v > m.1 { (k, *v) } else { m });
        let after = |v: &[f64]| settles_below(t, v, RECOVERED * max_abs(v)).map(|s| s - t_start);
        Self {
            t_start,
            ee_peak_deviation: max_abs(&ee),
            la_peak_deviation: la_peak.1,
            q1_peak_deviation: max_abs(&dq(0)),
            q2_peak_deviation: max_abs(&dq(1)),
            la_peak_after: t.get(la_peak.0).map_or(0.0, |x| x - t_start),
            ee_recovers_after: after(&ee),
            la_recovers_after: after(&la),
            wheel_torque_peak_deviation: max_abs(&dtau),
            wheel_torque_rms_deviation: rms(&dtau),
        }
    }
}

/// Everything measured on one run.
#[derive(Debug, Clone, Serialize)]
pub struct Metrics {
    /// against the plant (or the estimate, in link mode)
    pub tracking: Tracking,
    /// against the controller's own estimates (what the robot believes)
    pub tracking_estimated: Tracking,
    /// the applied torques
    pub torques: Torques,
    /// case 2: the response to the pulse
    pub disturbance: Option<Disturbance>,
    /// the contact plant: wheel slip
    pub slip: Option<Slip>,
}

/// Wheel slip on the contact plant: the steps on which `slipping` is set, the
/// largest slip velocities and the smallest normal forces (a wheel near lift-off).
#[derive(Debug, Clone, Serialize)]
pub struct Slip {
    /// rows (communication points) with `slipping` set
    pub slipping_steps: usize,
    /// time of the first such row [s]
    pub first_slip: Option<f64>,
    /// time of the last such row [s]
    pub last_slip: Option<f64>,
    /// largest slip velocity, right and left wheel [m/s]
    pub max_slip_velocity: [f64; 2],
    /// when the larger of the two peaks happened [s]
    pub max_slip_velocity_at: f64,
    /// smallest normal force, right and left wheel, from the second row on (the
    /// outputs at t = 0 precede the plant's first contact solve) [N]
    pub min_normal_force: [f64; 2],
}

impl Slip {
    /// The slip figures of one run's contact signals at the times `t`.
    pub fn of(t: &[f64], c: &ContactSignals) -> Self {
        let slipping: Vec<usize> = (0..c.slipping.len()).filter(|&k| c.slipping[k]).collect();
        let peak = c.slip_velocity.each_ref().map(|v| max_abs(v));
        let wheel = usize::from(peak[1] > peak[0]);
        let at = c.slip_velocity[wheel]
            .iter()
            .position(|v| v.abs() == peak[wheel])
            .map_or(0.0, |k| t[k]);
        Self {
            slipping_steps: slipping.len(),
            first_slip: slipping.first().map(|&k| t[k]),
            last_slip: slipping.last().map(|&k| t[k]),
            max_slip_velocity: peak,
            max_slip_velocity_at: at,
            min_normal_force: c
                .normal_force
                .each_ref()
                .map(|v| v.iter().skip(1).copied().fold(f64::INFINITY, f64::min)),
        }
    }
}

impl Metrics {
    /// `reference`: the undisturbed run of a disturbed case, with the pulse start.
    pub fn of(s: &Signals, reference: Option<(&Signals, f64)>) -> Self {
        let est_ee = distance(&s.ee_d, &s.ee_est);
        let est_la = distance(&s.la_d, &s.la_est);
        // the last row's torques are a sample at the stop time, never applied
        let applied = s.t.len().saturating_sub(1).max(1);
        let i = index_at(&s.t, TRANSIENT);
        let stats =
            |from: usize| [0, 1, 2, 3].map(|j| TorqueStats::of(&s.tau[j][from..applied], s.h));
        Self {
            tracking: Tracking::of(&s.t, &s.ee_error(), &s.la_error(), s.source),
            tracking_estimated: Tracking::of(&s.t, &est_ee, &est_la, "estimate"),
            torques: Torques {
                whole_run: stats(0),
                after_transient: (i < applied).then(|| stats(i)),
            },
            disturbance: reference.map(|(r, t0)| Disturbance::of(s, r, t0)),
            slip: s.contact.as_ref().map(|c| Slip::of(&s.t, c)),
        }
    }
}

/// `metrics.json`: the metrics of each variant of one `nhwmm run`.
pub fn write_json(path: &std::path::Path, entries: &[(String, &Metrics)]) -> Result<()> {
    let map: serde_json::Map<String, serde_json::Value> = entries
        .iter()
        .map(|(k, m)| Ok((k.clone(), serde_json::to_value(m)?)))
        .collect::<Result<_>>()?;
    let text = serde_json::to_string_pretty(&map)?;
    std::fs::write(path, text + "\n").map_err(Error::io(format!("cannot write {}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize, h: f64) -> Vec<f64> {
        (0..n).map(|k| k as f64 * h).collect()
    }

    #[test]
    fn rms_of_a_sine_over_whole_periods() {
        let t = grid(1000, 1e-3);
        let x: Vec<f64> = t
            .iter()
            .map(|t| 3.0 * (2.0 * std::f64::consts::PI * t).sin())
            .collect();
        assert!((rms(&x) - 3.0 / 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(rms(&[]), 0.0);
        assert_eq!(max_abs(&[1.0, -4.0, 2.0]), 4.0);
    }

    #[test]
    fn rate_of_a_ramp_is_its_slope() {
        let x: Vec<f64> = grid(11, 0.5).iter().map(|t| 2.0 * t - 1.0).collect();
        let r = rate(&x, 0.5);
        assert_eq!(r.len(), 10);
        assert!(r.iter().all(|v| (v - 2.0).abs() < 1e-12));
        let s = TorqueStats::of(&x, 0.5);
        assert_eq!(s.peak, 9.0);
        assert!((s.rate_rms - 2.0).abs() < 1e-12 && (s.rate_peak - 2.0).abs() < 1e-12);
    }

    #[test]
    fn settling_is_the_first_time_after_the_last_excursion() {
        let t = grid(5001, 1e-3);
        // e = 0.1 e^{-t}: below 1 cm from ln 10 = 2.3026 s on
        let e: Vec<f64> = t.iter().map(|t| 0.1 * (-t).exp()).collect();
        let s = settles_below(&t, &e, 0.01).unwrap();
        assert!((s - 10f64.ln()).abs() <= 1e-3, "{s}");
        // an excursion later resets it
        let mut e2 = e.clone();
        e2[4000] = 0.5;
        assert_eq!(settles_below(&t, &e2, 0.01), Some(4.001));
        assert_eq!(settles_below(&t, &[0.0, 0.0], 1.0), Some(0.0));
        assert_eq!(settles_below(&t, &[0.0, 2.0], 1.0), None);
    }

    #[test]
    fn index_at_tolerates_rounding_of_k_h() {
        let t = grid(3001, 1e-3);
        assert_eq!(index_at(&t, 2.0), 2000);
        assert_eq!(t[index_at(&t, 0.3)], 0.3);
        assert_eq!(index_at(&t, 0.0), 0);
    }

    fn signals(t: Vec<f64>, f: impl Fn(f64) -> f64) -> Signals {
        let n = t.len();
        let ee: Vec<[f64; 2]> = t.iter().map(|t| [f(*t), 0.0]).collect();
        Signals {
            h: 1e-3,
            ee_d: vec![[0.0; 2]; n],
            la_d: vec![[0.0; 2]; n],
            la: ee.iter().map(|p| [0.0, 10.0 * p[0]]).collect(),
            ee_est: ee.clone(),
            la_est: vec![[0.0; 2]; n],
            ee,
            source: "plant",
            q: [vec![0.0; n], t.iter().map(|t| f(*t)).collect()],
            tau: [vec![1.0; n], vec![-2.0; n], vec![0.0; n], vec![0.0; n]],
            contact: None,
            t,
        }
    }

    #[test]
    fn a_run_shorter_than_the_transient_has_no_window_after_it() {
        // 1.999 s: no row at or after TRANSIENT = 2 s
        let m = Metrics::of(&signals(grid(2000, 1e-3), |t| 0.1 + t), None);
        let t = &m.tracking;
        assert_eq!(
            (t.ee_rms_after_transient, t.ee_max_after_transient),
            (None, None)
        );
        assert_eq!(
            (t.la_rms_after_transient, t.la_max_after_transient),
            (None, None)
        );
        assert!(m.torques.after_transient.is_none());
        let json = serde_json::to_value(&m).unwrap();
        assert!(
            json["tracking"]["ee_rms_after_transient"].is_null(),
            "{json}"
        );
        assert!(json["torques"]["after_transient"].is_null());
        // 2 s: the row at 2 s is the window of the errors (the torques of that row
        // are a last sample, never applied)
        let m = Metrics::of(&signals(grid(2001, 1e-3), |t| 0.1 + t), None);
        assert!((m.tracking.ee_max_after_transient.unwrap() - 2.1).abs() < 1e-12);
        assert!(m.torques.after_transient.is_none());
        assert!(Metrics::of(&signals(grid(2002, 1e-3), |t| t), None)
            .torques
            .after_transient
            .is_some());
    }

    #[test]
    fn metrics_of_a_decaying_error_and_a_disturbance() {
        let t = grid(10_001, 1e-3);
        let s = signals(t.clone(), |t| 0.1 * (-10.0 * t).exp());
        let m = Metrics::of(&s, None);
        assert!((m.tracking.ee_initial - 0.1).abs() < 1e-15);
        assert!(m.tracking.ee_max_after_transient.unwrap() < 1e-9);
        assert!((m.tracking.la_initial - 1.0).abs() < 1e-12);
        assert_eq!(m.torques.after_transient.unwrap()[1].peak, 2.0);
        // 10 x 0.1 e^{-10 t} < 1 cm from t = ln(100)/10 = 0.4605 s
        let s1 = m.tracking.la_settles_1cm.unwrap();
        assert!((s1 - 0.4605).abs() < 1e-3, "{s1}");
        assert_eq!(m.tracking.la_at.len(), 5); // 0, 1, 2, 5, 10 s and not beyond
        assert_eq!(m.torques.whole_run[1].peak, 2.0);
        assert_eq!(m.torques.whole_run[0].rate_rms, 0.0);
        assert!(m.disturbance.is_none());
        // a bump of 1 mm at 5 s that decays back
        let bumped = signals(t.clone(), |t| {
            0.1 * (-10.0 * t).exp()
                + if t >= 5.0 {
                    1e-3 * (-(t - 5.0)).exp()
                } else {
                    0.0
                }
        });
        let m = Metrics::of(&bumped, Some((&s, 5.0)));
        let d = m.disturbance.unwrap();
        assert!((d.ee_peak_deviation - 1e-3).abs() < 1e-12);
        assert!((d.la_peak_deviation - 1e-2).abs() < 1e-12 && d.la_peak_after == 0.0);
        assert!((d.q2_peak_deviation - 1e-3).abs() < 1e-12);
        // 1e-3 e^{-t} < 10 % of its peak from ln 10 s on
        let r = d.ee_recovers_after.unwrap();
        assert!((r - 10f64.ln()).abs() < 2e-3, "{r}");
        assert_eq!(d.wheel_torque_peak_deviation, 0.0);
        assert!(m.slip.is_none());
    }

    #[test]
    fn slip_of_a_wheel_that_slips_for_a_while() {
        let t = grid(1001, 1e-3);
        // the right wheel slips on rows 100..200 ([0.1, 0.2) s), up to 3 mm/s at
        // 0.15 s; the left wheel's load drops to 5 N
        let v: Vec<f64> = (0..t.len())
            .map(|k| {
                if (100..200).contains(&k) {
                    -3e-3 * (1.0 - (k as f64 - 150.0).abs() / 50.0)
                } else {
                    0.0
                }
            })
            .collect();
        let c = ContactSignals {
            slipping: (0..t.len()).map(|k| (100..200).contains(&k)).collect(),
            slip_velocity: [v.clone(), vec![1e-6; t.len()]],
            normal_force: [
                vec![29.0; t.len()],
                t.iter().map(|t| 30.0 - 25.0 * t).collect(),
            ],
        };
        let s = Slip::of(&t, &c);
        assert_eq!(s.slipping_steps, 100);
        assert!(
            (s.first_slip.unwrap() - 0.1).abs() < 1e-9,
            "{:?}",
            s.first_slip
        );
        assert!((s.last_slip.unwrap() - 0.199).abs() < 1e-9);
        assert!((s.max_slip_velocity[0] - 3e-3).abs() < 1e-12);
        assert!((s.max_slip_velocity_at - 0.15).abs() < 1e-9);
        assert_eq!(s.min_normal_force, [29.0, 5.0]);
        let none = ContactSignals {
            slipping: vec![false; t.len()],
            ..c
        };
        let s = Slip::of(&t, &none);
        assert_eq!((s.slipping_steps, s.first_slip), (0, None));
    }

    #[test]
    fn a_run_that_stops_before_the_pulse_has_no_deviation() {
        // case 2 cut short (`nhwmm run --case 2 --stop 1`): the pulse would start at 5 s
        let t = grid(1_001, 1e-3);
        let s = signals(t.clone(), |t| 0.1 * (-10.0 * t).exp());
        let d = Metrics::of(&s, Some((&s, 5.0))).disturbance.unwrap();
        assert_eq!(d.ee_peak_deviation, 0.0);
        assert_eq!(d.wheel_torque_rms_deviation, 0.0);
    }
}
