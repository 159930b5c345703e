//! The repository stands alone: no tracked file reads or names anything beside it
//! (a user's clone has nothing there). The needles are built at run time so that
//! this file does not contain them.

use nhwmm_tools::workspace::{default_manifest, Workspace};
use std::path::{Path, PathBuf};
use std::process::Command;

fn needles() -> Vec<String> {
    let beside = ["..", "shared"].join("/");
    vec![
        beside.clone(),
        ["NHWMM", "SHARED"].join("_"),
        format!("{}/SPEC", &beside[3..]),
        format!("{}/reference", &beside[3..]),
    ]
}

/// `git ls-files` of the workspace.
fn tracked_files(root: &Path) -> Vec<PathBuf> {
    let out = Command::new("git")
        .arg("-C")
        .arg(root)
        .args(["ls-files", "-z"])
        .output()
        .expect("cannot run git");
    assert!(
        out.status.success(),
        "git ls-files failed in {}: {}",
        root.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
        .split(|b| *b == 0)
        .filter(|p| !p.is_empty())
        .map(|p| root.join(String::from_utf8_lossy(p).as_ref()))
        .collect()
}

/// The needles found in `bytes`.
fn found_in(bytes: &[u8], needles: &[String]) -> Vec<String> {
    needles
        .iter()
        .filter(|n| bytes.windows(n.len()).any(|w| w == n.as_bytes()))
        .cloned()
        .collect()
}

#[test]
fn no_tracked_file_names_anything_beside_the_repository() {
    let root = Workspace::discover(&default_manifest()).unwrap().root;
    let files = tracked_files(&root);
    assert!(
        files
            .iter()
            .any(|f| f.ends_with("tools/tests/self_contained.rs")),
        "git ls-files did not list this test: wrong root {}",
        root.display()
    );
    let needles = needles();
    let mut offenders = vec![];
    for f in &files {
        // a tracked file deleted in the working tree names nothing
        let Ok(bytes) = std::fs::read(f) else {
            continue;
        };
        let hits = found_in(&bytes, &needles);
        if !hits.is_empty() {
            offenders.push(format!("{}: {}", f.display(), hits.join(", ")));
        }
    }
    assert!(
        offenders.is_empty(),
        "tracked files name places outside the repository:\n  {}",
        offenders.join("\n  ")
    );
}

#[test]
fn the_search_finds_every_needle() {
    let needles = needles();
    for n in &needles {
        let text = format!("see {n}/x");
        assert_eq!(found_in(text.as_bytes(), &needles), vec![n.clone()]);
    }
    assert!(found_in(b"data/reference/", &needles).is_empty());
}
