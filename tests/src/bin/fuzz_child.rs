//! `fuzz_child <identifier> <calls>`: the fuzz driver of `nhwmm_tests::fuzz` on one
//! FMU in a process of its own (tests/fuzz_abi.rs runs NhwmmContactPlant's so, and
//! checks that nothing reached its standard error or working directory).

use nhwmm_tests::fuzz::{fuzz, Target};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, id, calls] = &args[..] else {
        eprintln!("usage: fuzz_child <identifier> <calls>");
        std::process::exit(2);
    };
    let calls = calls.parse().expect("calls: a number");
    fuzz(&Target {
        id,
        skip: &[],
        longest_h: 0.05,
        calls,
        extreme: nhwmm_tests::fuzz::CONTACT_EXTREMES,
        short_steps: true,
    });
}
