//! `ModelInfo::validate`: the sample passes, and each rule rejects its own kind of mistake.

mod common;

use common::{sample, with_var};
use model_description::{
    Causality, Error, Initial, ModelInfo, Start, UnitDef, VarDecl, VarType, Variability,
};

/// Asserts that `m` is rejected with a message containing both `var` and `needle`.
#[track_caller]
fn rejects(m: &ModelInfo, var: &str, needle: &str) {
    let errs = m.validate().expect_err("should be rejected");
    assert!(
        errs.iter().any(|e| e.contains(var) && e.contains(needle)),
        "no error mentioning `{var}` and `{needle}` in {errs:#?}"
    );
}

#[test]
fn sample_is_valid() {
    assert_eq!(sample().validate(), Ok(()));
}

#[test]
fn new_numbers_value_references_by_position() {
    let m = sample();
    for (i, v) in m.variables.iter().enumerate() {
        assert_eq!(v.vr as usize, i);
        assert_eq!(m.by_vr(v.vr), Some(v));
        assert_eq!(m.find(v.name), Some(v));
        assert_eq!(m.index_of(v.name), Some(v.vr + 1));
    }
    assert_eq!(m.find("nope"), None);
    assert_eq!(m.by_vr(10_000), None);
}

#[test]
fn duplicate_names() {
    let mut m = sample();
    m.variables
        .push(VarDecl::output_real("x_c", "m", "again").at(999));
    rejects(&m, "x_c", "not unique");
}

#[test]
fn duplicate_value_references() {
    let m = with_var("F_x", |v| v.vr = 1);
    rejects(&m, "F_x", "value reference 1");
}

#[test]
fn start_type_must_match() {
    let m = with_var("m_w", |v| v.start = Some(Start::Integer(1)));
    rejects(
        &m,
        "m_w",
        "start value of type Integer on a variable of type Real",
    );
}

#[test]
fn unit_only_on_real() {
    let m = with_var("encoder_lines", |v| v.unit = Some("m"));
    rejects(&m, "encoder_lines", "on a variable of type Integer");
}

#[test]
fn unit_must_be_declared() {
    let m = with_var("x_c", |v| v.unit = Some("furlong"));
    rejects(&m, "x_c", "`furlong` is not in the unit definitions");
    let mut m = sample();
    m.units.retain(|u| u.name != "m");
    rejects(&m, "x_c0", "`m` is not in the unit definitions");
}

#[test]
fn parameter_must_be_fixed_or_tunable() {
    let m = with_var("m_w", |v| v.variability = Variability::Continuous);
    rejects(&m, "m_w", "causality parameter with variability continuous");
    let m = with_var("m_w", |v| v.variability = Variability::Constant);
    rejects(&m, "m_w", "causality parameter with variability constant");
}

#[test]
fn input_cannot_be_fixed() {
    let m = with_var("tau_R", |v| v.variability = Variability::Fixed);
    rejects(&m, "tau_R", "causality input with variability fixed");
}

#[test]
fn output_cannot_be_tunable() {
    let m = with_var("x_c", |v| v.variability = Variability::Tunable);
    rejects(&m, "x_c", "causality output with variability tunable");
}

#[test]
fn input_must_have_start() {
    let m = with_var("tau_R", |v| v.start = None);
    rejects(&m, "tau_R", "start value is required");
}

#[test]
fn input_has_no_initial() {
    let m = with_var("tau_R", |v| v.initial = Some(Initial::Exact));
    rejects(&m, "tau_R", "initial exact is not allowed");
}

#[test]
fn constant_output_cannot_be_calculated() {
    let m = with_var("x_0", |v| {
        v.variability = Variability::Constant;
        v.initial = Some(Initial::Calculated);
        v.start = None;
    });
    rejects(&m, "x_0", "initial calculated is not allowed");
}

#[test]
fn parameter_cannot_be_approx() {
    let m = with_var("gear_w", |v| v.initial = Some(Initial::Approx));
    rejects(&m, "gear_w", "initial approx is not allowed");
}

#[test]
fn exact_requires_start() {
    let m = with_var("x_0", |v| v.start = None);
    rejects(&m, "x_0", "start value is required");
}

#[test]
fn calculated_forbids_start() {
    let m = with_var("x_c", |v| v.start = Some(Start::Real(0.0)));
    rejects(&m, "x_c", "calculated variable cannot have a start value");
    let m = with_var("m_total", |v| v.start = Some(Start::Real(1.0)));
    rejects(
        &m,
        "m_total",
        "calculated variable cannot have a start value",
    );
}

#[test]
fn independent_has_no_start() {
    let m = with_var("time", |v| v.start = Some(Start::Real(0.0)));
    rejects(&m, "time", "independent variable cannot have a start value");
}

#[test]
fn independent_is_unique_continuous_real() {
    let mut m = sample();
    m.variables.push(
        VarDecl::new(
            "t2",
            VarType::Real,
            Causality::Independent,
            Variability::Continuous,
            "",
        )
        .at(500),
    );
    rejects(&m, "", "more than one independent variable");
    let m = with_var("time", |v| v.variability = Variability::Discrete);
    rejects(
        &m,
        "time",
        "causality independent with variability discrete",
    );
}

