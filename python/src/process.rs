//! `arching.Process`: the stick-slip process, run in Rust with the GIL released.

use std::fmt::Debug;

use arching::noise::NoiseRule;
use arching::{
    Drawing, Estimate, Lattice, LoadField, Observer, Params, Phase, Propagator, Return, Side,
    SlipEvent, Step, Stepping, StickSlipProcess, Transitions,
};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::params::PyParams;
use crate::rules::{Law, LawSpec, NoiseSpec, Wall, WallSpec, WithRules, with_rules};
use crate::{DefaultRng, Seed, to_py_err};

/// Everything one call of `run` / `run_until` hands back, collected in Rust.
///
/// Each array keeps at most `limit` entries (memory is bounded whatever the length of
/// the run); beyond that it stops growing and `truncated` is set. The counts
/// (`sticks`, `slips`, `transitions`) are always complete.
#[derive(Debug, Default)]
pub(crate) struct Collector {
    /// Record `(t, k)` after every `every`-th stick (`None`: no trace).
    every: Option<u64>,
    limit: usize,
    truncated: bool,
    trace_t: Vec<u64>,
    trace_k: Vec<u64>,
    return_t: Vec<u64>,
    return_tau: Vec<u64>,
    slip_height: Vec<u64>,
    slip_t: Vec<u64>,
    slip_k_before: Vec<u64>,
    slip_reached_zero: Vec<bool>,
    transitions: Transitions,
    sticks: u64,
    slips: u64,
}

impl Observer for Collector {
    #[inline]
    fn on_stick(&mut self, step: &Step) {
        self.sticks += 1;
        if let Some(every) = self.every
            && step.t.is_multiple_of(every)
        {
            if self.trace_t.len() < self.limit {
                self.trace_t.push(step.t);
                self.trace_k.push(step.k);
            } else {
                self.truncated = true;
            }
        }
        self.transitions.on_stick(step);
    }
    #[inline]
    fn on_slip(&mut self, step: &Step) {
        self.slips += 1;
        self.transitions.on_slip(step);
    }
    fn on_slip_event_end(&mut self, event: &SlipEvent) {
        if self.slip_height.len() == self.limit {
            self.truncated = true;
            return;
        }
        self.slip_height.push(event.height);
        self.slip_t.push(event.t);
        self.slip_k_before.push(event.k_before);
        self.slip_reached_zero.push(event.reached_zero);
    }
    fn on_return_to_zero(&mut self, ret: &Return) {
        if self.return_t.len() == self.limit {
            self.truncated = true;
            return;
        }
        self.return_t.push(ret.t);
        self.return_tau.push(ret.tau);
    }
}

/// The load field of one configuration, as arrays.
pub(crate) struct FieldData {
    half_width: usize,
    rows: usize,
    loads: Vec<f64>,
    wall_loads: Vec<f64>,
    q: Vec<f64>,
    wall_numbers: Vec<f64>,
    applied: f64,
    walls: f64,
    free_surface: f64,
    transmits: bool,
}

/// The field of `lattice` under `force`, and its random numbers (NaN where a row is
/// not drawn yet).
pub(crate) fn field_data<D, W: Wall>(
    params: &Params,
    lattice: &Lattice<D>,
    wall: W,
    force: f64,
) -> arching::Result<FieldData> {
    let field = Propagator::with_wall(params, wall).field(lattice, force)?;
    Ok(field_arrays(
        params,
        &field,
        |i, n| lattice.q(i, n),
        |side, n| lattice.wall_number(side, n),
    ))
}

/// `field` as arrays, with the random numbers `q` and `wall_number` give (NaN where
/// they give none).
fn field_arrays(
    params: &Params,
    field: &LoadField,
    q: impl Fn(isize, usize) -> Option<f64>,
    wall_number: impl Fn(Side, usize) -> Option<f64>,
) -> FieldData {
    let l = params.half_width() as isize;
    let rows = params.rows();
    let mut loads = Vec::with_capacity(params.grains());
    let mut qs = Vec::with_capacity(params.grains());
    let mut wall_loads = Vec::with_capacity(2 * rows);
    let mut wall_numbers = Vec::with_capacity(2 * rows);
    for n in 0..rows {
        loads.extend(field.row(n));
        qs.extend((-l..=l).map(|i| q(i, n).unwrap_or(f64::NAN)));
        for side in [Side::Left, Side::Right] {
            wall_loads.push(field.wall_load(side, n));
            wall_numbers.push(wall_number(side, n).unwrap_or(f64::NAN));
        }
    }
    let b = field.balance();
    FieldData {
        half_width: params.half_width(),
        rows,
        loads,
        wall_loads,
        q: qs,
        wall_numbers,
        applied: b.applied(),
        walls: b.walls(),
        free_surface: b.free_surface(),
        transmits: b.transmits(),
    }
}

