//! The paper's case studies (docs/model.md §3) as start values of the FMUs: which
//! parameters a master sets on the plant, the controller and the gateway for one
//! run (case x null-space controller x boards x sensing).

use crate::coupling::{Boards, Plant, Role};
use crate::error::{bail, Result};
use crate::fmu::Value;
use serde::Serialize;

pub use nhwmm_robot::cases::{CaseStudy, InitialPose, Pulse, STEP};

/// The longest communication step a run takes [s], 100 times the cases' 1 ms: the
/// 10 rad/s task dynamics (docs/model.md §4) turn by 1 rad per sample at it, far
/// past where a sampled controller approximates the continuous law.
pub const MAX_STEP: f64 = 0.1;

/// Checks a communication step `step` [s] for a run of `stop` s: positive, at most
/// [`MAX_STEP`], and a whole number of steps in `stop` (within 1e-9 of a step, as
/// `nhwmm_cosim::step_count` counts them). The message names both numbers.
pub fn check_step(step: f64, stop: f64) -> Result<()> {
    if !(step.is_finite() && step > 0.0) {
        bail!("the step {step} s must be a positive number of seconds");
    }
    if step > MAX_STEP {
        bail!("the step {step} s is longer than {MAX_STEP} s, the longest a run takes");
    }
    if nhwmm_cosim::step_count(stop, step).is_err() {
        bail!(
            "the step {step} s does not divide the stop time {stop} s into whole steps ({} steps)",
            stop / step
        );
    }
    Ok(())
}

/// A step in milliseconds as text: `1`, `2.5` (rounded to 1e-9 ms, so 3e-3 s
/// shows as `3`, not `3.0000000000000004`).
pub fn millis(step: f64) -> String {
    format!("{}", (step * 1e12).round() / 1e9)
}

/// A time in seconds as text, rounded to 1 ns (the FMUs' messages print times so):
/// `0.009` for the communication point `9 x 0.001` (`0.009000000000000001`).
pub use fmi_layer::logger::seconds;

/// `text` with every character but `[A-Za-z0-9._+-]` replaced by `_`: a file name
/// on any file system (no `:`, `/`, spaces).
pub fn file_safe(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._+-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// One case study of docs/model.md §3 (the table is `nhwmm_robot::cases`): only
/// [`Case::of`] makes one, so every `Case` is a row of the table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Case(&'static CaseStudy);

impl Case {
    /// Case `index` of the table; an error for an unknown index.
    pub fn of(index: i32) -> Result<Self> {
        let Some(c) = nhwmm_robot::cases::case(index) else {
            bail!("case {index} is unknown: the paper's cases are 1, 2 and 3")
        };
        Ok(Self(c))
    }

    /// 1, 2 or 3 (the controller's `case` parameter).
    pub fn index(&self) -> i32 {
        self.0.index
    }

    /// Its stop time [s].
    pub fn stop(&self) -> f64 {
        self.0.stop
    }

    /// The robot's initial pose.
    pub fn pose(&self) -> &'static InitialPose {
        &self.0.pose
    }

    /// Case 2's torque pulse.
    pub fn disturbance(&self) -> Option<Pulse> {
        self.0.disturbance
    }

    /// The desired trajectories of docs/model.md §3.1, (end-effector, look-ahead) at `t`, for the
    /// checks of the controller's `x_e_d`, `x_a_d` outputs.
    pub fn desired(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        let r = self.0.reference(t);
        (r.end_effector.pos.into(), r.look_ahead.pos.into())
    }
}

/// The null-space controller (`null_space`): the controller's
/// [`nhwmm_controller::config::NullSpace`], which holds the codes, under the names of
/// the command line and the file names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum NullSpace {
    /// kinematic (23), backstepped rate servo
    Kinematic,
    /// dynamic (Sarkar-Yun-Kumar input-output linearization)
    Dynamic,
}

impl NullSpace {
    /// Both laws, in the order of their codes.
    pub const ALL: [Self; 2] = [Self::Kinematic, Self::Dynamic];

    /// The controller's own value of this law.
    fn controller(self) -> nhwmm_controller::config::NullSpace {
        match self {
            Self::Kinematic => nhwmm_controller::config::NullSpace::Kinematic,
            Self::Dynamic => nhwmm_controller::config::NullSpace::Dynamic,
        }
    }

