//! NhwmmPlant's Model Exchange path in process, through the layer's C ABI functions
//! (`fmi_layer::abi`, what `fmi2SetContinuousStates` and `fmi2GetDerivatives` of
//! the binary forward to): what a solver calls at every evaluation allocates nothing.

// the test drives the C ABI functions themselves, which take raw pointers
#![allow(unsafe_code)]

use fmi_layer::abi;
use fmi_layer::ffi::*;
use nhwmm_plant::Plant;
use nhwmm_test_support::allocations;

#[global_allocator]
static COUNTING: nhwmm_test_support::Counting = nhwmm_test_support::Counting;

const N: usize = 11;

#[test]
fn set_continuous_states_and_get_derivatives_allocate_nothing() {
    let a = allocations();
    std::hint::black_box(vec![0u8; 16]);
    assert!(allocations() > a, "the counting allocator counts");
    let guid = match fmi_layer::local::described::<Plant>() {
        Ok(d) => std::ffi::CString::new(d.guid.clone()).unwrap(),
        Err(e) => panic!("{e}"),
    };
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let tau_vrs: Vec<u32> = ["tau_R", "tau_L", "tau_1", "tau_2"]
        .iter()
        .map(|n| {
            <Plant as fmi_layer::Model>::model_info()
                .find(n)
                .expect("declared")
                .vr
        })
        .collect();
    unsafe {
        let c = abi::instantiate::<Plant>(
            c"me".as_ptr(),
            fmi2ModelExchange,
            guid.as_ptr(),
            c"file:///tmp".as_ptr(),
            &callbacks,
            fmi2False,
            fmi2False,
        );
        assert!(!c.is_null());
        assert_eq!(abi::setup_experiment::<Plant>(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(abi::enter_initialization_mode::<Plant>(c), 0);
        assert_eq!(abi::exit_initialization_mode::<Plant>(c), 0);
        let mut info = fmi2EventInfo::default();
        assert_eq!(abi::new_discrete_states::<Plant>(c, &mut info), 0);
        assert_eq!(abi::enter_continuous_time_mode::<Plant>(c), 0);
        let (mut x, mut dx) = ([0.0; N], [0.0; N]);
        assert_eq!(abi::get_continuous_states::<Plant>(c, x.as_mut_ptr(), N), 0);
        let tau = [0.3, 0.1, 0.05, -0.02];
        assert_eq!(
            abi::set_real::<Plant>(c, tau_vrs.as_ptr(), 4, tau.as_ptr()),
            0
        );
        let before = allocations();
        for k in 0..1000 {
            let t = k as f64 * 1e-4;
            assert_eq!(abi::set_time::<Plant>(c, t), 0);
            assert_eq!(abi::set_continuous_states::<Plant>(c, x.as_ptr(), N), 0);
            assert_eq!(abi::get_derivatives::<Plant>(c, dx.as_mut_ptr(), N), 0);
            // an explicit Euler step keeps the states moving
            x.iter_mut().zip(&dx).for_each(|(x, d)| *x += 1e-4 * d);
        }
        let n = allocations() - before;
        assert_eq!(n, 0, "{n} allocations in 1000 evaluations");
        assert!(dx.iter().any(|d| *d != 0.0), "the torques move the robot");
        abi::free_instance::<Plant>(c);
    }
}
