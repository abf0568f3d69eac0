//! The analysis entry points: alpha_c, the stick fraction, p_s, q_s, and sweeps over
//! many parameter points (in parallel, without the GIL, the same numbers on any
//! number of threads).

use std::time::Duration;

use arching::analysis::critical::{self, ChainRun, DriftPoint};
use arching::analysis::{AlphaC, alpha_c_with, mean_field, sweep};
use arching::{Estimate, Params, Stepping};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::params::PyParams;
use crate::process::parse_stepping;
use crate::rules::{Law, LawSpec, NoiseSpec, Wall, WallSpec, WithRules, with_rules};
use crate::{PyEstimate, Seed, to_py_err};

/// The settings of the alpha_c search (`analysis::alpha_c_with`), as Python gives them.
#[derive(Debug, Clone, Copy)]
pub(crate) struct AlphaCSettings {
    pub(crate) target_error: f64,
    /// `None`: no time budget.
    pub(crate) time_budget: Option<Duration>,
    pub(crate) bracket: (f64, f64),
    pub(crate) points_per_round: usize,
    pub(crate) max_rounds: usize,
    /// `None` for `"auto"` (each point's `Stepping::for_params`).
    pub(crate) stepping: Option<Stepping>,
}

impl AlphaCSettings {
    /// The settings from the Python arguments; the crate checks them when the search
    /// runs, except the time budget, which must become a `Duration` first.
    fn new(
        target_error: f64,
        time_budget: Option<f64>,
        bracket: (f64, f64),
        points_per_round: usize,
        max_rounds: usize,
        stepping: &str,
    ) -> PyResult<Self> {
        Ok(Self {
            target_error,
            time_budget: time_budget.map(parse_time_budget).transpose()?,
            bracket,
            points_per_round,
            max_rounds,
            stepping: parse_stepping(stepping)?,
        })
    }
}

/// A time budget in seconds as a `Duration`. Below 1 ms it is the crate that refuses it
/// (with its message); what cannot be a `Duration` at all is refused here.
fn parse_time_budget(seconds: f64) -> PyResult<Duration> {
    Duration::try_from_secs_f64(seconds).map_err(|_| {
        PyValueError::new_err(format!(
            "time budget = {seconds:?} s is out of range: allowed finite seconds >= 0.001 \
             (or None for no budget)"
        ))
    })
}

/// The alpha_c search with the chosen rules.
#[derive(Clone, Copy)]
struct Search<'a> {
    params: &'a Params,
    noise: &'a NoiseSpec,
    settings: &'a AlphaCSettings,
    seed: u64,
}

impl WithRules for Search<'_> {
    type Out = arching::Result<AlphaC>;
    fn call<D: Law, W: Wall>(self, law: D, wall: W) -> Self::Out {
        let s = self.settings;
        let mut search = alpha_c_with(self.params, law, wall)
            .with_noise(self.noise.clone())
            .with_target_error(s.target_error)
            .with_bracket(s.bracket.0, s.bracket.1)
            .with_points_per_round(s.points_per_round)
            .with_max_rounds(s.max_rounds)
            .with_seed(self.seed);
        if let Some(budget) = s.time_budget {
            search = search.with_time_budget(budget);
        }
        if let Some(stepping) = s.stepping {
            search = search.with_stepping(stepping);
        }
        search.run()
    }
}

/// The ONE place the package computes alpha_c: every Python entry point that needs it
/// calls this function, which runs the crate's one-call search
/// (`analysis::alpha_c_with`) with the chosen q law, wall rule and noise rule.
pub(crate) fn critical_point(
    params: &Params,
    law: &LawSpec,
    wall: WallSpec,
    noise: &NoiseSpec,
    settings: &AlphaCSettings,
    seed: u64,
) -> arching::Result<AlphaC> {
    with_rules(
        law,
        wall,
        Search {
            params,
            noise,
            settings,
            seed,
        },
    )
}

