//! The analysis entry points: alpha_c, the stick fraction, p_s, q_s, and sweeps over
//! many parameter points (in parallel, without the GIL, the same numbers on any
//! number of threads).

use arching::analysis::critical::{self, ChainRun, DriftZeroSearch};
use arching::analysis::{mean_field, sweep};
use arching::{Estimate, Params, Stepping};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::params::PyParams;
use crate::process::parse_stepping;
use crate::rules::{Law, LawSpec, Wall, WallSpec, WithRules, with_rules};
use crate::{PyEstimate, to_py_err};

/// The settings of the critical-point search, as Python gives them.
#[derive(Debug, Clone, Copy)]
pub(crate) struct AlphaCSettings {
    pub(crate) steps: u64,
    pub(crate) lower: f64,
    pub(crate) upper: f64,
    pub(crate) points_per_round: usize,
    pub(crate) rounds: usize,
    pub(crate) tolerance: f64,
    pub(crate) min_half_width: f64,
    /// `None` for `"auto"` (each point's `Stepping::for_params`).
    pub(crate) stepping: Option<Stepping>,
}

/// What the critical-point search found.
#[derive(Debug, Clone)]
pub(crate) struct AlphaCData {
    estimate: Estimate,
    alphas: Vec<f64>,
    stick_fractions: Vec<f64>,
    errors: Vec<f64>,
    rounds: usize,
}

/// The ONE place the package computes alpha_c: every Python entry point that needs it
/// calls this function, so switching the estimator behind it (for instance to a
/// one-call `alpha_c` of the crate) changes one body.
pub(crate) fn critical_point(
    params: &Params,
    s: &AlphaCSettings,
    seed: u64,
) -> arching::Result<AlphaCData> {
    let search = DriftZeroSearch {
        lower: s.lower,
        upper: s.upper,
        points_per_round: s.points_per_round,
        rounds: s.rounds,
        tolerance: s.tolerance,
        min_half_width: s.min_half_width,
        run: ChainRun {
            stepping: s.stepping,
            ..ChainRun::for_noise(params.noise(), s.steps)
        },
    };
    let found = critical::find_drift_zero(params, &search, seed)?;
    let mut points = found.points;
    points.sort_by(|a, b| a.alpha.total_cmp(&b.alpha));
    Ok(AlphaCData {
        estimate: found.estimate.alpha_c,
        alphas: points.iter().map(|d| d.alpha).collect(),
        stick_fractions: points.iter().map(|d| d.stick_fraction.value).collect(),
        errors: points.iter().map(|d| d.stick_fraction.std_error).collect(),
        rounds: found.rounds,
    })
}

/// The critical point alpha_c with its standard error, and the points measured.
#[pyclass(module = "arching", name = "CriticalPoint", frozen)]
pub struct PyCriticalPoint {
    /// alpha_c.
    #[pyo3(get)]
    value: f64,
    /// Its standard error.
    #[pyo3(get)]
    std_error: f64,
    /// float64[n]: every alpha measured, in increasing order.
    #[pyo3(get)]
    alphas: Py<PyArray1<f64>>,
    /// float64[n]: the stick fraction pi_J at each alpha.
    #[pyo3(get)]
    stick_fractions: Py<PyArray1<f64>>,
    /// float64[n]: the batch-means standard error of each pi_J.
    #[pyo3(get)]
    errors: Py<PyArray1<f64>>,
    /// The number of rounds the search ran.
    #[pyo3(get)]
    rounds: usize,
}

#[pymethods]
impl PyCriticalPoint {
    /// alpha_c and its error as an ``Estimate``.
    #[getter]
    fn estimate(&self) -> PyEstimate {
        (self.value, self.std_error).into()
    }
    fn __repr__(&self) -> String {
        format!(
            "CriticalPoint(value={:?}, std_error={:?}, rounds={})",
            self.value, self.std_error, self.rounds
        )
    }
}

fn chain_run(
    p: &Params,
    steps: u64,
    burn_in: Option<u64>,
    batch: Option<u64>,
    stepping: Option<Stepping>,
) -> ChainRun {
    let mut run = ChainRun {
        stepping,
        ..ChainRun::for_noise(p.noise(), steps)
    };
    if let Some(b) = batch {
        run.batch = b;
    }
    if let Some(b) = burn_in {
        run.burn_in = b;
    }
    run
}

