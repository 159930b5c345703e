//! MuJoCo's process-wide log handler for the FMUs that run MuJoCo (NhwmmContactPlant):
//! no MuJoCo message ends the host process or is written outside the FMI logger.
//!
//! MuJoCo 3.17.0 sends every error, warning and info message to one log handler for
//! the whole process (`mju_setLogHandler`). Its default handler appends the message to
//! `./MUJOCO_LOG.TXT`, prints it to stderr (stdout for info) and, for an error, calls
//! `exit(1)`; mujoco-rs's own hook (`mujoco_rs::logging`) also ends the process on
//! an error. [`call`] installs this crate's handler instead, once per process, before
//! the first MuJoCo call it guards, and runs a closure with a sink on its thread:
//!
//! - a MuJoCo **error** inside the closure does not return into MuJoCo (whose C code
//!   would go on in a broken state) and does not exit: the handler unwinds (it is an
//!   `extern "C-unwind"` function that `resume_unwind`s a payload of this crate's
//!   type) through MuJoCo's C frames (libmujoco.so.3.17.0 carries `.eh_frame`; the
//!   tests below trigger real MuJoCo errors) back to [`call`], which catches it and
//!   returns `Err` with MuJoCo's text. The `mjData` the closure was using is then
//!   inconsistent (MuJoCo's stack is left unbalanced): the caller must discard it.
//! - MuJoCo **warnings and info** raised inside the closure are collected on the
//!   calling thread and returned with the result, for the caller's FMI logger, and go
//!   nowhere else.
//! - a message raised **outside** any [`call`] on that thread (another MuJoCo user in
//!   the same process: a host that loaded the same libmujoco, or another library) goes
//!   to the handler that was installed before this one, MuJoCo's default unless the
//!   host set its own: exactly what would have happened without this crate. Unwinding
//!   is never done there, since nothing of ours would catch it.
//!
//! The sink is thread-local, so instances on different threads keep their messages
//! apart, and one instance's call only ever sees its own messages; nested calls each
//! get their own. The handler is installed with a plain write of MuJoCo's global (it
//! has no atomic API): a host that calls MuJoCo from another thread at the very moment
//! of the first install races with it, and a host that installs its own handler after
//! us replaces ours for everyone (our calls then get the host's behaviour); both are
//! documented in docs/contact.md.
//!
//! The MuJoCo functions a guarded step calls, where MuJoCo raises its run-time errors
//! (contact frames, stack and arena overflow), are declared here once more as
//! `extern "C-unwind"` ([`step1`], [`step2`], [`fwd_actuation`], [`fwd_acceleration`],
//! [`fwd_constraint`]), so Rust knows that they may unwind. The other MuJoCo calls go
//! through mujoco-rs, whose declarations say `extern "C"`: an error there (MuJoCo
//! raises them for allocation failures and for invalid arguments) is still caught, but
//! unwinds through a frame that Rust compiled as not unwinding (its destructors do
//! not run: a leak, not a crash, on this platform).

#![deny(missing_docs)]

use mujoco_rs::mujoco_c::{mjData, mjLogMessage, mjModel};
use mujoco_rs::wrappers::mj_data::MjData;
use mujoco_rs::wrappers::mj_model::traits::ModelType;
use std::cell::RefCell;
use std::ffi::{c_char, c_int, CStr};
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

/// A MuJoCo log handler that may unwind.
type Handler = unsafe extern "C-unwind" fn(*const mjLogMessage);

unsafe extern "C-unwind" {
    fn mju_setLogHandler(handler: Option<Handler>) -> Option<Handler>;
    fn mj_step1(m: *const mjModel, d: *mut mjData);
    fn mj_step2(m: *const mjModel, d: *mut mjData);
    fn mj_fwdActuation(m: *const mjModel, d: *mut mjData);
    fn mj_fwdAcceleration(m: *const mjModel, d: *mut mjData);
    fn mj_fwdConstraint(m: *const mjModel, d: *mut mjData);
    fn mj_solveM2(
        m: *const mjModel,
        d: *mut mjData,
        x: *mut f64,
        y: *const f64,
        sqrt_inv_d: *const f64,
        n: c_int,
    );
}

