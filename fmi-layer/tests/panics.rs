//! A model that panics must not take the master down: the layer catches the panic
//! at the C boundary, returns fmi2Error, logs why, and keeps the instance in the
//! error state until fmi2Reset.

use fmi_layer::ffi::*;
use fmi_layer::{abi, Logger, Model, Values};
use model_description::{ModelInfo, VarDecl};
use serde::{Deserialize, Serialize};
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

#[derive(Clone, Serialize, Deserialize)]
struct Panicky;

impl Model for Panicky {
    fn model_info() -> ModelInfo {
        fmi_layer::model_info(
            "Panicky",
            "panics when u > 1",
            vec![
                VarDecl::input_real("u", "", 0.0, "trigger"),
                VarDecl::output_real("y", "", "copy of u"),
            ],
            1e-3,
            10.0,
        )
    }
    fn configure(values: &mut Values, _: f64, _: &Logger) -> Result<Self, fmi_layer::ModelError> {
        values.set_real(fmi_layer::RealVar::declared_at(1), 0.0);
        Ok(Self)
    }
    fn do_step(
        &mut self,
        values: &mut Values,
        _: f64,
        _: f64,
        _: &Logger,
    ) -> Result<(), fmi_layer::ModelError> {
        let u = values.real(fmi_layer::RealVar::declared_at(0));
        assert!(u <= 1.0, "u = {u} is too large for this model");
        values.set_real(fmi_layer::RealVar::declared_at(1), u);
        Ok(())
    }
}

fmi_layer::export_fmu!(Panicky);

static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

// The FMUs always log through "%s" with one string argument (see nhwmm-tests).
unsafe extern "C" fn record(
    _: *mut c_void,
    _: fmi2String,
    _: fmi2Status,
    _: fmi2String,
    fmt: fmi2String,
    arg: *const c_char,
) {
    let text = if CStr::from_ptr(fmt).to_bytes() == b"%s" {
        arg
    } else {
        fmt
    };
    LOG.lock()
        .unwrap()
        .push(CStr::from_ptr(text).to_string_lossy().into_owned());
}

#[test]
fn a_panic_becomes_an_error_and_the_instance_recovers_by_reset() {
    type Record = unsafe extern "C" fn(
        *mut c_void,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        *const c_char,
    );
    let logger = unsafe {
        std::mem::transmute::<
            Record,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(record)
    };
    let callbacks = fmi2CallbackFunctions {
        logger: Some(logger),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let guid = CString::new(
        fmi_layer::model::described::<Panicky>()
            .as_ref()
            .unwrap()
            .guid
            .clone(),
    )
    .unwrap();
    unsafe {
        let c = abi::instantiate::<Panicky>(
            c"p".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            c"file:///r".as_ptr(),
            &callbacks,
            0,
            0,
        );
        assert!(!c.is_null());
        let init = |c| {
            assert_eq!(abi::setup_experiment::<Panicky>(c, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!(abi::enter_initialization_mode::<Panicky>(c), 0);
            assert_eq!(abi::exit_initialization_mode::<Panicky>(c), 0);
        };
        init(c);
        let vr = 0u32;
        assert_eq!(abi::set_real::<Panicky>(c, &vr, 1, &0.5), 0);
        assert_eq!(abi::do_step::<Panicky>(c, 0.0, 1e-3, 0), 0);
        assert_eq!(abi::set_real::<Panicky>(c, &vr, 1, &2.0), 0);
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {})); // keep the expected panic out of the test output
        let status = abi::do_step::<Panicky>(c, 1e-3, 1e-3, 0);
        std::panic::set_hook(hook);
        assert_eq!(status, Status::Error as i32);
        assert!(
            LOG.lock()
                .unwrap()
                .iter()
                .any(|m| m.contains("panic") && m.contains("too large")),
            "{:?}",
            LOG.lock().unwrap()
        );
        // the error state refuses steps until a reset
        assert_eq!(
            abi::do_step::<Panicky>(c, 2e-3, 1e-3, 0),
            Status::Error as i32
        );
        let mut y = f64::NAN;
        let out = 1u32;
        assert_eq!(
            abi::get_real::<Panicky>(c, &out, 1, &mut y),
            0,
            "outputs stay readable"
        );
        assert_eq!(y, 0.5);
        assert_eq!(abi::reset::<Panicky>(c), 0);
        init(c);
        assert_eq!(abi::do_step::<Panicky>(c, 0.0, 1e-3, 0), 0);
        abi::free_instance::<Panicky>(c);
    }
}

#[test]
fn the_c_abi_and_in_process_instances_share_one_declaration() {
    let exported = fmi_layer::model::described::<Panicky>().as_ref().unwrap();
    let local = fmi_layer::local::described::<Panicky>().unwrap();
    assert!(std::ptr::eq(exported, local));
}