#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (
    params, *, seed, steps = 200_000, lower = 0.0, upper = 1.0, points_per_round = 6,
    rounds = 6, tolerance = 0.002, min_half_width = 0.01, stepping = "auto",
))]
/// alpha_c(p, R_c, b) where the stick fraction pi_J of the configuration chain crosses
/// 1/2 (docs/MODEL.md section 5), by a bracketing search whose points run in parallel.
///
/// The search starts from ``[lower, upper]`` with ``points_per_round`` values of alpha
/// per round, each run for ``steps`` recorded steps of the chain (burn-in and batch
/// length scaled to the noise p), narrows the bracket round by round, and stops when
/// the error is at most ``tolerance`` or after ``rounds`` rounds. ``params.alpha`` is
/// ignored; the q law and walls are the paper's. Every chain of the search steps as
/// ``stepping`` says: ``"auto"`` (sparse from ``half_width = 150``, dense below),
/// ``"dense"`` or ``"sparse"``, as for ``Process``. Returns a ``CriticalPoint`` (value,
/// std_error, and every point measured). Raises ``ValueError`` for invalid settings or
/// when no crossing can be fitted.
pub fn alpha_c(
    py: Python<'_>,
    params: &PyParams,
    seed: u64,
    steps: u64,
    lower: f64,
    upper: f64,
    points_per_round: usize,
    rounds: usize,
    tolerance: f64,
    min_half_width: f64,
    stepping: &str,
) -> PyResult<PyCriticalPoint> {
    let settings = AlphaCSettings {
        steps,
        lower,
        upper,
        points_per_round,
        rounds,
        tolerance,
        min_half_width,
        stepping: parse_stepping(stepping)?,
    };
    let p = params.0;
    let d = py
        .detach(|| critical_point(&p, &settings, seed))
        .map_err(to_py_err)?;
    Ok(PyCriticalPoint {
        value: d.estimate.value,
        std_error: d.estimate.std_error,
        alphas: PyArray1::from_vec(py, d.alphas).unbind(),
        stick_fractions: PyArray1::from_vec(py, d.stick_fractions).unbind(),
        errors: PyArray1::from_vec(py, d.errors).unbind(),
        rounds: d.rounds,
    })
}

/// The stick fraction of the chosen rules at one point (the stepping is the run's).
#[derive(Clone, Copy)]
struct StickFraction<'a> {
    params: &'a Params,
    run: ChainRun,
    seed: u64,
}

impl WithRules for StickFraction<'_> {
    type Out = arching::Result<Estimate>;
    fn call<D: Law, W: Wall>(self, law: D, wall: W) -> Self::Out {
        critical::stick_fraction_with(self.params, law, wall, &self.run, self.seed)
            .map(|d| d.stick_fraction)
    }
}

#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (
    params, *, seed, steps = 200_000, burn_in = None, batch = None, law = None, wall = None,
    stepping = "auto",
))]
/// The stationary stick fraction pi_J of the configuration chain (the dynamics without
/// the floor at F = 0), with its batch-means standard error, over ``steps`` recorded
/// steps after ``burn_in`` (batches of ``batch`` steps; both default to the noise's
/// correlation time). ``stepping`` is ``"auto"`` (sparse from ``half_width = 150``,
/// dense below), ``"dense"`` or ``"sparse"``, as for ``Process``. Returns an
/// ``Estimate``.
pub fn stick_fraction(
    py: Python<'_>,
    params: &PyParams,
    seed: u64,
    steps: u64,
    burn_in: Option<u64>,
    batch: Option<u64>,
    law: Option<&Bound<'_, PyAny>>,
    wall: Option<&Bound<'_, PyAny>>,
    stepping: &str,
) -> PyResult<PyEstimate> {
    let (law, wall) = (LawSpec::extract(law)?, WallSpec::extract(wall)?);
    let p = params.0;
    let f = StickFraction {
        params: &p,
        run: chain_run(&p, steps, burn_in, batch, parse_stepping(stepping)?),
        seed,
    };
    py.detach(|| with_rules(&law, wall, f))
        .map(PyEstimate::from)
        .map_err(to_py_err)
}

#[pyfunction]
#[pyo3(signature = (params, *, seed, samples = 100_000))]
/// p_s: the fraction of fresh configurations that slip, with its binomial error.
pub fn p_s(py: Python<'_>, params: &PyParams, seed: u64, samples: u64) -> PyResult<PyEstimate> {
    let p = params.0;
    py.detach(|| mean_field::p_s(&p, samples, seed))
        .map(PyEstimate::from)
        .map_err(to_py_err)
}

#[pyfunction]
#[pyo3(signature = (params, *, seed, samples = 100_000, noise = None))]
/// The mean-field q_s(p): the fraction of freshly drawn stuck configurations that slip
/// after each number is redrawn with probability ``noise`` (default: ``params.noise``).
pub fn q_s(
    py: Python<'_>,
    params: &PyParams,
    seed: u64,
    samples: u64,
    noise: Option<f64>,
) -> PyResult<PyEstimate> {
    let p = params.0;
    let noise = noise.unwrap_or(p.noise());
    py.detach(|| mean_field::q_s_fresh(&p, noise, samples, seed))
        .map(PyEstimate::from)
        .map_err(to_py_err)
}

