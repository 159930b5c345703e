//! The FMU's binary finds libmujoco.so.3.17.0 beside itself (`binaries/linux64/` of
//! the .fmu, where `nhwmm package` puts it): rpath `$ORIGIN`, nothing else.

fn main() {
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo::rustc-link-arg-cdylib=-Wl,-rpath,$ORIGIN");
    }
}
