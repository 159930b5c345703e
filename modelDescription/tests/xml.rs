//! `ModelInfo::to_xml` read back by rust-fmi's `fmi-schema` (an independent FMI 2.0 reader)
//! and by the writer's own serde model (`schema`) for the attributes `fmi-schema` does not
//! keep; GUID rules.
//!
//! Set `MODEL_DESCRIPTION_DUMP=<path>` to write the sample's XML there (for XSD checks).

mod common;

use std::str::FromStr;

use common::{sample, with_var};
use fmi_schema::fmi2::{Fmi2ModelDescription, ScalarVariableElement};
use model_description::schema::Document;
use model_description::{
    Capabilities, DefaultExperiment, Initial, ModelInfo, Start, VarDecl, VarType,
};

fn parse(xml: &str) -> Fmi2ModelDescription {
    Fmi2ModelDescription::from_str(xml).unwrap_or_else(|e| panic!("fmi-schema: {e}\n{xml}"))
}

/// What fmi-schema drops: `unit`, `min`, `max`, String `start`, and whether `dependencies`
/// is absent or empty.
fn raw(xml: &str) -> Document {
    Document::from_xml(xml).expect("raw parse")
}

/// 1-based indices of `names`, ascending, space separated: the expected `dependencies`.
fn expected_deps(m: &ModelInfo, names: &[&str]) -> String {
    let mut idx: Vec<u32> = names.iter().map(|n| m.index_of(n).unwrap()).collect();
    idx.sort_unstable();
    idx.iter().map(u32::to_string).collect::<Vec<_>>().join(" ")
}

#[test]
fn header_and_co_simulation_read_back() {
    let m = sample();
    let xml = m.to_xml().unwrap();
    if let Some(path) = std::env::var_os("MODEL_DESCRIPTION_DUMP") {
        std::fs::write(path, &xml).unwrap();
    }
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription"));
    let md = parse(&xml);
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "Sample");
    assert_eq!(md.guid, m.guid().unwrap());
    assert_eq!(md.description.as_deref(), Some(m.description));
    assert_eq!(md.author.as_deref(), Some("nhwmm-fmi tests"));
    assert_eq!(md.version.as_deref(), Some(env!("CARGO_PKG_VERSION")));
    assert_eq!(
        md.generation_tool.as_deref(),
        Some(model_description::GENERATION_TOOL)
    );
    assert!(md
        .generation_tool
        .as_deref()
        .unwrap()
        .starts_with("nhwmm-fmi "));
    assert_eq!(md.generation_date_and_time, None);
    assert_eq!(md.variable_naming_convention.as_deref(), Some("structured"));
    assert_eq!(md.number_of_event_indicators, Some(0));
    assert!(md.model_exchange.is_none());

    let cs = md.co_simulation.expect("CoSimulation");
    assert_eq!(cs.model_identifier, "Sample");
    assert_eq!(cs.can_handle_variable_communication_step_size, Some(true));
    assert_eq!(cs.can_not_use_memory_management_functions, Some(true));
    assert_eq!(cs.needs_execution_tool, Some(false));
    assert_eq!(cs.can_interpolate_inputs, Some(false));
    assert_eq!(cs.max_output_derivative_order, Some(0));
    assert_eq!(cs.can_run_asynchronuously, Some(false));
    assert_eq!(cs.can_be_instantiated_only_once_per_process, Some(false));
    assert_eq!(cs.can_get_and_set_fmu_state, Some(false));
    assert_eq!(cs.can_serialize_fmu_state, Some(false));
    assert_eq!(cs.provides_directional_derivative, Some(false));

    let de = md.default_experiment.expect("DefaultExperiment");
    assert_eq!(
        (de.start_time, de.stop_time, de.tolerance, de.step_size),
        (Some(0.0), Some(20.0), Some(1e-6), Some(1e-3))
    );
    let cats: Vec<_> = md.log_categories.expect("LogCategories").categories;
    assert_eq!(cats.len(), m.log_categories.len());
    for (c, (name, desc)) in cats.iter().zip(&m.log_categories) {
        assert_eq!(
            (c.name.as_str(), c.description.as_deref()),
            (*name, Some(*desc))
        );
    }
}

#[test]
fn units_read_back() {
    let mut m = sample();
    m.units.push(
        model_description::UnitDef::si("deg", 0, 0, 0, 0, 1).scaled(std::f64::consts::PI / 180.0),
    );
    let md = parse(&m.to_xml().unwrap());
    let units = md.unit_definitions.expect("UnitDefinitions").units;
    assert_eq!(units.len(), m.units.len());
    let nz = |e: i32| (e != 0).then_some(e);
    for (u, d) in units.iter().zip(&m.units) {
        assert_eq!(u.name, d.name);
        let b = u.base_unit.as_ref().expect("BaseUnit");
        assert_eq!(
            (b.kg, b.m, b.s, b.a, b.rad, b.k, b.mol, b.cd, b.offset),
            (
                nz(d.kg),
                nz(d.m),
                nz(d.s),
                nz(d.a),
                nz(d.rad),
                None,
                None,
                None,
                None
            ),
            "{}",
            d.name
        );
        assert_eq!(
            b.factor,
            (d.factor != 1.0).then_some(d.factor),
            "{}",
            d.name
        );
    }
}