fn array2(py: Python<'_>, rows: usize, cols: usize, v: Vec<f64>) -> Py<PyArray2<f64>> {
    Array2::from_shape_vec((rows, cols), v)
        .expect("rows * cols values")
        .into_pyarray(py)
        .unbind()
}

/// The load field of one configuration (docs/MODEL.md section 3): ``loads[n, i + L]``
/// is the load of grain ``(i, n)`` (row 0 at the bottom, next to the piston),
/// ``wall_loads[n]`` the loads the left and right walls took in row ``n``; ``q`` and
/// ``wall_numbers`` are the configuration's random numbers. The load is conserved:
/// ``applied = walls + free_surface``, and each row carries what the row below carried
/// less what its walls took. For a picture:
/// ``plt.imshow(field.loads, origin="lower", extent=field.extent)``.
#[pyclass(module = "arching", name = "LoadField", frozen)]
pub struct PyField {
    /// float64[H + 1, 2L + 1]: the load of each grain, rows by columns.
    #[pyo3(get)]
    loads: Py<PyArray2<f64>>,
    /// float64[H + 1, 2]: the loads the left (column 0) and right (column 1) walls took.
    #[pyo3(get)]
    wall_loads: Py<PyArray2<f64>>,
    /// float64[H + 1, 2L + 1]: q of each grain (NaN where a sparse process has not drawn it).
    #[pyo3(get)]
    q: Py<PyArray2<f64>>,
    /// float64[H + 1, 2]: the wall numbers a(left, n), a(right, n).
    #[pyo3(get)]
    wall_numbers: Py<PyArray2<f64>>,
    /// The applied force F.
    #[pyo3(get)]
    applied: f64,
    /// The load all walls took together.
    #[pyo3(get)]
    walls: f64,
    /// The load that reached the free surface (applied = walls + free_surface).
    #[pyo3(get)]
    free_surface: f64,
    /// Whether some load reached the free surface (the configuration slips).
    #[pyo3(get)]
    transmits: bool,
    /// The half-width L.
    #[pyo3(get)]
    half_width: usize,
}

#[pymethods]
impl PyField {
    /// The ``extent`` for ``matplotlib.pyplot.imshow(field.loads, origin="lower",
    /// extent=field.extent)``: columns -L - 1/2 .. L + 1/2, rows -1/2 .. H + 1/2.
    #[getter]
    fn extent(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let l = self.half_width as f64;
        let rows = self.loads.bind(py).shape()[0] as f64;
        Ok((-l - 0.5, l + 0.5, -0.5, rows - 0.5)
            .into_pyobject(py)?
            .into_any()
            .unbind())
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let shape = self.loads.bind(py).shape().to_vec();
        format!(
            "LoadField(shape={shape:?}, applied={:?}, walls={:?}, free_surface={:?})",
            self.applied, self.walls, self.free_surface
        )
    }
}

impl PyField {
    pub(crate) fn new(py: Python<'_>, f: FieldData) -> Self {
        let w = 2 * f.half_width + 1;
        Self {
            loads: array2(py, f.rows, w, f.loads),
            wall_loads: array2(py, f.rows, 2, f.wall_loads),
            q: array2(py, f.rows, w, f.q),
            wall_numbers: array2(py, f.rows, 2, f.wall_numbers),
            applied: f.applied,
            walls: f.walls,
            free_surface: f.free_surface,
            transmits: f.transmits,
            half_width: f.half_width,
        }
    }
}

/// What the Python object needs of a process of any q law and wall rule (and any noise
/// rule: one type, [`NoiseSpec`]). The loops run inside one call (monomorphised); only
/// the call itself goes through the vtable.
trait ProcessOps: Send + Sync + Debug {
    fn run_steps(&mut self, steps: u64, c: &mut Collector) -> arching::Result<()>;
    fn run_until(&mut self, t_end: u64, c: &mut Collector) -> arching::Result<()>;
    fn k(&self) -> u64;
    fn t(&self) -> u64;
    fn force(&self) -> f64;
    fn time(&self) -> f64;
    fn params(&self) -> Params;
    fn drawing(&self) -> Drawing;
    fn stepping(&self) -> Stepping;
    fn noise(&self) -> NoiseSpec;
    fn redraw_share(&self) -> Estimate;
    fn field(&self, force: f64) -> arching::Result<FieldData>;
    fn to_json(&self) -> serde_json::Result<String>;
    fn box_clone(&self) -> Box<dyn ProcessOps>;
}

