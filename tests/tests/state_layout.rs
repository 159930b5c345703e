//! Versioned FMU states (issue 17 §4), through the C ABI of the built plant: a state
//! written by the previous layout is refused by its version, with fmi2Error and the
//! reason through the logger, and the instance is left as it was.
//!
//! `tests/data/NhwmmPlant-state-format1.bin` is such a state: format 1, before the
//! envelope carried the schema hash of the saved state (`fmi_layer::snapshot`),
//! written by fmpy's `serializeFMUstate` on that build's NhwmmPlant after ten steps
//! of 1 ms from its defaults.

use fmi_layer::ffi::*;
use nhwmm_tests::{Api, Description, Instance};

const OK: fmi2Status = Status::Ok as fmi2Status;
const ERROR: fmi2Status = Status::Error as fmi2Status;

#[test]
fn a_state_of_the_previous_layout_is_refused_by_its_version() {
    let api = Api::load("NhwmmPlant");
    let d = Description::of(&api);
    let inst = Instance::new(&api, &d, "p");
    inst.initialize();
    assert_eq!(inst.step(0.0, 1e-3), OK);
    let now = inst.serialize();
    let old = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/NhwmmPlant-state-format1.bin"
    ))
    .unwrap();
    assert_eq!(
        &old[..8],
        b"NHWMMFMU",
        "the fixture is an FMU state of ours"
    );
    inst.log.clear();
    assert_eq!(inst.deserialize(&old), ERROR);
    assert!(
        inst.log.has(&[
            "format version 1, this FMU reads version 2 only",
            "another layout"
        ]),
        "{:?}",
        inst.log.lines()
    );
    // nothing changed: the same state, and it steps on from where it was
    assert_eq!(inst.serialize(), now);
    assert_eq!(inst.step(1e-3, 1e-3), OK);
    // a state of this build restores
    assert_eq!(inst.deserialize(&now), OK);
}
