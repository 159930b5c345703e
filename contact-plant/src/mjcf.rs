//! The MuJoCo model (MJCF) of the robot, generated from the same [`Params`] as the
//! ideal plant (one source) and the contact parameters [`Contact`] (docs/contact.md §1).
//!
//! - World: a ground plane z = 0, gravity `-g` along z. The planar motion of
//!   docs/model.md §1 happens at hub height, so gravity does no work in it; it only
//!   loads the contacts.
//! - `base`: a free body with its CM at hub height `r`, mass `m_c`, yaw inertia `I_c`
//!   (less the yaw inertia the wheels get beyond `I_m`, below); roll and pitch
//!   inertias `I_c` each, so that MuJoCo's `Ixx + Iyy >= Izz` holds (they do not enter
//!   the planar motion). It carries the caster: a frictionless ball (`condim` 1)
//!   touching the ground; its rolling resistance is a force the plant applies.
//! - `wheel_R`, `wheel_L`: hinges about the axle (chassis y) at `(-d, -+b)` from the
//!   CM (docs/model.md §1.2), positive forward, damping `c_w`: one rigid wheel each,
//!   mass `m_w` at the hub, spin inertia `I_w` (the whole wheel: the motor drives and
//!   the encoder reads it). Its ground contact is a **sphere** of radius `r`, not a
//!   cylinder, which would touch at both tread edges and resist yaw by a friction
//!   couple; it is frictionless in MuJoCo (`condim` 1: the normal force only), and
//!   the tyre force is the plant's (docs/contact.md §1 "Tyre", [`crate::tyre`]).
//!   MuJoCo needs each body's inertias to satisfy the triangle inequality, so the two
//!   diameters get `max(I_m, I_w / 2)` per wheel; the base's yaw inertia is lowered by
//!   what that adds, so the yaw inertia of the whole is the ideal model's.
//! - `link1`, `link2`: hinges about z at the look-ahead point `L_a` ahead of the CM and
//!   at `L_1` along link 1 (`q_1`, `q_2` of docs/model.md §1.1), damping `c_1`, `c_2`;
//!   masses at `l_c1`, `l_c2`; site `end_effector` at `L_2` along link 2. No geometry:
//!   the arm touches nothing.
//! - `<size memory="1M">`: the arena, 60 times what a step uses (see [`ARENA`]).
//! - Contacts: normal only (`condim` 1) on every geom, `solref` / `solimp` from
//!   [`Contact`] on every geom, so MuJoCo's mixing of two geoms' values changes
//!   nothing.

use crate::variables::MIN_STEP;
use nhwmm_robot::stance::Stance;
use nhwmm_robot::Params;
use serde::{Deserialize, Serialize};

/// The contact parameters of NhwmmContactPlant (docs/contact.md §1), SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// wheel-ground Coulomb friction
    pub mu: f64,
    /// MuJoCo `solref`: time constant [s], damping ratio
    pub solref: [f64; 2],
    /// MuJoCo `solimp`: dmin, dmax, width [m]
    pub solimp: [f64; 3],
    /// caster ball centre in the chassis frame, from the base CM [m]
    pub caster: [f64; 2],
    /// caster ball radius [m]
    pub caster_r: f64,
    /// caster rolling resistance, drag force per unit load
    pub caster_rr: f64,
    /// gravity [m/s2]
    pub g: f64,
    /// the longest MuJoCo time step [s] (`max_substep`)
    pub step: f64,
    /// slip speed above which a wheel counts as slipping [m/s]
    pub slip_tol: f64,
}

impl Default for Contact {
    /// The declaration's defaults (docs/contact.md §1); friction, caster and gravity
    /// are [`Stance`]'s, which the controller's traction limit shares.
    fn default() -> Self {
        Self {
            mu: nhwmm_robot::stance::DEFAULT_MU,
            solref: [2e-4, 1.0],
            solimp: [0.9, 0.95, 0.001],
            caster: Stance::default().caster,
            caster_r: 0.025,
            caster_rr: 0.0,
            g: Stance::default().g,
            step: 1e-4,
            slip_tol: 0.01,
        }
    }
}