    /// The value of the controller's `null_space` parameter.
    pub fn index(self) -> i32 {
        self.controller().code()
    }

    /// The law whose `null_space` value is `code`.
    pub fn from_index(code: i32) -> Option<Self> {
        Self::ALL.into_iter().find(|n| n.index() == code)
    }

    /// The name on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Self::Kinematic => "kinematic",
            Self::Dynamic => "dynamic",
        }
    }
}

/// Where the controller's pose and rates come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Sensing {
    /// `pose_source = rate_source = 1`: the plant's true pose and rates.
    Ideal,
    /// `pose_source = rate_source = 0`: odometry and rates from the encoder angles
    /// (all the boards deliver, so the only choice with emulated or link boards).
    Encoders,
}

impl Sensing {
    /// The name on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ideal => "ideal",
            Self::Encoders => "encoders",
        }
    }

    /// Ideal boards sense ideally unless told otherwise; the boards cannot.
    pub fn default_for(boards: Boards) -> Self {
        if boards == Boards::Ideal {
            Self::Ideal
        } else {
            Self::Encoders
        }
    }
}

/// The co-simulation master of a run (`nhwmm run --master`, docs/cosimulation.md
/// section 1): nhwmm-cosim's two algorithms, with its initialization in both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum MasterAlgorithm {
    /// Per step, controller, [gateway,] plant in turn, each on the outputs of
    /// this step of those before it (no step of delay from the controller on).
    #[default]
    GaussSeidel,
    /// Per step, every FMU on the outputs of the previous exchange (at the first
    /// step: the outputs after initialization), all step, then all outputs are read:
    /// the scheme of OMSimulator, Ecos, libcosim and fmpy's `simulate_ssp`.
    Jacobi,
}

impl MasterAlgorithm {
    /// The name on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Self::GaussSeidel => "gauss-seidel",
            Self::Jacobi => "jacobi",
        }
    }

    /// nhwmm-cosim's algorithm.
    pub fn algorithm(self) -> nhwmm_cosim::Algorithm {
        match self {
            Self::GaussSeidel => nhwmm_cosim::Algorithm::GaussSeidel,
            Self::Jacobi => nhwmm_cosim::Algorithm::Jacobi,
        }
    }
}

/// One co-simulation run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Variant {
    /// the case study
    pub case: Case,
    /// the null-space controller
    pub null_space: NullSpace,
    /// how the controller reaches the robot
    pub boards: Boards,
    /// where the controller's pose and rates come from
    pub sensing: Sensing,
    /// Case 2 without its pulse: the reference run the disturbance response is
    /// measured against.
    pub undisturbed: bool,
    /// Link mode: the board emulator's `host:port`.
    #[serde(skip)]
    pub link: Option<String>,
    /// which plant FMU plays the robot (default: the ideal NhwmmPlant)
    pub plant: Plant,
    /// the stop time [s] (default: the case's)
    pub stop: f64,
    /// the communication step = the controller's and the boards' sample period [s]
    /// (default: the cases' [`STEP`], 1 ms); the gateway's `encoder_delay` counts
    /// these steps
    pub step: f64,
    /// the master (default: Gauss-Seidel)
    pub master: MasterAlgorithm,
    /// Further start values `(FMU, name, text)`, set after the variant's own and
    /// parsed by the variable's type (`--set`, gain studies).
    #[serde(skip)]
    pub overrides: Vec<(Role, String, String)>,
    /// Record the run (default); false: record nothing, for timing
    /// (`nhwmm run --no-output`), in memory that does not grow with the stop time.
    #[serde(skip)]
    pub record: bool,
}

impl Variant {
    /// A variant at the case's stop time; an error if the boards cannot deliver
    /// `sensing`. Over the link, case 2's pulse acts on the board emulator's robot
    /// ([`Variant::pulse`], passed on its command line).
    pub fn new(
        case: Case,
        null_space: NullSpace,
        boards: Boards,
        sensing: Sensing,
    ) -> Result<Self> {
        if boards != Boards::Ideal && sensing == Sensing::Ideal {
            bail!(
                "--sensing ideal needs --boards ideal: the {} boards deliver encoder angles only",
                boards.name()
            );
        }
        Ok(Self {
            case,
            null_space,
            boards,
            sensing,
            undisturbed: false,
            link: None,
            plant: Plant::Ideal,
            stop: case.stop(),
            step: STEP,
            master: MasterAlgorithm::GaussSeidel,
            overrides: vec![],
            record: true,
        })
    }

