//! The plant physics against the public reference trajectory of
//! `data/reference/case_i_const_torque.csv` (an independent symbolic derivation,
//! DOP853 at 1e-12): inputs held over each 1 ms step, every state compared.

use nhwmm_robot::kinematics::{relative_joint_angles, Kinematics};
use nhwmm_robot::{kinetic_energy, Coords, Inputs, Integrator, Params, Speeds, State};

struct Table {
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

fn read_table() -> Table {
    let path = nhwmm_robot::reference_trajectory();
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let columns = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    Table { columns, rows }
}

impl Table {
    fn col(&self, name: &str) -> usize {
        self.columns.iter().position(|c| c == name).unwrap()
    }
    fn get(&self, row: usize, name: &str) -> f64 {
        self.rows[row][self.col(name)]
    }
}

const STATES: [&str; 11] = [
    "x_c", "y_c", "phi", "theta_R", "theta_L", "theta_1", "theta_2", "dtheta_R", "dtheta_L",
    "dtheta_1", "dtheta_2",
];

#[test]
fn plant_matches_reference_trajectory() {
    let t = read_table();
    let p = Params::default();
    let mut s = State {
        q: Coords::from_fn(|i, _| t.get(0, STATES[i])),
        nu: Speeds::from_fn(|i, _| t.get(0, STATES[7 + i])),
    };
    let integrator = Integrator::default();
    let mut worst = 0.0f64;
    for k in 0..t.rows.len() - 1 {
        let u = Inputs {
            tau: ["tau_R", "tau_L", "tau_1", "tau_2"]
                .map(|n| t.get(k, n))
                .into(),
            force: ["F_x", "F_y"].map(|n| t.get(k, n)).into(),
        };
        let h = t.get(k + 1, "time") - t.get(k, "time");
        s = integrator.step(&p, &s, &u, h).unwrap();
        let k1 = k + 1;
        for (i, name) in STATES.iter().enumerate() {
            let ours = if i < 7 { s.q[i] } else { s.nu[i - 7] };
            worst = worst.max((ours - t.get(k1, name)).abs());
        }
        let kin = Kinematics::new(&p, &s.q, &s.nu);
        let (q1, q2) = relative_joint_angles(&s.q);
        let derived = [
            ("x_e", kin.end_effector.pos.x),
            ("y_e", kin.end_effector.pos.y),
            ("x_a", kin.look_ahead.pos.x),
            ("y_a", kin.look_ahead.pos.y),
            ("q_1", q1),
            ("q_2", q2),
            ("kinetic_energy", kinetic_energy(&p, &s.q, &s.nu)),
        ];
        for (name, ours) in derived {
            worst = worst.max((ours - t.get(k1, name)).abs());
        }
    }
    eprintln!(
        "max abs deviation from the reference over {} steps: {worst:e}",
        t.rows.len() - 1
    );
    assert!(worst < 1e-9, "max deviation {worst:e}");
}
