//! The q laws and wall rules a Python caller can choose, and the one place that turns
//! the run-time choice into the monomorphised Rust types (`with_rules`).

use std::fmt::Debug;

use arching::{
    AnchoringWall, ConstantQ, FrictionWall, PeriodicSides, QLaw, ReflectingWall, UniformQ, WallRule,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use rand::Rng;
use rand_distr::{Beta, Distribution};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::to_py_err;

/// What the generic code needs of a q law: an [`arching::QLaw`] that is cheap to copy
/// between threads, saves with a checkpoint and lives in a Python object (`'static`).
pub(crate) trait Law:
    QLaw + Clone + Debug + Send + Sync + Serialize + DeserializeOwned + 'static
{
}
impl<T> Law for T where
    T: QLaw + Clone + Debug + Send + Sync + Serialize + DeserializeOwned + 'static
{
}

/// What the generic code needs of a wall rule.
pub(crate) trait Wall: WallRule + Clone + Serialize + DeserializeOwned + 'static {}
impl<T> Wall for T where T: WallRule + Clone + Serialize + DeserializeOwned + 'static {}

/// `Beta(a, b)` for q, saved as its two shapes (`rand_distr::Beta` keeps only derived
/// constants) and validated again when read back.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "BetaShapes", into = "BetaShapes")]
pub(crate) struct BetaLaw {
    shapes: BetaShapes,
    law: Beta<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct BetaShapes {
    a: f64,
    b: f64,
}

impl From<BetaLaw> for BetaShapes {
    fn from(l: BetaLaw) -> Self {
        l.shapes
    }
}

impl TryFrom<BetaShapes> for BetaLaw {
    type Error = String;
    fn try_from(s: BetaShapes) -> Result<Self, String> {
        BetaLaw::new(s.a, s.b)
    }
}

impl BetaLaw {
    /// The message names the shape, its value and the allowed range, in the crate's style.
    fn new(a: f64, b: f64) -> Result<Self, String> {
        for (name, v) in [("a", a), ("b", b)] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!(
                    "Beta law shape {name} = {v} is out of range: allowed finite {name} > 0"
                ));
            }
        }
        let law = Beta::new(a, b).map_err(|e| format!("Beta({a}, {b}): {e}"))?;
        Ok(Self {
            shapes: BetaShapes { a, b },
            law,
        })
    }
}

impl Distribution<f64> for BetaLaw {
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        self.law.sample(rng)
    }
}

impl QLaw for BetaLaw {}

/// The paper's law: q uniform on (0, 1) (the default).
#[pyclass(module = "arching", name = "UniformQ", frozen, eq, from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UniformLaw;

#[pymethods]
impl UniformLaw {
    #[new]
    fn py_new() -> Self {
        Self
    }
    fn __repr__(&self) -> &'static str {
        "UniformQ()"
    }
}

/// Every q equal to one constant in [0, 1].
#[pyclass(module = "arching", name = "ConstantQ", frozen, eq, from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantLaw(ConstantQ);

#[pymethods]
impl ConstantLaw {
    #[new]
    fn py_new(q: f64) -> PyResult<Self> {
        ConstantQ::new(q).map(Self).map_err(to_py_err)
    }
    /// The constant value of q.
    #[getter]
    fn q(&self) -> f64 {
        self.0.value()
    }
    fn __repr__(&self) -> String {
        format!("ConstantQ({:?})", self.0.value())
    }
    fn __getnewargs__(&self) -> (f64,) {
        (self.0.value(),)
    }
}

/// q drawn from Beta(a, b) (a = b = 1 is uniform in law, but draws differently).
#[pyclass(module = "arching", name = "BetaQ", frozen, from_py_object)]
#[derive(Debug, Clone)]
pub struct BetaLawPy(pub(crate) BetaLaw);

#[pymethods]
impl BetaLawPy {
    #[new]
    fn py_new(a: f64, b: f64) -> PyResult<Self> {
        BetaLaw::new(a, b).map(Self).map_err(PyValueError::new_err)
    }
    /// The first shape.
    #[getter]
    fn a(&self) -> f64 {
        self.0.shapes.a
    }
    /// The second shape.
    #[getter]
    fn b(&self) -> f64 {
        self.0.shapes.b
    }
    fn __repr__(&self) -> String {
        format!("BetaQ({:?}, {:?})", self.0.shapes.a, self.0.shapes.b)
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<BetaLawPy>()
            .is_ok_and(|o| o.get().0.shapes == self.0.shapes)
    }
    fn __hash__(&self) -> u64 {
        self.0.shapes.a.to_bits() ^ self.0.shapes.b.to_bits().rotate_left(1)
    }
    fn __getnewargs__(&self) -> (f64, f64) {
        (self.0.shapes.a, self.0.shapes.b)
    }
}

/// The paper's stochastic anchoring wall (the default).
#[pyclass(module = "arching", name = "AnchoringWall", frozen, eq, from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnchoringWallPy;

#[pymethods]
impl AnchoringWallPy {
    #[new]
    fn py_new() -> Self {
        Self
    }
    fn __repr__(&self) -> &'static str {
        "AnchoringWall()"
    }
}

/// A friction wall: each wall grain sends the fraction mu of its load into the wall.
#[pyclass(module = "arching", name = "FrictionWall", frozen, eq, from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionWallPy(FrictionWall);

