//! docs/cosimulation.md shows `examples/couple.rs` verbatim: the shown code is the
//! code that `cargo test` builds.

#[test]
fn the_documented_example_is_the_built_one() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let example = std::fs::read_to_string(dir.join("examples/couple.rs")).unwrap();
    let doc = std::fs::read_to_string(dir.join("../docs/cosimulation.md")).unwrap();
    assert!(
        doc.contains(&format!("```rust\n{example}```")),
        "docs/cosimulation.md section 0 must show cosim/examples/couple.rs as it is"
    );
}