impl<D: Law, W: Wall> ProcessOps for StickSlipProcess<D, W, DefaultRng, NoiseSpec> {
    fn run_steps(&mut self, steps: u64, c: &mut Collector) -> arching::Result<()> {
        StickSlipProcess::run_steps(self, steps, c)
    }
    fn run_until(&mut self, t_end: u64, c: &mut Collector) -> arching::Result<()> {
        self.run_until_time(t_end, c)
    }
    fn k(&self) -> u64 {
        StickSlipProcess::k(self)
    }
    fn t(&self) -> u64 {
        StickSlipProcess::t(self)
    }
    fn force(&self) -> f64 {
        StickSlipProcess::force(self)
    }
    fn time(&self) -> f64 {
        StickSlipProcess::time(self)
    }
    fn params(&self) -> Params {
        *StickSlipProcess::params(self)
    }
    fn drawing(&self) -> Drawing {
        StickSlipProcess::drawing(self)
    }
    fn stepping(&self) -> Stepping {
        StickSlipProcess::stepping(self)
    }
    fn noise(&self) -> NoiseSpec {
        StickSlipProcess::noise(self).clone()
    }
    fn redraw_share(&self) -> Estimate {
        StickSlipProcess::redraw_share(self)
    }
    /// The field of the configuration the next step tests, as the library's
    /// `StickSlipProcess::field` computes it: the numbers not drawn yet (rows of lazy
    /// drawing, unknown numbers of sparse stepping) are drawn on a copy of the
    /// configuration with a copy of the generator. A sparse configuration reports the
    /// numbers it knows after that pass (NaN for the ones the load never reached).
    fn field(&self, force: f64) -> arching::Result<FieldData> {
        let params = StickSlipProcess::params(self);
        let wall = self.propagator().wall().clone();
        let mut rng = self.rng().clone();
        if let Some(sparse) = self.sparse_lattice() {
            let mut sparse = sparse.clone();
            let field =
                Propagator::with_wall(params, wall).field((&mut sparse, &mut rng), force)?;
            return Ok(field_arrays(
                params,
                &field,
                |i, n| sparse.q(i, n),
                |side, n| sparse.wall_number(side, n),
            ));
        }
        let lattice = self.lattice();
        if lattice.is_drawn() {
            return field_data(params, lattice, wall, force);
        }
        let mut lattice = lattice.clone();
        lattice.draw_rows(lattice.rows(), &mut rng)?;
        field_data(params, &lattice, wall, force)
    }
    fn to_json(&self) -> serde_json::Result<String> {
        serde_json::to_string(self)
    }
    fn box_clone(&self) -> Box<dyn ProcessOps> {
        Box::new(self.clone())
    }
}

/// Builds a process of the chosen rules.
struct Build {
    params: Params,
    seed: u64,
    noise: NoiseSpec,
    drawing: Drawing,
    stepping: Stepping,
}

impl WithRules for Build {
    type Out = arching::Result<Box<dyn ProcessOps>>;
    fn call<D: Law, W: Wall>(self, law: D, wall: W) -> Self::Out {
        let rng = DefaultRng::seed_from_u64(self.seed);
        // The rule first: sparse stepping with a rule that is not uniform is then the
        // crate's `Error::SparseNoise`.
        let p = StickSlipProcess::with_rules(self.params, law, wall, rng)?
            .with_noise(self.noise)?
            .with_stepping(self.stepping)?
            .with_drawing(self.drawing);
        Ok(Box::new(p))
    }
}

/// Reads a saved process of the chosen rules back.
struct Restore<'a>(&'a str);

impl WithRules for Restore<'_> {
    type Out = serde_json::Result<Box<dyn ProcessOps>>;
    fn call<D: Law, W: Wall>(self, _law: D, _wall: W) -> Self::Out {
        // The noise rule is the body's own field (none in a checkpoint from before noise
        // rules: the uniform rule).
        let p: StickSlipProcess<D, W, DefaultRng, NoiseSpec> = serde_json::from_str(self.0)?;
        Ok(Box::new(p))
    }
}

/// The first line of a checkpoint: which Rust types the rest is.
#[derive(Serialize, Deserialize)]
struct Header {
    format: String,
    law: LawSpec,
    wall: WallSpec,
}

/// The tag of checkpoints of this version of the package.
const FORMAT: &str = "arching.Process checkpoint 1";