impl Contact {
    /// Each parameter with the name of its FMU variable.
    pub fn named(&self) -> [(&'static str, f64); 13] {
        [
            ("mu", self.mu),
            ("solref_timeconst", self.solref[0]),
            ("solref_dampratio", self.solref[1]),
            ("solimp_dmin", self.solimp[0]),
            ("solimp_dmax", self.solimp[1]),
            ("solimp_width", self.solimp[2]),
            ("caster_x", self.caster[0]),
            ("caster_y", self.caster[1]),
            ("caster_r", self.caster_r),
            ("caster_rr", self.caster_rr),
            ("g", self.g),
            ("max_substep", self.step),
            ("slip_tol", self.slip_tol),
        ]
    }

    /// Refuses non-physical contact parameters, naming the FMU variable; `max_step`
    /// is the longest communication step known (the default experiment's).
    pub fn validate(&self, max_step: f64) -> Result<(), String> {
        let named = self.named();
        if let Some((name, x)) = named.iter().find(|(_, x)| !x.is_finite()) {
            return Err(format!("{name} = {x} is not finite"));
        }
        if self.mu < 0.0 {
            return Err(format!(
                "mu = {}: a friction coefficient cannot be negative",
                self.mu
            ));
        }
        if self.step <= 0.0 {
            return Err(format!(
                "max_substep = {} s: MuJoCo's time step must be positive",
                self.step
            ));
        }
        if self.step < MIN_STEP {
            return Err(format!(
                "max_substep = {} s: MuJoCo's time step must be at least {MIN_STEP} s",
                self.step
            ));
        }
        if self.step > max_step * (1.0 + 1e-12) {
            return Err(format!(
                "max_substep = {} s is longer than the communication step {max_step} s: MuJoCo's time step must fit in one step",
                self.step
            ));
        }
        let [tc, zeta] = self.solref;
        if tc <= 0.0 {
            return Err(format!(
                "solref_timeconst = {tc} s: zero or negative contact stiffness; give a positive time constant (default {} s)",
                Self::default().solref[0]
            ));
        }
        if tc < 2.0 * self.step * (1.0 - 1e-12) {
            return Err(format!(
                "solref_timeconst = {tc} s is below 2 max_substep = {} s, which MuJoCo would silently raise it to: make the step smaller or the time constant larger",
                2.0 * self.step
            ));
        }
        if zeta <= 0.0 {
            return Err(format!(
                "solref_dampratio = {zeta}: the contact damping ratio must be positive"
            ));
        }
        let [dmin, dmax, width] = self.solimp;
        if !(0.0 < dmin && dmin <= dmax && dmax < 1.0) {
            return Err(format!(
                "solimp_dmin = {dmin}, solimp_dmax = {dmax}: MuJoCo needs 0 < solimp_dmin <= solimp_dmax < 1"
            ));
        }
        if width <= 0.0 {
            return Err(format!(
                "solimp_width = {width} m: the impedance transition width must be positive"
            ));
        }
        if self.caster_r <= 0.0 {
            return Err(format!(
                "caster_r = {} m: the caster ball needs a positive radius",
                self.caster_r
            ));
        }
        if self.caster_rr < 0.0 {
            return Err(format!(
                "caster_rr = {}: rolling resistance cannot be negative",
                self.caster_rr
            ));
        }
        if self.g <= 0.0 {
            return Err(format!(
                "g = {} m/s2: without gravity nothing presses the wheels on the ground",
                self.g
            ));
        }
        if self.slip_tol < 0.0 {
            return Err(format!(
                "slip_tol = {} m/s cannot be negative",
                self.slip_tol
            ));
        }
        Ok(())
    }
}

/// MuJoCo's arena (`<size memory>`): a step uses about 17 kB (three contacts); the
/// default would be 14 MB, which the FMI layer's backup before each step
/// (`mj_copyData`) would copy every time.
const ARENA: &str = "1M";

/// Each wheel's inertia about its two diameters: `I_m`, raised to `I_w / 2` if
/// needed for MuJoCo's triangle inequality (module documentation).
pub fn wheel_diameter_inertia(p: &Params) -> f64 {
    p.i_m.max(0.5 * p.i_w)
}

/// The MJCF of the robot at its reference pose (base at the origin heading +x, arm
/// straight ahead, at rest); the initial state is set on the data, not here.
pub fn mjcf(p: &Params, c: &Contact) -> Result<String, String> {
    let i_d = wheel_diameter_inertia(p);
    let base_yaw = p.i_c - 2.0 * (i_d - p.i_m);
    if base_yaw <= 0.0 {
        return Err(format!(
            "I_c = {} kg.m2 is too small for the contact model: MuJoCo needs each wheel's diameter inertia at least I_w / 2 = {} kg.m2, taken from the base's yaw inertia",
            p.i_c,
            0.5 * p.i_w
        ));
    }
    let [tc, zeta] = c.solref;
    let [dmin, dmax, width] = c.solimp;
    let sol = format!(r#"solref="{tc} {zeta}" solimp="{dmin} {dmax} {width} 0.5 2""#);
    let r = p.r;
    let wheel = |side: &str, y: f64| {
        format!(
            r#"      <body name="wheel_{side}" pos="{x} {y} 0">
        <joint name="wheel_{side}" type="hinge" axis="0 1 0" damping="{c_w}"/>
        <inertial pos="0 0 0" mass="{m_w}" diaginertia="{i_d} {i_w} {i_d}"/>
        <geom name="wheel_{side}" type="sphere" size="{r}" condim="1" friction="0 0 0" {sol}/>
      </body>
"#,
            x = -p.d,
            c_w = p.c_w,
            m_w = p.m_w,
            i_w = p.i_w,
        )
    };
    let (wheel_r, wheel_l) = (wheel("R", -p.b), wheel("L", p.b));
    Ok(format!(
        r#"<mujoco model="NhwmmContactPlant">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{step}" gravity="0 0 {gz}" integrator="Euler">
    <flag energy="enable"/>
  </option>
  <size memory="{ARENA}"/>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" condim="1" friction="0 0 0" {sol}/>
    <body name="base" pos="0 0 {r}">
      <freejoint name="base"/>
      <inertial pos="0 0 0" mass="{m_c}" diaginertia="{i_c} {i_c} {base_yaw}"/>
      <geom name="caster" type="sphere" size="{cr}" pos="{cx} {cy} {cz}" condim="1" friction="0 0 0" {sol}/>
{wheel_r}{wheel_l}      <body name="link1" pos="{l_a} 0 0">
        <joint name="q_1" type="hinge" axis="0 0 1" damping="{c_1}"/>
        <inertial pos="{l_c1} 0 0" mass="{m_1}" diaginertia="{i_1} {i_1} {i_1}"/>
        <body name="link2" pos="{l_1} 0 0">
          <joint name="q_2" type="hinge" axis="0 0 1" damping="{c_2}"/>
          <inertial pos="{l_c2} 0 0" mass="{m_2}" diaginertia="{i_2} {i_2} {i_2}"/>
          <site name="end_effector" pos="{l_2} 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"#,
        step = c.step,
        gz = -c.g,
        m_c = p.m_c,
        i_c = p.i_c,
        cr = c.caster_r,
        cx = c.caster[0],
        cy = c.caster[1],
        cz = c.caster_r - r,
        l_a = p.l_a,
        c_1 = p.c_1,
        l_c1 = p.l_c1,
        m_1 = p.m_1,
        i_1 = p.i_1,
        l_1 = p.l_1,
        c_2 = p.c_2,
        l_c2 = p.l_c2,
        m_2 = p.m_2,
        i_2 = p.i_2,
        l_2 = p.l_2,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `contact-plant/NhwmmContactPlant.xml`, which the FMU carries in `resources/`:
    /// the MJCF of the default parameters. `NHWMM_BLESS=1 cargo test -p
    /// nhwmm-contact-plant` rewrites it.
    #[test]
    fn the_shipped_mjcf_is_what_the_defaults_generate() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("NhwmmContactPlant.xml");
        let want = mjcf(&Params::default(), &Contact::default()).unwrap();
        if std::env::var_os("NHWMM_BLESS").is_some() {
            std::fs::write(&path, &want).unwrap();
        }
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            have == want,
            "{} is stale: NHWMM_BLESS=1 cargo test -p nhwmm-contact-plant",
            path.display()
        );
    }

    #[test]
    fn non_physical_contacts_are_refused_by_name() {
        let ok = Contact::default();
        ok.validate(1e-3).unwrap();
        // a change to the defaults, and words the refusal must contain
        type Case = (fn(&mut Contact), &'static str);
        let cases: [Case; 8] = [
            (|c| c.mu = -0.1, "mu = -0.1"),
            (|c| c.solref[0] = 0.0, "zero or negative contact stiffness"),
            (|c| c.step = 0.0, "must be positive"),
            (|c| c.step = 1e-300, "must be at least 0.000001 s"),
            (|c| c.step = 2e-3, "longer than the communication step"),
            (|c| c.solref[0] = 1e-4, "below 2 max_substep"),
            (|c| c.solimp = [0.9, 0.8, 0.001], "solimp_dmin"),
            (|c| c.g = f64::NAN, "g = NaN is not finite"),
        ];
        for (change, words) in cases {
            let mut c = ok;
            change(&mut c);
            let e = c.validate(1e-3).unwrap_err();
            assert!(e.contains(words), "{e}");
        }
    }
}
