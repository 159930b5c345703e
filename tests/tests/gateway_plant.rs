//! NhwmmGateway (emulated boards) wired to NhwmmPlant through their C ABIs, as a
//! Gauss-Seidel master wires them: gateway then plant in each step, the gateway's
//! torques into the plant, the plant's joint angles into the gateway. Checks the
//! sampling convention: the counts after gateway doStep(t_k) are those of the plant
//! angles at t_{k-d}, and the plant receives the quantized torques.

use fmi_layer::ffi::*;
use nhwmm_tests::{Api, Description, Instance};
use std::f64::consts::TAU;

const OK: fmi2Status = Status::Ok as fmi2Status;

fn get_ints(i: &Instance, vrs: &[u32]) -> Vec<i32> {
    let mut out = vec![0; vrs.len()];
    assert_eq!(
        unsafe { (i.api.fmi2GetInteger)(i.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) },
        OK
    );
    out
}

#[test]
fn gateway_between_open_loop_commands_and_the_plant() {
    let (gw_api, plant_api) = (Api::load("NhwmmGateway"), Api::load("NhwmmPlant"));
    let (gd, pd) = (Description::of(&gw_api), Description::of(&plant_api));
    let gw = Instance::new(&gw_api, &gd, "gateway");
    let plant = Instance::new(&plant_api, &pd, "plant");
    let vr = |d: &Description, names: &[&str]| names.iter().map(|n| d.vr(n)).collect::<Vec<_>>();
    let angles_out = vr(&pd, &["theta_R", "theta_L", "q_1", "q_2"]);
    let angles_in = vr(&gd, &["theta_R", "theta_L", "q_1", "q_2"]);
    let cmd = vr(&gd, &["tau_R_cmd", "tau_L_cmd", "tau_1_cmd", "tau_2_cmd"]);
    let tau_out = vr(&gd, &["tau_R", "tau_L", "tau_1", "tau_2"]);
    let tau_in = vr(&pd, &["tau_R", "tau_L", "tau_1", "tau_2"]);
    let counts = vr(&gd, &["count_R", "count_L", "count_1", "count_2"]);
    let enc = vr(&gd, &["theta_R_enc", "theta_L_enc", "q_1_enc", "q_2_enc"]);
    let gear = [14.0, 14.0, 66.0, 43.0];
    let count = |j: usize, a: f64| (a * gear[j] * 2000.0 / TAU).floor() as i32;

    plant.initialize();
    // initial plant outputs into the gateway before its initialization, as a master does
    let (s, a0) = plant.get_real(&angles_out);
    assert_eq!(s, OK);
    assert_eq!(gw.set_real(&angles_in, &a0), OK);
    gw.initialize();
    assert_eq!(
        get_ints(&gw, &counts),
        (0..4).map(|j| count(j, a0[j])).collect::<Vec<_>>()
    );

    let h = 1e-3;
    let d = 1; // the default encoder_delay
    let mut sampled = vec![];
    for k in 0..400usize {
        let t = k as f64 * h;
        let u = [0.8, 0.6, 1.5 * (5.0 * t).sin(), -0.7];
        assert_eq!(gw.set_real(&cmd, &u), OK);
        let (_, a) = plant.get_real(&angles_out); // the plant's state at t_k
        assert_eq!(gw.set_real(&angles_in, &a), OK);
        sampled.push(a);
        assert_eq!(gw.step(t, h), OK, "{:?}", gw.log.lines());
        let (_, tau) = gw.get_real(&tau_out);
        for j in 0..4 {
            // within half a duty code of the command (no command reaches the limit)
            let code = 0.0302 * gear[j] * 5.0 / 1023.0;
            assert!(
                (tau[j] - u[j]).abs() <= 0.5 * code + 1e-12,
                "step {k} joint {j}"
            );
        }
        let old = &sampled[k.saturating_sub(d)];
        let c = get_ints(&gw, &counts);
        let (_, e) = gw.get_real(&enc);
        for j in 0..4 {
            assert_eq!(c[j], count(j, old[j]), "step {k} joint {j}");
            let resolution = TAU / (2000.0 * gear[j]);
            assert!(old[j] - e[j] >= -1e-12 && old[j] - e[j] < resolution + 1e-12);
        }
        assert_eq!(plant.set_real(&tau_in, &tau), OK);
        assert_eq!(plant.step(t, h), OK);
    }
    // the robot moved: the wheels turned forward and the encoders saw it
    let (_, e) = gw.get_real(&enc);
    assert!(e[0] > 0.05 && e[1] > 0.05, "{e:?}");
}
