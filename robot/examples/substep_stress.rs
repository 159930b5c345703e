//! How the internal step affects accuracy away from the public reference: friction,
//! a moving start, time-varying torques and an end-effector force, against a run at
//! 1e-5 s internal steps: `cargo run --release -p nhwmm-robot --example substep_stress`.
use nalgebra::Vector2;
use nhwmm_robot::{Coords, Inputs, Integrator, Params, Speeds, State};

fn run(p: &Params, max_substep: f64, seconds: f64) -> State {
    let integ = Integrator { max_substep };
    let mut s = State {
        q: Coords::from([-0.1, -0.05, 0.3, 0.0, 0.0, 1.0, -0.5]),
        nu: Speeds::new(8.0, -3.0, 2.0, -4.0),
    };
    let h = 1e-3;
    for k in 0..(seconds / h).round() as usize {
        let t = k as f64 * h;
        let u = Inputs {
            tau: [
                1.5 * (7.0 * t).sin(),
                -1.0 + 0.5 * (3.0 * t).cos(),
                2.0 * (11.0 * t).sin(),
                -1.5 * (5.0 * t).cos(),
            ]
            .into(),
            force: Vector2::new(2.0 * (2.0 * t).sin(), -1.0),
        };
        s = integ.step(p, &s, &u, h).unwrap();
    }
    s
}

fn main() {
    for (label, p) in [
        ("Table I", Params::default()),
        (
            "friction 0.5, I_m 0.003",
            Params {
                c_w: 0.5,
                c_1: 0.5,
                c_2: 0.5,
                i_m: 0.003,
                ..Default::default()
            },
        ),
        (
            "friction 2.0",
            Params {
                c_w: 2.0,
                c_1: 2.0,
                c_2: 2.0,
                ..Default::default()
            },
        ),
    ] {
        let truth = run(&p, 1e-5, 3.0);
        for max_substep in [1e-3, 5e-4, 2.5e-4, 1e-4] {
            let s = run(&p, max_substep, 3.0);
            let err = (s.q - truth.q).amax().max((s.nu - truth.nu).amax());
            println!("{label:28} max_substep {max_substep:e}: max state error after 3 s {err:.2e}");
        }
    }
}
