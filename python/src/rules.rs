//! The q laws, wall rules and noise rules a Python caller can choose, and the one place
//! that turns the run-time choice of law and wall into the monomorphised Rust types
//! (`with_rules`). The noise rule is one Rust type for every choice ([`NoiseSpec`]), so
//! that it does not multiply the law x wall pairs.

use std::fmt::Debug;

use arching::noise::{NoiseRule, Number, Stuck};
use arching::{
    AnchoringWall, ConstantQ, DepthNoise, FrictionWall, LoadNoise, Params, PeriodicSides, QLaw,
    ReflectingWall, UniformNoise, UniformQ, WallNoise, WallRule,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use rand::Rng;
use rand_distr::{Beta, Distribution};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::params::PyParams;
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

/// The paper's noise: after a stick every number is redrawn with the noise p of the
/// parameters (the default).
#[pyclass(module = "arching", name = "UniformNoise", frozen, eq, from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UniformNoisePy;

#[pymethods]
impl UniformNoisePy {
    #[new]
    fn py_new() -> Self {
        Self
    }
    fn __repr__(&self) -> &'static str {
        "UniformNoise()"
    }
}

/// A float's bits for a hash, with -0.0 hashed as 0.0 (the two compare equal).
fn hash_bits(x: f64) -> u64 {
    (x + 0.0).to_bits()
}

/// Load-dependent noise: a loaded grain's q is redrawn with probability
/// min(1, p (w / w_mean)^gamma), an unloaded grain's with the floor p_0, and each wall
/// number with ``wall`` (the floor when ``None``).
#[pyclass(module = "arching", name = "LoadNoise", frozen, from_py_object)]
#[derive(Debug, Clone, Copy)]
pub struct LoadNoisePy(pub(crate) LoadNoise);

#[pymethods]
impl LoadNoisePy {
    #[new]
    #[pyo3(signature = (gamma, floor, wall = None))]
    fn py_new(gamma: f64, floor: f64, wall: Option<f64>) -> PyResult<Self> {
        let rule = LoadNoise::new(gamma, floor).map_err(to_py_err)?;
        match wall {
            Some(w) => rule.with_wall_probability(w),
            None => Ok(rule),
        }
        .map(Self)
        .map_err(to_py_err)
    }
    /// The exponent gamma of the relative load.
    #[getter]
    fn gamma(&self) -> f64 {
        self.0.gamma()
    }
    /// The floor p_0: the probability of an unloaded grain's q.
    #[getter]
    fn floor(&self) -> f64 {
        self.0.floor()
    }
    /// The probability of a wall number (the floor unless ``wall`` was given).
    #[getter]
    fn wall(&self) -> f64 {
        self.0.wall_probability()
    }
    fn __repr__(&self) -> String {
        load_repr(&self.0)
    }
    /// Equal when the rules redraw alike: the same gamma, floor and wall probability.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<LoadNoisePy>()
            .is_ok_and(|o| load_key(&o.get().0) == load_key(&self.0))
    }
    fn __hash__(&self) -> u64 {
        let (g, f, w) = load_key(&self.0);
        hash_bits(g) ^ hash_bits(f).rotate_left(1) ^ hash_bits(w).rotate_left(2)
    }
    fn __getnewargs__(&self) -> (f64, f64, f64) {
        load_key(&self.0)
    }
}

/// `LoadNoise(gamma, floor)`, with `wall=` when the wall probability is not the floor.
fn load_repr(rule: &LoadNoise) -> String {
    let (gamma, floor, wall) = load_key(rule);
    if wall == floor {
        format!("LoadNoise({gamma:?}, {floor:?})")
    } else {
        format!("LoadNoise({gamma:?}, {floor:?}, wall={wall:?})")
    }
}

/// What a load rule's redraws depend on: gamma, the floor and the wall probability.
fn load_key(rule: &LoadNoise) -> (f64, f64, f64) {
    (rule.gamma(), rule.floor(), rule.wall_probability())
}

