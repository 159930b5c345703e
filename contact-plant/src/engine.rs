//! The MuJoCo side: the model compiled from the MJCF of [`crate::mjcf`], its data,
//! one communication step as MuJoCo steps, and what the FMU reads back. All of it
//! through mujoco-rs's safe API (no `unsafe` here).

use crate::mjcf::{mjcf, Contact};
use crate::tyre;
use mujoco_guard::{fwd_acceleration, fwd_actuation, fwd_constraint, solve_m_half, step1, step2};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_data::MjtState;
use nalgebra::{Matrix3, Matrix4, SMatrix, SVector, Vector3, Vector4};
use nhwmm_robot::Params;
use serde::{Deserialize, Serialize};

/// What MuJoCo's state vector holds for an exact restart (`mjSTATE_INTEGRATION`:
/// time, qpos, qvel, act, warm start, controls, applied forces, ...).
const STATE: u32 = MjtState::mjSTATE_INTEGRATION as u32;

// Indices fixed by the MJCF's order (checked against the names by a test).
/// bodies
pub(crate) const BASE: usize = 1;
pub(crate) const WHEEL_R: usize = 2;
pub(crate) const WHEEL_L: usize = 3;
pub(crate) const LINK1: usize = 4;
pub(crate) const LINK2: usize = 5;
/// geoms
pub(crate) const GEOM_CASTER: usize = 1;
pub(crate) const GEOM_WHEEL_R: usize = 2;
pub(crate) const GEOM_WHEEL_L: usize = 3;
/// the end-effector site
pub(crate) const SITE_EE: usize = 0;
/// qpos addresses: the free joint (position 0..3, quaternion 3..7), then the hinges
pub(crate) const QPOS_THETA_R: usize = 7;
pub(crate) const QPOS_THETA_L: usize = 8;
pub(crate) const QPOS_Q1: usize = 9;
pub(crate) const QPOS_Q2: usize = 10;
/// dof addresses: the free joint (linear 0..3 world frame, angular 3..6 body frame)
pub(crate) const DOF_THETA_R: usize = 6;
pub(crate) const DOF_THETA_L: usize = 7;
pub(crate) const DOF_Q1: usize = 8;
pub(crate) const DOF_Q2: usize = 9;
/// how many dofs (the free joint and four hinges)
pub(crate) const NV: usize = 10;

/// The names of the dofs, for messages.
const DOF_NAMES: [&str; NV] = [
    "base x",
    "base y",
    "base z",
    "base roll",
    "base pitch",
    "base yaw",
    "theta_R",
    "theta_L",
    "q_1",
    "q_2",
];

/// Below this speed [m/s] the caster's rolling resistance grows linearly from zero
/// (a regularized Coulomb law: no force at rest, no chatter about it).
pub const CASTER_REGULARIZATION: f64 = 1e-3;

/// Which of right wheel, left wheel, caster (0, 1, 2) a contact of the geoms `geom`
/// (one of them the ground) touches.
fn slot_of(geom: [i32; 2]) -> Option<usize> {
    let g = if geom[0] == 0 { geom[1] } else { geom[0] };
    [GEOM_WHEEL_R, GEOM_WHEEL_L, GEOM_CASTER]
        .iter()
        .position(|&k| k as i32 == g)
}

/// The robot in MuJoCo.
///
/// Every method that calls MuJoCo must run inside [`mujoco_guard::call`] (the
/// plant's `guarded`), which turns a MuJoCo error into an `Err`; after one the data is
/// inconsistent: [`Self::discard`] marks it so.
#[derive(Debug)]
pub struct Sim {
    pub(crate) data: MjData<Box<MjModel>>,
    /// wheel-ground friction coefficient and wheel radius (the tyre, [`Self::apply_tyres`])
    mu: f64,
    r: f64,
    /// the tyre forces of the last MuJoCo step
    tyre: Tyres,
    /// what the last constraint solve found (the next step's friction bound, caster
    /// drag and lagged normal force; the outputs)
    solved: Solved,
    /// whether a MuJoCo error interrupted a call on `data` (its stack unbalanced):
    /// nothing may be copied into it, only a new one made
    pub(crate) broken: bool,
}

impl Clone for Sim {
    /// `mj_copyModel` and `mj_copyData`, guarded: MuJoCo fails them only when memory
    /// runs out, which is then a panic (the FMI layer catches it, the instance goes
    /// to the error state) rather than MuJoCo's `exit`.
    fn clone(&self) -> Self {
        let (data, _) = mujoco_guard::call(|| self.data.clone());
        Self {
            data: data.unwrap_or_else(|e| panic!("MuJoCo cannot copy its data: {e}")),
            mu: self.mu,
            r: self.r,
            tyre: self.tyre,
            solved: self.solved,
            broken: false,
        }
    }