/// The layout of MuJoCo's `mjLogMessage` (mujoco.h of 3.17.0; mujoco-rs keeps the
/// fields private and its accessors panic on invalid UTF-8, which the handler must
/// not). A test checks the size against mujoco-rs's binding.
#[repr(C)]
struct RawMessage {
    level: c_int,
    topic: c_int,
    subject: [c_char; 1024],
    body: *const c_char,
    func: *const c_char,
    file: *const c_char,
    line: c_int,
    timestamp: u8,
}

/// MuJoCo's `mjtLogLevel` values.
const LEVEL_ERROR: c_int = 3;
const LEVEL_WARNING: c_int = 2;
const LEVEL_INFO: c_int = 1;

/// How severe a MuJoCo message is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// `mjLOG_WARNING`
    Warning,
    /// `mjLOG_INFO`
    Info,
    /// `mjLOG_DEBUG`
    Debug,
}

/// A MuJoCo warning or info message raised inside a [`call`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    /// its level
    pub level: Level,
    /// MuJoCo's text: the function (if MuJoCo names it), the subject, the body
    pub text: String,
}

/// The payload the handler unwinds with on a MuJoCo error: MuJoCo's text.
struct MujocoError(String);

thread_local! {
    /// The messages of the innermost running [`call`] on this thread; `None` outside.
    static SINK: RefCell<Option<Vec<Message>>> = const { RefCell::new(None) };
}

/// The handler installed before ours (MuJoCo's default unless the host set one):
/// messages raised outside a [`call`] go there. Set once, by [`install`].
static PREVIOUS: OnceLock<Option<Handler>> = OnceLock::new();

/// Installs the handler, once per process.
fn install() {
    PREVIOUS.get_or_init(|| {
        // SAFETY: `handler` is a valid log handler for the life of the process (this
        // crate is never unloaded while MuJoCo can call it: the library that links it
        // links libmujoco too). The write of MuJoCo's global is not atomic: see the
        // crate documentation for a host calling MuJoCo at this moment.
        unsafe { mju_setLogHandler(Some(handler)) }
    });
}