/// The critical point alpha_c with its standard error, how the search went, and the
/// points it measured.
#[pyclass(module = "arching", name = "CriticalPoint", frozen)]
pub struct PyCriticalPoint {
    /// alpha_c.
    #[pyo3(get)]
    value: f64,
    /// Its standard error.
    #[pyo3(get)]
    std_error: f64,
    /// Whether the standard error can be trusted.
    #[pyo3(get)]
    reliable: bool,
    /// Why the standard error can or cannot be trusted, in words ("reliable" when it can).
    #[pyo3(get)]
    reliability: String,
    /// Whether the search stopped on a reliable standard error within the target (false
    /// only when the time budget or the largest number of rounds ran out first).
    #[pyo3(get)]
    target_met: bool,
    /// Chain steps run in all (both stages).
    #[pyo3(get)]
    steps: u64,
    /// Refine rounds run (0 when the bracket's probes met the target already).
    #[pyo3(get)]
    rounds: usize,
    /// Wall time of the search, in seconds.
    #[pyo3(get)]
    elapsed: f64,
    /// float64[n]: every alpha measured (both stages), in increasing order.
    #[pyo3(get)]
    alphas: Py<PyArray1<f64>>,
    /// float64[n]: the stick fraction pi_J at each alpha.
    #[pyo3(get)]
    stick_fractions: Py<PyArray1<f64>>,
    /// float64[n]: the regenerative standard error of each pi_J.
    #[pyo3(get)]
    errors: Py<PyArray1<f64>>,
    /// str[n]: the stage that measured each point, ``"bracket"`` or ``"refine"``.
    #[pyo3(get)]
    stage: Py<PyAny>,
    /// uint64[n]: the chain steps recorded at each point.
    #[pyo3(get)]
    chain_steps: Py<PyArray1<u64>>,
    /// The crate's one-line summary of the result.
    summary: String,
}

impl PyCriticalPoint {
    fn new(py: Python<'_>, found: &AlphaC) -> PyResult<Self> {
        let mut points: Vec<(&DriftPoint, &'static str)> = found
            .bracket
            .points
            .iter()
            .map(|d| (d, "bracket"))
            .chain(found.points.iter().map(|d| (d, "refine")))
            .collect();
        // Stable: a refine point at the alpha of a probe comes after it.
        points.sort_by(|a, b| a.0.alpha.total_cmp(&b.0.alpha));
        let column = |f: fn(&DriftPoint) -> f64| {
            PyArray1::from_iter(py, points.iter().map(|(d, _)| f(d))).unbind()
        };
        let stages: Vec<&str> = points.iter().map(|(_, s)| *s).collect();
        let stage = py.import("numpy")?.getattr("array")?.call1((stages,))?;
        let e = found.alpha_c;
        Ok(Self {
            value: e.value,
            std_error: e.std_error,
            reliable: e.is_reliable(),
            reliability: e.reliability.to_string(),
            target_met: found.target_met,
            steps: found.steps,
            rounds: found.rounds,
            elapsed: found.elapsed.as_secs_f64(),
            alphas: column(|d| d.alpha),
            stick_fractions: column(|d| d.stick_fraction.value),
            errors: column(|d| d.stick_fraction.std_error),
            stage: stage.unbind(),
            chain_steps: PyArray1::from_iter(py, points.iter().map(|(d, _)| d.steps)).unbind(),
            summary: found.to_string(),
        })
    }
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
            "CriticalPoint(value={:?}, std_error={:?}, reliable={}, target_met={}, steps={}, \
             rounds={})",
            self.value,
            self.std_error,
            py_bool(self.reliable),
            py_bool(self.target_met),
            self.steps,
            self.rounds
        )
    }
    fn __str__(&self) -> &str {
        &self.summary
    }
}

/// A bool as Python writes it.
fn py_bool(b: bool) -> &'static str {
    if b { "True" } else { "False" }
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
    params, *, target_error = 0.001, law = None, wall = None, noise = None, time_budget = None,
    seed = Seed(0), stepping = "auto", bracket = (0.0, 1.0), points_per_round = 4,
    max_rounds = 8,
), text_signature = "(params, *, target_error=0.001, law=None, wall=None, noise=None, \
    time_budget=None, seed=0, stepping='auto', bracket=(0.0, 1.0), points_per_round=4, \
    max_rounds=8)")]
