//! The library on two toy models run in process: a sampled gain `u = k (r - y)`
//! and an exact integrator `y' = u`. Checks the connection refusals, the step
//! semantics of both masters against hand-computed sequences, the recorder, the
//! FMU state and reset, and that the stepping loop allocates nothing.

use fmi_layer::{Logger, Model, Values};
use model_description::{ModelInfo, VarDecl};
use nhwmm_cosim::local::LocalSlave;
use nhwmm_cosim::{Algorithm, Error, Master, OnDiscard, Recorder, Slave, System, Timing, Value};
use nhwmm_test_support::allocations;
use serde::{Deserialize, Serialize};

/// `u = k (r - y)`, sampled at the start of each step and held.
#[derive(Clone, Serialize, Deserialize)]
struct Gain;

impl Model for Gain {
    fn model_info() -> ModelInfo {
        fmi_layer::model_info(
            "Gain",
            "u = k (r - y)",
            vec![
                VarDecl::input_real("y", "m", 0.0, "measured"),
                VarDecl::input_real("r", "m", 1.0, "reference"),
                VarDecl::parameter_real("k", "1/s", 2.0, "gain"),
                VarDecl::output_real("u", "m/s", "command").with_initial_deps(&[]),
                VarDecl::input_real("w", "s", 0.0, "a time, to test units"),
            ],
            1e-3,
            10.0,
        )
    }
    fn configure(_: &mut Values, _: f64, _: &Logger) -> Result<Self, fmi_layer::ModelError> {
        Ok(Self)
    }
    fn do_step(
        &mut self,
        v: &mut Values,
        _: f64,
        _: f64,
        _: &Logger,
    ) -> Result<(), fmi_layer::ModelError> {
        v.set_real(
            fmi_layer::RealVar::declared_at(3),
            v.real(fmi_layer::RealVar::declared_at(2))
                * (v.real(fmi_layer::RealVar::declared_at(1))
                    - v.real(fmi_layer::RealVar::declared_at(0))),
        );
        Ok(())
    }
}

/// `y' = u`, exact for a held `u`.
#[derive(Clone, Serialize, Deserialize)]
struct Integrator;

impl Model for Integrator {
    fn model_info() -> ModelInfo {
        fmi_layer::model_info(
            "Integrator",
            "y' = u",
            vec![
                VarDecl::input_real("u", "m/s", 0.0, "rate"),
                VarDecl::parameter_real("y0", "m", 0.0, "initial y"),
                VarDecl::output_real("y", "m", "position").with_initial_deps(&["y0"]),
            ],
            1e-3,
            10.0,
        )
    }
    fn configure(v: &mut Values, _: f64, _: &Logger) -> Result<Self, fmi_layer::ModelError> {
        v.set_real(
            fmi_layer::RealVar::declared_at(2),
            v.real(fmi_layer::RealVar::declared_at(1)),
        );
        Ok(Self)
    }
    fn do_step(
        &mut self,
        v: &mut Values,
        _: f64,
        h: f64,
        _: &Logger,
    ) -> Result<(), fmi_layer::ModelError> {
        v.set_real(
            fmi_layer::RealVar::declared_at(2),
            v.real(fmi_layer::RealVar::declared_at(2))
                + h * v.real(fmi_layer::RealVar::declared_at(0)),
        );
        Ok(())
    }
}

fn system() -> System {
    system_with(Box::new(LocalSlave::<Integrator>::new("plant").unwrap()))
}

/// The gain feeding `plant` (an integrator's interface) and fed by it.
fn system_with(plant: Box<dyn Slave>) -> System {
    let mut s = System::new();
    let g = s
        .add(
            Box::new(LocalSlave::<Gain>::new("gain").unwrap()),
            Timing::Sampled,
        )
        .unwrap();
    let p = s.add(plant, Timing::Continuous).unwrap();
    s.connect(p, "y", g, "y").unwrap();
    s.connect(g, "u", p, "u").unwrap();
    s
}