/// Runs `f` over `points` through the crate's sweep (point `j` seeded by
/// `point_seed(seed, j)`), on `threads` threads (default: all cores), without the GIL.
fn run_sweep<T, F>(
    py: Python<'_>,
    points: &[PyParams],
    seed: u64,
    threads: Option<usize>,
    f: F,
) -> PyResult<Vec<T>>
where
    T: Send,
    F: Fn(&Params, u64) -> arching::Result<T> + Sync + Send,
{
    let params: Vec<Params> = points.iter().map(|p| p.0).collect();
    let go = || sweep::run(&params, seed, |_, p, s| f(p, s));
    let result = match threads {
        None => py.detach(go),
        Some(0) => {
            return Err(to_py_err(arching::Error::Setting {
                name: "threads",
                value: 0,
                allowed: ">= 1 (or None for all cores)",
            }));
        }
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| PyValueError::new_err(format!("threads = {n}: {e}")))?;
            py.detach(|| pool.install(go))
        }
    };
    result.map_err(to_py_err)
}

type Arrays<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

fn estimates_to_arrays(py: Python<'_>, e: Vec<Estimate>) -> Arrays<'_> {
    let v = PyArray1::from_iter(py, e.iter().map(|e| e.value));
    let s = PyArray1::from_iter(py, e.iter().map(|e| e.std_error));
    (v, s)
}

#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (
    points, *, seed, steps = 200_000, burn_in = None, batch = None, law = None, wall = None,
    threads = None, stepping = "auto",
))]
/// ``stick_fraction`` at every point of ``points``, in parallel; returns the values
/// and their standard errors as two float64 arrays. ``stepping`` as for
/// ``stick_fraction`` (``"auto"`` chooses per point, from its own half-width).
pub fn stick_fraction_sweep<'py>(
    py: Python<'py>,
    points: Vec<PyParams>,
    seed: u64,
    steps: u64,
    burn_in: Option<u64>,
    batch: Option<u64>,
    law: Option<&Bound<'py, PyAny>>,
    wall: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
    stepping: &str,
) -> PyResult<Arrays<'py>> {
    let (law, wall) = (LawSpec::extract(law)?, WallSpec::extract(wall)?);
    let stepping = parse_stepping(stepping)?;
    let e = run_sweep(py, &points, seed, threads, |p, s| {
        let f = StickFraction {
            params: p,
            run: chain_run(p, steps, burn_in, batch, stepping),
            seed: s,
        };
        with_rules(&law, wall, f)
    })?;
    Ok(estimates_to_arrays(py, e))
}

#[pyfunction]
#[pyo3(signature = (points, *, seed, samples = 100_000, threads = None))]
/// ``p_s`` at every point of ``points``, in parallel: (values, standard errors).
pub fn p_s_sweep(
    py: Python<'_>,
    points: Vec<PyParams>,
    seed: u64,
    samples: u64,
    threads: Option<usize>,
) -> PyResult<Arrays<'_>> {
    let e = run_sweep(py, &points, seed, threads, |p, s| {
        mean_field::p_s(p, samples, s)
    })?;
    Ok(estimates_to_arrays(py, e))
}

#[pyfunction]
#[pyo3(signature = (points, *, seed, samples = 100_000, threads = None))]
/// The mean-field ``q_s`` (at each point's own noise) at every point of ``points``, in
/// parallel: (values, standard errors).
pub fn q_s_sweep(
    py: Python<'_>,
    points: Vec<PyParams>,
    seed: u64,
    samples: u64,
    threads: Option<usize>,
) -> PyResult<Arrays<'_>> {
    let e = run_sweep(py, &points, seed, threads, |p, s| {
        mean_field::q_s_fresh(p, p.noise(), samples, s)
    })?;
    Ok(estimates_to_arrays(py, e))
}

#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (
    points, *, seed, steps = 200_000, lower = 0.0, upper = 1.0, points_per_round = 6,
    rounds = 6, tolerance = 0.002, min_half_width = 0.01, threads = None, stepping = "auto",
))]
/// ``alpha_c`` at every point of ``points`` (their own alpha is ignored), in parallel:
/// (values, standard errors). ``stepping`` as for ``alpha_c`` (``"auto"`` chooses per
/// point, from its own half-width).
pub fn alpha_c_sweep<'py>(
    py: Python<'py>,
    points: Vec<PyParams>,
    seed: u64,
    steps: u64,
    lower: f64,
    upper: f64,
    points_per_round: usize,
    rounds: usize,
    tolerance: f64,
    min_half_width: f64,
    threads: Option<usize>,
    stepping: &str,
) -> PyResult<Arrays<'py>> {
    let settings = AlphaCSettings {
        steps,
        lower,
        upper,
        points_per_round,
        rounds,
        tolerance,
        min_half_width,
        stepping: parse_stepping(stepping)?,
    };
    let e = run_sweep(py, &points, seed, threads, |p, s| {
        critical_point(p, &settings, s).map(|d| d.estimate)
    })?;
    Ok(estimates_to_arrays(py, e))
}
