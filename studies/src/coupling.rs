//! Which FMU feeds which: the step order, the timing and the connections of the
//! three topologies, as data, so that `nhwmm run` ([`crate::master`], on
//! nhwmm-cosim, through [`Boards::wire`]) and the SSP packages ([`crate::ssp`]) wire
//! the FMUs identically (docs/model.md §2, hw-gateway/README.md "Timing").

use nhwmm_cosim::{SlaveId, System, Timing};
use serde::Serialize;

/// Which plant FMU plays [`Role::Plant`] (`nhwmm run --plant`): both have the same
/// inputs, outputs and parameters of docs/model.md, so the connections are the same.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Plant {
    /// NhwmmPlant: the ideal model (the nonholonomic constraints hold exactly).
    #[default]
    Ideal,
    /// NhwmmContactPlant: MuJoCo, wheels on frictional contacts, a caster; adds
    /// contact parameters (`mu`, ...) and outputs (slip, normal forces, `slipping`).
    Contact,
}

impl Plant {
    /// Both plants.
    pub const ALL: [Self; 2] = [Self::Ideal, Self::Contact];

    /// The model identifier (also its instance name and CSV-column prefix).
    pub fn id(self) -> &'static str {
        match self {
            Self::Ideal => "NhwmmPlant",
            Self::Contact => "NhwmmContactPlant",
        }
    }

    /// The name on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ideal => "ideal",
            Self::Contact => "contact",
        }
    }

    /// The plant whose columns (`<Id>.x_c`) a recording has, if any: `has` tells
    /// whether a column exists.
    pub fn of_columns(has: impl Fn(&str) -> bool) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|p| has(&format!("{}.x_c", p.id())))
    }
}

/// One of the three FMUs of a run; its model identifier ([`Role::id`], which for the
/// plant depends on the [`Plant`] in the run) is also its instance, component and
/// CSV-column prefix (`NhwmmPlant.x_c`, as fmpy names SSP results).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum Role {
    /// NhwmmController
    Controller,
    /// NhwmmGateway (the boards)
    Gateway,
    /// NhwmmPlant or NhwmmContactPlant (the robot)
    Plant,
}

impl Role {
    /// The model identifier of the role's FMU when `plant` plays the plant.
    pub fn id(self, plant: Plant) -> &'static str {
        match self {
            Self::Controller => "NhwmmController",
            Self::Gateway => "NhwmmGateway",
            Self::Plant => plant.id(),
        }
    }

    /// The role of a model identifier in a run with `plant` (so `NhwmmPlant` is no
    /// role of a run on the contact plant).
    pub fn from_id(id: &str, plant: Plant) -> Option<Self> {
        [Self::Controller, Self::Gateway, Self::Plant]
            .into_iter()
            .find(|r| r.id(plant) == id)
    }

    /// Plant outputs after `fmi2DoStep(t_k, h)` are the state at `t_{k+1}`; the
    /// controller's and the gateway's are sampled at `t_k` and held over the step.
    pub fn timing(self) -> Timing {
        match self {
            Self::Plant => Timing::Continuous,
            Self::Controller | Self::Gateway => Timing::Sampled,
        }
    }
}

/// `from.output -> to.input`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Connection {
    /// the FMU whose output it is
    pub from: Role,
    /// the output variable
    pub output: &'static str,
    /// the FMU whose input it sets
    pub to: Role,
    /// the input variable
    pub input: &'static str,
}

const fn c(from: Role, output: &'static str, to: Role, input: &'static str) -> Connection {
    Connection {
        from,
        output,
        to,
        input,
    }
}

/// The encoder angles, as plant outputs and as controller/gateway inputs.
pub const ANGLES: [&str; 4] = ["theta_R", "theta_L", "q_1", "q_2"];
/// What ideal sensing adds: rates and pose (used with `rate_source = pose_source = 1`).
pub const IDEAL_SENSORS: [&str; 7] = ["dtheta_R", "dtheta_L", "dq_1", "dq_2", "x_c", "y_c", "phi"];
/// The actuator torques, as plant inputs.
pub const TORQUES: [&str; 4] = ["tau_R", "tau_L", "tau_1", "tau_2"];
const COMMANDS: [&str; 4] = ["tau_R_cmd", "tau_L_cmd", "tau_1_cmd", "tau_2_cmd"];
const ENCODERS: [&str; 4] = ["theta_R_enc", "theta_L_enc", "q_1_enc", "q_2_enc"];