#[test]
fn variables_read_back() {
    let m = sample();
    let xml = m.to_xml().unwrap();
    let md = parse(&xml);
    let raw = raw(&xml);
    let vars = &md.model_variables.variables;
    assert_eq!(vars.len(), m.variables.len());
    assert_eq!(raw.model_variables.variables.len(), m.variables.len());
    for ((sv, rv), d) in vars
        .iter()
        .zip(&raw.model_variables.variables)
        .zip(&m.variables)
    {
        assert_eq!(sv.name, d.name);
        assert_eq!(sv.value_reference, d.vr);
        assert_eq!(sv.description.as_deref(), Some(d.description));
        assert_eq!(sv.causality.to_string(), d.causality.as_str(), "{}", d.name);
        assert_eq!(
            sv.variability.map(|v| v.to_string()).as_deref(),
            Some(d.variability.as_str()),
            "{}",
            d.name
        );
        assert_eq!(
            sv.initial.as_ref().map(ToString::to_string).as_deref(),
            d.initial.map(Initial::as_str),
            "{}",
            d.name
        );
        match (&sv.elem, d.ty) {
            (ScalarVariableElement::Real(r), VarType::Real) => {
                let want = match d.start {
                    Some(Start::Real(x)) => Some(x.to_bits()),
                    _ => None,
                };
                assert_eq!(
                    r.start.map(f64::to_bits),
                    want,
                    "{} start must round-trip",
                    d.name
                );
                let t = rv.real.as_ref().unwrap();
                assert_eq!(t.unit.as_deref(), d.unit, "{}", d.name);
                let bound = |s: &Option<String>| s.as_ref().map(|s| s.parse::<f64>().unwrap());
                assert_eq!((bound(&t.min), bound(&t.max)), (d.min, d.max), "{}", d.name);
            }
            (ScalarVariableElement::Integer(i), VarType::Integer) => {
                let want = match d.start {
                    Some(Start::Integer(x)) => Some(x),
                    _ => None,
                };
                assert_eq!(i.start, want, "{}", d.name);
                let t = rv.integer.as_ref().unwrap();
                let bound =
                    |s: &Option<String>| s.as_ref().map(|s| f64::from(s.parse::<i32>().unwrap()));
                assert_eq!((bound(&t.min), bound(&t.max)), (d.min, d.max), "{}", d.name);
            }
            (ScalarVariableElement::Boolean(b), VarType::Boolean) => {
                let want = match d.start {
                    Some(Start::Boolean(x)) => Some(x),
                    _ => None,
                };
                assert_eq!(b.start, want, "{}", d.name);
            }
            (ScalarVariableElement::String, VarType::String) => {
                let want = match d.start {
                    Some(Start::String(s)) => Some(s),
                    _ => None,
                };
                let t = rv.string.as_ref().unwrap();
                assert_eq!(t.start.as_deref(), want, "{} (escaping)", d.name);
            }
            (e, ty) => panic!("{}: element {e:?} for type {ty}", d.name),
        }
    }
}

#[test]
fn model_structure_read_back() {
    let m = sample();
    let xml = m.to_xml().unwrap();
    let ms = parse(&xml).model_structure;
    let raw = raw(&xml).model_structure;

    // Outputs: every output, in order, 1-based index, dependencies written exactly as declared.
    let outputs: Vec<&VarDecl> = m.outputs().collect();
    assert_eq!(ms.outputs.unknowns.len(), outputs.len());
    let raw_outputs = raw.outputs.expect("Outputs").unknowns;
    for ((u, r), d) in ms.outputs.unknowns.iter().zip(&raw_outputs).zip(&outputs) {
        assert_eq!(Some(u.index), m.index_of(d.name));
        assert_eq!(r.index, u.index);
        let deps = d.output_deps.map(|names| expected_deps(&m, names));
        assert_eq!(r.dependencies, deps, "{}", d.name);
    }
    // x_c has no direct feedthrough (dependencies=""), dtheta_R depends on tau_R and F_x.
    let at = |name: &str| {
        let i = m.index_of(name).unwrap();
        raw_outputs.iter().find(|u| u.index == i).unwrap()
    };
    assert_eq!(at("x_c").dependencies.as_deref(), Some(""));
    let dtheta = ms
        .outputs
        .unknowns
        .iter()
        .find(|u| Some(u.index) == m.index_of("dtheta_R"));
    assert_eq!(
        dtheta.unwrap().dependencies,
        vec![m.index_of("tau_R").unwrap(), m.index_of("F_x").unwrap()]
    );

    // InitialUnknowns: calculated outputs and calculated parameters, not x_0 (initial exact).
    let names: Vec<&str> = ms
        .initial_unknowns
        .unknowns
        .iter()
        .map(|u| m.variables[u.index as usize - 1].name)
        .collect();
    assert_eq!(
        names,
        [
            "x_c",
            "dtheta_R",
            "kinetic_energy",
            "count_R",
            "limited",
            "m_total"
        ]
    );
    let raw_init = raw.initial_unknowns.expect("InitialUnknowns").unknowns;
    for r in &raw_init {
        let d = &m.variables[r.index as usize - 1];
        let deps = d.initial_deps.map(|names| expected_deps(&m, names));
        assert_eq!(r.dependencies, deps, "{}", d.name);
    }
    let ke = ms
        .initial_unknowns
        .unknowns
        .iter()
        .find(|u| Some(u.index) == m.index_of("kinetic_energy"))
        .unwrap();
    assert!(ke.dependencies.windows(2).all(|w| w[0] < w[1]), "ascending");
}

