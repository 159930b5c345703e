//! Restores a serialized FMU state in a fresh process and continues it:
//! `restore_and_step <identifier> <state file> <t> <h> <steps> <vr,vr,...>`
//! prints the Reals at those value references after each step as bit patterns.

use nhwmm_tests::{Api, Description, Instance};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, id, file, t, h, steps, vrs] = &args[..] else {
        eprintln!("usage: restore_and_step <identifier> <state file> <t> <h> <steps> <vr,...>");
        std::process::exit(2);
    };
    let api = Api::load(id);
    let desc = Description::of(&api);
    let inst = Instance::new(&api, &desc, "restored");
    let bytes = std::fs::read(file).expect("state file");
    assert_eq!(inst.deserialize(&bytes), 0, "{:?}", inst.log.lines());
    let (mut t, h): (f64, f64) = (t.parse().unwrap(), h.parse().unwrap());
    let vrs: Vec<u32> = vrs.split(',').map(|v| v.parse().unwrap()).collect();
    for _ in 0..steps.parse::<usize>().unwrap() {
        assert_eq!(inst.step(t, h), 0, "{:?}", inst.log.lines());
        t += h;
        let (s, xs) = inst.get_real(&vrs);
        assert_eq!(s, 0);
        println!(
            "{}",
            xs.iter()
                .map(|x| format!("{:016x}", x.to_bits()))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
}