fn parse_drawing(drawing: &str) -> PyResult<Drawing> {
    match drawing {
        "eager" => Ok(Drawing::Eager),
        "lazy" => Ok(Drawing::Lazy),
        other => Err(PyValueError::new_err(format!(
            "drawing = {other:?} is out of range: allowed \"eager\" or \"lazy\""
        ))),
    }
}

fn drawing_name(d: Drawing) -> &'static str {
    match d {
        Drawing::Lazy => "lazy",
        _ => "eager",
    }
}

/// Reads the keyword `stepping`: `"auto"` (`None`: `Stepping::for_params` of each
/// point, as the analysis's `ChainRun::stepping` takes it), `"dense"` or `"sparse"`.
pub(crate) fn parse_stepping(stepping: &str) -> PyResult<Option<Stepping>> {
    match stepping {
        "auto" => Ok(None),
        "dense" => Ok(Some(Stepping::Dense)),
        "sparse" => Ok(Some(Stepping::Sparse)),
        other => Err(PyValueError::new_err(format!(
            "stepping = {other:?} is out of range: allowed \"auto\", \"dense\" or \"sparse\""
        ))),
    }
}

fn stepping_name(s: Stepping) -> &'static str {
    match s {
        Stepping::Sparse => "sparse",
        _ => "dense",
    }
}

/// The drawing of a process of `stepping`: `drawing` chooses how dense stepping's slips
/// redraw (default eager); sparse stepping has no such choice (a slip forgets every
/// number, each drawn when propagation first reads it), so naming one is an error
/// rather than a choice silently ignored.
/// `choice` is the keyword's, `stepping` the mode it resolves to for `params`.
fn resolve_drawing(
    drawing: Option<&str>,
    choice: Option<Stepping>,
    stepping: Stepping,
    params: &Params,
) -> PyResult<Drawing> {
    match (drawing, stepping) {
        (None, _) => Ok(Drawing::Eager),
        (Some(d), Stepping::Dense) => parse_drawing(d),
        (Some(d), _) => {
            parse_drawing(d)?;
            let why = if choice.is_none() {
                format!(
                    "stepping = \"auto\" is sparse at half_width = {} (sparse from {})",
                    params.half_width(),
                    Stepping::SPARSE_FROM_HALF_WIDTH
                )
            } else {
                "stepping = \"sparse\"".to_owned()
            };
            Err(PyValueError::new_err(format!(
                "drawing = {d:?} applies to dense stepping only, and {why}: pass \
                 stepping=\"dense\" to choose how slips redraw, or leave drawing out"
            )))
        }
    }
}

/// The stick-slip process (docs/MODEL.md section 4), seeded: the same seed gives the
/// same numbers as the Rust crate's ``StickSlipProcess``.
///
/// ``Process(params, seed, *, law=None, wall=None, noise=None, stepping="auto",
/// drawing=None)``: ``law`` is the q law (``UniformQ()`` by default, ``ConstantQ(q)``,
/// ``BetaQ(a, b)``), ``wall`` the wall rule (``AnchoringWall()`` by default,
/// ``FrictionWall(mu)``, ``ReflectingWall()``, ``PeriodicSides()``), ``noise`` the rule
/// of which numbers a stick redraws (docs/MODEL.md, "Noise rules"): ``UniformNoise()``
/// by default (the paper's: each number with probability ``params.noise``),
/// ``LoadNoise(gamma, floor, wall=None)``, ``WallNoise()``, ``DepthNoise(profile)``.
/// A rule other than the uniform one is drawn number by number from the whole
/// configuration, so the process steps densely: ``"auto"`` is then dense at any size,
/// and ``stepping="sparse"`` raises ``ValueError``. ``redraw_share`` is the mean share
/// of the numbers a stick redraws.
///
/// ``stepping`` is how the process keeps its configuration and steps: ``"dense"``
/// stores and redraws all N numbers (a step costs O(N)); ``"sparse"`` draws a number
/// only when propagation reads it and forgets numbers instead of redrawing them (a
/// step costs what the loaded grains cost, much faster at large L); ``"auto"`` (the
/// default) is sparse from ``half_width = 150`` up and dense below, from the geometry
/// alone (and the noise rule), so a seed gives the same numbers on every machine. Both
/// are exact (the same law for everything observed) but give different numbers for the
/// same seed.
///
/// ``drawing`` is how a dense process's slips redraw the configuration (``"eager"``,
/// the default: all numbers at once; ``"lazy"``: a row when propagation reaches it, the
/// same law but other numbers for the same seed). Sparse stepping has no such choice:
/// naming a ``drawing`` for a sparse process raises ``ValueError``.
///
/// ``run(steps)`` and ``run_until(time)`` run whole in Rust with the GIL released and
/// return a ``Run`` of numpy arrays. The process pickles: the pickle is a checkpoint
/// (parameters, configuration, generator state, counters) from which the copy goes on
/// bit for bit, noise rule included; ``copy.deepcopy`` works the same way.
#[pyclass(module = "arching", name = "Process")]
#[derive(Debug)]
pub struct PyProcess {
    inner: Box<dyn ProcessOps>,
    law: LawSpec,
    wall: WallSpec,
}