/// A model with nothing optional to list must not write elements the XSD rejects empty.
#[test]
fn empty_optional_elements_are_omitted() {
    let mut m = ModelInfo::new(
        "Bare",
        "",
        vec![VarDecl::parameter_integer("n", 1, "A number")],
    );
    m.units.clear();
    m.log_categories.clear();
    let xml = m.to_xml().unwrap();
    for tag in [
        "<UnitDefinitions",
        "<LogCategories",
        "<Outputs",
        "<InitialUnknowns",
        "description=\"\"",
        "author=",
    ] {
        assert!(!xml.contains(tag), "{tag} in\n{xml}");
    }
    assert!(xml.contains("<ModelStructure/>"), "{xml}");
    let md = parse(&xml);
    assert_eq!(md.model_variables.variables.len(), 1);
    assert!(md.unit_definitions.is_none() && md.log_categories.is_none());
}

#[test]
fn output_with_omitted_dependencies_writes_none() {
    let m = with_var("x_c", |v| v.output_deps = None);
    let raw = raw(&m.to_xml().unwrap());
    let i = m.index_of("x_c").unwrap();
    let u = raw.model_structure.outputs.unwrap().unknowns;
    assert_eq!(u.iter().find(|u| u.index == i).unwrap().dependencies, None);
}

#[test]
fn booleans_and_reals_are_spelled_for_xsd() {
    let xml = sample().to_xml().unwrap();
    assert!(xml.contains("canHandleVariableCommunicationStepSize=\"true\""));
    assert!(xml.contains("<Boolean start=\"false\"/>"), "{xml}");
    assert!(xml.contains("<Real unit=\"N.m\" start=\"0\"/>"), "{xml}");
    assert!(xml.contains("start=\"1e-300\""), "{xml}");
    assert!(xml.contains("start=\"0.30000000000000004\""), "{xml}");
}

#[test]
fn xml_is_deterministic() {
    assert_eq!(sample().to_xml().unwrap(), sample().to_xml().unwrap());
}

#[test]
fn guid_is_a_braced_v5_uuid_written_into_the_xml() {
    let m = sample();
    let g = m.guid().unwrap();
    assert_eq!(g.len(), 38);
    assert!(g.starts_with('{') && g.ends_with('}'));
    let inner = &g[1..37];
    let u = uuid::Uuid::parse_str(inner).unwrap();
    assert_eq!(u.get_version_num(), 5);
    assert_eq!(inner, u.hyphenated().to_string());
    assert!(m.to_xml().unwrap().contains(&format!("guid=\"{g}\"")));
}

#[test]
fn same_content_same_guid() {
    let a = sample();
    let b = sample();
    assert_eq!(a.guid().unwrap(), b.guid().unwrap());
    assert_eq!(a.guid().unwrap(), a.clone().guid().unwrap());
}

#[test]
fn any_change_changes_guid() {
    let base = sample().guid().unwrap();
    let mut changed: Vec<(&str, ModelInfo)> = vec![
        (
            "start",
            with_var("m_w", |v| v.start = Some(Start::Real(0.16))),
        ),
        (
            "description",
            with_var("m_w", |v| v.description = "Mass of a wheel"),
        ),
        ("unit", with_var("F_x", |v| v.unit = Some("N.m"))),
        ("vr", with_var("F_x", |v| v.vr = 100)),
        (
            "initial",
            with_var("x_0", |v| v.initial = Some(Initial::Approx)),
        ),
        ("tunable", with_var("gear_w", |v| *v = v.tunable())),
        ("output deps", with_var("x_c", |v| v.output_deps = None)),
        (
            "initial deps",
            with_var("m_total", |v| v.initial_deps = None),
        ),
        ("max", with_var("m_w", |v| v.max = Some(1.0))),
    ];
    let mut m = sample();
    m.variables.swap(1, 2);
    changed.push(("order", m));
    let mut m = sample();
    m.capabilities = Capabilities::default();
    changed.push(("capabilities", m));
    let mut m = sample();
    m.default_experiment = DefaultExperiment {
        stop_time: 21.0,
        ..m.default_experiment
    };
    changed.push(("experiment", m));
    let mut m = sample();
    m.model_name = "Sample2";
    changed.push(("model name", m));
    let mut m = sample();
    m.units.pop();
    changed.push(("units", m));

    let mut seen = std::collections::HashSet::from([base.clone()]);
    for (what, m) in changed {
        let g = m.guid().unwrap_or_else(|e| panic!("{what}: {e}"));
        assert!(seen.insert(g), "changing {what} did not change the GUID");
    }
}
