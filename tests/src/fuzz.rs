//! A seeded random driver over FMI call sequences on a built FMU binary (issue 7,
//! point 5; issue 20 for NhwmmContactPlant): random functions in random states, valid
//! and unknown value references, NaN / infinite / huge values, null pointers,
//! restored states with mutated bytes and valid checksums, and for the FMUs that ask
//! for it ([`Target::extreme`], [`Target::short_steps`]) huge and tiny values of
//! chosen parameters, set and forged into restored states, and steps down to 1e-13 s.
//! It asserts: no crash; no fmi2OK (or fmi2Warning) step with a non-finite output; a
//! call that returns fmi2Error leaves the instance's state as it was (the serialized
//! state, but for the phase a failed step moves to). Used by tests/fuzz_abi.rs and
//! by the `fuzz_child` binary (which runs it in a process of its own, so that its
//! standard error and working directory can be checked).

use crate::{without_phase, Api, Description, Instance};
use fmi_layer::ffi::*;
use fmi_layer::snapshot;

/// What to drive and how.
pub struct Target<'a> {
    /// the FMU's model identifier
    pub id: &'a str,
    /// variables never set
    pub skip: &'a [&'a str],
    /// the longest random step size
    pub longest_h: f64,
    /// calls by default (`NHWMM_FUZZ_CALLS` overrides)
    pub calls: usize,
    /// Real parameters set now and then to huge, tiny or zero values, and forged so
    /// into restored states (where their start value's bytes are found)
    pub extreme: &'a [&'a str],
    /// whether steps far below the default step (down to 1e-13 s) are tried too
    pub short_steps: bool,
}

const OK: fmi2Status = Status::Ok as fmi2Status;
const WARNING: fmi2Status = Status::Warning as fmi2Status;
const ERROR: fmi2Status = Status::Error as fmi2Status;
/// The calls per FMU of tests/fuzz_abi.rs (a few seconds in release).
pub const CALLS: usize = 20_000;

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

struct Vars {
    reals: Vec<u32>,
    integers: Vec<u32>,
    booleans: Vec<u32>,
    real_outputs: Vec<u32>,
}

/// Value references by type from the modelDescription (read with
/// `model_description::schema`); `skip` are never set (the gateway's `mode`, `link`,
/// `real_time`, `frame_log`: they would reach out to a network, a file or the wall
/// clock, which the ABI tests cover on their own).
fn vars(d: &Description, skip: &[&str]) -> Vars {
    let doc = &d.doc;
    let mut v = Vars {
        reals: vec![],
        integers: vec![],
        booleans: vec![],
        real_outputs: vec![],
    };
    for sv in &doc.model_variables.variables {
        let vr = sv.value_reference;
        if sv.real.is_some() && sv.causality.as_deref() == Some("output") {
            v.real_outputs.push(vr);
        }
        if skip.contains(&sv.name.as_str()) {
            continue;
        }
        if sv.real.is_some() {
            v.reals.push(vr);
        } else if sv.integer.is_some() {
            v.integers.push(vr);
        } else if sv.boolean.is_some() {
            v.booleans.push(vr);
        }
    }
    v
}

fn real(rng: &mut fastrand::Rng) -> f64 {
    match rng.u8(0..10) {
        0 => f64::NAN,
        1 => [f64::INFINITY, f64::NEG_INFINITY][rng.usize(0..2)],
        2 => [f64::MAX, -f64::MAX, 1e300, -1e160, 1e6][rng.usize(0..5)],
        3 => 0.0,
        4 => [1e-300, 5e-324, -1e-7][rng.usize(0..3)],
        _ => (rng.f64() - 0.5) * 10f64.powi(rng.i32(-3..4)),
    }
}

fn pick(rng: &mut fastrand::Rng, vrs: &[u32]) -> u32 {
    if vrs.is_empty() || rng.u8(0..10) == 0 {
        rng.u32(..)
    } else {
        vrs[rng.usize(0..vrs.len())]
    }
}

/// The serialized state, or None where fmi2GetFMUstate is refused.
fn state_of(i: &Instance) -> Option<Vec<u8>> {
    unsafe {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        if (i.api.fmi2GetFMUstate)(i.c, &mut s) != OK {
            return None;
        }
        let mut n = 0usize;
        assert_eq!((i.api.fmi2SerializedFMUstateSize)(i.c, s, &mut n), OK);
        let mut bytes = vec![0u8; n];
        assert_eq!(
            (i.api.fmi2SerializeFMUstate)(i.c, s, bytes.as_mut_ptr() as *mut fmi2Byte, n),
            OK
        );
        assert_eq!((i.api.fmi2FreeFMUstate)(i.c, &mut s), OK);
        Some(bytes)
    }
}