/// The arrays of one run.
#[pyclass(module = "arching", name = "Run", frozen)]
pub struct PyRun {
    /// uint64[n]: time index t of each trace sample (after a stick).
    #[pyo3(get)]
    trace_t: Py<PyArray1<u64>>,
    /// uint64[n]: force index k of each trace sample.
    #[pyo3(get)]
    trace_k: Py<PyArray1<u64>>,
    /// float64[n]: the time t dt of each trace sample.
    #[pyo3(get)]
    trace_time: Py<PyArray1<f64>>,
    /// float64[n]: the force k dF of each trace sample.
    #[pyo3(get)]
    trace_force: Py<PyArray1<f64>>,
    /// uint64[m]: the return times tau (in units of t) of the force to zero.
    #[pyo3(get)]
    return_times: Py<PyArray1<u64>>,
    /// uint64[m]: the time index t of each return to zero.
    #[pyo3(get)]
    return_t: Py<PyArray1<u64>>,
    /// uint64[s]: the height (number of dF) of each slip event that ended.
    #[pyo3(get)]
    slip_heights: Py<PyArray1<u64>>,
    /// uint64[s]: the time index of each slip event.
    #[pyo3(get)]
    slip_t: Py<PyArray1<u64>>,
    /// uint64[s]: the force index just before each slip event.
    #[pyo3(get)]
    slip_k_before: Py<PyArray1<u64>>,
    /// bool[s]: whether each slip event ended at zero force.
    #[pyo3(get)]
    slip_reached_zero: Py<PyArray1<bool>>,
    /// uint64[2, 2]: transitions[from, to] between consecutive tested steps
    /// (0 = stick, 1 = slip).
    #[pyo3(get)]
    transitions: Py<PyArray2<u64>>,
    /// The number of stick steps of the run.
    #[pyo3(get)]
    sticks: u64,
    /// The number of slip steps of the run.
    #[pyo3(get)]
    slips: u64,
    /// Whether an array reached ``max_records`` and stopped growing (the counts and the
    /// state are complete).
    #[pyo3(get)]
    truncated: bool,
    q_s: (f64, f64),
    p_s: (f64, f64),
}

#[pymethods]
impl PyRun {
    /// The steps of the run (sticks + slips).
    #[getter]
    fn steps(&self) -> u64 {
        self.sticks + self.slips
    }
    /// Empirical q_s (fraction of stick -> slip among transitions from a stick) and its
    /// binomial standard error.
    #[getter]
    fn q_s(&self) -> crate::PyEstimate {
        self.q_s.into()
    }
    /// Empirical p_s (fraction of slip -> slip among transitions from a slip) and its
    /// binomial standard error.
    #[getter]
    fn p_s(&self) -> crate::PyEstimate {
        self.p_s.into()
    }
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "Run(steps={}, sticks={}, slips={}, trace samples={}, returns={}, slip events={})",
            self.sticks + self.slips,
            self.sticks,
            self.slips,
            self.trace_t.bind(py).len(),
            self.return_times.bind(py).len(),
            self.slip_heights.bind(py).len()
        )
    }
}

fn vec1<T: numpy::Element>(py: Python<'_>, v: Vec<T>) -> Py<PyArray1<T>> {
    PyArray1::from_vec(py, v).unbind()
}

