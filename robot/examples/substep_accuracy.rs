//! Accuracy of the integrator against the public reference trajectory, by internal
//! step: `cargo run --release -p nhwmm-robot --example substep_accuracy`.
use nhwmm_robot::{Coords, Inputs, Integrator, Params, Speeds, State};

fn main() {
    let text = std::fs::read_to_string(nhwmm_robot::reference_trajectory()).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let c = |n: &str| cols.iter().position(|x| *x == n).unwrap();
    let states = [
        "x_c", "y_c", "phi", "theta_R", "theta_L", "theta_1", "theta_2", "dtheta_R", "dtheta_L",
        "dtheta_1", "dtheta_2",
    ];
    for max_substep in [1e-3, 5e-4, 2.5e-4, 1e-4, 5e-5] {
        let integ = Integrator { max_substep };
        let p = Params::default();
        let mut s = State {
            q: Coords::from_fn(|i, _| rows[0][c(states[i])]),
            nu: Speeds::from_fn(|i, _| rows[0][c(states[7 + i])]),
        };
        let mut worst = 0.0f64;
        let t0 = std::time::Instant::now();
        for k in 0..rows.len() - 1 {
            let u = Inputs {
                tau: ["tau_R", "tau_L", "tau_1", "tau_2"]
                    .map(|n| rows[k][c(n)])
                    .into(),
                force: ["F_x", "F_y"].map(|n| rows[k][c(n)]).into(),
            };
            s = integ.step(&p, &s, &u, 1e-3).unwrap();
            for (i, n) in states.iter().enumerate() {
                let ours = if i < 7 { s.q[i] } else { s.nu[i - 7] };
                worst = worst.max((ours - rows[k + 1][c(n)]).abs());
            }
        }
        let per = t0.elapsed().as_secs_f64() / (rows.len() - 1) as f64;
        println!(
            "max_substep {max_substep:e}: max state error {worst:.3e}, {:.2} us/step",
            per * 1e6
        );
    }
}
