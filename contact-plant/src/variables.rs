//! The interface of NhwmmContactPlant, declared once: NhwmmPlant's whole interface
//! (its table `nhwmm_plant::variables::Var` and the robot's physical parameters of
//! `fmu_common`, reused, not copied: same names, units, defaults and value
//! references), then the contact table [`ContactVar`] below.
//!
//! One variable of NhwmmPlant changes meaning: `max_substep` is MuJoCo's time step
//! here (its default 0.1 ms, docs/contact.md).

use crate::mjcf::Contact;
use model_description::{ModelInfo, VarDecl};
pub use nhwmm_plant::variables::Var;

/// The default MuJoCo time step: 0.1 ms (docs/contact.md §2: with `solref`'s time
/// constant at twice the step, the contact follows the ideal plant to tens of µm).
pub const DEFAULT_STEP: f64 = 1e-4;

/// How many variables NhwmmPlant declares: the contact table starts here.
pub const PLANT_VARIABLES: u32 =
    nhwmm_plant::variables::FIRST_PARAMETER + nhwmm_robot::params::PARAMETERS.len() as u32;

fmi_layer::variables! {
    pub enum ContactVar: PLANT_VARIABLES {
        // contact parameters (docs/contact.md §1), with their ranges
        mu = parameter_real("", Contact::default().mu, "Wheel-ground Coulomb friction coefficient (elliptic cone); refused below 0").with_min(0.0).with_max(100.0),
        solref_timeconst = parameter_real("s", 2.0 * DEFAULT_STEP, "Contact stiffness as MuJoCo solref[0]: the time constant of the contact's mass-spring-damper; at least 2 max_substep (MuJoCo's stability limit), refused at 0").with_min(0.0).with_max(10.0),
        solref_dampratio = parameter_real("", 1.0, "Contact damping as MuJoCo solref[1]: damping ratio (1 = critical)").with_min(0.0).with_max(100.0),
        solimp_dmin = parameter_real("", 0.9, "MuJoCo solimp[0]: constraint impedance at zero penetration, in (0, 1)").with_min(0.0).with_max(1.0),
        solimp_dmax = parameter_real("", 0.95, "MuJoCo solimp[1]: constraint impedance at solimp_width penetration, in [solimp_dmin, 1)").with_min(0.0).with_max(1.0),
        solimp_width = parameter_real("m", 0.001, "MuJoCo solimp[2]: penetration over which the impedance goes from solimp_dmin to solimp_dmax").with_min(0.0).with_max(1.0),
        caster_x = parameter_real("m", Contact::default().caster[0], "Caster ball centre ahead of the base CM (chassis frame)").with_min(-5.0).with_max(5.0),
        caster_y = parameter_real("m", Contact::default().caster[1], "Caster ball centre left of the base CM (chassis frame)").with_min(-5.0).with_max(5.0),
        caster_r = parameter_real("m", 0.025, "Caster ball radius").with_min(0.001).with_max(2.0),
        caster_rr = parameter_real("", 0.0, "Caster rolling resistance: horizontal drag force per newton of caster load, against the caster's ground-plane motion").with_min(0.0).with_max(10.0),
        g = parameter_real("m/s2", Contact::default().g, "Gravity, world -z (the wheels' and caster's loads; the planar motion does no work against it)").with_min(0.0).with_max(1e3),
        slip_tol = parameter_real("m/s", 0.01, "Slip speed above which a wheel counts as slipping (output slipping)").with_min(0.0).with_max(1e3),

        // contact outputs at the communication point
        slip_R = output_real("m/s", "Right wheel slip speed: horizontal speed of the wheel's material point at its ground contact"),
        slip_L = output_real("m/s", "Left wheel slip speed: horizontal speed of the wheel's material point at its ground contact"),
        N_R = output_real("N", "Right wheel normal force from the ground"),
        N_L = output_real("N", "Left wheel normal force from the ground"),
        N_caster = output_real("N", "Caster normal force from the ground"),
        F_caster = output_real("N", "Caster rolling-resistance force (horizontal, against the caster's motion): caster_rr N_caster when it moves"),
        slipping = output_boolean("Whether a wheel slips: slip_R or slip_L above slip_tol"),
    }
}

pub use nhwmm_plant::variables::FIRST_PARAMETER;

