//! The FMU's binary finds libmujoco.so.3.17.0 beside itself (`binaries/linux64/` of
//! the .fmu, where `nhwmm package` puts it): rpath `$ORIGIN`. And it is never
//! unloaded (`-z nodelete`): MuJoCo's log handler is one per process and points into
//! the copy of this binary that installed it last, while libmujoco (shared by every
//! copy through its soname) stays loaded; a copy unloaded by `dlclose` would leave
//! MuJoCo calling unmapped code (docs/contact.md §5).

fn main() {
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo::rustc-link-arg-cdylib=-Wl,-rpath,$ORIGIN");
        println!("cargo::rustc-link-arg-cdylib=-Wl,-z,nodelete");
    }
}