#[pymethods]
impl FrictionWallPy {
    #[new]
    fn py_new(mu: f64) -> PyResult<Self> {
        FrictionWall::new(mu).map(Self).map_err(to_py_err)
    }
    /// The fraction that goes into the wall.
    #[getter]
    fn mu(&self) -> f64 {
        self.0.mu()
    }
    fn __repr__(&self) -> String {
        format!("FrictionWall({:?})", self.0.mu())
    }
    fn __getnewargs__(&self) -> (f64,) {
        (self.0.mu(),)
    }
}

/// Reflecting walls: a wall grain sends everything to its interior neighbour.
#[pyclass(
    module = "arching",
    name = "ReflectingWall",
    frozen,
    eq,
    from_py_object
)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReflectingWallPy;

#[pymethods]
impl ReflectingWallPy {
    #[new]
    fn py_new() -> Self {
        Self
    }
    fn __repr__(&self) -> &'static str {
        "ReflectingWall()"
    }
}

/// No walls: columns -L and +L are neighbours (each row is a ring).
#[pyclass(module = "arching", name = "PeriodicSides", frozen, eq, from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicSidesPy;

#[pymethods]
impl PeriodicSidesPy {
    #[new]
    fn py_new() -> Self {
        Self
    }
    fn __repr__(&self) -> &'static str {
        "PeriodicSides()"
    }
}

/// The q law chosen at run time (saved in checkpoints, validated on the way in).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) enum LawSpec {
    Uniform,
    Constant(ConstantQ),
    Beta(BetaLaw),
}

/// The wall rule chosen at run time (saved in checkpoints, validated on the way in).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub(crate) enum WallSpec {
    Anchoring,
    Friction(FrictionWall),
    Reflecting,
    Periodic,
}

impl LawSpec {
    /// `None` is the uniform law.
    pub(crate) fn extract(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let Some(obj) = obj else {
            return Ok(Self::Uniform);
        };
        if obj.cast::<UniformLaw>().is_ok() {
            Ok(Self::Uniform)
        } else if let Ok(c) = obj.cast::<ConstantLaw>() {
            Ok(Self::Constant(c.get().0))
        } else if let Ok(b) = obj.cast::<BetaLawPy>() {
            Ok(Self::Beta(b.get().0.clone()))
        } else {
            Err(PyTypeError::new_err(format!(
                "law must be UniformQ(), ConstantQ(q) or BetaQ(a, b), not {}",
                obj.repr()?
            )))
        }
    }

    pub(crate) fn to_py(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        Ok(match self {
            Self::Uniform => Py::new(py, UniformLaw)?.into_any(),
            Self::Constant(c) => Py::new(py, ConstantLaw(*c))?.into_any(),
            Self::Beta(b) => Py::new(py, BetaLawPy(b.clone()))?.into_any(),
        })
    }
}

impl WallSpec {
    /// `None` is the anchoring wall.
    pub(crate) fn extract(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let Some(obj) = obj else {
            return Ok(Self::Anchoring);
        };
        if obj.cast::<AnchoringWallPy>().is_ok() {
            Ok(Self::Anchoring)
        } else if let Ok(f) = obj.cast::<FrictionWallPy>() {
            Ok(Self::Friction(f.get().0))
        } else if obj.cast::<ReflectingWallPy>().is_ok() {
            Ok(Self::Reflecting)
        } else if obj.cast::<PeriodicSidesPy>().is_ok() {
            Ok(Self::Periodic)
        } else {
            Err(PyTypeError::new_err(format!(
                "wall must be AnchoringWall(), FrictionWall(mu), ReflectingWall() or \
                 PeriodicSides(), not {}",
                obj.repr()?
            )))
        }
    }

    pub(crate) fn to_py(self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        Ok(match self {
            Self::Anchoring => Py::new(py, AnchoringWallPy)?.into_any(),
            Self::Friction(f) => Py::new(py, FrictionWallPy(f))?.into_any(),
            Self::Reflecting => Py::new(py, ReflectingWallPy)?.into_any(),
            Self::Periodic => Py::new(py, PeriodicSidesPy)?.into_any(),
        })
    }
}

/// Code generic over the q law and the wall rule, called with the concrete types of a
/// run-time choice by [`with_rules`].
pub(crate) trait WithRules {
    type Out;
    fn call<D: Law, W: Wall>(self, law: D, wall: W) -> Self::Out;
}

/// Calls `f` with the Rust types of `law` and `wall`: the one run-time switch; the
/// code inside is monomorphised for each of the twelve pairs.
pub(crate) fn with_rules<F: WithRules>(law: &LawSpec, wall: WallSpec, f: F) -> F::Out {
    match law {
        LawSpec::Uniform => with_wall(UniformQ, wall, f),
        LawSpec::Constant(c) => with_wall(*c, wall, f),
        LawSpec::Beta(b) => with_wall(b.clone(), wall, f),
    }
}

fn with_wall<D: Law, F: WithRules>(law: D, wall: WallSpec, f: F) -> F::Out {
    match wall {
        WallSpec::Anchoring => f.call(law, AnchoringWall),
        WallSpec::Friction(w) => f.call(law, w),
        WallSpec::Reflecting => f.call(law, ReflectingWall),
        WallSpec::Periodic => f.call(law, PeriodicSides),
    }
}