/// Only the walls move: each wall number is redrawn with the noise p of the
/// parameters, no q ever after a stick.
#[pyclass(module = "arching", name = "WallNoise", frozen, eq, from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallNoisePy;

#[pymethods]
impl WallNoisePy {
    #[new]
    fn py_new() -> Self {
        Self
    }
    fn __repr__(&self) -> &'static str {
        "WallNoise()"
    }
}

/// `DepthNoise([p(0), ..., p(H)])`.
fn depth_repr(rule: &DepthNoise) -> String {
    format!("DepthNoise({:?})", rule.profile())
}

/// A depth profile: every number of row n (its grains' q and its two wall numbers) is
/// redrawn with probability ``profile[n]``, one probability in [0, 1] per row 0..=H
/// (it replaces the noise p of the parameters).
#[pyclass(module = "arching", name = "DepthNoise", frozen, from_py_object)]
#[derive(Debug, Clone)]
pub struct DepthNoisePy(pub(crate) DepthNoise);

#[pymethods]
impl DepthNoisePy {
    #[new]
    fn py_new(profile: Vec<f64>) -> PyResult<Self> {
        DepthNoise::new(profile).map(Self).map_err(to_py_err)
    }
    /// A straight profile for ``params``: ``bottom`` at row 0, ``top`` at row H.
    #[staticmethod]
    fn linear(params: &PyParams, bottom: f64, top: f64) -> PyResult<Self> {
        DepthNoise::linear(&params.0, bottom, top)
            .map(Self)
            .map_err(to_py_err)
    }
    /// float64[H + 1]: the probability of each row, from the bottom (a copy).
    #[getter]
    fn profile<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        numpy::PyArray1::from_slice(py, self.0.profile())
    }
    fn __repr__(&self) -> String {
        depth_repr(&self.0)
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<DepthNoisePy>()
            .is_ok_and(|o| o.get().0.profile() == self.0.profile())
    }
    fn __hash__(&self) -> u64 {
        self.0
            .profile()
            .iter()
            .fold(self.0.profile().len() as u64, |h, &p| {
                h.rotate_left(5) ^ hash_bits(p)
            })
    }
    fn __getnewargs__(&self) -> (Vec<f64>,) {
        (self.0.profile().to_vec(),)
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

/// The noise rule chosen at run time: ONE Rust type for all of them, so that the law x
/// wall pairs are not multiplied by the rules. It delegates to the wrapped rule; its
/// [`uniform`](NoiseRule::uniform) is the paper's `Some(p)` for [`NoiseSpec::Uniform`], so
/// the uniform rule keeps the paper's random stream and sparse stepping. It may read
/// loads as a type (`READS_LOADS`), and answers [`reads_loads`](NoiseRule::reads_loads)
/// for the rule it holds, so that only the load rule has the field computed at each
/// stick.
///
/// Saved in checkpoints as the Rust process's `noise` field: the uniform rule as `null`
/// (what the crate's `UniformNoise` writes), and read back from `null` or from a missing
/// field (a checkpoint from before noise rules, which the crate reads as a unit value);
/// the others as objects tagged by `"rule"`, validated on the way in.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum NoiseSpec {
    Uniform,
    Load(LoadNoise),
    Walls,
    Depth(DepthNoise),
}

/// The rules other than the uniform one, as saved (`{"rule": "load", "gamma": ...}`).
#[derive(Serialize)]
#[serde(tag = "rule", rename_all = "lowercase")]
enum TaggedRef<'a> {
    Load(&'a LoadNoise),
    Walls,
    Depth(&'a DepthNoise),
}

/// [`TaggedRef`] read back.
#[derive(Deserialize)]
#[serde(tag = "rule", rename_all = "lowercase")]
enum Tagged {
    Load(LoadNoise),
    Walls,
    Depth(DepthNoise),
}

impl Serialize for NoiseSpec {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Uniform => serializer.serialize_unit(),
            Self::Load(r) => TaggedRef::Load(r).serialize(serializer),
            Self::Walls => TaggedRef::Walls.serialize(serializer),
            Self::Depth(r) => TaggedRef::Depth(r).serialize(serializer),
        }
    }
}