/// NhwmmContactPlant's [`Target::extreme`]: its geometry (where MuJoCo's geometry
/// overflowed, issue 20), masses, contact parameters and MuJoCo step.
pub const CONTACT_EXTREMES: &[&str] = &[
    "r",
    "caster_r",
    "b",
    "d",
    "L_a",
    "L_1",
    "L_2",
    "caster_x",
    "caster_y",
    "max_substep",
    "m_c",
    "I_c",
    "mu",
    "solref_timeconst",
    "g",
];

/// Huge, tiny and zero values for [`Target::extreme`].
const EXTREME: [f64; 8] = [1e200, -1e200, 1e300, -1e300, 1e-300, 0.0, f64::MAX, 1e6];

/// Drives `t` (module documentation).
pub fn fuzz(t: &Target) {
    let Target {
        id,
        skip,
        longest_h,
        ..
    } = *t;
    let api = Api::load(id);
    let d = Description::of(&api);
    let v = vars(&d, skip);
    let seed = env_or("NHWMM_FUZZ_SEED", 1);
    let calls = env_or("NHWMM_FUZZ_CALLS", t.calls as u64) as usize;
    let doc = &d.doc;
    // the extreme parameters: value reference and start value
    let extreme: Vec<(u32, f64)> = doc
        .model_variables
        .variables
        .iter()
        .filter(|sv| t.extreme.contains(&sv.name.as_str()))
        .map(|sv| {
            let start = sv.real.as_ref().and_then(|r| r.start.as_deref());
            (sv.value_reference, start.unwrap().parse().unwrap())
        })
        .collect();
    assert_eq!(extreme.len(), t.extreme.len(), "{id}: {:?}", t.extreme);
    let mut rng = fastrand::Rng::with_seed(seed);
    let mut insts: Vec<Instance> = (0..3)
        .map(|k| Instance::new(&api, &d, &format!("f{k}")))
        .collect();
    let mut times = [0.0f64; 3];
    let mut blobs: Vec<Vec<u8>> = Vec::new();
    let (mut oks, mut errors) = (0usize, 0usize);
    for call in 0..calls {
        let k = rng.usize(0..insts.len());
        let i = &insts[k];
        let before = state_of(i);
        let action = rng.u8(0..20);
        let status = unsafe {
            match action {
                0 => {
                    let start = if rng.bool() { 0.0 } else { real(&mut rng) };
                    let s = (i.api.fmi2SetupExperiment)(
                        i.c,
                        0,
                        0.0,
                        start,
                        fmi2Boolean::from(rng.bool()),
                        real(&mut rng),
                    );
                    if s == OK {
                        times[k] = start;
                    }
                    s
                }
                1 => i.enter(),
                2 => i.exit(),
                3 => (i.api.fmi2Terminate)(i.c),
                4 => {
                    let s = (i.api.fmi2Reset)(i.c);
                    times[k] = 0.0;
                    s
                }
                5 | 6 if !extreme.is_empty() && rng.u8(0..3) == 0 => {
                    let (vr, _) = extreme[rng.usize(0..extreme.len())];
                    i.set_real(&[vr], &[EXTREME[rng.usize(0..EXTREME.len())]])
                }
                5 | 6 => {
                    let n = rng.usize(1..4);
                    let vrs: Vec<u32> = (0..n).map(|_| pick(&mut rng, &v.reals)).collect();
                    let xs: Vec<f64> = (0..n).map(|_| real(&mut rng)).collect();
                    i.set_real(&vrs, &xs)
                }
                7 => {
                    let vr = pick(&mut rng, &v.integers);
                    let x = [rng.i32(-3..5), i32::MIN, i32::MAX, rng.i32(..)][rng.usize(0..4)];
                    (i.api.fmi2SetInteger)(i.c, &vr, 1, &x)
                }
                8 => {
                    let vr = pick(&mut rng, &v.booleans);
                    let x = rng.i32(-1..3);
                    (i.api.fmi2SetBoolean)(i.c, &vr, 1, &x)
                }
                9 => {
                    let vr = pick(&mut rng, &v.real_outputs);
                    let mut x = 0.0;
                    (i.api.fmi2GetReal)(i.c, &vr, 1, &mut x)
                }
                10..=13 => {
                    let h = match rng.u8(0..12) {
                        0 => [0.0, -1e-3, f64::NAN, f64::INFINITY, 1e300, 1e9][rng.usize(0..6)],
                        1 => longest_h * rng.f64(),
                        2 if t.short_steps => [1e-13, 1e-9, 3e-5][rng.usize(0..3)],
                        _ => 1e-3,
                    };
                    let t = if rng.u8(0..10) == 0 {
                        real(&mut rng)
                    } else {
                        times[k]
                    };
                    let s = (i.api.fmi2DoStep)(i.c, t, h, fmi2True);
                    if s == OK || s == WARNING {
                        times[k] = t + h;
                        let (g, out) = i.get_real(&v.real_outputs);
                        assert!(
                            g == OK || g == WARNING,
                            "{id} call {call}: {:?}",
                            i.log.lines().last()
                        );
                        assert!(
                            out.iter().all(|x| x.is_finite()),
                            "{id} call {call}: fmi2DoStep returned {s} with a non-finite output: {out:?}"
                        );
                    }
                    s
                }
                14 => {
                    if let Some(b) = before.clone() {
                        if blobs.len() < 16 {
                            blobs.push(b);
                        } else {
                            let j = rng.usize(0..blobs.len());
                            blobs[j] = b;
                        }
                    }
                    OK
                }
                15 | 16 if !blobs.is_empty() => {
                    let mut b = blobs[rng.usize(0..blobs.len())].clone();
                    let r = snapshot::payload_range(&b).unwrap();
                    if action == 16 && !extreme.is_empty() && rng.bool() {
                        // an extreme parameter forged where its start value's bytes
                        // are (the instance's values, the model's own copy, or both)
                        let (_, start) = extreme[rng.usize(0..extreme.len())];
                        let to = EXTREME[rng.usize(0..EXTREME.len())].to_le_bytes();
                        let mut at = r.start;
                        while at + 8 <= r.end {
                            if b[at..at + 8] == start.to_le_bytes() && rng.bool() {
                                b[at..at + 8].copy_from_slice(&to);
                            }
                            at += 1;
                        }
                        snapshot::reseal(&mut b);
                    } else if action == 16 {
                        // a mutated blob with a valid checksum
                        for _ in 0..rng.usize(1..4) {
                            let at = rng.usize(r.clone());
                            b[at] = match rng.u8(0..3) {
                                0 => rng.u8(..),
                                1 => b[at] ^ (1 << rng.u8(0..8)),
                                _ => 0xff,
                            };
                        }
                        snapshot::reseal(&mut b);
                    }
                    let s = i.deserialize(&b);
                    if s == OK {
                        let mut t = 0.0;
                        if (i.api.fmi2GetRealStatus)(i.c, fmi2LastSuccessfulTime, &mut t) == OK {
                            times[k] = t;
                        }
                    }
                    s
                }
                17 => {
                    // null pointers
                    let vr = pick(&mut rng, &v.reals);
                    let mut x = 0.0;
                    match rng.u8(0..4) {
                        0 => (i.api.fmi2GetReal)(i.c, std::ptr::null(), 1, &mut x),
                        1 => (i.api.fmi2GetReal)(i.c, &vr, 1, std::ptr::null_mut()),
                        2 => (i.api.fmi2SetReal)(i.c, &vr, 1, std::ptr::null()),
                        _ => (i.api.fmi2DeSerializeFMUstate)(
                            i.c,
                            std::ptr::null(),
                            8,
                            std::ptr::null_mut(),
                        ),
                    }
                }
                18 => {
                    let mut s = 0;
                    let kind = rng.i32(-1..5);
                    match rng.u8(0..3) {
                        0 => (i.api.fmi2GetStatus)(i.c, kind, &mut s),
                        1 => {
                            let mut t = 0.0;
                            (i.api.fmi2GetRealStatus)(i.c, kind, &mut t)
                        }
                        _ => (i.api.fmi2GetBooleanStatus)(i.c, kind, &mut s),
                    }
                }
                _ => {
                    // a fresh instance now and then
                    insts[k] = Instance::new(&api, &d, &format!("f{k}"));
                    times[k] = 0.0;
                    OK
                }
            }
        };
        let i = &insts[k];
        assert!(status <= ERROR, "{id} call {call}: status {status}");
        if status == ERROR {
            errors += 1;
            // a refused or failed call changed nothing but, for a failed step, the phase
            if let (Some(b), Some(a)) = (before, state_of(i)) {
                let (a, b) = (without_phase(a), without_phase(b));
                let at = a.iter().zip(&b).position(|(x, y)| x != y);
                assert!(
                    a == b,
                    "{id} call {call} (action {action}) returned fmi2Error and changed the state (first difference at byte {at:?}, lengths {} and {}): {:?}",
                    a.len(),
                    b.len(),
                    i.log.lines().last()
                );
            }
        } else {
            oks += 1;
        }
        if call % 64 == 0 {
            i.log.clear();
        }
    }
    println!("{id}: {calls} calls (seed {seed}): {oks} accepted, {errors} refused");
    assert!(
        oks > calls / 10 && errors > calls / 10,
        "{id}: the driver exercised little"
    );
}