fn run(algorithm: Algorithm, recorder: Recorder) -> Recorder {
    let mut m = Master::new(system(), algorithm, 0.1, 0.3, recorder).unwrap();
    m.initialize().unwrap();
    m.run().unwrap();
    m.terminate().unwrap().1
}

fn graph_error(r: nhwmm_cosim::Result<()>) -> String {
    match r {
        Err(Error::Graph(e)) => e,
        other => panic!("expected a graph error, got {other:?}"),
    }
}

#[test]
fn connections_are_checked() {
    let mut s = system();
    let (g, p) = (s.find("gain").unwrap(), s.find("plant").unwrap());
    let e = graph_error(s.connect(g, "r", p, "u"));
    assert!(e.contains("gain.r is not an output"), "{e}");
    let e = graph_error(s.connect(p, "y", g, "k"));
    assert!(e.contains("gain.k is not an input"), "{e}");
    let e = graph_error(s.connect(p, "y", g, "w"));
    assert!(e.contains("units differ: m output, s input"), "{e}");
    let mut s = system();
    let (g, p) = (s.find("gain").unwrap(), s.find("plant").unwrap());
    let e = graph_error(s.connect(g, "u", p, "u"));
    assert!(e.contains("already fed by gain.u"), "{e}");
    assert!(matches!(
        s.connect(p, "nope", g, "y"),
        Err(Error::Variable(_))
    ));
    assert!(s.set_start(g, "k", Value::Integer(3)).is_err());
    let twin = LocalSlave::<Gain>::new("gain").unwrap();
    assert!(matches!(
        s.add(Box::new(twin), Timing::Sampled),
        Err(Error::Graph(_))
    ));
}

#[test]
fn an_output_may_feed_inputs_of_other_names() {
    // y (m) into r (m): same type and unit
    let mut s = System::new();
    let g = s
        .add(
            Box::new(LocalSlave::<Gain>::new("g").unwrap()),
            Timing::Sampled,
        )
        .unwrap();
    let p = s
        .add(
            Box::new(LocalSlave::<Integrator>::new("p").unwrap()),
            Timing::Continuous,
        )
        .unwrap();
    s.connect(p, "y", g, "r").unwrap();
    assert_eq!(s.connections().len(), 1);
}

/// h = 0.1, k = 2, r = 1, y(0) = 0. Gauss-Seidel: u_k = 2 (1 - y_k), y_{k+1} = y_k + 0.1 u_k.
/// Jacobi: the plant integrates the previous step's u (u = 0 at initialization).
#[test]
fn gauss_seidel_and_jacobi_step_as_documented() {
    let gs = run(Algorithm::GaussSeidel, Recorder::all());
    assert_eq!(
        gs.columns(),
        ["time", "gain.y", "gain.u", "plant.u", "plant.y"]
    );
    let y: Vec<f64> = gs.rows().map(|r| r[4]).collect();
    let u: Vec<f64> = gs.rows().map(|r| r[2]).collect();
    let mut yy = 0.0;
    for k in 0..4 {
        assert_eq!(y[k], yy, "row {k}");
        assert_eq!(u[k], 2.0 * (1.0 - yy), "row {k}");
        yy += 0.1 * u[k];
    }
    let j = run(Algorithm::Jacobi, Recorder::all());
    let (mut y, mut held) = (0.0, 0.0);
    for (k, r) in j.rows().enumerate() {
        assert_eq!(r[4], y, "row {k}");
        assert_eq!(r[3], held, "row {k}: the plant's input is last step's u");
        held = 2.0 * (1.0 - y);
        assert_eq!(r[2], held, "row {k}");
        y += 0.1 * r[3];
    }
    assert_eq!(
        gs.rows().map(|r| r[0]).collect::<Vec<_>>(),
        [0.0, 0.1, 0.2, 0.30000000000000004]
    );
}