/// alpha_c(p, R_c, b) where the stick fraction pi_J of the configuration chain crosses
/// 1/2 (docs/MODEL.md section 5), by the crate's one-call search
/// (``analysis::alpha_c_with``): the same numbers as the Rust crate for the same seed.
///
/// A bracket stage of short probes over ``bracket`` finds the crossing, then refine
/// rounds of ``points_per_round`` chains around it, each pi_J with its regenerative
/// error, fit a line through the points and stop when the standard error of alpha_c is
/// reliable and at most ``target_error`` (``target_met``), after ``max_rounds`` refine
/// rounds, or when the next round would end after ``time_budget`` seconds (``None``: no
/// budget; with one, the steps depend on the machine's speed). The cost follows the
/// target. ``params.alpha`` is ignored. ``law`` (default ``UniformQ()``), ``wall``
/// (default ``AnchoringWall()``) and ``noise`` (default ``UniformNoise()``) are the
/// rules, as for ``Process``; every chain steps as ``stepping`` says (``"auto"``:
/// sparse from ``half_width = 150``, dense below; ``"dense"`` or ``"sparse"``), except
/// that a noise rule other than the uniform one steps densely whatever ``stepping``
/// says (the crate's search). ``seed``: an integer, 0 <= seed < 2**64.
///
/// Returns a ``CriticalPoint``: value, std_error, reliable and reliability,
/// target_met, steps, rounds, elapsed, and every point measured (alphas,
/// stick_fractions, errors, stage, chain_steps). Raises ``ValueError`` for an invalid
/// setting (with the crate's message: the setting, its value and the allowed range) or
/// when pi_J does not cross 1/2 in [0, 1].
///
/// The knobs of the former search (``steps``, ``lower``/``upper``, ``rounds``,
/// ``tolerance``, ``min_half_width``) are gone: the chain lengths follow the target
/// error, ``bracket`` is ``(lower, upper)``, ``max_rounds`` bounds the refine rounds
/// and ``target_error`` replaces ``tolerance``.
pub fn alpha_c(
    py: Python<'_>,
    params: &PyParams,
    target_error: f64,
    law: Option<&Bound<'_, PyAny>>,
    wall: Option<&Bound<'_, PyAny>>,
    noise: Option<&Bound<'_, PyAny>>,
    time_budget: Option<f64>,
    seed: Seed,
    stepping: &str,
    bracket: (f64, f64),
    points_per_round: usize,
    max_rounds: usize,
) -> PyResult<PyCriticalPoint> {
    let (law, wall) = (LawSpec::extract(law)?, WallSpec::extract(wall)?);
    let noise = NoiseSpec::extract(noise)?;
    let settings = AlphaCSettings::new(
        target_error,
        time_budget,
        bracket,
        points_per_round,
        max_rounds,
        stepping,
    )?;
    let p = params.0;
    let found = py
        .detach(|| critical_point(&p, &law, wall, &noise, &settings, seed.0))
        .map_err(to_py_err)?;
    PyCriticalPoint::new(py, &found)
}

/// The stick fraction of the chosen rules at one point (the stepping is the run's, or
/// dense for a noise rule that is not uniform).
#[derive(Clone, Copy)]
struct StickFraction<'a> {
    params: &'a Params,
    noise: &'a NoiseSpec,
    run: ChainRun,
    seed: u64,
}

impl WithRules for StickFraction<'_> {
    type Out = arching::Result<Estimate>;
    fn call<D: Law, W: Wall>(self, law: D, wall: W) -> Self::Out {
        let noise = self.noise.clone();
        critical::stick_fraction_with_noise(self.params, law, wall, noise, &self.run, self.seed)
            .map(|d| d.stick_fraction)
    }
}

#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (
    params, *, seed, steps = 200_000, burn_in = None, batch = None, law = None, wall = None,
    noise = None, stepping = "auto",
))]
/// The stationary stick fraction pi_J of the configuration chain (the dynamics without
/// the floor at F = 0), with its batch-means standard error, over ``steps`` recorded
/// steps after ``burn_in`` (batches of ``batch`` steps; both default to the noise's
/// correlation time). ``law``, ``wall`` and ``noise`` are the rules, as for
/// ``Process``. ``stepping`` is ``"auto"`` (sparse from ``half_width = 150``, dense
/// below), ``"dense"`` or ``"sparse"``, as for ``Process``; a noise rule other than the
/// uniform one steps densely whatever it says (the crate's chain). Returns an
/// ``Estimate``.
pub fn stick_fraction(
    py: Python<'_>,
    params: &PyParams,
    seed: Seed,
    steps: u64,
    burn_in: Option<u64>,
    batch: Option<u64>,
    law: Option<&Bound<'_, PyAny>>,
    wall: Option<&Bound<'_, PyAny>>,
    noise: Option<&Bound<'_, PyAny>>,
    stepping: &str,
) -> PyResult<PyEstimate> {
    let (law, wall) = (LawSpec::extract(law)?, WallSpec::extract(wall)?);
    let noise = NoiseSpec::extract(noise)?;
    let p = params.0;
    let f = StickFraction {
        params: &p,
        noise: &noise,
        run: chain_run(&p, steps, burn_in, batch, parse_stepping(stepping)?),
        seed: seed.0,
    };
    py.detach(|| with_rules(&law, wall, f))
        .map(PyEstimate::from)
        .map_err(to_py_err)
}

