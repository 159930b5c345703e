//! `documentation/index.html` of an FMU: what the model is, the conventions every
//! user must know (docs/model.md §1, briefly), the model's own notes, and a table of all
//! variables read back from the modelDescription that is in the same archive.

use crate::describe::{ModelDoc, VarDoc};
use std::fmt::Write;

fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

const STYLE: &str = "body{font-family:sans-serif;max-width:72em;margin:2em auto;padding:0 1em;line-height:1.4}\
table{border-collapse:collapse;font-size:90%}th,td{border:1px solid #bbb;padding:.2em .5em;text-align:left;vertical-align:top}\
th{background:#eee}code{background:#f4f4f4}td.num{font-family:monospace}h2{margin-top:1.6em}";

/// docs/model.md §1 in brief: the same for every FMU of the project.
const CONVENTIONS: &str = r#"
<h2>Conventions (shared by all NH-WMM FMUs)</h2>
<ul>
<li><b>Frames.</b> Planar robot in a horizontal plane (no gravity). World frame <i>x</i>, <i>y</i>;
every angle is measured counter-clockwise about +<i>z</i> from the world <i>x</i> axis, in rad, and is
never wrapped (angles are continuous over many turns). All values are SI and carry their unit in the
modelDescription.</li>
<li><b>Coordinates.</b> <code>q = [x_c, y_c, phi, theta_R, theta_L, theta_1, theta_2]</code>,
independent velocities <code>nu = [dtheta_R, dtheta_L, dtheta_1, dtheta_2]</code> (paper (7)).
<code>(x_c, y_c)</code> is the base's centre of mass, <code>phi</code> its heading.</li>
<li><b>Base geometry.</b> The wheel axle lies a distance <code>d</code> behind the centre of mass:
axle midpoint <code>P0 = CM - d (cos phi, sin phi)</code>; the left wheel hub is at
<code>P0 + b (-sin phi, cos phi)</code>, the right one at <code>P0 - b (-sin phi, cos phi)</code>.
Rolling without slip and without lateral skid gives <code>v = r (dtheta_R + dtheta_L) / 2</code> and
<code>dphi/dt = r (dtheta_R - dtheta_L) / (2 b)</code>.</li>
<li><b>Wheel angles.</b> <code>theta_R</code>, <code>theta_L</code> are the spins of the wheels relative
to the chassis, positive when that wheel drives the robot forward.</li>
<li><b>Arm angles.</b> Joint 1 sits at the look-ahead point <code>P_a = CM + L_a (cos phi, sin phi)</code>
(outputs <code>x_a</code>, <code>y_a</code>). <code>theta_1</code>, <code>theta_2</code> are
<b>absolute</b> link angles (from the world <i>x</i> axis, as in the paper's (8)); the joint encoders see the
<b>relative</b> angles <code>q_1 = theta_1 - phi</code> and <code>q_2 = theta_2 - theta_1</code>.
End-effector: <code>P_e = P_a + L_1 (cos theta_1, sin theta_1) + L_2 (cos theta_2, sin theta_2)</code>.</li>
<li><b>Torques.</b> The motors act at the physical joints: <code>tau_R</code>, <code>tau_L</code> between
chassis and wheel (on <code>theta_R</code>, <code>theta_L</code>); <code>tau_1</code> between chassis and
link 1 (on <code>q_1</code>, so the chassis feels <code>-tau_1</code>); <code>tau_2</code> between link 1 and
link 2 (on <code>q_2</code>). A positive torque drives its relative angle positive. Viscous friction
(<code>c_w</code>, <code>c_1</code>, <code>c_2</code>) acts on the same relative rates. The external force
<code>(F_x, F_y)</code> is in the world frame and acts at the end-effector.</li>
<li><b>Timing.</b> Inputs are held constant over each communication step <code>[t_k, t_k + h)</code>
(zero-order hold), and <code>t_k</code> must continue from the previous communication point. What the
outputs read after <code>fmi2DoStep(t_k, h)</code> stand for is said in the model's section above.</li>
</ul>
"#;

const FMI_BEHAVIOUR: &str = r#"
<h2>FMI behaviour</h2>
<ul>
<li>A refused call (wrong state, unknown value reference, NaN or out-of-range value, a fixed parameter
after initialization, invalid parameters at <code>fmi2ExitInitializationMode</code>) returns
<code>fmi2Error</code>, logs why, and changes nothing: the instance stays where it was.</li>
<li>A failed <code>fmi2DoStep</code> puts the instance in the error state; <code>fmi2Reset</code> or
<code>fmi2SetFMUstate</code> recover it.</li>
<li>Logging: the error and warning categories are on by default, every category with
<code>loggingOn = fmi2True</code>; <code>logCalls</code> traces every FMI call.</li>
<li>FMU states can be serialized: the blob is self-contained, versioned and checksummed, and can be
restored in any instance of this same FMU (same GUID), in any process.</li>
</ul>
"#;

const PLANT_NOTES: &str = r#"
<h2>The plant model</h2>
<p>The outputs read after <code>fmi2DoStep(t_k, h)</code> are the state at <code>t_k + h</code> (and what
follows from it: <code>q_1</code>, <code>q_2</code>, <code>x_e</code>, ..., <code>kinetic_energy</code>);
before the first step, the initial state.</p>
<p>The projected reduced dynamics of the paper's (10), <code>H(q) dnu/dt + c(q, nu) = S(q)^T Q</code>,
<code>dq/dt = S(q) nu</code>, with <code>H = S^T M S</code> built from the kinetic energy of the base, both
wheels (mass at the hubs, spin inertia <code>I_w</code>, yaw inertia <code>I_m</code>) and both links.
The initial state is set by the parameters <code>x_c0</code> ... <code>dtheta_20</code>; their defaults
are the case-1 start of the case studies, so a run with default values is case 1.</p>
<h3>Integrator and its accuracy</h3>
<p>Classical fourth-order Runge-Kutta on <code>(q, nu)</code>. Each communication step <code>h</code> is
split into <code>ceil(h / max_substep)</code> equal internal steps (parameter <code>max_substep</code>,
default 2.5e-4 s). Because <code>q</code> is integrated from <code>S(q) nu</code>, the nonholonomic
constraints hold exactly at every instant. Against an independent symbolic derivation integrated with
DOP853 at rtol = atol = 1e-12 (constant torques, 3 s from rest, 1 ms steps) the largest error of any state
is about 3e-13. Variable communication step sizes are supported; the result depends on <code>h</code> only
through the integrator's O(max_substep^4) error.</p>
<h3>Disturbance pulse</h3>
<p>The force <code>(F_dist_x, F_dist_y)</code> is added to the inputs <code>F_x</code>, <code>F_y</code> over
every communication step whose start time <code>t_k</code> (the master's
<code>currentCommunicationPoint</code>, never a time summed inside the FMU) satisfies
<code>t_dist &lt;= t_k &lt; t_dist + T_dist</code>, held over that step like an input. Both edges are
compared with a tolerance of <code>1e-9 h</code>, so <code>k h</code> rounding never moves the pulse by a
step: <code>t_dist = 5.5</code>, <code>T_dist = 0.2</code> at <code>h = 1 ms</code> acts over exactly the
200 steps starting at 5.500 ... 5.699 s.</p>
<h3>Refused parameters</h3>
<p><code>fmi2ExitInitializationMode</code> fails, with a logged reason, for parameters that are not a robot:
non-finite values, negative masses, inertias or friction, non-positive <code>m_c</code>, <code>b</code>,
<code>r</code>, <code>L_1</code>, <code>L_2</code>, and <code>L_a = -d</code> (the look-ahead point on the
wheel axle, where its Jacobian is singular). <code>fmi2DoStep</code> fails if the state becomes
non-finite.</p>
"#;

const CONTROLLER_NOTES: &str = r#"
<h2>The controller</h2>
<p>A sampled-data controller: <code>fmi2DoStep(t_k, h)</code> samples the inputs set before the call,
computes the torques from them and from the desired trajectory at <code>t_k</code>, and holds them over
<code>[t_k, t_k + h)</code>; the outputs read after that call are those torques. A master steps the
controller first and then the plant within each communication step (Gauss-Seidel); a parallel (Jacobi)
master adds one step of delay.</p>
"#;

const GATEWAY_NOTES: &str = r#"
<h2>The gateway</h2>
<p>Stands where the prototype's encoder counter board, PWM motor-controller board and current amplifiers
stand: it converts the controller's torque commands into what the amplifiers deliver and the robot's joint
angles into what the encoder board reports, against emulated boards (<code>mode = 0</code>, for
co-simulation with NhwmmPlant) or boards reached over a byte link (<code>mode = 1</code>).</p>
"#;

fn model_notes(id: &str) -> &'static str {
    match id {
        "NhwmmPlant" => PLANT_NOTES,
        "NhwmmController" => CONTROLLER_NOTES,
        "NhwmmGateway" => GATEWAY_NOTES,
        _ => "",
    }
}