#[test]
fn recorder_selects_columns_and_refuses_unknown_ones() {
    let r = run(Algorithm::GaussSeidel, Recorder::select(&["plant.y"]));
    assert_eq!(r.columns(), ["time", "plant.y"]);
    assert_eq!(r.len(), 4);
    let all = run(Algorithm::GaussSeidel, Recorder::all());
    for (a, b) in r.rows().zip(all.rows()) {
        assert_eq!(a, [b[0], b[4]]);
    }
    let e = Master::new(
        system(),
        Algorithm::GaussSeidel,
        0.1,
        0.3,
        Recorder::select(&["plant.nope"]),
    );
    assert!(matches!(e, Err(Error::Variable(m)) if m.contains("plant.nope")));
    assert!(Master::new(system(), Algorithm::Jacobi, 0.1, 0.25, Recorder::all()).is_err());
}

#[test]
fn start_values_apply_and_refusals_carry_the_layer_message() {
    let mut s = system();
    let p = s.find("plant").unwrap();
    s.set_start(p, "y0", Value::Real(0.5)).unwrap();
    let mut m = Master::new(s, Algorithm::GaussSeidel, 0.1, 0.3, Recorder::all()).unwrap();
    m.initialize().unwrap();
    m.step().unwrap();
    assert_eq!(m.recorder().row(0).unwrap()[4], 0.5);
    let slave = m.system_mut().slave_mut(p).unwrap();
    let e = slave.set_real("y0", 1.0).unwrap_err().to_string();
    assert!(e.contains("fixed parameter"), "{e}");
    let e = slave.set_real("u", f64::NAN).unwrap_err().to_string();
    assert!(e.contains("not a finite number"), "{e}");
    let e = slave.do_step(5.0, 0.1).unwrap_err().to_string();
    assert!(e.contains("does not continue"), "{e}");
}

#[test]
fn state_round_trips_and_reset_returns_to_instantiated() {
    let mut a = LocalSlave::<Integrator>::new("a").unwrap();
    assert_eq!(a.variable("y").unwrap().unit.as_deref(), Some("m"));
    a.setup(0.0, None).unwrap();
    a.exit_init().unwrap();
    a.set_real("u", 1.0).unwrap();
    a.do_step(0.0, 0.5).unwrap();
    let blob = a.save_state().unwrap();
    let mut b = LocalSlave::<Integrator>::new("b").unwrap();
    b.restore_state(&blob, a.time()).unwrap();
    a.do_step(0.5, 0.5).unwrap();
    b.do_step(0.5, 0.5).unwrap();
    assert_eq!(a.get("y").unwrap(), Value::Real(1.0));
    assert_eq!(b.get("y").unwrap(), Value::Real(1.0));
    a.reset().unwrap();
    assert!(a.do_step(0.0, 0.1).is_err(), "reset: not initialized");
    a.setup(0.0, None).unwrap();
    a.exit_init().unwrap();
    assert_eq!(a.get_real("y").unwrap(), 0.0);
}

#[global_allocator]
static COUNTING: nhwmm_test_support::Counting = nhwmm_test_support::Counting;

/// In process the models run on this thread, so this counts the master, the
/// layer and the models together: nothing allocates per step, for both masters.
#[test]
fn the_stepping_loop_does_not_allocate() {
    let a = allocations();
    std::hint::black_box(vec![0u8; 16]);
    assert!(allocations() > a, "the counting allocator counts");
    for algorithm in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        let mut m = Master::new(system(), algorithm, 1e-3, 2.0, Recorder::all()).unwrap();
        m.initialize().unwrap();
        for _ in 0..10 {
            m.step().unwrap();
        }
        let before = allocations();
        m.run().unwrap();
        let n = allocations() - before;
        assert_eq!(
            n,
            0,
            "{algorithm:?}: {n} allocations in {} steps",
            m.steps() - 9
        );
        assert_eq!(m.recorder().len(), m.steps() + 1);
    }
}