#[pyfunction]
#[pyo3(signature = (params, *, seed, samples = 100_000))]
/// p_s: the fraction of fresh configurations that slip, with its binomial error.
pub fn p_s(py: Python<'_>, params: &PyParams, seed: Seed, samples: u64) -> PyResult<PyEstimate> {
    let p = params.0;
    py.detach(|| mean_field::p_s(&p, samples, seed.0))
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
    seed: Seed,
    samples: u64,
    noise: Option<f64>,
) -> PyResult<PyEstimate> {
    let p = params.0;
    let noise = noise.unwrap_or(p.noise());
    py.detach(|| mean_field::q_s_fresh(&p, noise, samples, seed.0))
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
    noise = None, threads = None, stepping = "auto",
))]
/// ``stick_fraction`` at every point of ``points``, in parallel; returns the values
/// and their standard errors as two float64 arrays. ``stepping`` as for
/// ``stick_fraction`` (``"auto"`` chooses per point, from its own half-width).
pub fn stick_fraction_sweep<'py>(
    py: Python<'py>,
    points: Vec<PyParams>,
    seed: Seed,
    steps: u64,
    burn_in: Option<u64>,
    batch: Option<u64>,
    law: Option<&Bound<'py, PyAny>>,
    wall: Option<&Bound<'py, PyAny>>,
    noise: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
    stepping: &str,
) -> PyResult<Arrays<'py>> {
    let (law, wall) = (LawSpec::extract(law)?, WallSpec::extract(wall)?);
    let noise = NoiseSpec::extract(noise)?;
    let stepping = parse_stepping(stepping)?;
    let e = run_sweep(py, &points, seed.0, threads, |p, s| {
        let f = StickFraction {
            params: p,
            noise: &noise,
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
    seed: Seed,
    samples: u64,
    threads: Option<usize>,
) -> PyResult<Arrays<'_>> {
    let e = run_sweep(py, &points, seed.0, threads, |p, s| {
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
    seed: Seed,
    samples: u64,
    threads: Option<usize>,
) -> PyResult<Arrays<'_>> {
    let e = run_sweep(py, &points, seed.0, threads, |p, s| {
        mean_field::q_s_fresh(p, p.noise(), samples, s)
    })?;
    Ok(estimates_to_arrays(py, e))
}

#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (
    points, *, target_error = 0.001, law = None, wall = None, noise = None, time_budget = None,
    seed = Seed(0), stepping = "auto", bracket = (0.0, 1.0), points_per_round = 4,
    max_rounds = 8, threads = None,
), text_signature = "(points, *, target_error=0.001, law=None, wall=None, noise=None, \
    time_budget=None, seed=0, stepping='auto', bracket=(0.0, 1.0), points_per_round=4, \
    max_rounds=8, threads=None)")]
/// ``alpha_c`` at every point of ``points`` (their own alpha is ignored), in parallel:
/// (values, standard errors) as two float64 arrays. The settings are those of
/// ``alpha_c``, for every point (``time_budget``: each point's search gets it;
/// ``"auto"`` stepping chooses per point, from its own half-width); point ``j`` is
/// ``alpha_c(points[j], seed=point_seed(seed, j), ...)``, so call that for a point's
/// ``target_met`` and measured points.
pub fn alpha_c_sweep<'py>(
    py: Python<'py>,
    points: Vec<PyParams>,
    target_error: f64,
    law: Option<&Bound<'py, PyAny>>,
    wall: Option<&Bound<'py, PyAny>>,
    noise: Option<&Bound<'py, PyAny>>,
    time_budget: Option<f64>,
    seed: Seed,
    stepping: &str,
    bracket: (f64, f64),
    points_per_round: usize,
    max_rounds: usize,
    threads: Option<usize>,
) -> PyResult<Arrays<'py>> {
    let (law, wall) = (LawSpec::extract(law)?, WallSpec::extract(wall)?);
    let noise = NoiseSpec::extract(noise)?;
    let settings = AlphaCSettings::new(
        target_error,
        time_budget,
        bracket,
        points_per_round,
        max_rounds,
        stepping,
    )?;
    let e = run_sweep(py, &points, seed.0, threads, |p, s| {
        critical_point(p, &law, wall, &noise, &settings, s).map(|found| found.alpha_c)
    })?;
    Ok(estimates_to_arrays(py, e))
}
