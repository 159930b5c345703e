//! The builds of single packages (`cargo build -p nhwmm-tools` in the main job,
//! maturin's build of nhwmm-py) resolve every dependency with features that the
//! workspace's test build also uses, so the dependency tree is compiled once: every
//! feature set a dependency has in those builds is one it has in `cargo test
//! --workspace` (which adds dev-dependencies). A dependency that fails this is compiled
//! twice; its missing features belong in this crate's Cargo.toml.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// `(name, version)` of each registry dependency -> its feature sets (one per kind of
/// build: host and target may differ), from `cargo tree` over `selection`.
fn feature_sets(selection: &[&str]) -> BTreeMap<(String, String), BTreeSet<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["tree", "--locked", "--offline", "--prefix", "none"])
        .args(["--format", "{p}|{f}"])
        .args(selection)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree {selection:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut sets: BTreeMap<_, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8(out.stdout).unwrap().lines() {
        // (blank lines separate the roots of a workspace's trees)
        let Some((package, features)) = line.split_once('|') else {
            continue;
        };
        let mut words = package.split_whitespace();
        let (Some(name), Some(version)) = (words.next(), words.next()) else {
            continue;
        };
        // workspace members print their path: they are compiled per build anyway
        if package.contains("(/") {
            continue;
        }
        let features = features.trim_end_matches(" (*)").to_owned();
        sets.entry((name.to_owned(), version.to_owned()))
            .or_default()
            .insert(features);
    }
    sets
}

#[test]
fn single_package_builds_reuse_the_test_builds_dependencies() {
    let workspace = feature_sets(&["--workspace", "--edges", "normal,build,dev"]);
    let mut twice = Vec::new();
    for package in ["nhwmm-tools", "nhwmm-py"] {
        for (dep, sets) in feature_sets(&["--package", package, "--edges", "normal,build"]) {
            let theirs = workspace.get(&dep).cloned().unwrap_or_default();
            for set in sets.difference(&theirs) {
                twice.push(format!(
                    "{package}: {} {} [{set}] (the test build has {theirs:?})",
                    dep.0, dep.1
                ));
            }
        }
    }
    assert!(
        twice.is_empty(),
        "compiled twice (add the features to workspace-hack/Cargo.toml):\n{}",
        twice.join("\n")
    );
}
