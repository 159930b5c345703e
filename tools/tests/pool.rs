//! nhwmm-studies' FMU pool (`master::Instances::Pooled`, what the Python package runs
//! on) on the packaged FMUs: runs on reset instances equal a fresh run bit for bit,
//! each `.fmu` is loaded once, and a refused start value gives its instances back.
//! Its own test binary: the pool's counters are per process.

use nhwmm_studies::coupling::{Boards, Role};
use nhwmm_studies::master::{self, FmuPaths, Instances, Run};
use nhwmm_studies::pool;
use nhwmm_studies::scenario::{Case, NullSpace, Sensing, Variant};
use nhwmm_tools::workspace::{default_manifest, Workspace};
use std::path::PathBuf;

fn fmus() -> FmuPaths {
    let dist = std::env::var_os("NHWMM_DIST")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Workspace::discover(&default_manifest())
                .unwrap()
                .root
                .join("dist")
        });
    for role in Boards::Emulated.step_order() {
        let p = dist.join(format!("{}.fmu", role.id()));
        assert!(
            p.exists(),
            "{} is missing: run `cargo run --release -p nhwmm-tools -- package` first (tools/test.sh does)",
            p.display()
        );
    }
    FmuPaths { dist }
}

fn bits(run: &Run) -> Vec<Vec<u64>> {
    run.table
        .rows
        .iter()
        .map(|r| r.iter().map(|x| x.to_bits()).collect())
        .collect()
}

#[test]
fn reset_instances_run_as_fresh_ones_and_each_fmu_loads_once() {
    // keeps the FMUs' messages for the errors
    nhwmm_studies::master_log::init(log::LevelFilter::Off);
    let paths = fmus();
    let mut v = Variant::new(
        Case::of(1).unwrap(),
        NullSpace::Dynamic,
        Boards::Emulated,
        Sensing::Encoders,
    )
    .unwrap();
    v.stop = 1.0;
    let fresh = master::run(&v, &paths).unwrap();
    assert_eq!(pool::counts(), pool::Counts::default());
    let first = master::run_with(&v, &paths, Instances::Pooled).unwrap();
    let second = master::run_with(&v, &paths, Instances::Pooled).unwrap();
    // controller, gateway, plant: loaded and instantiated once, then reset and reused
    let c = pool::counts();
    assert_eq!((c.loads, c.instantiations, c.reuses), (3, 3, 3));
    assert_eq!(first.table.columns, fresh.table.columns);
    assert_eq!(bits(&first), bits(&fresh));
    assert_eq!(bits(&second), bits(&fresh));

    // a start value the plant refuses at initialization: the run fails with the FMU's
    // message, its instances are reset and serve the next run
    let mut bad = v.clone();
    bad.overrides = vec![(Role::Plant, "m_c".into(), "-1".into())];
    let e = master::run_with(&bad, &paths, Instances::Pooled)
        .err()
        .expect("m_c = -1 is out of range");
    let text = format!("{e:#}");
    assert!(text.contains("lies outside its declared range"), "{text}");
    let third = master::run_with(&v, &paths, Instances::Pooled).unwrap();
    assert_eq!(bits(&third), bits(&fresh));
    let c = pool::counts();
    assert_eq!((c.loads, c.instantiations, c.reuses), (3, 3, 9));
}