/// How the controller reaches the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Boards {
    /// Virtual prototype: controller <-> plant directly (exact angles, torques).
    Ideal,
    /// HIL in co-simulation: controller -> gateway (emulated boards) -> plant.
    Emulated,
    /// Hardware execution: controller -> gateway (mode 1) -> byte link -> the board
    /// emulator process (its own robot physics, real time); no plant FMU.
    Link,
}

impl Boards {
    /// The name on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ideal => "ideal",
            Self::Emulated => "emulated",
            Self::Link => "link",
        }
    }

    /// The FMUs, in the order the master steps them in each communication step.
    pub fn step_order(self) -> &'static [Role] {
        match self {
            Self::Ideal => &[Role::Controller, Role::Plant],
            Self::Emulated => &[Role::Controller, Role::Gateway, Role::Plant],
            Self::Link => &[Role::Controller, Role::Gateway],
        }
    }

    /// Every connection. The ideal topology always wires the rates and the pose too
    /// (the controller reads them only with `rate_source`/`pose_source` = 1); the
    /// boards deliver encoder angles only.
    pub fn connections(self) -> Vec<Connection> {
        use Role::*;
        let mut v = Vec::new();
        match self {
            Self::Ideal => {
                for n in ANGLES.iter().chain(&IDEAL_SENSORS) {
                    v.push(c(Plant, n, Controller, n));
                }
                for n in TORQUES {
                    v.push(c(Controller, n, Plant, n));
                }
            }
            Self::Emulated | Self::Link => {
                for (e, n) in ENCODERS.iter().zip(ANGLES) {
                    v.push(c(Gateway, e, Controller, n));
                }
                for (t, cmd) in TORQUES.iter().zip(COMMANDS) {
                    v.push(c(Controller, t, Gateway, cmd));
                }
                if self == Self::Emulated {
                    for n in ANGLES {
                        v.push(c(Plant, n, Gateway, n));
                    }
                    for n in TORQUES {
                        v.push(c(Gateway, n, Plant, n));
                    }
                }
            }
        }
        v
    }

    /// Makes [`Boards::connections`] in `system`, where `ids` gives each role's slave.
    pub fn wire(self, system: &mut System, ids: &[(Role, SlaveId)]) -> nhwmm_cosim::Result<()> {
        let id = |r: Role| {
            ids.iter()
                .find(|(x, _)| *x == r)
                .map(|(_, i)| *i)
                .ok_or_else(|| nhwmm_cosim::Error::Graph(format!("the {r:?} is not in the system")))
        };
        for x in self.connections() {
            system.connect(id(x.from)?, x.output, id(x.to)?, x.input)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_input_has_one_source_and_roles_are_stepped() {
        for b in [Boards::Ideal, Boards::Emulated, Boards::Link] {
            let cs = b.connections();
            for x in &cs {
                assert!(b.step_order().contains(&x.from) && b.step_order().contains(&x.to));
                let n = cs
                    .iter()
                    .filter(|y| y.to == x.to && y.input == x.input)
                    .count();
                assert_eq!(n, 1, "{b:?}: {} fed twice", x.input);
            }
        }
        assert_eq!(Boards::Ideal.connections().len(), 15);
        assert_eq!(Boards::Emulated.connections().len(), 16);
        assert_eq!(Boards::Link.connections().len(), 8);
    }

    #[test]
    fn the_plant_role_is_named_after_the_plant_in_the_run() {
        assert_eq!(Role::Plant.id(Plant::Ideal), "NhwmmPlant");
        assert_eq!(Role::Plant.id(Plant::Contact), "NhwmmContactPlant");
        assert_eq!(
            Role::from_id("NhwmmContactPlant", Plant::Contact),
            Some(Role::Plant)
        );
        assert_eq!(Role::from_id("NhwmmPlant", Plant::Contact), None);
        assert_eq!(Role::from_id("NhwmmContactPlant", Plant::Ideal), None);
        assert_eq!(
            Role::from_id("NhwmmGateway", Plant::Contact),
            Some(Role::Gateway)
        );
        let cols = ["time", "NhwmmContactPlant.x_c"];
        assert_eq!(
            Plant::of_columns(|c| cols.contains(&c)),
            Some(Plant::Contact)
        );
        assert_eq!(
            Plant::of_columns(|c| c == "NhwmmPlant.x_c"),
            Some(Plant::Ideal)
        );
        assert_eq!(Plant::of_columns(|c| c == "x_c"), None);
    }
}