impl PyRun {
    fn new(py: Python<'_>, c: Collector, params: &Params) -> Self {
        let (df, dt) = (params.force_step(), params.time_step());
        let trace_time = c.trace_t.iter().map(|&t| t as f64 * dt).collect();
        let trace_force = c.trace_k.iter().map(|&k| k as f64 * df).collect();
        let tr = &c.transitions;
        let counts = vec![
            tr.count(Phase::Stick, Phase::Stick),
            tr.count(Phase::Stick, Phase::Slip),
            tr.count(Phase::Slip, Phase::Stick),
            tr.count(Phase::Slip, Phase::Slip),
        ];
        let (q, p) = (tr.q_s(), tr.p_s());
        Self {
            trace_t: vec1(py, c.trace_t),
            trace_k: vec1(py, c.trace_k),
            trace_time: vec1(py, trace_time),
            trace_force: vec1(py, trace_force),
            return_times: vec1(py, c.return_tau),
            return_t: vec1(py, c.return_t),
            slip_heights: vec1(py, c.slip_height),
            slip_t: vec1(py, c.slip_t),
            slip_k_before: vec1(py, c.slip_k_before),
            slip_reached_zero: vec1(py, c.slip_reached_zero),
            transitions: Array2::from_shape_vec((2, 2), counts)
                .expect("four counts")
                .into_pyarray(py)
                .unbind(),
            sticks: c.sticks,
            slips: c.slips,
            truncated: c.truncated,
            q_s: (q.value, q.std_error),
            p_s: (p.value, p.std_error),
        }
    }
}

/// The default `max_records`: the Rust `ForceTrace`'s default capacity, 2^24 entries
/// per array (128 MiB for a `uint64` array).
const MAX_RECORDS: usize = arching::ForceTrace::DEFAULT_LIMIT;

fn collector(trace_every: Option<u64>, max_records: usize) -> PyResult<Collector> {
    if trace_every == Some(0) {
        return Err(to_py_err(arching::Error::Setting {
            name: "trace decimation",
            value: 0,
            allowed: ">= 1 (or None for no trace)",
        }));
    }
    Ok(Collector {
        every: trace_every,
        limit: max_records,
        ..Collector::default()
    })
}

/// Warns (`RuntimeWarning`) when a run's arrays were cut at `max_records`.
fn warn_if_truncated(py: Python<'_>, run: &PyRun) -> PyResult<()> {
    if run.truncated {
        let category = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
        PyErr::warn(
            py,
            &category,
            c"run: an array reached max_records and stopped growing (Run.truncated); \
              decimate the trace (trace_every) or run in shorter pieces",
            1,
        )?;
    }
    Ok(())
}

