//! Python bindings of `arching`: the module `arching._arching`, re-exported by the
//! Python package `arching` (see `python/arching/__init__.py` and its type stubs).
//!
//! Every call runs whole in Rust with the GIL released; the numbers are the Rust
//! crate's own for the same seed. The library crate knows nothing of Python.

use pyo3::exceptions::{PyOSError, PyOverflowError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

mod analysis;
mod params;
mod process;
mod rules;

/// The crate's default generator, which every seeded entry point uses.
pub(crate) type DefaultRng = arching::DefaultRng;

/// The crate's error as a Python exception with the crate's message: `OSError` for
/// files, `OverflowError` for a counter that would overflow, `ValueError` otherwise.
pub(crate) fn to_py_err(e: arching::Error) -> PyErr {
    let msg = e.to_string();
    match e {
        arching::Error::Io { .. } => PyOSError::new_err(msg),
        arching::Error::Overflow { .. } => PyOverflowError::new_err(msg),
        _ => PyValueError::new_err(msg),
    }
}

/// A seed argument: any Python integer with `0 <= seed < 2**64` (what the crate's
/// `u64` seeds take). The one place seeds are read from Python: every entry point that
/// takes a seed takes a `Seed`, so an integer out of range raises `ValueError` naming
/// the range (not the `OverflowError` of a plain `u64`), and a value that is not an
/// integer raises `TypeError` naming it too.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Seed(pub(crate) u64);

/// The allowed range of a seed, in the messages.
const SEED_RANGE: &str = "allowed integers 0 <= seed < 2**64 (0..2^64)";

impl<'a, 'py> FromPyObject<'a, 'py> for Seed {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        match obj.extract::<u64>() {
            Ok(seed) => Ok(Self(seed)),
            Err(e) if e.is_instance_of::<PyOverflowError>(obj.py()) => Err(PyValueError::new_err(
                format!("seed = {} is out of range: {SEED_RANGE}", obj.repr()?),
            )),
            Err(e) if e.is_instance_of::<PyTypeError>(obj.py()) => Err(PyTypeError::new_err(
                format!("seed = {} is not an integer: {SEED_RANGE}", obj.repr()?),
            )),
            Err(e) => Err(e),
        }
    }
}

/// An estimate with its standard error; unpacks as ``value, std_error = estimate``.
#[pyclass(module = "arching", name = "Estimate", frozen, eq, from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyEstimate {
    /// The estimate.
    #[pyo3(get)]
    value: f64,
    /// Its standard error (NaN when the data cannot give one).
    #[pyo3(get)]
    std_error: f64,
}

impl From<(f64, f64)> for PyEstimate {
    fn from((value, std_error): (f64, f64)) -> Self {
        Self { value, std_error }
    }
}

impl From<arching::Estimate> for PyEstimate {
    fn from(e: arching::Estimate) -> Self {
        Self {
            value: e.value,
            std_error: e.std_error,
        }
    }
}

#[pymethods]
impl PyEstimate {
    #[new]
    fn py_new(value: f64, std_error: f64) -> Self {
        Self { value, std_error }
    }
    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(PyTuple::new(py, [self.value, self.std_error])?
            .as_any()
            .try_iter()?
            .into_any())
    }
    fn __len__(&self) -> usize {
        2
    }
    fn __repr__(&self) -> String {
        format!(
            "Estimate(value={:?}, std_error={:?})",
            self.value, self.std_error
        )
    }
    fn __getnewargs__(&self) -> (f64, f64) {
        (self.value, self.std_error)
    }
}

/// The seed a sweep gives its point ``index``: ``stick_fraction(p, seed=point_seed(s, j))``
/// is point ``j`` of ``stick_fraction_sweep(points, seed=s)``.
#[pyfunction]
fn point_seed(seed: Seed, index: u64) -> u64 {
    arching::analysis::sweep::point_seed(seed.0, index)
}

/// The number of threads sweeps run on by default (all cores).
#[pyfunction]
fn threads() -> usize {
    arching::analysis::sweep::threads()
}

#[pymodule]
fn _arching(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<params::PyParams>()?;
    m.add_class::<process::PyProcess>()?;
    m.add_class::<process::PyRun>()?;
    m.add_class::<process::PyField>()?;
    m.add_class::<PyEstimate>()?;
    m.add_class::<analysis::PyCriticalPoint>()?;
    m.add_class::<rules::UniformLaw>()?;
    m.add_class::<rules::ConstantLaw>()?;
    m.add_class::<rules::BetaLawPy>()?;
    m.add_class::<rules::AnchoringWallPy>()?;
    m.add_class::<rules::FrictionWallPy>()?;
    m.add_class::<rules::ReflectingWallPy>()?;
    m.add_class::<rules::PeriodicSidesPy>()?;
    m.add_class::<rules::UniformNoisePy>()?;
    m.add_class::<rules::LoadNoisePy>()?;
    m.add_class::<rules::WallNoisePy>()?;
    m.add_class::<rules::DepthNoisePy>()?;
    m.add_function(wrap_pyfunction!(process::load_field, m)?)?;
    m.add_function(wrap_pyfunction!(process::_rust_run_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::alpha_c, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::stick_fraction, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::p_s, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::q_s, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::stick_fraction_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::p_s_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::q_s_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::alpha_c_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(point_seed, m)?)?;
    m.add_function(wrap_pyfunction!(threads, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