fn opt(s: &Option<String>) -> String {
    s.as_deref().map(esc).unwrap_or_default()
}

fn range(v: &VarDoc) -> String {
    match (&v.min, &v.max) {
        (None, None) => String::new(),
        (Some(a), None) => format!("&ge; {}", esc(a)),
        (None, Some(b)) => format!("&le; {}", esc(b)),
        (Some(a), Some(b)) => format!("[{}, {}]", esc(a), esc(b)),
    }
}

fn variable_table(doc: &ModelDoc) -> String {
    let mut s = String::new();
    s.push_str("<table>\n<tr><th>name</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>range</th><th>vr</th><th>description</th></tr>\n");
    for v in doc.by_causality() {
        let _ = writeln!(
            s,
            "<tr id=\"{n}\"><td><code>{n}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td></tr>",
            esc(&v.causality),
            esc(&v.variability),
            v.type_name,
            opt(&v.unit),
            opt(&v.start),
            range(v),
            v.value_reference,
            esc(&v.description),
            n = esc(&v.name),
        );
    }
    s.push_str("</table>\n");
    s
}

/// The whole page.
pub fn index_html(doc: &ModelDoc) -> String {
    let count = |c: &str| doc.variables.iter().filter(|v| v.causality == c).count();
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{id}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{id}</h1>\n<p>{desc}</p>\n",
        id = esc(&doc.model_identifier),
        desc = esc(&doc.description),
    );
    s.push_str("<p>Part of <b>nhwmm-fmi</b>: a nonholonomic wheeled mobile manipulator (a differentially driven base carrying a planar two-link arm) delivered as FMI 2.0 Co-Simulation FMUs, after White, Bhatt, Tang, Krovi, <i>Experimental Evaluation of Dynamic Redundancy Resolution in a Nonholonomic Wheeled Mobile Manipulator</i>.</p>\n");
    let _ = write!(
        s,
        "<table>\n<tr><th>FMI</th><td>2.0 Co-Simulation, modelIdentifier <code>{id}</code>, binary for linux64</td></tr>\n<tr><th>GUID</th><td><code>{guid}</code></td></tr>\n<tr><th>version</th><td>{ver} ({tool})</td></tr>\n<tr><th>variables</th><td>{ni} inputs, {no} outputs, {np} parameters</td></tr>\n<tr><th>capabilities</th><td>variable communication step: {vs}; get/set FMU state: {gs}; serialize FMU state: {ss}</td></tr>\n",
        id = esc(&doc.model_identifier),
        guid = esc(&doc.guid),
        ver = esc(&doc.version),
        tool = esc(&doc.generation_tool),
        ni = count("input"),
        no = count("output"),
        np = count("parameter"),
        vs = yes_no(doc.can_handle_variable_step),
        gs = yes_no(doc.can_get_and_set_state),
        ss = yes_no(doc.can_serialize_state),
    );
    if let (Some(h), Some(stop)) = (doc.default_step, doc.default_stop) {
        let _ = writeln!(
            s,
            "<tr><th>default experiment</th><td>step {h} s, stop {stop} s</td></tr>"
        );
    }
    s.push_str("</table>\n");
    s.push_str(model_notes(&doc.model_identifier));
    s.push_str(CONVENTIONS);
    s.push_str(FMI_BEHAVIOUR);
    if !doc.log_categories.is_empty() {
        s.push_str("<h3>Log categories</h3>\n<ul>\n");
        for (name, desc) in &doc.log_categories {
            let _ = writeln!(s, "<li><code>{}</code>: {}</li>", esc(name), esc(desc));
        }
        s.push_str("</ul>\n");
    }
    s.push_str("<h2>Variables</h2>\n<p>As declared in this FMU's modelDescription.xml (value reference <i>vr</i>). Parameters with variability <i>fixed</i> can be set only before <code>fmi2ExitInitializationMode</code>.</p>\n");
    s.push_str(&variable_table(doc));
    s.push_str("</body>\n</html>\n");
    s
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::describe::fixture;

    #[test]
    fn escapes_and_lists_every_variable() {
        let doc = fixture::doc(
            "a <b> & c",
            vec![fixture::var("tau_R", "input", "N.m", "0", "torque")],
        );
        let html = index_html(&doc);
        assert!(html.contains("a &lt;b&gt; &amp; c"));
        assert!(html.contains("<code>tau_R</code>"));
        assert!(html.contains("N.m"));
        assert!(html.contains("Disturbance pulse"));
        assert!(html.contains("absolute</b> link angles"));
    }
}
