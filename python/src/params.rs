//! `arching.Params`: the crate's validated parameters.

use arching::params::{MAX_HALF_WIDTH, MAX_HEIGHT};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::to_py_err;

/// Validated model parameters (docs/MODEL.md sections 1, 3 and 4).
///
/// ``Params(half_width=30, aspect_ratio=1.0, threshold=0.5, alpha=0.838, noise=0.01,
/// force_step=1.0, time_step=1.0, *, height=None)``: the silo has columns ``-L..=L``
/// (``half_width`` L) and rows ``0..=H``, with ``H = round(2 b L)`` from the
/// ``aspect_ratio`` b unless ``height`` gives H (not both); ``threshold`` is the slip
/// threshold R_c (``math.inf`` switches the arching rule off), ``alpha`` the walls'
/// jamming ability, ``noise`` the redraw probability p while stuck, ``force_step`` dF
/// and ``time_step`` dt. The defaults are the paper's reference point.
///
/// Raises ``ValueError`` with the Rust crate's message (the parameter, its value, the
/// allowed range) for the first invalid value. Immutable, hashable and picklable; use
/// ``replace(**changes)`` for a modified copy.
#[pyclass(module = "arching", name = "Params", frozen, eq, from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyParams(pub(crate) arching::Params);

/// A negative integer cannot reach the crate's `usize` check: the same message here.
fn non_negative(value: i64, what: &str, max: usize) -> PyResult<usize> {
    usize::try_from(value).map_err(|_| {
        PyValueError::new_err(format!(
            "{what} = {value} is out of range: allowed 1..={max}"
        ))
    })
}

#[pymethods]
impl PyParams {
    #[new]
    #[pyo3(signature = (
        half_width = 30,
        aspect_ratio = None,
        threshold = 0.5,
        alpha = 0.838,
        noise = 0.01,
        force_step = 1.0,
        time_step = 1.0,
        *,
        height = None,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn py_new(
        half_width: i64,
        aspect_ratio: Option<f64>,
        threshold: f64,
        alpha: f64,
        noise: f64,
        force_step: f64,
        time_step: f64,
        height: Option<i64>,
    ) -> PyResult<Self> {
        let mut b = arching::Params::builder()
            .with_half_width(non_negative(half_width, "half-width L", MAX_HALF_WIDTH)?)
            .with_threshold(threshold)
            .with_alpha(alpha)
            .with_noise(noise)
            .with_force_step(force_step)
            .with_time_step(time_step);
        match (aspect_ratio, height) {
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err(
                    "give either aspect_ratio (H = round(2 b L)) or height (H), not both",
                ));
            }
            (None, Some(h)) => b = b.with_height(non_negative(h, "height H", MAX_HEIGHT)?),
            (Some(r), None) => b = b.with_aspect_ratio(r),
            (None, None) => b = b.with_aspect_ratio(1.0),
        }
        b.build().map(Self).map_err(to_py_err)
    }

    /// A copy with some values changed, e.g. ``params.replace(alpha=0.85)``
    /// (validated again).
    #[pyo3(signature = (**changes))]
    fn replace(&self, py: Python<'_>, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let kwargs = self.kwargs(py)?;
        if let Some(changes) = changes {
            if changes.contains("aspect_ratio")? {
                kwargs.del_item("height")?;
            }
            kwargs.update(changes.as_mapping())?;
        }
        let cls = py.get_type::<PyParams>();
        cls.call((), Some(&kwargs))?
            .extract::<PyParams>()
            .map_err(Into::into)
    }

    /// The half-width L: columns -L..=L.
    #[getter]
    fn half_width(&self) -> usize {
        self.0.half_width()
    }
    /// The height H: rows 0..=H.
    #[getter]
    fn height(&self) -> usize {
        self.0.height()
    }
    /// The width 2L + 1.
    #[getter]
    fn width(&self) -> usize {
        self.0.width()
    }
    /// The number of rows H + 1.
    #[getter]
    fn rows(&self) -> usize {
        self.0.rows()
    }
    /// The number of grains (2L + 1)(H + 1).
    #[getter]
    fn grains(&self) -> usize {
        self.0.grains()
    }
    /// The aspect ratio b = H / (2L).
    #[getter]
    fn aspect_ratio(&self) -> f64 {
        self.0.aspect_ratio()
    }
    /// The slip threshold R_c.
    #[getter]
    fn threshold(&self) -> f64 {
        self.0.threshold()
    }
    /// The walls' jamming ability alpha.
    #[getter]
    fn alpha(&self) -> f64 {
        self.0.alpha()
    }
    /// The mechanical noise p.
    #[getter]
    fn noise(&self) -> f64 {
        self.0.noise()
    }
    /// The force step dF.
    #[getter]
    fn force_step(&self) -> f64 {
        self.0.force_step()
    }
    /// The time step dt.
    #[getter]
    fn time_step(&self) -> f64 {
        self.0.time_step()
    }

    fn __repr__(&self) -> String {
        let p = &self.0;
        format!(
            "Params(half_width={}, height={}, threshold={:?}, alpha={:?}, noise={:?}, \
             force_step={:?}, time_step={:?})",
            p.half_width(),
            p.height(),
            p.threshold(),
            p.alpha(),
            p.noise(),
            p.force_step(),
            p.time_step()
        )
    }

    fn __hash__(&self) -> u64 {
        let p = &self.0;
        let mut h = (p.half_width() as u64) ^ ((p.height() as u64) << 32);
        for x in [
            p.threshold(),
            p.alpha(),
            p.noise(),
            p.force_step(),
            p.time_step(),
        ] {
            h = h.rotate_left(13) ^ x.to_bits();
        }
        h
    }

    /// Pickling: the keyword arguments that rebuild these parameters exactly.
    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<((), Bound<'py, PyDict>)> {
        Ok(((), self.kwargs(py)?))
    }
}

impl PyParams {
    fn kwargs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = &self.0;
        let d = PyDict::new(py);
        d.set_item("half_width", p.half_width())?;
        d.set_item("height", p.height())?;
        d.set_item("threshold", p.threshold())?;
        d.set_item("alpha", p.alpha())?;
        d.set_item("noise", p.noise())?;
        d.set_item("force_step", p.force_step())?;
        d.set_item("time_step", p.time_step())?;
        Ok(d)
    }
}