/// A slave that discards steps (FMI 2.0 section 4.2.3) as an unstable model does:
/// `discards` times, any step longer than `longest`; it has stepped its model by
/// then (its state is spoiled: only a restore makes the step good again).
struct Flaky {
    inner: LocalSlave<Integrator>,
    discards: usize,
    longest: f64,
    can_keep: bool,
    /// every `(t, h)` asked for, for the test to read
    steps: Asked,
}

type Asked = std::sync::Arc<std::sync::Mutex<Vec<(f64, f64)>>>;

impl Flaky {
    fn new(discards: usize, longest: f64) -> Self {
        Self {
            inner: LocalSlave::new("plant").unwrap(),
            discards,
            longest,
            can_keep: true,
            steps: Asked::default(),
        }
    }
}

impl Slave for Flaky {
    fn do_step(&mut self, t: f64, h: f64) -> nhwmm_cosim::Result<()> {
        self.steps.lock().unwrap().push((t, h));
        self.inner.do_step(t, h)?;
        if self.discards > 0 && h > self.longest {
            self.discards -= 1;
            return Err(Error::Discarded {
                instance: "plant".into(),
                call: format!("fmi2DoStep({t}, {h})"),
                why: Some(format!("unstable step of {h} s")),
            });
        }
        Ok(())
    }
    fn can_keep_state(&self) -> bool {
        self.can_keep
    }
    fn instance_name(&self) -> &str {
        self.inner.instance_name()
    }
    fn model_identifier(&self) -> &str {
        self.inner.model_identifier()
    }
    fn guid(&self) -> &str {
        self.inner.guid()
    }
    fn variables(&self) -> &[nhwmm_cosim::Variable] {
        self.inner.variables()
    }
    fn setup(&mut self, start: f64, stop: Option<f64>) -> nhwmm_cosim::Result<()> {
        self.inner.setup(start, stop)
    }
    fn exit_init(&mut self) -> nhwmm_cosim::Result<()> {
        self.inner.exit_init()
    }
    fn terminate(&mut self) -> nhwmm_cosim::Result<()> {
        self.inner.terminate()
    }
    fn reset(&mut self) -> nhwmm_cosim::Result<()> {
        self.inner.reset()
    }
    fn time(&self) -> f64 {
        self.inner.time()
    }
    fn set_reals(&mut self, vrs: &[u32], xs: &[f64]) -> nhwmm_cosim::Result<()> {
        self.inner.set_reals(vrs, xs)
    }
    fn get_reals_into(&mut self, vrs: &[u32], out: &mut [f64]) -> nhwmm_cosim::Result<()> {
        self.inner.get_reals_into(vrs, out)
    }
    fn set_integers(&mut self, vrs: &[u32], xs: &[i32]) -> nhwmm_cosim::Result<()> {
        self.inner.set_integers(vrs, xs)
    }
    fn get_integers_into(&mut self, vrs: &[u32], out: &mut [i32]) -> nhwmm_cosim::Result<()> {
        self.inner.get_integers_into(vrs, out)
    }
    fn set_booleans(&mut self, vrs: &[u32], xs: &[bool]) -> nhwmm_cosim::Result<()> {
        self.inner.set_booleans(vrs, xs)
    }
    fn get_booleans_into(&mut self, vrs: &[u32], out: &mut [bool]) -> nhwmm_cosim::Result<()> {
        self.inner.get_booleans_into(vrs, out)
    }
    fn set_strings(&mut self, vrs: &[u32], xs: &[&str]) -> nhwmm_cosim::Result<()> {
        self.inner.set_strings(vrs, xs)
    }
    fn get_strings_into(&mut self, vrs: &[u32], out: &mut [String]) -> nhwmm_cosim::Result<()> {
        self.inner.get_strings_into(vrs, out)
    }
    fn save_state(&mut self) -> nhwmm_cosim::Result<Vec<u8>> {
        self.inner.save_state()
    }
    fn restore_state(&mut self, bytes: &[u8], time: f64) -> nhwmm_cosim::Result<()> {
        self.inner.restore_state(bytes, time)
    }
    fn can_vary_step(&self) -> bool {
        self.inner.can_vary_step()
    }
    fn keep_state(&mut self) -> nhwmm_cosim::Result<()> {
        self.inner.keep_state()
    }
    fn restore_kept(&mut self, time: f64) -> nhwmm_cosim::Result<()> {
        self.inner.restore_kept(time)
    }
}

