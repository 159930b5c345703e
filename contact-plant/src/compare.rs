//! Running NhwmmContactPlant beside NhwmmPlant in process, through `fmi_layer::Model`
//! with the same start values: the harness of the cross-validation and tyre tests
//! (docs/contact.md §2) and of the speed/accuracy table of `nhwmm contact-cost`
//! (docs/benchmarks.md §7).

use crate::ContactPlant;
use fmi_layer::declare::{find, Variable};
use fmi_layer::{Logger, Model, Values, Var};
use model_description::ModelInfo;
use nhwmm_plant::Plant;

/// The communication step [s] (the default experiment's).
pub const H: f64 = nhwmm_robot::cases::STEP;

/// The inputs a [`Run`] sets before each step, in [`Run::step`]'s order.
pub const INPUTS: [&str; 6] = ["tau_R", "tau_L", "tau_1", "tau_2", "F_x", "F_y"];

/// A model of type `M` with `set` applied to its start values, initialized at t = 0,
/// stepped by `h`.
pub struct Run<M: Model> {
    /// the model
    pub model: M,
    /// its variables' values
    pub values: Values,
    info: ModelInfo,
    /// the time [s]
    pub t: f64,
    /// the communication step [s]
    pub h: f64,
}

impl<M: Model> Run<M> {
    /// The model of `set` (names and values of Real variables), communication step [`H`].
    ///
    /// # Panics
    /// On an unknown name or a refused configuration (a harness for tests and tools).
    pub fn new(set: &[(&str, f64)]) -> Self {
        let info = M::model_info();
        let mut values = Values::from_starts(&info);
        for (name, x) in set {
            values.set_real(var(&info, name), *x);
        }
        let model = M::configure(&mut values, 0.0, &Logger::silent())
            .unwrap_or_else(|e| panic!("configure: {e}"));
        Self {
            model,
            values,
            info,
            t: 0.0,
            h: H,
        }
    }

    /// The handle of the variable `name` of type `T`.
    pub fn var<T: Variable>(&self, name: &str) -> Var<T> {
        var(&self.info, name)
    }

    /// The Real variable `name`.
    pub fn get(&self, name: &str) -> f64 {
        self.values.real(self.var(name))
    }

    /// Whether the Boolean variable `name` is set.
    pub fn flag(&self, name: &str) -> bool {
        self.values.boolean(self.var(name))
    }

    /// One communication step under the inputs `u` ([`INPUTS`]).
    ///
    /// # Panics
    /// When the model refuses the step.
    pub fn step(&mut self, u: [f64; 6]) {
        for (name, x) in INPUTS.iter().zip(u) {
            let v = self.var(name);
            self.values.set_real(v, x);
        }
        self.model
            .do_step(&mut self.values, self.t, self.h, &Logger::silent())
            .unwrap_or_else(|e| panic!("t = {}: {e}", self.t));
        self.t += self.h;
    }
}

fn var<T: Variable>(info: &ModelInfo, name: &str) -> Var<T> {
    find(info, name).unwrap_or_else(|| panic!("no variable {name} of this type"))
}

/// The largest distance over `[0, stop]` between NhwmmPlant's and NhwmmContactPlant's
/// base CM and end-effector `(base, end-effector)` [m], under `inputs` (of the time),
/// the contact plant's start values changed by `set`.
pub fn gap(inputs: impl Fn(f64) -> [f64; 6], set: &[(&str, f64)], stop: f64) -> (f64, f64) {
    let mut ideal = Run::<Plant>::new(&[]);
    let mut contact = Run::<ContactPlant>::new(set);
    let (mut base, mut ee) = (0.0f64, 0.0f64);
    for k in 0..(stop / H).round() as usize {
        let u = inputs(k as f64 * H);
        ideal.step(u);
        contact.step(u);
        let d =
            |x: &str, y: &str| (ideal.get(x) - contact.get(x)).hypot(ideal.get(y) - contact.get(y));
        base = base.max(d("x_c", "y_c"));
        ee = ee.max(d("x_e", "y_e"));
    }
    (base, ee)
}
