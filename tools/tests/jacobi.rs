//! `nhwmm run --master jacobi` ([`MasterAlgorithm::Jacobi`]) on the packaged FMUs
//! (`dist/`, or `$NHWMM_DIST`): the rows say which outputs each FMU stepped on (the
//! previous exchange's; at the first step the outputs after initialization), the
//! cases still track, and the default stays Gauss-Seidel. The agreement with Ecos and
//! libcosim is tests/python/test_engines.py.

use nhwmm_tools::coupling::{Boards, Plant, Role, TORQUES};
use nhwmm_tools::master::{self, FmuPaths};
use nhwmm_tools::metrics::{Metrics, Signals};
use nhwmm_tools::scenario::{Case, MasterAlgorithm, NullSpace, Sensing, Variant};

fn fmus() -> FmuPaths {
    FmuPaths {
        dist: nhwmm_test_support::packaged_dist(&["NhwmmController", "NhwmmPlant", "NhwmmGateway"]),
    }
}

fn jacobi(case: i32, boards: Boards, stop: f64) -> Variant {
    let mut v = Variant::new(
        Case::of(case).unwrap(),
        NullSpace::Dynamic,
        boards,
        Sensing::default_for(boards),
    )
    .unwrap();
    v.stop = stop;
    v.master = MasterAlgorithm::Jacobi;
    v
}

/// Row k of a Jacobi run: every input set before `doStep(t_k)` is its source's output
/// of row k - 1 for a sampled source (controller, gateway: the outputs of
/// `doStep(t_{k-1})`) and of row k for the plant (its state at t_k, read after the
/// previous exchange); at k = 0 the outputs after `fmi2ExitInitializationMode`, i.e.
/// zero torques from the controller, the plant's initial state, and the gateway's
/// counts of it.
#[test]
fn each_fmu_steps_on_the_previous_exchange() {
    for boards in [Boards::Ideal, Boards::Emulated] {
        let v = jacobi(1, boards, 0.2);
        let name = match boards {
            Boards::Ideal => "dynamic-jacobi-stop0.2",
            _ => "dynamic-emulated-jacobi-stop0.2",
        };
        assert_eq!(v.name(), name);
        let run = master::run(&v, &fmus()).unwrap();
        let t = &run.table;
        let col = |n: &str| t.col(n).unwrap();
        for c in boards.connections() {
            let src = col(&format!("{}.{}", v.id(c.from), c.output));
            let dst = col(&format!("{}.{}", v.id(c.to), c.input));
            let continuous = c.from == Role::Plant;
            for k in 1..t.rows.len() {
                let from = if continuous { k } else { k - 1 };
                assert_eq!(
                    t.rows[k][dst].to_bits(),
                    t.rows[from][src].to_bits(),
                    "{boards:?}, row {k}: {}.{} from {}.{}",
                    v.id(c.to),
                    c.input,
                    v.id(c.from),
                    c.output
                );
            }
            if continuous {
                assert_eq!(t.rows[0][dst], t.rows[0][src]);
            }
        }
        // at k = 0 the torques are the controller's (and the gateway's) initial zeros
        for n in TORQUES {
            assert_eq!(t.rows[0][col(&format!("NhwmmPlant.{n}"))], 0.0);
        }
        assert!(
            run.comments[0].contains("Jacobi master"),
            "{:?}",
            run.comments
        );
    }
}

/// The cases track under Jacobi too (one step of delay on every connection), close
/// to the Gauss-Seidel run; the default master is Gauss-Seidel.
#[test]
fn jacobi_runs_track_close_to_gauss_seidel() {
    for (case, boards) in [(1, Boards::Ideal), (1, Boards::Emulated)] {
        let j = jacobi(case, boards, 5.0);
        let gs = Variant {
            master: MasterAlgorithm::GaussSeidel,
            ..j.clone()
        };
        assert_eq!(
            Variant::new(j.case, j.null_space, boards, j.sensing)
                .unwrap()
                .master,
            MasterAlgorithm::GaussSeidel
        );
        assert!(j.name().contains("-jacobi") && !gs.name().contains("jacobi"));
        let a = master::run(&j, &fmus()).unwrap();
        let b = master::run(&gs, &fmus()).unwrap();
        assert_eq!((a.faults, b.faults), (0, 0));
        let ma = Metrics::of(&Signals::from_table(&a.table).unwrap(), None);
        let mb = Metrics::of(&Signals::from_table(&b.table).unwrap(), None);
        let (ea, eb) = (
            ma.tracking
                .ee_rms_after_transient
                .expect("a run past the transient"),
            mb.tracking
                .ee_rms_after_transient
                .expect("a run past the transient"),
        );
        assert!(ea < 1e-3 && eb < 1e-3, "case {case}: {ea} / {eb}");
        let x = a.table.col(&format!("{}.x_e", Plant::Ideal.id())).unwrap();
        let last = a.table.rows.len() - 1;
        let d = (a.table.rows[last][x] - b.table.rows[last][x]).abs();
        assert!(d > 0.0 && d < 1e-3, "case {case}: |x_e(J) - x_e(GS)| = {d}");
    }
}