    /// The same run on `plant`; an error for link mode, whose robot is the board
    /// emulator's (no plant FMU).
    pub fn with_plant(self, plant: Plant) -> Result<Self> {
        if self.boards == Boards::Link && plant != Plant::Ideal {
            bail!(
                "--plant {} needs --boards ideal or emulated: with --boards link the robot is the board emulator's, there is no plant FMU",
                plant.name()
            );
        }
        Ok(Self { plant, ..self })
    }

    /// The same run at the communication step `step` [s]; an error if
    /// [`check_step`] refuses it for the variant's stop time.
    pub fn with_step(self, step: f64) -> Result<Self> {
        check_step(step, self.stop)?;
        Ok(Self { step, ..self })
    }

    /// The model identifier of `role`'s FMU in this run (its instance name, the
    /// prefix of its CSV columns and of its `--set` overrides).
    pub fn id(&self, role: Role) -> &'static str {
        role.id(self.plant)
    }

    /// The file stem: `dynamic`, `kinematic-emulated`, `dynamic-encoders`,
    /// `dynamic-contact`, `kinematic-contact-mu0.3`, `kinematic-step0.002`,
    /// `dynamic-stop5`, `dynamic-jacobi`, `kinematic-undisturbed`, ...: the null-space
    /// controller, [`Variant::setup`], and `-undisturbed` for case 2's reference run.
    pub fn name(&self) -> String {
        let mut s = self.null_space.name().to_owned() + &self.setup();
        if self.undisturbed {
            s += "-undisturbed";
        }
        s
    }

    /// What sets the run apart from the case's defaults, as a file-name suffix (empty
    /// for the defaults): `-emulated` or `-link` (boards), `-encoders` (sensing on ideal
    /// boards), `-contact` (plant), `-<name><value>` per `--set`, `-step<s>` and
    /// `-stop<s>` if not the case's. Only `[A-Za-z0-9._+-]`: any other character of a
    /// `--set` (a link's `host:port`, a path) becomes `_`.
    pub fn setup(&self) -> String {
        let mut s = String::new();
        if self.boards != Boards::Ideal {
            s += "-";
            s += self.boards.name();
        } else if self.sensing != Sensing::default_for(self.boards) {
            s += "-";
            s += self.sensing.name();
        }
        if self.plant != Plant::Ideal {
            s += "-";
            s += self.plant.name();
        }
        for (_, name, value) in &self.overrides {
            s += &file_safe(&format!("-{name}{value}"));
        }
        if self.step != STEP {
            s += &format!("-step{}", self.step);
        }
        if self.master != MasterAlgorithm::GaussSeidel {
            s += "-";
            s += self.master.name();
        }
        if self.stop != self.case.stop() {
            s += &file_safe(&format!("-stop{}", self.stop));
        }
        s
    }

    /// The settings that differ from the case's defaults, for a figure's title
    /// (empty for the defaults): `NhwmmController.Kp_B = 10`, `2 ms steps`, `stop at 5 s`.
    pub fn changes(&self) -> Vec<String> {
        let mut v: Vec<String> = self
            .overrides
            .iter()
            .map(|(r, n, x)| format!("{}.{n} = {x}", self.id(*r)))
            .collect();
        if self.step != STEP {
            v.push(format!("{} ms steps", millis(self.step)));
        }
        if self.stop != self.case.stop() {
            v.push(format!("stop at {} s", seconds(self.stop)));
        }
        v
    }

    /// The pulse this run applies: the case's, unless it is the undisturbed reference.
    pub fn pulse(&self) -> Option<Pulse> {
        self.case.disturbance().filter(|_| !self.undisturbed)
    }

    /// The same run without the case-2 pulse.
    pub fn without_disturbance(&self) -> Self {
        Self {
            undisturbed: true,
            ..self.clone()
        }
    }

    /// The overrides of `role`: `(name, text)`.
    pub fn overrides_of(&self, role: Role) -> impl Iterator<Item = (&str, &str)> {
        self.overrides
            .iter()
            .filter(move |(r, _, _)| *r == role)
            .map(|(_, n, x)| (n.as_str(), x.as_str()))
    }

    /// Start values of `role`, set in initialization mode before
    /// `fmi2ExitInitializationMode` (then [`Variant::overrides_of`]).
    pub fn parameters(&self, role: Role) -> Vec<(&'static str, Value)> {
        let p = self.case.pose();
        let real = |n, x| (n, Value::Real(x));
        match role {
            Role::Plant => {
                let mut v = vec![
                    real("x_c0", p.x_c0),
                    real("y_c0", p.y_c0),
                    real("phi0", p.phi0),
                    real("theta_10", p.theta_10),
                    real("theta_20", p.theta_20),
                ];
                if let Some(d) = self.pulse() {
                    v.extend([
                        real("F_dist_x", d.f_x),
                        real("F_dist_y", d.f_y),
                        real("t_dist", d.t),
                        real("T_dist", d.duration),
                    ]);
                }
                v
            }
            Role::Controller => {
                let source = match self.sensing {
                    Sensing::Ideal => 1,
                    Sensing::Encoders => 0,
                };
                vec![
                    ("case", Value::Integer(self.case.index())),
                    ("null_space", Value::Integer(self.null_space.index())),
                    real("x_c0", p.x_c0),
                    real("y_c0", p.y_c0),
                    real("phi0", p.phi0),
                    ("pose_source", Value::Integer(source)),
                    ("rate_source", Value::Integer(source)),
                ]
            }
            Role::Gateway => match (self.boards, &self.link) {
                (Boards::Link, Some(addr)) => vec![
                    ("mode", Value::Integer(1)),
                    ("link", Value::String(addr.clone())),
                    ("real_time", Value::Boolean(true)),
                ],
                _ => vec![("mode", Value::Integer(0))],
            },
        }
    }

    /// One line saying what was run (CSV header, reports).
    pub fn describe(&self) -> String {
        let mut s = format!(
            "case {}, {} null-space controller (null_space = {}), {} boards, {} sensing",
            self.case.index(),
            self.null_space.name(),
            self.null_space.index(),
            self.boards.name(),
            self.sensing.name()
        );
        if self.boards != Boards::Link {
            s += &format!(", plant {}", self.plant.id());
        }
        if let Some(d) = self.pulse() {
            s += &format!(
                ", disturbance ({}, {}) N over [{}, {}) s",
                d.f_x,
                d.f_y,
                d.t,
                d.t + d.duration
            );
        } else if self.undisturbed {
            s += ", without the case-2 disturbance (reference run)";
        }
        for (r, n, x) in &self.overrides {
            s += &format!(", {}.{n} = {x}", self.id(*r));
        }
        s += &format!(", {} s at {} ms steps", self.stop, millis(self.step));
        if self.master != MasterAlgorithm::GaussSeidel {
            s += &format!(", {} master", self.master.name());
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_null_space_laws_are_the_controllers() {
        let ours: Vec<_> = NullSpace::ALL.map(|n| (n.index(), n.name())).to_vec();
        let controllers: Vec<_> = nhwmm_controller::config::NullSpace::VALUES
            .iter()
            .map(|(code, _, meaning)| (*code, *meaning))
            .collect();
        assert_eq!(ours, controllers);
        assert_eq!(NullSpace::from_index(2), Some(NullSpace::Dynamic));
        assert_eq!(NullSpace::from_index(3), None);
    }

    #[test]
    fn case_three_places_the_look_ahead_point_outside_its_circle() {
        // look-ahead = CM + L_a (cos phi, sin phi); end-effector from the arm angles
        let c = Case::of(3).unwrap();
        let p = c.pose();
        let pa = [p.x_c0 + 0.1, p.y_c0];
        let pe = [
            pa[0] + 0.514 * p.theta_10.cos() + 0.362 * p.theta_20.cos(),
            pa[1] + 0.514 * p.theta_10.sin() + 0.362 * p.theta_20.sin(),
        ];
        let (e, a) = c.desired(0.0);
        assert!((pa[1] - a[1] - 0.15).abs() < 1e-12 && (pa[0] - a[0]).abs() < 1e-12);
        assert!(
            (pe[0] - e[0]).abs() < 1e-5 && (pe[1] - e[1]).abs() < 1e-5,
            "{pe:?}"
        );
    }

    #[test]
    fn variants_are_named_and_checked() {
        let c1 = Case::of(1).unwrap();
        let v = Variant::new(c1, NullSpace::Dynamic, Boards::Ideal, Sensing::Ideal).unwrap();
        assert_eq!(v.name(), "dynamic");
        let v = Variant::new(
            c1,
            NullSpace::Kinematic,
            Boards::Emulated,
            Sensing::Encoders,
        );
        assert_eq!(v.unwrap().name(), "kinematic-emulated");
        let v = Variant::new(c1, NullSpace::Kinematic, Boards::Ideal, Sensing::Encoders);
        assert_eq!(v.unwrap().name(), "kinematic-encoders");
        assert!(Variant::new(c1, NullSpace::Dynamic, Boards::Emulated, Sensing::Ideal).is_err());
        // the emulator starts at any case's pose and takes case 2's pulse
        let c3 = Case::of(3).unwrap();
        assert!(Variant::new(c3, NullSpace::Dynamic, Boards::Link, Sensing::Encoders).is_ok());
        assert!(Case::of(4).is_err());
        let c2 = Case::of(2).unwrap();
        let l = Variant::new(c2, NullSpace::Dynamic, Boards::Link, Sensing::Encoders).unwrap();
        assert_eq!(l.pulse(), c2.disturbance());
        assert_eq!(l.without_disturbance().pulse(), None);
        let v = Variant::new(c2, NullSpace::Dynamic, Boards::Ideal, Sensing::Ideal).unwrap();
        assert_eq!(v.parameters(Role::Plant).len(), 9);
        let u = v.without_disturbance();
        assert_eq!(u.parameters(Role::Plant).len(), 5);
        assert_eq!(u.name(), "dynamic-undisturbed");
        let c = u.with_plant(Plant::Contact).unwrap();
        assert_eq!(c.name(), "dynamic-contact-undisturbed");
        assert_eq!(c.id(Role::Plant), "NhwmmContactPlant");
        assert!(c.describe().contains("plant NhwmmContactPlant"));
        let link = Variant::new(c3, NullSpace::Dynamic, Boards::Link, Sensing::Encoders).unwrap();
        assert!(link.with_plant(Plant::Contact).is_err());
    }

    #[test]
    fn a_step_must_be_positive_short_and_divide_the_stop_time() {
        let c1 = Case::of(1).unwrap();
        let v = Variant::new(
            c1,
            NullSpace::Kinematic,
            Boards::Emulated,
            Sensing::Encoders,
        )
        .unwrap();
        assert_eq!(v.step, STEP);
        assert!(
            v.describe().ends_with("20 s at 1 ms steps"),
            "{}",
            v.describe()
        );
        let v2 = v.clone().with_step(0.002).unwrap();
        assert_eq!(v2.name(), "kinematic-emulated-step0.002");
        assert!(v2.describe().ends_with("20 s at 2 ms steps"));
        // 3 ms divides 21 s, not 20 s (6666.67 steps)
        let e = v.clone().with_step(0.003).unwrap_err().to_string();
        assert!(e.contains("does not divide the stop time 20 s"), "{e}");
        let v21 = Variant {
            stop: 21.0,
            ..v.clone()
        };
        assert!(v21.describe().contains("21 s at 1 ms"));
        assert!(v21
            .clone()
            .with_step(0.003)
            .unwrap()
            .describe()
            .ends_with("at 3 ms steps"));
        assert!(v21.with_step(0.007).is_ok());
        for bad in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
            let e = v.clone().with_step(bad).unwrap_err().to_string();
            assert!(
                e.contains("must be a positive number of seconds"),
                "{bad}: {e}"
            );
        }
        let e = v.with_step(0.2).unwrap_err().to_string();
        assert!(e.contains("longer than 0.1 s"), "{e}");
        assert!(check_step(MAX_STEP, 20.0).is_ok());
        assert_eq!(millis(1e-3), "1");
        assert_eq!(millis(7e-3), "7");
        assert_eq!(millis(2.5e-3), "2.5");
        assert_eq!(seconds(9.0 * 1e-3), "0.009");
        assert_eq!(seconds(20.0), "20");
    }
}