/// `"func: subject\nbody"` of a message, the parts MuJoCo gives.
///
/// # Safety
/// `m` points to a valid message whose strings are NUL-terminated.
unsafe fn text_of(m: &RawMessage) -> String {
    let cstr = |p: *const c_char| {
        // SAFETY: MuJoCo's non-null message strings are NUL-terminated (caller).
        (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    };
    let bytes: Vec<u8> = m
        .subject
        .iter()
        .take_while(|&&c| c != 0)
        .map(|&c| c as u8)
        .collect();
    let mut text = String::from_utf8_lossy(&bytes).into_owned();
    if let Some(func) = cstr(m.func) {
        text = format!("{func}: {text}");
    }
    if let Some(body) = cstr(m.body) {
        text = format!("{text}\n{body}");
    }
    text
}

/// The handler MuJoCo calls for every message.
///
/// # Safety
/// MuJoCo passes a valid message for the duration of the call.
unsafe extern "C-unwind" fn handler(msg: *const mjLogMessage) {
    if msg.is_null() {
        return;
    }
    // SAFETY: MuJoCo's message has the layout of `RawMessage` (test
    // `the_message_layout_is_mujocos`) and stays valid for the call.
    let raw = unsafe { &*msg.cast::<RawMessage>() };
    let inside = SINK
        .try_with(|s| s.try_borrow().is_ok_and(|s| s.is_some()))
        .unwrap_or(false);
    if !inside {
        if let Some(Some(previous)) = PREVIOUS.get() {
            // SAFETY: the handler that was installed before ours, called with the
            // message MuJoCo gave us (as MuJoCo would have called it).
            unsafe { previous(msg) };
        }
        return;
    }
    // SAFETY: a valid MuJoCo message (above).
    let text = unsafe { text_of(raw) };
    if raw.level == LEVEL_ERROR {
        // Never returns into MuJoCo: unwinds to the `catch_unwind` of `call` on this
        // thread (the sink is set, so one is running). `resume_unwind` does not run the
        // panic hook: nothing is printed.
        resume_unwind(Box::new(MujocoError(text)));
    }
    let level = match raw.level {
        LEVEL_WARNING => Level::Warning,
        LEVEL_INFO => Level::Info,
        _ => Level::Debug,
    };
    let _ = SINK.try_with(|s| {
        if let Ok(mut s) = s.try_borrow_mut() {
            if let Some(v) = s.as_mut() {
                v.push(Message { level, text });
            }
        }
    });
}

/// Runs `f` with MuJoCo's messages routed to this call (crate documentation):
/// returns `f`'s result, or `Err` with MuJoCo's text if MuJoCo raised an error inside
/// it, and the warnings and info messages MuJoCo raised meanwhile. After an `Err` the
/// MuJoCo data `f` worked on must be discarded. A panic of `f` itself propagates.
pub fn call<R>(f: impl FnOnce() -> R) -> (Result<R, String>, Vec<Message>) {
    install();
    let outer = SINK.with(|s| s.borrow_mut().replace(Vec::new()));
    let result = catch_unwind(AssertUnwindSafe(f));
    let messages = SINK.with(|s| std::mem::replace(&mut *s.borrow_mut(), outer));
    let messages = messages.unwrap_or_default();
    match result {
        Ok(r) => (Ok(r), messages),
        Err(payload) => match payload.downcast::<MujocoError>() {
            Ok(e) => (Err(e.0), messages),
            Err(other) => resume_unwind(other),
        },
    }
}

/// `mj_step1`: position and velocity dependent computations.
pub fn step1<M: ModelType>(d: &mut MjData<M>) {
    let m: *const mjModel = d.model().ffi();
    // SAFETY: a valid model and its data (mujoco-rs's invariants), as mujoco-rs's
    // own `MjData::step1` calls it; declared "C-unwind" so a MuJoCo error may unwind.
    unsafe { mj_step1(m, d.ffi_mut()) }
}

/// `mj_step2`: the rest of the step, and the integration.
pub fn step2<M: ModelType>(d: &mut MjData<M>) {
    let m: *const mjModel = d.model().ffi();
    // SAFETY: as in `step1`.
    unsafe { mj_step2(m, d.ffi_mut()) }
}

/// `mj_fwdActuation`: actuator forces.
pub fn fwd_actuation<M: ModelType>(d: &mut MjData<M>) {
    let m: *const mjModel = d.model().ffi();
    // SAFETY: as in `step1`.
    unsafe { mj_fwdActuation(m, d.ffi_mut()) }
}

/// `mj_fwdAcceleration`: the non-constraint forces, `qacc_smooth`.
pub fn fwd_acceleration<M: ModelType>(d: &mut MjData<M>) {
    let m: *const mjModel = d.model().ffi();
    // SAFETY: as in `step1`.
    unsafe { mj_fwdAcceleration(m, d.ffi_mut()) }
}

/// `mj_fwdConstraint`: the constraint solver.
pub fn fwd_constraint<M: ModelType>(d: &mut MjData<M>) {
    let m: *const mjModel = d.model().ffi();
    // SAFETY: as in `step1`.
    unsafe { mj_fwdConstraint(m, d.ffi_mut()) }
}

/// `mj_solveM2`, half of a solve with the inertia matrix: `x = D^-1/2 L'^-1 y` for
/// each of the `y.len() / nv` vectors of `y` (one after the other), with the
/// factorization `M = L' D L` that `mj_step1` (`mj_fwdPosition`) computed and
/// `sqrt_inv_d` the square roots of its `qLDiagInv`. So `y1' M^-1 y2 = x1' x2`.
///
/// # Panics
/// When `x` and `y` differ in length, it is not a multiple of the model's `nv`, or
/// `sqrt_inv_d` is not `nv` long (a caller's bug, before MuJoCo is called).
pub fn solve_m_half<M: ModelType>(d: &mut MjData<M>, x: &mut [f64], y: &[f64], sqrt_inv_d: &[f64]) {
    let nv = d.model().ffi().nv as usize;
    assert!(
        nv > 0 && x.len() == y.len() && y.len().is_multiple_of(nv) && sqrt_inv_d.len() == nv,
        "solve_m_half: {} and {} numbers, {} diagonal, for nv = {nv}",
        x.len(),
        y.len(),
        sqrt_inv_d.len()
    );
    let n = c_int::try_from(y.len() / nv).expect("solve_m_half: too many vectors");
    let m: *const mjModel = d.model().ffi();
    // SAFETY: a valid model and its data (mujoco-rs's invariants); `x` and `y` hold
    // `n` vectors of `nv` each and `sqrt_inv_d` holds `nv` (checked); `x` does not
    // overlap the others (borrows).
    unsafe {
        mj_solveM2(
            m,
            d.ffi_mut(),
            x.as_mut_ptr(),
            y.as_ptr(),
            sqrt_inv_d.as_ptr(),
            n,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mujoco_rs::prelude::*;

    /// A ball on a plane: a model MuJoCo compiles.
    /// `solve_m_half` is half of MuJoCo's inverse inertia matrix: `x1' x2 = y1' M^-1
    /// y2`, checked against `mj_fullM` (`M^-1 y2` solved by hand for the 2x2 matrix).
    #[test]
    fn solve_m_half_is_half_the_inverse_inertia() {
        let model = MjModel::from_xml_string(
            r#"<mujoco><worldbody><body><joint type="hinge" axis="0 1 0"/>
            <inertial pos="0.2 0 0" mass="2" diaginertia="0.1 0.3 0.2"/>
            <body pos="0.5 0 0"><joint type="hinge" axis="0 0 1"/>
            <inertial pos="0.1 0.1 0" mass="1" diaginertia="0.1 0.1 0.1"/></body>
            </body></worldbody></mujoco>"#,
        )
        .unwrap();
        let mut d = MjData::new(&model);
        d.qpos_mut().copy_from_slice(&[0.3, 0.7]);
        call(|| step1(&mut d)).0.unwrap();
        let sqrt_inv_d: Vec<f64> = d.q_ldiag_inv().iter().map(|x| x.sqrt()).collect();
        let y = [1.0, -2.0, 0.5, 3.0];
        let mut x = [0.0; 4];
        call(|| solve_m_half(&mut d, &mut x, &y, &sqrt_inv_d))
            .0
            .unwrap();
        let mut m = [0.0; 4];
        d.full_m(&mut m).unwrap();
        // M^-1 y2 by Cramer's rule
        let det = m[0] * m[3] - m[1] * m[2];
        let inv_y2 = [
            (m[3] * y[2] - m[1] * y[3]) / det,
            (m[0] * y[3] - m[2] * y[2]) / det,
        ];
        let want = y[0] * inv_y2[0] + y[1] * inv_y2[1];
        let got = x[0] * x[2] + x[1] * x[3];
        assert!((got - want).abs() < 1e-12 * want.abs(), "{got} {want}");
    }

    const BALL: &str = r#"<mujoco><worldbody><geom type="plane" size="1 1 1"/>
        <body pos="0 0 0.1"><freejoint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
        <geom type="sphere" size="0.1"/></body>
        <body pos="0.5 0 0.1"><freejoint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
        <geom type="sphere" size="0.1"/></body>
        </worldbody></mujoco>"#;

    fn data(xml: &str) -> MjData<Box<MjModel>> {
        MjData::new(Box::new(MjModel::from_xml_string(xml).unwrap()))
    }

    #[test]
    fn the_message_layout_is_mujocos() {
        assert_eq!(
            std::mem::size_of::<RawMessage>(),
            std::mem::size_of::<mjLogMessage>()
        );
        assert_eq!(
            std::mem::align_of::<RawMessage>(),
            std::mem::align_of::<mjLogMessage>()
        );
    }

    /// A ball of radius 1e200 m high above a small one: MuJoCo cannot build their
    /// contact's frame (the error of issue 20).
    const HUGE: &str = r#"<mujoco><worldbody>
        <body pos="0 0 1e200"><freejoint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
        <geom type="sphere" size="1e200"/></body>
        <body pos="0.1 0 0.1"><freejoint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
        <geom type="sphere" size="0.1"/></body></worldbody></mujoco>"#;

    /// Real MuJoCo errors inside MuJoCo's step (a contact frame MuJoCo cannot build,
    /// an arena too small for the step): the call returns `Err` with MuJoCo's text
    /// instead of ending the process, and the process goes on using MuJoCo.
    #[test]
    fn a_mujoco_error_becomes_an_err_and_the_process_goes_on() {
        let mut d = data(HUGE);
        let (result, messages) = call(|| {
            step1(&mut d);
            step2(&mut d);
        });
        let e = result.unwrap_err();
        assert!(
            e.contains("mju_makeFrame: xaxis of contact frame undefined"),
            "{e}"
        );
        // the warning MuJoCo raised before the error
        assert!(
            messages.iter().any(|m| m.text.contains("unstable")),
            "{messages:?}"
        );
        let small = BALL.replace("<worldbody>", r#"<size memory="2K"/><worldbody>"#);
        let mut d = data(&small);
        let e = call(|| step1(&mut d)).0.unwrap_err();
        assert!(e.contains("mj_stackAlloc: out of memory"), "{e}");
        drop(d);
        // the next calls work, on this thread and on another
        let mut d = data(BALL);
        let (result, messages) = call(|| {
            step1(&mut d);
            step2(&mut d);
        });
        assert_eq!((result, messages), (Ok(()), Vec::new()));
        let e = std::thread::spawn(move || {
            let mut d = data(HUGE);
            call(|| {
                step1(&mut d);
                step2(&mut d);
            })
            .0
            .unwrap_err()
        })
        .join()
        .unwrap();
        assert!(e.contains("mju_makeFrame"), "{e}");
    }

    /// A MuJoCo warning (NaN in the state: "the simulation is unstable") reaches the
    /// call that raised it, on its thread.
    #[test]
    fn warnings_reach_the_call_that_raised_them() {
        let mut d = data(BALL);
        d.qvel_mut()[0] = f64::NAN;
        let (result, messages) = call(|| {
            step1(&mut d);
            step2(&mut d);
        });
        assert_eq!(result, Ok(()));
        assert_eq!(messages.len(), 1, "{messages:?}");
        assert_eq!(messages[0].level, Level::Warning);
        assert!(messages[0].text.contains("unstable"), "{messages:?}");
    }

    /// Each call gets the messages raised inside it only: an inner call's stay in it,
    /// and the outer call still gets its own after it.
    #[test]
    fn nested_calls_keep_their_messages_apart() {
        let mut inner = data(BALL);
        let mut outer = data(BALL);
        inner.qvel_mut()[0] = f64::NAN;
        outer.qvel_mut()[1] = f64::INFINITY;
        let (result, messages) = call(|| {
            let (r, m) = call(|| {
                step1(&mut inner);
                step2(&mut inner);
            });
            step1(&mut outer);
            step2(&mut outer);
            (r, m)
        });
        let (inner_result, inner_messages) = result.unwrap();
        assert_eq!(inner_result, Ok(()));
        assert_eq!(inner_messages.len(), 1, "{inner_messages:?}");
        assert_eq!(messages.len(), 1, "{messages:?}");
    }

    /// A panic of the closure itself is not taken for a MuJoCo error.
    #[test]
    fn a_panic_of_the_closure_propagates() {
        let r = std::panic::catch_unwind(|| call(|| panic!("ours")));
        assert!(r.is_err());
    }
}
