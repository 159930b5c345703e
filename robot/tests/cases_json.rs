//! `tests/python/cases.json` is the case table of `nhwmm_robot::cases` for the
//! Python side (the fmpy twin master, the SSP tests): this test fails when it is
//! not what the table serializes to. Rewrite it with
//! `NHWMM_WRITE_CASES=1 cargo test --release -p nhwmm-robot --features serde --test cases_json`.
#![cfg(feature = "serde")]

use nhwmm_robot::cases::{CASES, STEP};
use std::path::Path;

fn table() -> String {
    let json = serde_json::json!({
        "about": "generated from robot/src/cases.rs (docs/model.md §3) by robot/tests/cases_json.rs; do not edit",
        "step": STEP,
        "cases": CASES,
    });
    serde_json::to_string_pretty(&json).unwrap() + "\n"
}

#[test]
fn python_cases_json_is_current() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/python/cases.json");
    let want = table();
    if std::env::var_os("NHWMM_WRITE_CASES").is_some() {
        std::fs::write(&path, &want).unwrap();
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "{} is not the table of robot/src/cases.rs: rewrite it with \
         NHWMM_WRITE_CASES=1 cargo test --release -p nhwmm-robot --features serde --test cases_json",
        path.display()
    );
    let back: serde_json::Value = serde_json::from_str(&have).unwrap();
    assert_eq!(back["cases"][1]["disturbance"]["F_dist_x"], -0.3);
    assert_eq!(back["cases"][2]["pose"]["y_c0"], 1.55);
}