#[pymethods]
impl PyProcess {
    #[new]
    #[pyo3(signature = (
        params, seed, *, law = None, wall = None, noise = None, stepping = "auto", drawing = None,
    ))]
    fn py_new(
        params: &PyParams,
        seed: Seed,
        law: Option<&Bound<'_, PyAny>>,
        wall: Option<&Bound<'_, PyAny>>,
        noise: Option<&Bound<'_, PyAny>>,
        stepping: &str,
        drawing: Option<&str>,
    ) -> PyResult<Self> {
        let law = LawSpec::extract(law)?;
        let wall = WallSpec::extract(wall)?;
        let noise = NoiseSpec::extract(noise)?;
        let choice = parse_stepping(stepping)?;
        // "auto": the geometry's choice for the uniform rule; any other steps densely.
        let stepping = choice.unwrap_or_else(|| match noise.uniform(&params.0) {
            Some(_) => Stepping::for_params(&params.0),
            None => Stepping::Dense,
        });
        let build = Build {
            params: params.0,
            seed: seed.0,
            noise,
            drawing: resolve_drawing(drawing, choice, stepping, &params.0)?,
            stepping,
        };
        let inner = with_rules(&law, wall, build).map_err(to_py_err)?;
        Ok(Self { inner, law, wall })
    }

    /// Runs ``steps`` steps (sticks and slips alike) in Rust, without the GIL, and
    /// returns their trace, return times, slip events and transition counts.
    ///
    /// The trace holds ``(t, k)`` after every ``trace_every``-th time index (a stick);
    /// ``None`` records none. Each array keeps at most ``max_records`` entries (then
    /// ``Run.truncated`` is set and a ``RuntimeWarning`` is issued).
    #[pyo3(
        signature = (steps, *, trace_every = Some(1), max_records = MAX_RECORDS),
        text_signature = "($self, steps, *, trace_every=1, max_records=2**24)"
    )]
    fn run(
        &mut self,
        py: Python<'_>,
        steps: u64,
        trace_every: Option<u64>,
        max_records: usize,
    ) -> PyResult<PyRun> {
        let mut c = collector(trace_every, max_records)?;
        let inner = &mut self.inner;
        let done = py.detach(|| inner.run_steps(steps, &mut c));
        let run = PyRun::new(py, c, &self.inner.params());
        done.map_err(to_py_err)?;
        warn_if_truncated(py, &run)?;
        Ok(run)
    }

    /// Runs until the time ``t dt`` reaches ``time`` (or the time index reaches ``t``;
    /// give one of the two), ending right after the stick that reaches it; the arrays
    /// as for ``run``.
    #[pyo3(
        signature = (time = None, *, t = None, trace_every = Some(1), max_records = MAX_RECORDS),
        text_signature = "($self, time=None, *, t=None, trace_every=1, max_records=2**24)"
    )]
    fn run_until(
        &mut self,
        py: Python<'_>,
        time: Option<f64>,
        t: Option<u64>,
        trace_every: Option<u64>,
        max_records: usize,
    ) -> PyResult<PyRun> {
        let mut c = collector(trace_every, max_records)?;
        let dt = self.inner.params().time_step();
        let t_end = match (time, t) {
            (Some(_), Some(_)) | (None, None) => {
                return Err(PyValueError::new_err("give either time or t, exactly one"));
            }
            (None, Some(t)) => t,
            (Some(time), None) => time_index(time, dt)?,
        };
        let inner = &mut self.inner;
        let done = py.detach(|| inner.run_until(t_end, &mut c));
        let run = PyRun::new(py, c, &self.inner.params());
        done.map_err(to_py_err)?;
        warn_if_truncated(py, &run)?;
        Ok(run)
    }

    /// The load field of the current configuration under ``force`` (propagation is
    /// linear: the field at force F is F times the field at 1): the configuration the
    /// next step tests, so ``field.transmits`` says whether it slips (at k > 0). The
    /// numbers not drawn yet (lazy drawing's rows, sparse stepping's unknown numbers)
    /// are drawn on a copy with a copy of the generator: the process is untouched. A
    /// sparse process's ``q`` and ``wall_numbers`` are NaN where the load never reached.
    #[pyo3(signature = (force = 1.0))]
    fn load_field(&self, py: Python<'_>, force: f64) -> PyResult<PyField> {
        let inner = &self.inner;
        let data = py.detach(|| inner.field(force)).map_err(to_py_err)?;
        Ok(PyField::new(py, data))
    }

    /// The force index k (F = k dF).
    #[getter]
    fn k(&self) -> u64 {
        self.inner.k()
    }
    /// The time index t.
    #[getter]
    fn t(&self) -> u64 {
        self.inner.t()
    }
    /// The force F = k dF.
    #[getter]
    fn force(&self) -> f64 {
        self.inner.force()
    }
    /// The time t dt.
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }
    /// The parameters.
    #[getter]
    fn params(&self) -> PyParams {
        PyParams(self.inner.params())
    }
    /// How slips redraw the configuration of a dense process: "eager" or "lazy";
    /// ``None`` for a sparse process (its slips forget every number).
    #[getter]
    fn drawing(&self) -> Option<&'static str> {
        match self.inner.stepping() {
            Stepping::Dense => Some(drawing_name(self.inner.drawing())),
            _ => None,
        }
    }
    /// The stepping in use: "dense" or "sparse" (``"auto"`` resolved).
    #[getter]
    fn stepping(&self) -> &'static str {
        stepping_name(self.inner.stepping())
    }
    /// The q law.
    #[getter]
    fn law(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.law.to_py(py)
    }
    /// The wall rule.
    #[getter]
    fn wall(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.wall.to_py(py)
    }
    /// The noise rule of the redraws after a stick.
    #[getter]
    fn noise(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.inner.noise().to_py(py)
    }
    /// The mean share of the N numbers a stick redraws, sum_x p_x / N averaged over the
    /// sticks, as an ``Estimate`` with its regenerative error (over the cycles "sticks,
    /// then a slip"): ``params.noise`` exactly for the uniform rule, and exact (error 0)
    /// whenever every stick redrew the same share (a rule that does not read loads).
    /// Counted since the process was built or restored (a checkpoint does not carry it);
    /// NaN while there is nothing to count: before the first stick, and for a share that
    /// varies (the load rule) before the first cycle has ended.
    #[getter]
    fn redraw_share(&self) -> crate::PyEstimate {
        self.inner.redraw_share().into()
    }

    fn __repr__(&self) -> String {
        format!(
            "Process(k={}, t={}, {:?}, {:?}, noise={}, stepping={:?}, drawing={:?})",
            self.inner.k(),
            self.inner.t(),
            self.law,
            self.wall,
            self.inner.noise().repr(),
            self.stepping(),
            self.drawing()
        )
    }

    fn __copy__(&self) -> Self {
        Self {
            inner: self.inner.box_clone(),
            law: self.law.clone(),
            wall: self.wall,
        }
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.__copy__()
    }

    /// The checkpoint: parameters, configuration, generator state and counters, as
    /// bytes (JSON, every float bit for bit). ``pickle`` uses it.
    fn __getstate__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let header = Header {
            format: FORMAT.to_owned(),
            law: self.law.clone(),
            wall: self.wall,
        };
        let head = serde_json::to_string(&header).map_err(json_err)?;
        let body = self.inner.to_json().map_err(json_err)?;
        Ok(PyBytes::new(py, format!("{head}\n{body}").as_bytes()))
    }

    /// Restores a checkpoint made by ``__getstate__`` (validated on the way in).
    fn __setstate__(&mut self, state: &[u8]) -> PyResult<()> {
        let text = std::str::from_utf8(state)
            .map_err(|e| PyValueError::new_err(format!("checkpoint is not UTF-8: {e}")))?;
        let (head, body) = text
            .split_once('\n')
            .ok_or_else(|| PyValueError::new_err("checkpoint has no header line"))?;
        let header: Header = serde_json::from_str(head).map_err(json_err)?;
        if header.format != FORMAT {
            return Err(PyValueError::new_err(format!(
                "checkpoint format {:?} is not {FORMAT:?}",
                header.format
            )));
        }
        let inner = with_rules(&header.law, header.wall, Restore(body)).map_err(json_err)?;
        *self = Self {
            inner,
            law: header.law,
            wall: header.wall,
        };
        Ok(())
    }

    /// Pickling: a placeholder process that ``__setstate__`` then replaces.
    fn __getnewargs__(&self) -> (PyParams, u64) {
        (PyParams(self.inner.params()), 0)
    }
}