    /// `mj_copyData` into the existing buffers (the FMI layer's backup before each
    /// step), allocating nothing; a broken data is replaced instead.
    fn clone_from(&mut self, source: &Self) {
        if self.broken || source.broken {
            *self = source.clone();
            return;
        }
        let (copied, _) = mujoco_guard::call(|| source.data.copy_to(&mut self.data));
        if !matches!(copied, Ok(Ok(()))) {
            *self = source.clone();
        }
        self.tyre = source.tyre;
        self.solved = source.solved;
    }
}

/// The rotation matrix of the base from its free joint's unit quaternion `(w, x, y,
/// z)` in `qpos`. Written out rather than nalgebra's `UnitQuaternion::
/// to_rotation_matrix`, which computes the same matrix in another order of operations
/// (`w^2 + x^2 - y^2 - z^2` for `1 - 2 (y^2 + z^2)`): that moved every result of the
/// contact plant by rounding (case 1's metrics in their 14th digit), and the shipped
/// results are bit-identical across refactors. The products are nalgebra's.
fn orientation(q: &[f64]) -> Matrix3<f64> {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// The planar state NhwmmPlant's outputs describe, read from MuJoCo.
#[derive(Debug, Clone, Copy, Default)]
pub struct Planar {
    pub x_c: f64,
    pub y_c: f64,
    /// heading in (-pi, pi]: the caller unwraps it
    pub yaw: f64,
    /// world-z angular rate of the base
    pub yaw_rate: f64,
    pub theta_r: f64,
    pub theta_l: f64,
    pub q_1: f64,
    pub q_2: f64,
    pub dtheta_r: f64,
    pub dtheta_l: f64,
    pub dq_1: f64,
    pub dq_2: f64,
    /// joint 1 (the look-ahead point)
    pub look_ahead: [f64; 2],
    pub end_effector: [f64; 2],
    pub kinetic_energy: f64,
}

/// What the contacts do at the communication point.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Contacts {
    /// normal force on the right wheel, left wheel, caster [N]
    pub normal: [f64; 3],
    /// penetration of the right wheel, left wheel, caster into the ground [m]
    pub depth: [f64; 3],
    /// the tyre forces of the last MuJoCo step
    pub tyre: Tyres,
    /// slip speed of the right and left wheel [m/s]
    pub slip: [f64; 2],
}

/// What a constraint solve found that the next MuJoCo step uses and no MuJoCo state
/// holds (so an FMU state saves it, [`Sim::set_state`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Solved {
    /// normal forces on the right wheel, left wheel, caster [N]
    pub loads: [f64; 3],
    /// the generalized force of all contacts (MuJoCo's `qfrc_constraint`)
    pub qfrc: [f64; NV],
}

impl Solved {
    /// Every number, for the checks of a restored state.
    pub fn values(&self) -> impl Iterator<Item = &f64> {
        self.loads.iter().chain(&self.qfrc)
    }
}

/// The tyre forces of one MuJoCo step ([`Sim::apply_tyres`]), right wheel first.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tyres {
    /// the tangential force's magnitude [N]
    pub force: [f64; 2],
    /// its bound, `mu N` with the wheel's load `N` of the solve before [N]
    pub bound: [f64; 2],
}

/// One step's inputs: motor torques `[tau_R, tau_L, tau_1, tau_2]`, the end-effector
/// force (world x, y), and the caster drag coefficient with the caster load.
#[derive(Debug, Clone, Copy)]
pub struct Drive {
    pub tau: [f64; 4],
    pub force: [f64; 2],
}

impl Sim {
    /// Compiles the model of `p` and `c` (at the reference pose, at rest).
    pub fn new(p: &Params, c: &Contact) -> Result<Self, String> {
        let xml = mjcf(p, c)?;
        let model = MjModel::from_xml_string(&xml)
            .map_err(|e| format!("MuJoCo refuses the robot's model: {e}"))?;
        Ok(Self {
            data: MjData::new(Box::new(model)),
            mu: c.mu,
            r: p.r,
            tyre: Tyres::default(),
            solved: Solved::default(),
            broken: false,
        })
    }