#[test]
fn only_reals_are_continuous() {
    let m = with_var("count_R", |v| v.variability = Variability::Continuous);
    rejects(
        &m,
        "count_R",
        "variable of type Integer cannot be continuous",
    );
}

#[test]
fn output_deps_must_be_inputs() {
    let m = with_var("x_c", |v| v.output_deps = Some(&["m_w"]));
    rejects(&m, "x_c", "output dependency `m_w`");
    let m = with_var("x_c", |v| v.output_deps = Some(&["no_such"]));
    rejects(&m, "x_c", "`no_such` does not exist");
    let m = with_var("x_c", |v| v.output_deps = Some(&["tau_R", "tau_R"]));
    rejects(&m, "x_c", "listed twice");
}

#[test]
fn output_deps_only_on_outputs() {
    let m = with_var("m_w", |v| v.output_deps = Some(&[]));
    rejects(&m, "m_w", "not an output");
}

#[test]
fn initial_deps_must_be_knowns() {
    // x_c is calculated during initialization, so not a known.
    let m = with_var("kinetic_energy", |v| v.initial_deps = Some(&["x_c"]));
    rejects(&m, "kinetic_energy", "initial dependency `x_c`");
    let m = with_var("kinetic_energy", |v| v.initial_deps = Some(&["ghost"]));
    rejects(&m, "kinetic_energy", "`ghost` does not exist");
}

#[test]
fn initial_deps_only_on_initial_unknowns() {
    let m = with_var("x_0", |v| v.initial_deps = Some(&["m_w"]));
    rejects(&m, "x_0", "not an initial unknown");
}

#[test]
fn min_not_above_max() {
    let m = with_var("Kp", |v| v.min = Some(2e6));
    rejects(&m, "Kp", "greater than max");
}

#[test]
fn start_within_bounds() {
    let m = with_var("m_w", |v| v.start = Some(Start::Real(-0.1)));
    rejects(&m, "m_w", "start -0.1 is outside");
    let m = with_var("encoder_lines", |v| v.start = Some(Start::Integer(200_000)));
    rejects(&m, "encoder_lines", "start 200000 is outside");
}

#[test]
fn integer_bounds_are_integers() {
    let m = with_var("encoder_lines", |v| v.min = Some(0.5));
    rejects(&m, "encoder_lines", "min 0.5 is not a 32-bit integer");
    let m = with_var("encoder_lines", |v| v.max = Some(1e10));
    rejects(&m, "encoder_lines", "is not a 32-bit integer");
}

#[test]
fn bounds_only_on_numbers() {
    let m = with_var("limit_torque", |v| v.max = Some(1.0));
    rejects(&m, "limit_torque", "min/max on a variable of type Boolean");
}

#[test]
fn reals_must_be_finite() {
    let m = with_var("m_w", |v| v.start = Some(Start::Real(f64::NAN)));
    rejects(&m, "m_w", "start value is not finite");
    let m = with_var("Kp", |v| v.max = Some(f64::INFINITY));
    rejects(&m, "Kp", "max is not finite");
    let mut m = sample();
    m.default_experiment.tolerance = Some(f64::NAN);
    rejects(&m, "", "tolerance is not finite");
    let mut m = sample();
    m.units[0].factor = f64::INFINITY;
    rejects(&m, "", "factor must be finite");
}

#[test]
fn names_are_structured() {
    let m = with_var("x_c", |v| v.name = "x c");
    rejects(&m, "x c", "structured");
    let m = with_var("x_c", |v| v.name = "");
    rejects(&m, "``", "structured");
}

#[test]
fn model_identifier_is_a_c_identifier() {
    let mut m = sample();
    m.model_identifier = "Nhwmm-Plant";
    rejects(&m, "Nhwmm-Plant", "not a C identifier");
}

#[test]
fn default_experiment_is_sane() {
    let mut m = sample();
    m.default_experiment.stop_time = 0.0;
    rejects(&m, "", "startTime must be before stopTime");
    let mut m = sample();
    m.default_experiment.step_size = 0.0;
    rejects(&m, "", "stepSize must be positive");
}

#[test]
fn units_and_log_categories_are_unique() {
    let mut m = sample();
    m.units.push(UnitDef::si("N", 1, 1, -2, 0, 0));
    rejects(&m, "`N`", "defined twice");
    let mut m = sample();
    m.log_categories.push(("logAll", "again"));
    rejects(&m, "logAll", "declared twice");
}

#[test]
fn needs_at_least_one_variable() {
    let mut m = sample();
    m.variables.clear();
    rejects(&m, "", "no variables");
}

#[test]
fn invalid_model_yields_no_xml() {
    let m = with_var("tau_R", |v| v.start = None);
    match m.to_xml() {
        Err(Error::Invalid(errs)) => assert!(errs.iter().any(|e| e.contains("tau_R"))),
        other => panic!("expected Error::Invalid, got {other:?}"),
    }
    assert!(matches!(m.guid(), Err(Error::Invalid(_))));
}
