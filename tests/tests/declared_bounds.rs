//! Every bound an FMU declares is the bound it enforces (docs/model.md §2,
//! "Declared bounds"): through the C ABI of each built FMU, every declared `min` and
//! `max` is accepted by fmi2SetReal / fmi2SetInteger and the value one ulp (one,
//! for an Integer) outside it refused with fmi2Error.

use fmi_layer::declare::ulp_step;
use fmi_layer::ffi::*;
use nhwmm_tests::{Api, Description, Instance};

const OK: fmi2Status = Status::Ok as fmi2Status;
const ERROR: fmi2Status = Status::Error as fmi2Status;

fn set_integer(inst: &Instance, vr: u32, x: i32) -> fmi2Status {
    unsafe { (inst.api.fmi2SetInteger)(inst.c, &vr, 1, &x) }
}

/// Checks every declared bound of the FMU `identifier`; returns how many.
fn check_bounds_of(identifier: &str) -> usize {
    let api = Api::load(identifier);
    let desc = Description::of(&api);
    // before initialization every input and parameter may be set
    let inst = Instance::new(&api, &desc, "bounds");
    let mut checked = 0;
    for v in &desc.doc.model_variables.variables {
        let vr = v.value_reference;
        if let Some(real) = &v.real {
            for (bound, up) in [(&real.min, false), (&real.max, true)] {
                let Some(b) = bound.as_deref() else { continue };
                let b: f64 = b.parse().unwrap();
                assert_eq!(inst.set_real(&[vr], &[b]), OK, "{} = {b}", v.name);
                let out = ulp_step(b, up);
                assert_eq!(
                    inst.set_real(&[vr], &[out]),
                    ERROR,
                    "{} = {out:e} (one ulp outside {b})",
                    v.name
                );
                checked += 1;
            }
        }
        if let Some(int) = &v.integer {
            for (bound, step) in [(&int.min, -1), (&int.max, 1)] {
                let Some(b) = bound.as_deref() else { continue };
                let b: i32 = b.parse().unwrap();
                assert_eq!(set_integer(&inst, vr, b), OK, "{} = {b}", v.name);
                if let Some(out) = b.checked_add(step) {
                    assert_eq!(set_integer(&inst, vr, out), ERROR, "{} = {out}", v.name);
                }
                checked += 1;
            }
        }
    }
    assert!(
        inst.log.has(&["lies outside its declared range"]),
        "{:?}",
        inst.log.lines()
    );
    checked
}

#[test]
fn every_declared_bound_is_enforced_to_the_ulp() {
    // the counts: a new bound shows up here, a lost one too
    for (identifier, bounds) in [
        ("NhwmmPlant", 18),
        ("NhwmmContactPlant", 67),
        ("NhwmmController", 39),
        ("NhwmmGateway", 20),
    ] {
        let n = check_bounds_of(identifier);
        eprintln!("{identifier}: {n} bounds");
        assert_eq!(n, bounds, "{identifier}");
    }
}