    /// The model with MuJoCo's arena set to `arena` (`<size memory>`) instead of the
    /// MJCF's: too small an arena is how the tests raise a MuJoCo error in a step.
    #[cfg(test)]
    pub(crate) fn with_arena(p: &Params, c: &Contact, arena: &str) -> Result<Self, String> {
        let xml = mjcf(p, c)?.replace(
            r#"<size memory="1M"/>"#,
            &format!(r#"<size memory="{arena}"/>"#),
        );
        Self::from_xml(p, c, &xml)
    }

    /// The model of the MJCF `xml` in place of [`mjcf`]'s (for the tests' reference
    /// models).
    #[cfg(test)]
    pub(crate) fn from_xml(p: &Params, c: &Contact, xml: &str) -> Result<Self, String> {
        let mut sim = Self::new(p, c)?;
        let model = MjModel::from_xml_string(xml).map_err(|e| e.to_string())?;
        sim.data = MjData::new(Box::new(model));
        Ok(sim)
    }

    /// Marks the data as interrupted by a MuJoCo error ([`Self::clone_from`]).
    pub fn discard(&mut self) {
        self.broken = true;
    }

    /// Rows x, y of the translational Jacobian (`4 x NV`, right wheel first) of each
    /// wheel's contact point: the wheel's material point `r` below its hub (the
    /// sphere's lowest point, the ideal model's rolling radius, docs/model.md §1.3),
    /// horizontal velocity. Its velocity is `v_base + w_base x (p - x_base) + dtheta
    /// axle x (p - x_hub)`, the free joint's angular velocity in the base frame.
    fn tyre_jacobian(&self) -> SMatrix<f64, 4, NV> {
        let d = &self.data;
        let rot = Matrix3::from_row_slice(&d.xmat()[BASE]);
        let axle = rot.column(1).into_owned();
        let base = Vector3::from(d.xpos()[BASE]);
        let down = Vector3::new(0.0, 0.0, -self.r);
        let mut j = SMatrix::<f64, 4, NV>::zeros();
        for (k, (body, dof)) in [(WHEEL_R, DOF_THETA_R), (WHEEL_L, DOF_THETA_L)]
            .into_iter()
            .enumerate()
        {
            let arm = Vector3::from(d.xpos()[body]) + down - base;
            j[(2 * k, 0)] = 1.0;
            j[(2 * k + 1, 1)] = 1.0;
            for a in 0..3 {
                let c = rot.column(a).cross(&arm);
                j[(2 * k, 3 + a)] = c.x;
                j[(2 * k + 1, 3 + a)] = c.y;
            }
            let c = axle.cross(&down);
            j[(2 * k, dof)] = c.x;
            j[(2 * k + 1, dof)] = c.y;
        }
        j
    }

    /// The contacts' tangential Delassus matrix `W = J (M + dt D)^-1 J^T` and `J (M +
    /// dt D)^-1 f` (`D` the joints' damping, which MuJoCo's Euler step integrates
    /// implicitly): with MuJoCo's own factorization of `M` (from `mj_step1`, half of
    /// its solve, `W = X' X`) when nothing is damped, as at the defaults, else a dense
    /// Cholesky factorization of `M + dt D`.
    fn delassus(
        &mut self,
        dt: f64,
        j: &SMatrix<f64, 4, NV>,
        f: &SVector<f64, NV>,
    ) -> Result<(Matrix4<f64>, Vector4<f64>), String> {
        let mut y = SMatrix::<f64, NV, 5>::zeros();
        y.fixed_columns_mut::<4>(0).copy_from(&j.transpose());
        y.set_column(4, f);
        let damping = self.data.model().dof_damping();
        if damping.iter().all(|&c| c == 0.0) {
            let diag = self.data.q_ldiag_inv();
            let sqrt_inv_d: [f64; NV] = std::array::from_fn(|i| diag[i].sqrt());
            let mut x = SMatrix::<f64, NV, 5>::zeros();
            solve_m_half(&mut self.data, x.as_mut_slice(), y.as_slice(), &sqrt_inv_d);
            let xj = x.fixed_columns::<4>(0);
            return Ok((xj.transpose() * xj, xj.transpose() * x.column(4)));
        }
        let mut m = [0.0; NV * NV];
        self.data.full_m(&mut m).map_err(|e| e.to_string())?;
        let mut mass = SMatrix::<f64, NV, NV>::from_row_slice(&m);
        for (i, c) in damping.iter().enumerate() {
            mass[(i, i)] += dt * c;
        }
        let chol = mass
            .cholesky()
            .ok_or("the inertia matrix is not positive definite: a mass or inertia is too small")?;
        let x = chol.solve(&y);
        let w = j * x.fixed_columns::<4>(0);
        Ok(((w + w.transpose()) * 0.5, j * x.column(4)))
    }

    /// The tyre forces of one MuJoCo step of `dt` (docs/contact.md §1 "Tyre"), added to
    /// `qfrc_applied` after the drive's forces are set there: the impulses that
    /// [`tyre::solve`] finds from the contacts' tangential Delassus matrix
    /// `J (M + dt D)^-1 J^T` and the slip velocities the step would end with without
    /// them (under the step's smooth forces and the last solve's normal forces), in
    /// the friction discs `mu N dt` of the wheel loads of the last solve.
    fn apply_tyres(&mut self, dt: f64) -> Result<(), String> {
        let j = self.tyre_jacobian();
        let d = &self.data;
        // the step's forces: MuJoCo's smooth force (qfrc_smooth, which
        // mj_fwdAcceleration would sum: there is no actuator and no xfrc_applied,
        // [`Self::apply`]) and the last solve's normal forces
        let f = SVector::<f64, NV>::from_fn(|i, _| {
            d.qfrc_passive()[i] - d.qfrc_bias()[i]
                + d.qfrc_applied()[i]
                + d.qfrc_actuator()[i]
                + self.solved.qfrc[i]
        });
        let qvel = SVector::<f64, NV>::from_column_slice(&d.qvel()[..NV]);
        let (w, jmf) = self.delassus(dt, &j, &f)?;
        let free = j * qvel + jmf * dt;
        let cap = [self.solved.loads[0], self.solved.loads[1]].map(|n| self.mu * n.max(0.0) * dt);
        let impulse = tyre::solve(&w, &free, cap);
        let qfrc = j.transpose() * impulse / dt;
        for (a, q) in self.data.qfrc_applied_mut().iter_mut().zip(qfrc.iter()) {
            *a += q;
        }
        self.tyre = Tyres {
            force: [0, 1].map(|k| impulse.fixed_rows::<2>(2 * k).norm() / dt),
            bound: cap.map(|c| c / dt),
        };
        Ok(())
    }

    /// What the constraint solve MuJoCo just made found.
    fn solved_now(&self) -> Solved {
        let d = &self.data;
        let mut loads = [0.0; 3];
        for (i, con) in d.contact().iter().enumerate() {
            if let Some(slot) = slot_of(con.geom) {
                loads[slot] += d.contact_force(i)[0];
            }
        }
        Solved {
            loads,
            qfrc: std::array::from_fn(|i| d.qfrc_constraint()[i]),
        }
    }

    /// Puts the robot in the planar state `q = [x_c, y_c, phi, theta_R, theta_L,
    /// theta_1, theta_2]`, `nu = [dtheta_R, dtheta_L, dtheta_1, dtheta_2]` of
    /// docs/model.md §1.1, rolling without slip (§1.3), at time `t`, and computes
    /// everything of that state: `mj_forward` without sensors, whose constraint solve
    /// gives the loads of the first step's friction bound (zero: the robot is put
    /// exactly touching the ground, at rest vertically).
    pub fn set_planar(&mut self, p: &Params, q: &[f64; 7], nu: &[f64; 4], t: f64) {
        let [x, y, phi, th_r, th_l, th1, th2] = *q;
        let [w_r, w_l, w1, w2] = *nu;
        let v = p.r * (w_r + w_l) / 2.0;
        let phidot = p.yaw_rate(w_r, w_l);
        let (s, c) = phi.sin_cos();
        let d = &mut self.data;
        d.qpos_mut()[..QPOS_Q2 + 1].copy_from_slice(&[
            x,
            y,
            p.r,
            (phi / 2.0).cos(),
            0.0,
            0.0,
            (phi / 2.0).sin(),
            th_r,
            th_l,
            th1 - phi,
            th2 - th1,
        ]);
        // the CM moves along the heading at v and sideways at d phidot (§1.3)
        d.qvel_mut()[..DOF_Q2 + 1].copy_from_slice(&[
            v * c - p.d * phidot * s,
            v * s + p.d * phidot * c,
            0.0,
            0.0,
            0.0,
            phidot,
            w_r,
            w_l,
            w1 - phidot,
            w2 - w1,
        ]);
        d.qacc_warmstart_mut().fill(0.0);
        d.set_time(t);
        step1(&mut self.data);
        fwd_actuation(&mut self.data);
        fwd_acceleration(&mut self.data);
        fwd_constraint(&mut self.data);
        self.solved = self.solved_now();
        self.tyre = Tyres::default();
    }

    /// MuJoCo's state, enough for an exact restart.
    pub fn state(&self) -> Vec<f64> {
        self.data.state(STATE).into_vec()
    }

    /// Restores [`Self::state`] and what the last solve found ([`Self::solved`]) and
    /// recomputes what depends on them (`mj_step1`), so a restored run continues bit
    /// for bit as the original.
    pub fn set_state(&mut self, state: &[f64], solved: Solved) -> Result<(), String> {
        let n = self.data.model().state_size(STATE);
        if state.len() != n {
            return Err(format!(
                "the MuJoCo state holds {} numbers, this model's holds {n}",
                state.len()
            ));
        }
        if let Some(x) = state.iter().find(|x| !x.is_finite()) {
            return Err(format!("the MuJoCo state holds a non-finite value ({x})"));
        }
        self.data
            .set_state(state, STATE)
            .map_err(|e| e.to_string())?;
        // all applied forces are in qfrc_applied (`Self::apply`): a forged state's
        // xfrc_applied would act unseen by the tyre
        self.data.xfrc_applied_mut().fill([0.0; 6]);
        step1(&mut self.data);
        self.solved = solved;
        self.tyre = Tyres::default();
        Ok(())
    }

    /// What the last constraint solve found: the next MuJoCo step's friction bound
    /// and lagged normal force, and the outputs' normal forces.
    pub fn solved(&self) -> Solved {
        self.solved
    }

    /// MuJoCo's warning counters.
    fn warnings(&self) -> [i32; 7] {
        let w = self.data.warning();
        std::array::from_fn(|i| w[i].number)
    }

    /// The first warning counter that grew since `before`, as a message.
    fn new_warning(&self, before: &[i32; 7]) -> Option<String> {
        let w = self.data.warning();
        let i = (0..7).find(|&i| w[i].number > before[i])?;
        let info = w[i].lastinfo;
        let dof = usize::try_from(info)
            .ok()
            .and_then(|k| DOF_NAMES.get(k))
            .copied()
            .unwrap_or("?");
        Some(match i {
            0 => format!("the inertia matrix is not positive definite (dof {dof}): a mass or inertia is too small"),
            1 => format!("the contact buffer is full ({info} contacts)"),
            2 => format!("the constraint buffer is full ({info} rows)"),
            3 => format!("NaN, Inf or a huge value in qpos at dof {dof}: the simulation is unstable"),
            4 => format!("NaN, Inf or a huge value in qvel at dof {dof}: the simulation is unstable"),
            5 => format!("NaN, Inf or a huge value in qacc at dof {dof}: the simulation is unstable"),
            _ => format!("NaN, Inf or a huge value in ctrl {info}"),
        })
    }

    /// Applies the step's forces at the state `mj_step1` computed, all as generalized
    /// forces in `qfrc_applied` (so that the tyre reads the step's smooth forces
    /// without a call to MuJoCo): motor torques on their hinges, the end-effector
    /// force at the end-effector, the caster's rolling resistance (from the caster's
    /// `load`) at the caster's ground point.
    fn apply(
        &mut self,
        drive: &Drive,
        rr: f64,
        caster: [f64; 2],
        r: f64,
        load: f64,
    ) -> Result<(), String> {
        let mut q = [0.0; NV];
        let d = &mut self.data;
        if drive.force != [0.0; 2] {
            let at = d.site_xpos()[SITE_EE];
            let f = [drive.force[0], drive.force[1], 0.0];
            d.apply_ft(&f, &[0.0; 3], &at, LINK2, &mut q)
                .map_err(|e| e.to_string())?;
        }
        if rr > 0.0 && load > 0.0 {
            let rot = orientation(&d.qpos()[3..7]);
            let at = rot * Vector3::new(caster[0], caster[1], -r);
            let qvel = d.qvel();
            let omega = rot * Vector3::new(qvel[3], qvel[4], qvel[5]);
            let spin = omega.cross(&at);
            let v = [qvel[0] + spin.x, qvel[1] + spin.y];
            let speed = v[0].hypot(v[1]).max(CASTER_REGULARIZATION);
            let k = -rr * load / speed;
            let point = (Vector3::from(d.xpos()[BASE]) + at).into();
            d.apply_ft(&[k * v[0], k * v[1], 0.0], &[0.0; 3], &point, BASE, &mut q)
                .map_err(|e| e.to_string())?;
        }
        for (dof, t) in [DOF_THETA_R, DOF_THETA_L, DOF_Q1, DOF_Q2]
            .into_iter()
            .zip(drive.tau)
        {
            q[dof] += t;
        }
        d.qfrc_applied_mut().copy_from_slice(&q);
        Ok(())
    }

    /// Steps MuJoCo `n` times by `dt` from time `t` under `drive`, the tyre forces
    /// applied in each step ([`Self::apply_tyres`]). Each MuJoCo step is `mj_step1`,
    /// the applied forces, `mj_step2`; the state between calls has had its `mj_step1`
    /// (here, [`Self::set_planar`], [`Self::set_state`]), so a step starts with the
    /// applied forces and ends with the next state's `mj_step1`: the outputs' positions,
    /// velocities and energy, with no constraint solve more than MuJoCo's own. A
    /// MuJoCo warning or a non-finite state stops it with the message (the FMI layer
    /// then restores the state from before the step).
    pub fn advance(
        &mut self,
        c: &Contact,
        r: f64,
        drive: &Drive,
        t: f64,
        n: usize,
        dt: f64,
    ) -> Result<(), String> {
        self.data.model_opt_mut().timestep = dt;
        self.data.set_time(t);
        let before = self.warnings();
        for k in 0..n {
            self.apply(drive, c.caster_rr, c.caster, r, self.solved.loads[2])?;
            self.apply_tyres(dt)?;
            step2(&mut self.data);
            self.solved = self.solved_now();
            // where an unstable MuJoCo step is detected: MuJoCo's own checks of qpos,
            // qvel and qacc count a warning (and reset its state)
            if let Some(w) = self.new_warning(&before) {
                return Err(format!(
                    "MuJoCo warning in its step {} of {n} (dt = {dt} s): {w}; a smaller max_substep, softer contacts (larger solref_timeconst) or smaller inputs may help",
                    k + 1
                ));
            }
            step1(&mut self.data);
        }
        if let Some(w) = self.new_warning(&before) {
            return Err(format!("MuJoCo warning at the end of the step: {w}"));
        }
        let d = &self.data;
        if let Some((i, x)) = d
            .qpos()
            .iter()
            .chain(d.qvel())
            .enumerate()
            .find(|(_, x)| !x.is_finite() || x.abs() > 1e10)
        {
            return Err(format!(
                "the MuJoCo state ran away (component {i} = {x}): the simulation is unstable"
            ));
        }
        Ok(())
    }

    /// The planar state, after [`Self::advance`] or [`Self::set_planar`].
    pub fn planar(&self) -> Planar {
        let d = &self.data;
        let qpos = d.qpos();
        let qvel = d.qvel();
        let rot = orientation(&qpos[3..7]);
        let omega = rot * Vector3::new(qvel[3], qvel[4], qvel[5]);
        let la = d.xpos()[LINK1];
        let ee = d.site_xpos()[SITE_EE];
        Planar {
            x_c: qpos[0],
            y_c: qpos[1],
            yaw: rot[(1, 0)].atan2(rot[(0, 0)]),
            yaw_rate: omega.z,
            theta_r: qpos[QPOS_THETA_R],
            theta_l: qpos[QPOS_THETA_L],
            q_1: qpos[QPOS_Q1],
            q_2: qpos[QPOS_Q2],
            dtheta_r: qvel[DOF_THETA_R],
            dtheta_l: qvel[DOF_THETA_L],
            dq_1: qvel[DOF_Q1],
            dq_2: qvel[DOF_Q2],
            look_ahead: [la[0], la[1]],
            end_effector: [ee[0], ee[1]],
            kinetic_energy: d.energy()[1],
        }
    }

    /// The normal forces of the last solve, the contacts' penetrations now, and the
    /// last MuJoCo step's tyre forces.
    pub fn contacts_now(&self) -> Contacts {
        let mut out = Contacts {
            normal: self.solved.loads,
            tyre: self.tyre,
            ..Contacts::default()
        };
        for con in self.data.contact() {
            if let Some(slot) = slot_of(con.geom) {
                out.depth[slot] = out.depth[slot].max(-con.dist);
            }
        }
        out
    }

    /// [`Self::contacts_now`] with the slip speeds: the horizontal speed of each
    /// wheel's contact point ([`Self::tyre_jacobian`]), what the tyre stops when the
    /// wheel rolls.
    pub fn contacts(&self) -> Contacts {
        let mut out = self.contacts_now();
        let v =
            self.tyre_jacobian() * SVector::<f64, NV>::from_column_slice(&self.data.qvel()[..NV]);
        out.slip = [0, 1].map(|k| v.fixed_rows::<2>(2 * k).norm());
        out
    }

    /// `n` plain MuJoCo steps (`mj_step`, no tyre) under the motor torques `tau`
    /// (`[tau_R, tau_L, tau_1, tau_2]`): the reference of the cost benchmark
    /// (docs/benchmarks.md §7).
    pub fn raw_steps(&mut self, n: usize, tau: [f64; 4]) -> Result<(), String> {
        let qfrc = self.data.qfrc_applied_mut();
        for (dof, t) in [DOF_THETA_R, DOF_THETA_L, DOF_Q1, DOF_Q2]
            .into_iter()
            .zip(tau)
        {
            qfrc[dof] = t;
        }
        mujoco_guard::call(|| {
            for _ in 0..n {
                self.data.step();
            }
        })
        .0
    }

    /// The horizontal linear momentum of the whole robot (world x, y) [N.s]: what only
    /// the tyres change (the ground's normal forces and gravity are vertical, the
    /// caster is frictionless), with the end-effector force and the caster drag.
    pub fn momentum(&self) -> [f64; 2] {
        let d = &self.data;
        let mass = d.model().body_mass();
        (1..mass.len()).fold([0.0; 2], |[x, y], b| {
            let v = d.object_velocity(MjtObjBase::mjOBJ_BODY, b, false);
            [x + mass[b] * v[3], y + mass[b] * v[4]]
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_match_the_names() {
        let sim = Sim::new(&Params::default(), &Contact::default()).unwrap();
        let m = sim.data.model();
        let id = |t, n| m.name_to_id(t, n).unwrap();
        assert_eq!(id(MjtObjBase::mjOBJ_BODY, "base"), BASE);
        assert_eq!(id(MjtObjBase::mjOBJ_BODY, "wheel_R"), WHEEL_R);
        assert_eq!(id(MjtObjBase::mjOBJ_BODY, "wheel_L"), WHEEL_L);
        assert_eq!(id(MjtObjBase::mjOBJ_BODY, "link1"), LINK1);
        assert_eq!(id(MjtObjBase::mjOBJ_BODY, "link2"), LINK2);
        assert_eq!(id(MjtObjBase::mjOBJ_GEOM, "caster"), GEOM_CASTER);
        assert_eq!(id(MjtObjBase::mjOBJ_GEOM, "wheel_R"), GEOM_WHEEL_R);
        assert_eq!(id(MjtObjBase::mjOBJ_GEOM, "wheel_L"), GEOM_WHEEL_L);
        assert_eq!(id(MjtObjBase::mjOBJ_SITE, "end_effector"), SITE_EE);
        let joints = ["wheel_R", "wheel_L", "q_1", "q_2"];
        let qpos = [QPOS_THETA_R, QPOS_THETA_L, QPOS_Q1, QPOS_Q2];
        let dofs = [DOF_THETA_R, DOF_THETA_L, DOF_Q1, DOF_Q2];
        for ((j, q), v) in joints.iter().zip(qpos).zip(dofs) {
            let k = id(MjtObjBase::mjOBJ_JOINT, j);
            assert_eq!(m.jnt_qposadr()[k] as usize, q, "{j}");
            assert_eq!(m.jnt_dofadr()[k] as usize, v, "{j}");
        }
        assert_eq!(NV, m.ffi().nv as usize);
    }

    /// The tyre's Jacobian is MuJoCo's (`mj_jac` at the same point) in a pose with
    /// every freedom moved.
    #[test]
    fn the_tyre_jacobian_is_mujocos() {
        let p = Params::default();
        let mut sim = Sim::new(&p, &Contact::default()).unwrap();
        sim.set_planar(
            &p,
            &[0.3, -0.2, 0.7, 1.0, -2.0, 1.5, 0.4],
            &[1.0, 3.0, 0.5, -0.2],
            0.0,
        );
        sim.data.qpos_mut()[2] += 0.01;
        sim.data.qpos_mut()[3..7].copy_from_slice(&[0.9, 0.1, -0.2, 0.37]);
        let norm = sim.data.qpos()[3..7]
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt();
        sim.data.qpos_mut()[3..7]
            .iter_mut()
            .for_each(|x| *x /= norm);
        step1(&mut sim.data);
        let j = sim.tyre_jacobian();
        for (k, body) in [WHEEL_R, WHEEL_L].into_iter().enumerate() {
            let hub = sim.data.xpos()[body];
            let point = [hub[0], hub[1], hub[2] - p.r];
            let (jacp, _) = sim.data.jac(true, false, &point, body);
            for row in 0..2 {
                for dof in 0..NV {
                    let (ours, theirs) = (j[(2 * k + row, dof)], jacp[row * NV + dof]);
                    assert!(
                        (ours - theirs).abs() < 1e-14,
                        "wheel {k} row {row} dof {dof}: {ours} {theirs}"
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod traction_tests {
    use super::*;
    use nhwmm_robot::cases::CASES;

    /// 50 ms from rest at the case-1 pose with 2.7 N.m on each wheel (the
    /// closed loop's start-up torques, docs/results.md §7.1): the lowest normal
    /// force on each wheel after the first millisecond, the highest base rise
    /// above hub height, and the last slip speeds.
    fn start_up(mu: f64, c_w: f64) -> ([f64; 2], f64, [f64; 2]) {
        let p = Params {
            c_w,
            ..Params::default()
        };
        let c = Contact {
            mu,
            ..Contact::default()
        };
        let mut sim = Sim::new(&p, &c).unwrap();
        let pose = CASES[0].pose;
        let q = [
            pose.x_c0,
            pose.y_c0,
            pose.phi0,
            0.0,
            0.0,
            pose.theta_10,
            pose.theta_20,
        ];
        sim.set_planar(&p, &q, &[0.0; 4], 0.0);
        let drive = Drive {
            tau: [2.7, 2.7, 0.0, 0.0],
            force: [0.0; 2],
        };
        let (mut n_min, mut rise) = ([f64::INFINITY; 2], 0.0_f64);
        for k in 0..50 {
            let t = k as f64 * 1e-3;
            sim.advance(&c, p.r, &drive, t, 10, 1e-4).unwrap();
            let contacts = sim.contacts();
            if k == 0 {
                println!(
                    "mu = {mu}, c_w = {c_w}: normal forces R / L / caster after 1 ms {:.1?} N",
                    contacts.normal
                );
            }
            for (m, n) in n_min.iter_mut().zip(contacts.normal) {
                *m = m.min(n);
            }
            rise = rise.max(sim.data.qpos()[2] - p.r);
        }
        let slip = sim.contacts().slip;
        println!("mu = {mu}, c_w = {c_w}: lowest normal force R / L {n_min:.2?} N, base rise {rise:.1e} m, slip speed after 50 ms R / L {:.2e} {:.2e} m/s", slip[0], slip[1]);
        (n_min, rise, slip)
    }

    /// At mu = 0.5 the wheels cannot carry 2.7 N.m (the right one, about 30 N of
    /// load, gives at most 0.8 N.m): they spin, and stay on the ground. Before the
    /// slip hinges MuJoCo's sliding contact lifted the right wheel within 2 ms
    /// (normal force 0, the base up by millimetres) and diverged after 7-12 ms.
    #[test]
    fn a_wheel_on_low_friction_slips_on_the_ground() {
        let (n_min, rise, slip) = start_up(0.5, 0.0);
        assert!(n_min.iter().all(|&n| n > 15.0), "normal forces {n_min:?}");
        assert!(rise < 1e-6, "the base rose by {rise} m");
        assert!(slip.iter().all(|&s| s > 1.0), "slip speeds {slip:?}");
    }

    /// At mu = 2 the same torques are carried: no slip beyond the creep of the
    /// soft contact.
    #[test]
    fn a_wheel_on_high_friction_rolls() {
        let (n_min, rise, slip) = start_up(2.0, 0.0);
        assert!(n_min.iter().all(|&n| n > 15.0), "normal forces {n_min:?}");
        assert!(rise < 1e-6, "the base rose by {rise} m");
        assert!(slip.iter().all(|&s| s < 1e-4), "slip speeds {slip:?}");
    }

    /// With viscous friction on the wheels (which MuJoCo's Euler step integrates
    /// implicitly, so the tyre takes the dense `M + dt D`): the same, still rolling.
    #[test]
    fn a_damped_wheel_on_high_friction_rolls() {
        let (n_min, rise, slip) = start_up(2.0, 0.05);
        assert!(n_min.iter().all(|&n| n > 15.0), "normal forces {n_min:?}");
        assert!(rise < 1e-6, "the base rose by {rise} m");
        assert!(slip.iter().all(|&s| s < 1e-4), "slip speeds {slip:?}");
    }

    /// The coasting turn of issue 19 (zero torques, 1 m/s, 2 rad/s, mu = 0.3: 2 m/s2
    /// of centripetal acceleration against mu g = 2.9 m/s2, so the ground holds the
    /// robot on its circle) against an independent MuJoCo model: the same MJCF with
    /// MuJoCo's own frictional contacts at the wheels (`condim` 3, friction `mu`,
    /// elliptic cones) and no tyre, stepped by plain `mj_step`. The tyre reports no
    /// slip on any sample, and the base path and the encoders' wheel angles follow
    /// the plain-contact model's. (The tyre of the slip hinges reported `slipping` on
    /// 41 % of these samples, and theta_R ended 0.275 rad ahead.)
    #[test]
    fn coasting_turn_rolls_as_a_plain_contact_model() {
        let p = Params::default();
        let c = Contact {
            mu: 0.3,
            ..Contact::default()
        };
        let (v, yaw) = (1.0, 2.0);
        let nu = [(v + p.b * yaw) / p.r, (v - p.b * yaw) / p.r, yaw, yaw];
        let xml = mjcf(&p, &c).unwrap().replace(
            &format!(r#"size="{}" condim="1" friction="0 0 0""#, p.r),
            &format!(r#"size="{}" condim="3" friction="{} 0 0""#, p.r, c.mu),
        );
        let xml = xml.replace(
            r#"integrator="Euler""#,
            r#"integrator="Euler" cone="elliptic""#,
        );
        let mut ours = Sim::new(&p, &c).unwrap();
        let mut plain = Sim::from_xml(&p, &c, &xml).unwrap();
        // the ground, caster and both wheels: the replacement must hit the wheels
        let frictional = (0..4)
            .filter(|&g| plain.data.model().geom_condim()[g] == 3)
            .count();
        assert_eq!(frictional, 2);
        let q = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        ours.set_planar(&p, &q, &nu, 0.0);
        plain.set_planar(&p, &q, &nu, 0.0);
        let drive = Drive {
            tau: [0.0; 4],
            force: [0.0; 2],
        };
        let (mut path, mut angle, mut slip, mut used) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
        for k in 0..2000 {
            ours.advance(&c, p.r, &drive, k as f64 * 1e-3, 10, 1e-4)
                .unwrap();
            for _ in 0..10 {
                plain.data.step();
            }
            let (a, b) = (ours.planar(), plain.planar());
            path = path.max((a.x_c - b.x_c).hypot(a.y_c - b.y_c));
            angle = angle.max(
                (a.theta_r - b.theta_r)
                    .abs()
                    .max((a.theta_l - b.theta_l).abs()),
            );
            let contacts = ours.contacts();
            slip = slip.max(contacts.slip[0].max(contacts.slip[1]));
            // after the contacts took the load (placed touching the ground, unloaded)
            if k >= 10 {
                for w in 0..2 {
                    used = used.max(contacts.tyre.force[w] / contacts.tyre.bound[w]);
                }
            }
        }
        println!("coasting turn, 2 s: base path {path:.2e} m, wheel angles {angle:.2e} rad from the plain-contact model; largest slip {slip:.1e} m/s, friction used after 10 ms at most {used:.3} of mu N");
        assert!(slip < c.slip_tol, "slip {slip} m/s");
        assert!(used < 1.0, "a wheel reached its friction bound ({used})");
        assert!(
            path < 1e-4 && angle < 1e-3,
            "path {path} m, angle {angle} rad"
        );
    }
}