/// [`system_with`] `plant`; runs `[0, 0.3]` at 0.1 s under `policy`:
/// the result, the master and the steps the plant was asked for.
fn run_flaky(
    plant: Flaky,
    policy: OnDiscard,
) -> (nhwmm_cosim::Result<()>, Master, Vec<(f64, f64)>) {
    let asked = plant.steps.clone();
    let s = system_with(Box::new(plant));
    let mut m = Master::new(s, Algorithm::GaussSeidel, 0.1, 0.3, Recorder::all())
        .unwrap()
        .on_discard(policy);
    m.initialize().unwrap();
    let r = m.run();
    let asked = asked.lock().unwrap().clone();
    (r, m, asked)
}

#[test]
fn a_discarded_step_stops_the_run_with_the_fmus_message_by_default() {
    let (r, m, asked) = run_flaky(Flaky::new(1, 0.0), OnDiscard::default());
    let e = r.unwrap_err();
    assert!(matches!(e, Error::Discarded { .. }), "{e:?}");
    assert_eq!(
        e.to_string(),
        "plant: fmi2DoStep(0, 0.1) returned fmi2Discard: unstable step of 0.1 s"
    );
    assert_eq!(asked, [(0.0, 0.1)]);
    assert_eq!(m.recorder().len(), 0, "the discarded step records no row");
}

#[test]
fn a_discarded_step_is_redone_from_the_kept_state_in_halves() {
    let good = run(Algorithm::GaussSeidel, Recorder::all());
    let (r, m, asked) = run_flaky(Flaky::new(1, 0.0), OnDiscard::Retry { halvings: 3 });
    r.unwrap();
    assert_eq!(m.retried_steps(), 1);
    assert_eq!(
        asked,
        [
            (0.0, 0.1),
            (0.0, 0.05),
            (0.05, 0.05),
            (0.1, 0.1),
            (0.2, 0.1)
        ]
    );
    // the spoiled step was undone: the run is the undisturbed one (the integrator
    // is exact for the held input, up to the rounding of two half steps)
    for (a, b) in good.rows().zip(m.recorder().rows()) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-15, "{a:?} {b:?}");
        }
    }
    // steps longer than 0.02 s are discarded as often as they are tried: three
    // halvings (0.0125 s) pass, two (0.025 s) do not; a halving stops at its first
    // discarded sub-step
    let (r, m, asked) = run_flaky(
        Flaky::new(usize::MAX, 0.02),
        OnDiscard::Retry { halvings: 3 },
    );
    r.unwrap();
    assert_eq!(m.retried_steps(), 3);
    assert_eq!(asked.len(), 3 * (1 + 1 + 1 + 8));
    assert_eq!(m.recorder().len(), 4);
    let (r, _, _) = run_flaky(
        Flaky::new(usize::MAX, 0.02),
        OnDiscard::Retry { halvings: 2 },
    );
    assert_eq!(
        r.unwrap_err().to_string(),
        "plant: fmi2DoStep(0, 0.025) returned fmi2Discard: unstable step of 0.025 s; the step from t = 0 was discarded also in 4 sub-steps"
    );
}

#[test]
fn a_slave_that_cannot_restore_its_state_stops_on_a_discard() {
    let mut plant = Flaky::new(1, 0.0);
    plant.can_keep = false;
    let (r, _, asked) = run_flaky(plant, OnDiscard::Retry { halvings: 3 });
    let e = r.unwrap_err().to_string();
    assert!(
        e.ends_with("unstable step of 0.1 s; not retried: the slave cannot restore its state and vary its step (canGetAndSetFMUstate, canHandleVariableCommunicationStepSize)"),
        "{e}"
    );
    assert_eq!(asked, [(0.0, 0.1)]);
}
