//! tests/closed_loop.rs links the plant and the controller models in process. Until
//! the models are split from their cdylib crates (issue 8 item 1), both rlibs carry
//! the `export_fmu!` symbols (`fmi2DoStep`, ...): let the test binaries' linker keep
//! the first definition. Nothing in process calls those symbols; the ABI tests
//! dlopen the built .so files and do not link the rlibs.
fn main() {
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-link-arg-tests=-Wl,--allow-multiple-definition");
    }
}