/// The ranges `[min, max]` this FMU declares for the robot's parameters, where the
/// shared declaration (`fmu_common`, also NhwmmPlant's and NhwmmController's, which
/// keep theirs) has none or only `min = 0`: a wheeled mobile manipulator a person can
/// build, with room around Table I (r = 0.0508 m, b = 0.182 m, m_c = 17.25 kg); the
/// contact parameters declare theirs in [`ContactVar`]. Outside them MuJoCo's geometry
/// overflows (a caster or wheel radius of 1e200 m made MuJoCo end the host process:
/// "mju_makeFrame: xaxis of contact frame undefined"). Refused at `fmi2SetReal`, in
/// restored FMU states, and by [`crate::plant`]'s checks before MuJoCo is built.
/// `min = 0` keeps its meaning where `Params::validate` refuses 0 itself (a radius, a
/// length).
#[rustfmt::skip]
pub const ROBOT_RANGES: [(&str, f64, f64); 20] = [
    ("m_w", 0.0, 1e3), ("m_c", 0.0, 1e4), ("m_1", 0.0, 1e3), ("m_2", 0.0, 1e3),
    ("I_w", 0.0, 1e2), ("I_c", 0.0, 1e4), ("I_1", 0.0, 1e3), ("I_2", 0.0, 1e3), ("I_m", 0.0, 1e2),
    ("b", 0.005, 5.0), ("r", 0.005, 2.0), ("d", -5.0, 5.0), ("L_a", -5.0, 5.0),
    ("L_1", 0.005, 10.0), ("L_2", 0.005, 10.0), ("l_c1", -10.0, 10.0), ("l_c2", -10.0, 10.0),
    ("c_w", 0.0, 1e3), ("c_1", 0.0, 1e3), ("c_2", 0.0, 1e3),
];

/// The shortest `max_substep` [s] (MuJoCo's time step): as NhwmmPlant's
/// `max_substep`. A communication step shorter than it is taken as one MuJoCo step
/// of its length (docs/contact.md §1 "Stepping").
pub const MIN_STEP: f64 = nhwmm_plant::variables::MIN_SUBSTEP;

/// The whole declaration of NhwmmContactPlant.
pub fn model_info() -> ModelInfo {
    let mut variables = Var::declarations();
    variables[Var::max_substep.vr() as usize] = VarDecl::parameter_real(
        "max_substep",
        "s",
        DEFAULT_STEP,
        "MuJoCo time step (the longest): a communication step is split into equal steps no longer than this (a shorter step is one MuJoCo step of its length); at most the default communication step",
    )
    .with_min(MIN_STEP)
    .with_max(nhwmm_robot::cases::STEP);
    variables.extend(fmu_common::parameter_declarations().into_iter().map(|d| {
        match ROBOT_RANGES.iter().find(|(name, ..)| *name == d.name) {
            Some(&(_, min, max)) => d.with_min(min).with_max(max),
            None => d,
        }
    }));
    variables.extend(ContactVar::declarations());
    fmu_common::model_info(
        "NhwmmContactPlant",
        "Nonholonomic wheeled mobile manipulator on contact physics (MuJoCo 3.17.0): NhwmmPlant's interface, the wheels touch the ground through frictional contacts and may slip, a caster carries the base",
        variables,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_range_is_declared_and_holds_its_default() {
        let info = model_info();
        for (name, min, max) in ROBOT_RANGES {
            let d = info.variables.iter().find(|d| d.name == name).unwrap();
            assert_eq!((d.min, d.max), (Some(min), Some(max)), "{name}");
        }
        for d in ContactVar::declarations() {
            if d.causality == model_description::Causality::Parameter {
                assert!(
                    d.min.is_some() && d.max.is_some(),
                    "{} has no range",
                    d.name
                );
            }
        }
        for d in &info.variables {
            if let (Some(min), Some(max), Some(model_description::Start::Real(start))) =
                (d.min, d.max, d.start)
            {
                assert!((min..=max).contains(&start), "{} = {start}", d.name);
            }
        }
    }

    #[test]
    fn declaration_is_valid_and_handles_match_positions() {
        let info = model_info();
        Var::check_declaration(&info).unwrap();
        ContactVar::check_declaration(&info).unwrap();
    }

    #[test]
    fn every_plant_variable_keeps_its_name_and_reference() {
        let ours = model_info();
        let plant = nhwmm_plant::variables::model_info();
        // NhwmmPlant's Co-Simulation interface (its derivatives are Model Exchange's)
        for d in plant.variables.iter().filter(|d| d.derivative.is_none()) {
            let o = ours.variables.iter().find(|o| o.name == d.name).unwrap();
            assert_eq!(
                (o.vr, o.causality, o.unit),
                (d.vr, d.causality, d.unit),
                "{}",
                d.name
            );
        }
    }
}
