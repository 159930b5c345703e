//! NhwmmPlant as a co-simulation model: reads parameters, inputs and the initial
//! state from the FMU's values, integrates the robot (crate `nhwmm-robot`) over each
//! communication step, writes the outputs.

use crate::variables::{Var, FIRST_PARAMETER};
use fmi_layer::{Logger, Model, Values};
use model_description::ModelInfo;
use nalgebra::Vector2;
use nhwmm_robot::kinematics::{relative_joint_angles, relative_joint_rates, Kinematics};
use nhwmm_robot::{
    accelerations, kinetic_energy, Coords, Inputs, Integrator, Params, Speeds, State,
};
use serde::{Deserialize, Serialize};

/// The built-in disturbance pulse of SPEC section 2.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct Pulse {
    force: [f64; 2],
    start: f64,
    duration: f64,
}

impl Pulse {
    /// Active over a step starting at the master's `t_k` if `t_dist <= t_k < t_dist + T_dist`,
    /// compared with a micro-step tolerance so `k h` rounding moves no edge by a step.
    fn force_at(&self, t_k: f64, h: f64) -> Vector2<f64> {
        let eps = 1e-9 * h;
        if self.duration > 0.0 && t_k >= self.start - eps && t_k < self.start + self.duration - eps
        {
            Vector2::from(self.force)
        } else {
            Vector2::zeros()
        }
    }
}

/// The NhwmmPlant model: the robot's parameters, integrator and state between steps.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Plant {
    params: Params,
    integrator: Integrator,
    pulse: Pulse,
    state: State,
}

const COORDS: [Var; 7] = [
    Var::x_c,
    Var::y_c,
    Var::phi,
    Var::theta_R,
    Var::theta_L,
    Var::theta_1,
    Var::theta_2,
];
const SPEEDS: [Var; 4] = [Var::dtheta_R, Var::dtheta_L, Var::dtheta_1, Var::dtheta_2];
const COORDS0: [Var; 7] = [
    Var::x_c0,
    Var::y_c0,
    Var::phi0,
    Var::theta_R0,
    Var::theta_L0,
    Var::theta_10,
    Var::theta_20,
];
const SPEEDS0: [Var; 4] = [
    Var::dtheta_R0,
    Var::dtheta_L0,
    Var::dtheta_10,
    Var::dtheta_20,
];

impl Plant {
    fn write_outputs(&self, v: &mut Values) {
        let (p, s) = (&self.params, &self.state);
        for (var, x) in COORDS.iter().zip(s.q.iter()) {
            v.set_real(*var, *x);
        }
        for (var, x) in SPEEDS.iter().zip(s.nu.iter()) {
            v.set_real(*var, *x);
        }
        let k = Kinematics::new(p, &s.q, &s.nu);
        let (q1, q2) = relative_joint_angles(&s.q);
        let (dq1, dq2) = relative_joint_rates(p, &s.nu);
        let pairs = [
            (Var::q_1, q1),
            (Var::q_2, q2),
            (Var::dq_1, dq1),
            (Var::dq_2, dq2),
            (Var::x_e, k.end_effector.pos.x),
            (Var::y_e, k.end_effector.pos.y),
            (Var::x_a, k.look_ahead.pos.x),
            (Var::y_a, k.look_ahead.pos.y),
            (Var::kinetic_energy, kinetic_energy(p, &s.q, &s.nu)),
        ];
        for (var, x) in pairs {
            v.set_real(var, x);
        }
    }
}

impl Model for Plant {
    fn model_info() -> ModelInfo {
        crate::variables::model_info()
    }

    fn initialize(values: &mut Values, _start_time: f64, _log: &Logger) -> Result<Self, String> {
        let params = fmu_common::read_params(values, FIRST_PARAMETER);
        params.validate()?;
        let state = State {
            q: Coords::from_fn(|i, _| values.real(COORDS0[i])),
            nu: Speeds::from_fn(|i, _| values.real(SPEEDS0[i])),
        };
        if accelerations(
            &params,
            &state.q,
            &state.nu,
            &Default::default(),
            &Vector2::zeros(),
        )
        .is_none()
        {
            return Err("the reduced inertia matrix H is singular for these parameters (a body with neither mass nor inertia?)".into());
        }
        let plant = Self {
            params,
            integrator: Integrator {
                max_substep: values.real(Var::max_substep),
            },
            pulse: Pulse {
                force: [values.real(Var::F_dist_x), values.real(Var::F_dist_y)],
                start: values.real(Var::t_dist),
                duration: values.real(Var::T_dist),
            },
            state,
        };
        plant.write_outputs(values);
        Ok(plant)
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        t: f64,
        h: f64,
        _log: &Logger,
    ) -> Result<(), String> {
        let inputs = Inputs {
            tau: [Var::tau_R, Var::tau_L, Var::tau_1, Var::tau_2]
                .map(|v| values.real(v))
                .into(),
            force: Vector2::new(values.real(Var::F_x), values.real(Var::F_y))
                + self.pulse.force_at(t, h),
        };
        self.state = self
            .integrator
            .step(&self.params, &self.state, &inputs, h)
            .map_err(|e| e.to_string())?;
        self.write_outputs(values);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pulse_edges_tolerate_rounding() {
        let p = Pulse {
            force: [1.0, 0.0],
            start: 5.5,
            duration: 0.2,
        };
        let h = 1e-3;
        let active: Vec<usize> = (0..10_000)
            .filter(|k| p.force_at(*k as f64 * h, h).x != 0.0)
            .collect();
        assert_eq!(active.first(), Some(&5500));
        assert_eq!(active.last(), Some(&5699));
        assert_eq!(active.len(), 200);
        // a time accumulated by summing h rounds differently but hits the same steps
        let mut t = 0.0;
        let mut n = 0;
        for _ in 0..10_000 {
            if p.force_at(t, h).x != 0.0 {
                n += 1;
            }
            t += h;
        }
        assert_eq!(n, 200);
    }
}
