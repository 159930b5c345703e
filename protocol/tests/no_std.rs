//! The crate builds as `no_std` and allocation-free, proven on the host target (no
//! other target or `rust-src` is installed here):
//! 1. `nostd-check/`, a `#![no_std]` staticlib with its own panic handler and no
//!    global allocator, links the crate: std anywhere in the tree would make the
//!    panic handler a duplicate lang item, and `alloc` would need an allocator, so
//!    either fails this build (both failures were checked by hand);
//! 2. `cargo tree`: no (non-proc-macro) dependency has a `std` or `alloc` feature on.
//!
//! For a microcontroller: `rustup target add thumbv7em-none-eabihf`, then
//! `cargo build -p nhwmm-protocol --target thumbv7em-none-eabihf` (not run here).

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn cargo() -> Command {
    Command::new(env!("CARGO"))
}

#[test]
fn a_no_std_staticlib_without_an_allocator_links_the_crate() {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("nostd-check/Cargo.toml");
    let out = cargo()
        .args(["build", "--offline", "--manifest-path"])
        .arg(&manifest)
        .arg("--target-dir")
        .arg(root().join("target/nostd-check"))
        // the outer cargo's settings (profile, features) are not this build's
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("RUSTFLAGS")
        .output()
        .expect("run cargo");
    assert!(
        out.status.success(),
        "the no_std check build failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn no_dependency_enables_std_or_alloc() {
    let out = cargo()
        .current_dir(root())
        .args([
            "tree",
            "--offline",
            "-p",
            "nhwmm-protocol",
            "-e",
            "normal",
            "--prefix",
            "none",
            "-f",
            "{p} [{f}]",
        ])
        .output()
        .expect("run cargo tree");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tree = String::from_utf8_lossy(&out.stdout);
    let linked: Vec<&str> = tree
        .lines()
        .filter(|l| !l.contains("(proc-macro)"))
        .collect();
    assert!(linked.iter().any(|l| l.starts_with("crc ")), "{tree}");
    assert!(linked.iter().any(|l| l.starts_with("cobs ")), "{tree}");
    for line in &linked {
        let features = line.rsplit_once('[').map_or("", |(_, f)| f);
        for f in features
            .trim_end_matches([']', ' ', '(', '*', ')'])
            .split(',')
        {
            assert!(f != "std" && f != "alloc", "{line}: feature {f} is on");
        }
    }
}

#[test]
fn the_crate_says_no_std_and_names_neither_alloc_nor_std_outside_tests() {
    let lib = std::fs::read_to_string(root().join("protocol/src/lib.rs")).unwrap();
    assert!(lib.lines().any(|l| l.trim() == "#![no_std]"));
    for file in ["lib.rs", "wire.rs", "board.rs"] {
        let src = std::fs::read_to_string(root().join("protocol/src").join(file)).unwrap();
        // unit tests (the last module of a file) may use std
        let code = src.split("#[cfg(test)]").next().unwrap();
        for word in ["extern crate", "alloc::", "std::"] {
            assert!(!code.contains(word), "{file} names {word}");
        }
    }
}
