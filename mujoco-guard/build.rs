//! Makes `cargo test` / `cargo run` of this crate and of everything that links it
//! find libmujoco at run time: cargo puts a build script's link-search directories on
//! the dynamic library path only when they lie inside the target directory, and
//! MUJOCO_DYNAMIC_LINK_DIR (.cargo/config.toml: `.venv/mujoco`) does not. So the
//! library is linked into OUT_DIR under its SONAME. The FMU itself does not rely on
//! this: it carries the library beside its binary (rpath `$ORIGIN`, fmu-contact-plant).

use std::path::PathBuf;

/// The SONAME of the MuJoCo library mujoco-rs 7.0.0 binds.
const SONAME: &str = "libmujoco.so.3.17.0";

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    let Some(dir) = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR") else {
        return; // mujoco-rs's own build script says what is missing
    };
    let lib = PathBuf::from(dir).join(SONAME);
    println!("cargo::rerun-if-changed={}", lib.display());
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let link = out.join(SONAME);
    let _ = std::fs::remove_file(&link);
    #[cfg(unix)]
    std::os::unix::fs::symlink(&lib, &link)
        .unwrap_or_else(|e| panic!("cannot link {} to {}: {e}", link.display(), lib.display()));
    println!("cargo::rustc-link-search=native={}", out.display());
}