fn json_err(e: serde_json::Error) -> PyErr {
    PyValueError::new_err(format!("checkpoint: {e}"))
}

/// The first time index whose time `t dt` is at least `time`.
fn time_index(time: f64, dt: f64) -> PyResult<u64> {
    const MAX: f64 = 9.0e15; // below 2^53: t and t dt stay exact integers / products
    if !(time >= 0.0 && time.is_finite()) || (time / dt).ceil() > MAX {
        return Err(PyValueError::new_err(format!(
            "time = {time} is out of range: allowed 0 <= time <= {MAX:e} dt"
        )));
    }
    let mut t = (time / dt).ceil() as u64;
    while t > 0 && (t - 1) as f64 * dt >= time {
        t -= 1;
    }
    while (t as f64) * dt < time {
        t += 1;
    }
    Ok(t)
}

/// The load field of a fresh configuration drawn from ``seed`` (the first configuration
/// of ``Process(params, seed, law=law, wall=wall)``) under the applied force ``force``,
/// as a ``LoadField`` (2D numpy arrays, rows by columns). Raises ``ValueError`` for a
/// negative or non-finite force.
#[pyfunction]
#[pyo3(signature = (params, seed, *, force = 1.0, law = None, wall = None))]
pub fn load_field(
    py: Python<'_>,
    params: &PyParams,
    seed: Seed,
    force: f64,
    law: Option<&Bound<'_, PyAny>>,
    wall: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyField> {
    struct Fresh {
        params: Params,
        seed: u64,
        force: f64,
    }
    impl WithRules for Fresh {
        type Out = arching::Result<FieldData>;
        fn call<D: Law, W: Wall>(self, law: D, wall: W) -> Self::Out {
            let mut rng = DefaultRng::seed_from_u64(self.seed);
            let lattice = Lattice::new(&self.params, law, &mut rng)?;
            field_data(&self.params, &lattice, wall, self.force)
        }
    }
    let law = LawSpec::extract(law)?;
    let wall = WallSpec::extract(wall)?;
    let fresh = Fresh {
        params: params.0,
        seed: seed.0,
        force,
    };
    let data = py
        .detach(|| with_rules(&law, wall, fresh))
        .map_err(to_py_err)?;
    Ok(PyField::new(py, data))
}

/// Bench helper: the plain Rust loop (``StickSlipProcess::run_steps`` with no observer)
/// for ``steps`` steps from ``seed``; returns the seconds it took (construction
/// excluded), measured in Rust without the GIL.
#[pyfunction]
pub fn _rust_run_seconds(
    py: Python<'_>,
    params: &PyParams,
    seed: Seed,
    steps: u64,
) -> PyResult<f64> {
    let params = params.0;
    py.detach(|| {
        let mut p = StickSlipProcess::new(params, seed.0)?;
        let start = std::time::Instant::now();
        p.run_steps(steps, &mut ())?;
        std::hint::black_box(p.k());
        Ok(start.elapsed().as_secs_f64())
    })
    .map_err(to_py_err)
}