impl<'de> Deserialize<'de> for NoiseSpec {
    /// `null` (or a unit value) is the uniform rule; an object its tagged rule.
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Ok(match Option::<Tagged>::deserialize(deserializer)? {
            None => Self::Uniform,
            Some(Tagged::Load(r)) => Self::Load(r),
            Some(Tagged::Walls) => Self::Walls,
            Some(Tagged::Depth(r)) => Self::Depth(r),
        })
    }
}

impl NoiseRule for NoiseSpec {
    const READS_LOADS: bool = true;
    fn uniform(&self, params: &Params) -> Option<f64> {
        match self {
            Self::Uniform => UniformNoise.uniform(params),
            Self::Load(r) => r.uniform(params),
            Self::Walls => WallNoise.uniform(params),
            Self::Depth(r) => r.uniform(params),
        }
    }
    fn reads_loads(&self) -> bool {
        match self {
            Self::Uniform => UniformNoise.reads_loads(),
            Self::Load(r) => r.reads_loads(),
            Self::Walls => WallNoise.reads_loads(),
            Self::Depth(r) => r.reads_loads(),
        }
    }
    fn probability(&self, number: Number, stuck: &Stuck<'_>) -> f64 {
        match self {
            Self::Uniform => UniformNoise.probability(number, stuck),
            Self::Load(r) => r.probability(number, stuck),
            Self::Walls => WallNoise.probability(number, stuck),
            Self::Depth(r) => r.probability(number, stuck),
        }
    }
    fn check(&self, params: &Params) -> arching::Result<()> {
        match self {
            Self::Uniform => UniformNoise.check(params),
            Self::Load(r) => r.check(params),
            Self::Walls => WallNoise.check(params),
            Self::Depth(r) => r.check(params),
        }
    }
    fn name(&self) -> &'static str {
        match self {
            Self::Uniform => UniformNoise.name(),
            Self::Load(r) => r.name(),
            Self::Walls => WallNoise.name(),
            Self::Depth(r) => r.name(),
        }
    }
}

impl NoiseSpec {
    /// `None` is the uniform rule.
    pub(crate) fn extract(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let Some(obj) = obj else {
            return Ok(Self::Uniform);
        };
        if obj.cast::<UniformNoisePy>().is_ok() {
            Ok(Self::Uniform)
        } else if let Ok(r) = obj.cast::<LoadNoisePy>() {
            Ok(Self::Load(r.get().0))
        } else if obj.cast::<WallNoisePy>().is_ok() {
            Ok(Self::Walls)
        } else if let Ok(r) = obj.cast::<DepthNoisePy>() {
            Ok(Self::Depth(r.get().0.clone()))
        } else {
            Err(PyTypeError::new_err(format!(
                "noise must be UniformNoise(), LoadNoise(gamma, floor), WallNoise() or \
                 DepthNoise(profile), not {} (the probability p itself is Params.noise)",
                obj.repr()?
            )))
        }
    }

    pub(crate) fn to_py(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        Ok(match self {
            Self::Uniform => Py::new(py, UniformNoisePy)?.into_any(),
            Self::Load(r) => Py::new(py, LoadNoisePy(*r))?.into_any(),
            Self::Walls => Py::new(py, WallNoisePy)?.into_any(),
            Self::Depth(r) => Py::new(py, DepthNoisePy(r.clone()))?.into_any(),
        })
    }

    /// The rule as Python writes it (`UniformNoise()`, `LoadNoise(2.0, 0.01)`, ...).
    pub(crate) fn repr(&self) -> String {
        match self {
            Self::Uniform => "UniformNoise()".to_owned(),
            Self::Load(r) => load_repr(r),
            Self::Walls => "WallNoise()".to_owned(),
            Self::Depth(r) => depth_repr(r),
        }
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
