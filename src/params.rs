//! Validated model parameters and their builder.

use crate::error::{Error, Result};

/// The most memory, in bytes, that a lattice and the propagator working on it may take
/// together: 1 GiB. [`ParamsBuilder::build`] refuses a geometry that would need more
/// ([`Error::LatticeTooLarge`]); [`memory_bytes`] says what a geometry needs.
pub const MAX_BYTES: usize = 1 << 30;

/// Bytes per row of a lattice besides its `q`: the two wall numbers.
const WALL_BYTES_PER_ROW: usize = 2 * 8;
/// Row buffers of the propagator's scratch, `padded(W)` `f64` each: the four load
/// buffers (`plus`, `minus` and their next-row copies) and the three masks (`bulk`,
/// `side`, `keep`).
const SCRATCH_ROWS: usize = 7;

use crate::geometry::{LANES as ROW_ALIGN, padded as padded_width};

/// The bytes that a lattice of half-width `half_width` and height `height` and a
/// propagator working on it take: the lattice's padded `q` rows and wall numbers,
/// `(H + 1) (8 padded(W) + 16)`, plus the propagator's seven padded row buffers,
/// `56 padded(W)`, where `padded(W)` is `W = 2L + 1` rounded up to a multiple of 8.
/// Saturates at `usize::MAX`.
///
/// A [`LoadField`](crate::LoadField) asked for with
/// [`Propagator::field`](crate::Propagator::field) takes another
/// `8 (2L + 1)(H + 1) + 24 (H + 1)` bytes, at most as much again.
///
/// ```
/// use arching::params::{MAX_BYTES, memory_bytes};
///
/// // L = 1: three grains per row, padded to eight.
/// assert_eq!(memory_bytes(1, 3), 4 * (8 * 8 + 16) + 56 * 8);
/// assert!(memory_bytes(1 << 21, 30) > MAX_BYTES);
/// ```
#[must_use]
pub const fn memory_bytes(half_width: usize, height: usize) -> usize {
    let Some(width) = half_width.checked_mul(2) else {
        return usize::MAX;
    };
    let Some(width) = width.checked_add(1) else {
        return usize::MAX;
    };
    if width > usize::MAX - ROW_ALIGN {
        return usize::MAX;
    }
    let stride = padded_width(width);
    let Some(row) = stride.checked_mul(8) else {
        return usize::MAX;
    };
    let Some(rows) = height.checked_add(1) else {
        return usize::MAX;
    };
    let Some(lattice) = rows.checked_mul(row + WALL_BYTES_PER_ROW) else {
        return usize::MAX;
    };
    let Some(scratch) = row.checked_mul(SCRATCH_ROWS) else {
        return usize::MAX;
    };
    lattice.saturating_add(scratch)
}

/// An upper bound on the grains `(2L + 1)(H + 1)` of any allowed lattice, 2^27: every
/// grain takes at least 8 bytes of [`MAX_BYTES`].
pub const MAX_GRAINS: usize = MAX_BYTES / 8;

/// The largest half-width `L`: the widest lattice of two rows (`H = 1`) that fits in
/// [`MAX_BYTES`] (7,456,539).
pub const MAX_HALF_WIDTH: usize = {
    // 2 (8 s + 16) + 56 s <= MAX_BYTES for the padded width s.
    let stride =
        (MAX_BYTES - 2 * WALL_BYTES_PER_ROW) / (8 * (2 + SCRATCH_ROWS)) / ROW_ALIGN * ROW_ALIGN;
    (stride - 2) / 2
};

/// The largest height `H`: the tallest lattice of three columns (`L = 1`) that fits in
/// [`MAX_BYTES`] (13,421,766).
pub const MAX_HEIGHT: usize = {
    let row = 8 * ROW_ALIGN;
    (MAX_BYTES - SCRATCH_ROWS * row) / (row + WALL_BYTES_PER_ROW) - 1
};

const _: () = assert!(memory_bytes(MAX_HALF_WIDTH, 1) <= MAX_BYTES);
const _: () = assert!(memory_bytes(MAX_HALF_WIDTH + 1, 1) > MAX_BYTES);
const _: () = assert!(memory_bytes(1, MAX_HEIGHT) <= MAX_BYTES);
const _: () = assert!(memory_bytes(1, MAX_HEIGHT + 1) > MAX_BYTES);

/// The smallest force step `dF` and time step `dt`: with `1e-150 <= dF, dt <= 1e150`
/// every reachable force `k dF` and time `t dt` (`k <= t < 2^64`) is finite and a valid
/// applied force (between `1e-300` and `1e300`, [`MAX_FORCE`](crate::propagator::MAX_FORCE)),
/// and so is every slope `F / (t dt)`.
pub const MIN_STEP: f64 = 1e-150;

/// The largest force step `dF` and time step `dt` (see [`MIN_STEP`]).
pub const MAX_STEP: f64 = 1e150;

/// Validated parameters of the stick-slip Scalar Arching Model.
///
/// # Model
///
/// The silo has columns `i = -L ..= L` (width `W = 2L + 1`) and rows `n = 0 ..= H`;
/// `H = round(2 b L)` from the aspect ratio `b` unless `H` is given directly. A bulk
/// grain fed unevenly, `|w_minus - w_plus| / w >= R_c`, sends its whole load straight on
/// (the arching rule; `R_c > 1` switches it off). A wall grain is anchored when its wall
/// number is below `alpha`. While the column sticks each random number is redrawn with
/// probability `p`. The applied force is `F = k dF` and the time `t dt`.
///
/// # Example
///
/// ```
/// use arching::Params;
///
/// let params = Params::builder()
///     .with_half_width(30)
///     .with_aspect_ratio(3.0)
///     .with_alpha(0.85)
///     .with_noise(0.01)
///     .build()?;
/// assert_eq!(params.height(), 180);
/// assert_eq!(params.width(), 61);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// With the `serde` feature, a parameter file may give only some fields; the others
/// take the builder's defaults (the height from `aspect_ratio`, default 1, unless
/// `height` is given), and `"threshold": null` means `R_c = +inf`:
///
/// ```
/// # #[cfg(feature = "serde")] {
/// use arching::{Params, checkpoint};
///
/// let p: Params = checkpoint::from_json(r#"{"half_width": 20, "alpha": 0.8}"#)?;
/// assert_eq!((p.height(), p.alpha(), p.threshold()), (40, 0.8, 0.5));
/// let p: Params = checkpoint::from_json(r#"{"half_width": 20, "aspect_ratio": 3}"#)?;
/// assert_eq!(p.height(), 120);
/// # }
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`ParamsBuilder::build`] returns the [`Error`] variant of the first invalid value, in
/// the order: `L`, `H` or `b`, memory ([`MAX_BYTES`]), `R_c`, `alpha`, `p`, `dF`, `dt`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "ParamsIn", into = "ParamsRepr"))]
pub struct Params {
    half_width: usize,
    height: usize,
    threshold: f64,
    alpha: f64,
    noise: f64,
    force_step: f64,
    time_step: f64,
}

/// The serialized form of [`Params`]: the same fields, `R_c = +inf` written as `None`
/// (formats such as JSON have no infinity).
#[cfg(feature = "serde")]
#[derive(serde::Serialize)]
struct ParamsRepr {
    half_width: usize,
    height: usize,
    threshold: Option<f64>,
    alpha: f64,
    noise: f64,
    force_step: f64,
    time_step: f64,
}

#[cfg(feature = "serde")]
impl From<Params> for ParamsRepr {
    fn from(p: Params) -> Self {
        Self {
            half_width: p.half_width,
            height: p.height,
            threshold: p.threshold.is_finite().then_some(p.threshold),
            alpha: p.alpha,
            noise: p.noise,
            force_step: p.force_step,
            time_step: p.time_step,
        }
    }
}

/// What [`Params`] reads: every field optional, a missing one taking the builder's
/// default ([`ParamsBuilder`]), the height given as `height` or as `aspect_ratio`
/// (not both), `"threshold": null` meaning `R_c = +inf`; validated by the builder.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamsIn {
    #[serde(default)]
    half_width: Option<usize>,
    #[serde(default)]
    height: Option<usize>,
    #[serde(default)]
    aspect_ratio: Option<f64>,
    /// Missing: the default; `null`: `+inf`.
    #[serde(default, deserialize_with = "present")]
    threshold: Option<Option<f64>>,
    #[serde(default)]
    alpha: Option<f64>,
    #[serde(default)]
    noise: Option<f64>,
    #[serde(default)]
    force_step: Option<f64>,
    #[serde(default)]
    time_step: Option<f64>,
}

/// A field that is present, `null` included (`Some(None)`); a missing one is `None`.
#[cfg(feature = "serde")]
fn present<'de, De: serde::Deserializer<'de>>(
    d: De,
) -> core::result::Result<Option<Option<f64>>, De::Error> {
    <Option<f64> as serde::Deserialize>::deserialize(d).map(Some)
}

#[cfg(feature = "serde")]
impl TryFrom<ParamsIn> for Params {
    type Error = Error;
    fn try_from(r: ParamsIn) -> Result<Self> {
        let mut b = ParamsBuilder::default();
        if let Some(l) = r.half_width {
            b = b.with_half_width(l);
        }
        match (r.height, r.aspect_ratio) {
            (Some(h), None) => b = b.with_height(h),
            (None, Some(a)) => b = b.with_aspect_ratio(a),
            (None, None) => {}
            (Some(h), Some(_)) => {
                return Err(Error::Setting {
                    name: "height given together with aspect_ratio",
                    value: h as u64,
                    allowed: "either height or aspect_ratio, not both",
                });
            }
        }
        if let Some(t) = r.threshold {
            b = b.with_threshold(t.unwrap_or(f64::INFINITY));
        }
        if let Some(a) = r.alpha {
            b = b.with_alpha(a);
        }
        if let Some(p) = r.noise {
            b = b.with_noise(p);
        }
        if let Some(f) = r.force_step {
            b = b.with_force_step(f);
        }
        if let Some(t) = r.time_step {
            b = b.with_time_step(t);
        }
        b.build()
    }
}

impl Params {
    /// A builder with the paper's defaults (see [`ParamsBuilder`]).
    pub fn builder() -> ParamsBuilder {
        ParamsBuilder::default()
    }

    crate::geometry::geometry_accessors!();

    /// The aspect ratio `H / (2L)`.
    #[must_use]
    pub fn aspect_ratio(&self) -> f64 {
        self.height as f64 / (2 * self.half_width) as f64
    }

    /// The slip threshold `R_c` (may be `+inf`).
    #[must_use]
    pub fn threshold(&self) -> f64 {
        self.threshold
    }

    /// Whether the arching rule can act at all (`R_c <= 1`).
    #[must_use]
    pub fn arching(&self) -> bool {
        self.threshold <= 1.0
    }

    /// The walls' jamming ability `alpha`.
    #[must_use]
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The mechanical noise `p`: the probability that each random number is redrawn after
    /// a stick.
    #[must_use]
    pub fn noise(&self) -> f64 {
        self.noise
    }

    /// The force step `dF`.
    #[must_use]
    pub fn force_step(&self) -> f64 {
        self.force_step
    }

    /// The time step `dt`.
    #[must_use]
    pub fn time_step(&self) -> f64 {
        self.time_step
    }

    /// A builder starting from these parameters, to change a few of them.
    ///
    /// The height is carried over as an explicit `H`: changing the half-width keeps
    /// `H`, not the aspect ratio. Call
    /// [`with_aspect_ratio`](ParamsBuilder::with_aspect_ratio) to set `H = round(2 b L)`
    /// for the new `L`.
    ///
    /// ```
    /// use arching::Params;
    ///
    /// let p = Params::default(); // L = 30, H = 60
    /// assert_eq!(p.to_builder().with_half_width(60).build()?.height(), 60);
    /// let b1 = p.to_builder().with_half_width(60).with_aspect_ratio(1.0).build()?;
    /// assert_eq!(b1.height(), 120);
    /// # Ok::<(), arching::Error>(())
    /// ```
    pub fn to_builder(&self) -> ParamsBuilder {
        ParamsBuilder {
            half_width: self.half_width,
            shape: Shape::Height(self.height),
            threshold: self.threshold,
            alpha: self.alpha,
            noise: self.noise,
            force_step: self.force_step,
            time_step: self.time_step,
        }
    }
}

/// One line with every parameter, in the model's symbols:
/// `L = 30, H = 60 (b = 1), R_c = 0.5, alpha = 0.838, p = 0.01, dF = 1, dt = 1`.
///
/// ```
/// assert_eq!(
///     arching::Params::default().to_string(),
///     "L = 30, H = 60 (b = 1), R_c = 0.5, alpha = 0.838, p = 0.01, dF = 1, dt = 1"
/// );
/// ```
impl core::fmt::Display for Params {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "L = {}, H = {} (b = {}), R_c = {}, alpha = {}, p = {}, dF = {}, dt = {}",
            self.half_width,
            self.height,
            self.aspect_ratio(),
            self.threshold,
            self.alpha,
            self.noise,
            self.force_step,
            self.time_step
        )
    }
}

impl Default for Params {
    /// The paper's reference point: `L = 30`, `b = 1`, `R_c = 0.5`, `alpha = 0.838`,
    /// `p = 0.01`, `dF = dt = 1`.
    fn default() -> Self {
        ParamsBuilder::default()
            .build()
            .expect("the default parameters are valid")
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    AspectRatio(f64),
    Height(usize),
}

/// Builder for [`Params`]; every setter documents its default.
///
/// The defaults are the paper's reference point (Claudin & Bouchaud 1998, figure 2):
/// `L = 30`, `b = 1`, `R_c = 0.5`, `alpha = 0.838` (the critical point there),
/// `p = 0.01`, `dF = 1`, `dt = 1`.
///
/// # Example
///
/// ```
/// use arching::{Error, Params, ParamsBuilder};
///
/// // Only what differs from the paper's point; the rest keeps its default.
/// let tall = ParamsBuilder::default().with_aspect_ratio(3.0).build()?;
/// assert_eq!((tall.half_width(), tall.height()), (30, 180));
/// // A builder is a plain value: reuse it for a sweep.
/// let base = Params::builder().with_half_width(10).with_noise(0.1);
/// let points: Vec<Params> = [0.7, 0.8, 0.9]
///     .iter()
///     .map(|&a| base.with_alpha(a).build())
///     .collect::<Result<_, Error>>()?;
/// assert_eq!(points[2].alpha(), 0.9);
/// // Bad values are refused with the parameter's own error.
/// assert_eq!(base.with_noise(2.0).build(), Err(Error::Noise { value: 2.0 }));
/// # Ok::<(), arching::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[must_use]
pub struct ParamsBuilder {
    half_width: usize,
    shape: Shape,
    threshold: f64,
    alpha: f64,
    noise: f64,
    force_step: f64,
    time_step: f64,
}

impl Default for ParamsBuilder {
    fn default() -> Self {
        Self {
            half_width: 30,
            shape: Shape::AspectRatio(1.0),
            threshold: 0.5,
            alpha: 0.838,
            noise: 0.01,
            force_step: 1.0,
            time_step: 1.0,
        }
    }
}

impl ParamsBuilder {
    /// Half-width `L >= 1` (default 30).
    pub fn with_half_width(mut self, half_width: usize) -> Self {
        self.half_width = half_width;
        self
    }

    /// Aspect ratio `b > 0`, giving `H = round(2 b L)` (default 1). Replaces an earlier
    /// [`with_height`](Self::with_height).
    pub fn with_aspect_ratio(mut self, b: f64) -> Self {
        self.shape = Shape::AspectRatio(b);
        self
    }

    /// Height `H >= 1` given directly. Replaces an earlier
    /// [`with_aspect_ratio`](Self::with_aspect_ratio).
    pub fn with_height(mut self, height: usize) -> Self {
        self.shape = Shape::Height(height);
        self
    }

    /// Slip threshold `R_c >= 0` (default 0.5); any value above 1, `+inf` included,
    /// switches the arching rule off.
    pub fn with_threshold(mut self, threshold: f64) -> Self {
        self.threshold = threshold;
        self
    }

    /// Jamming ability of the walls, `0 <= alpha <= 1` (default 0.838).
    pub fn with_alpha(mut self, alpha: f64) -> Self {
        self.alpha = alpha;
        self
    }

    /// Mechanical noise `0 <= p <= 1` (default 0.01).
    pub fn with_noise(mut self, p: f64) -> Self {
        self.noise = p;
        self
    }

    /// Force step `1e-150 <= dF <= 1e150` (default 1; see [`MIN_STEP`]).
    pub fn with_force_step(mut self, force_step: f64) -> Self {
        self.force_step = force_step;
        self
    }

    /// Time step `1e-150 <= dt <= 1e150` (default 1; see [`MIN_STEP`]).
    pub fn with_time_step(mut self, time_step: f64) -> Self {
        self.time_step = time_step;
        self
    }

    /// Validates and builds the parameters.
    ///
    /// # Errors
    ///
    /// The [`Error`] variant named after the first invalid value.
    pub fn build(self) -> Result<Params> {
        let half_width = self.half_width;
        if half_width == 0 || half_width > MAX_HALF_WIDTH {
            return Err(Error::HalfWidth {
                value: half_width,
                max: MAX_HALF_WIDTH,
            });
        }
        let height = match self.shape {
            Shape::Height(h) => h,
            Shape::AspectRatio(b) => {
                if !(b.is_finite() && b > 0.0) {
                    return Err(Error::AspectRatio { value: b });
                }
                let h = (2.0 * b * half_width as f64).round();
                if h < 1.0 {
                    return Err(Error::AspectRatio { value: b });
                }
                // Saturating conversion; an absurd height is caught just below.
                if h >= MAX_HEIGHT as f64 + 1.0 {
                    usize::MAX
                } else {
                    h as usize
                }
            }
        };
        if height == 0 || height > MAX_HEIGHT {
            return Err(Error::Height {
                value: height,
                max: MAX_HEIGHT,
            });
        }
        let bytes = memory_bytes(half_width, height);
        if bytes > MAX_BYTES {
            return Err(Error::LatticeTooLarge {
                half_width,
                height,
                bytes,
                max: MAX_BYTES,
            });
        }
        if self.threshold.is_nan() || self.threshold < 0.0 {
            return Err(Error::Threshold {
                value: self.threshold,
            });
        }
        if !(0.0..=1.0).contains(&self.alpha) {
            return Err(Error::Alpha { value: self.alpha });
        }
        if !(0.0..=1.0).contains(&self.noise) {
            return Err(Error::Noise { value: self.noise });
        }
        if !(MIN_STEP..=MAX_STEP).contains(&self.force_step) {
            return Err(Error::ForceStep {
                value: self.force_step,
            });
        }
        if !(MIN_STEP..=MAX_STEP).contains(&self.time_step) {
            return Err(Error::TimeStep {
                value: self.time_step,
            });
        }
        Ok(Params {
            half_width,
            height,
            threshold: self.threshold,
            alpha: self.alpha,
            noise: self.noise,
            force_step: self.force_step,
            time_step: self.time_step,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_geometry() {
        let p = Params::default();
        assert_eq!((p.half_width(), p.height(), p.width()), (30, 60, 61));
        assert_eq!(p.grains(), 61 * 61);
        assert_eq!(p.random_numbers(), 61 * 61 + 2 * 61);
        let p3 = Params::builder().with_aspect_ratio(3.0).build().unwrap();
        assert_eq!(p3.height(), 180);
        assert_eq!(p3.aspect_ratio(), 3.0);
    }

    #[test]
    fn height_rounds_half_away() {
        // 2 * 0.25 * 3 = 1.5 -> 2
        let p = Params::builder()
            .with_half_width(3)
            .with_aspect_ratio(0.25)
            .build()
            .unwrap();
        assert_eq!(p.height(), 2);
    }

    #[test]
    fn memory_bound_matches_the_lattice_layout() {
        // One padding for the bound and the lattice (`geometry::padded`): 1..=8 -> 8.
        assert_eq!(
            (padded_width(1), padded_width(8), padded_width(9)),
            (8, 8, 16)
        );
        // The numbers of the issue: L = 1, H = 3e6 takes 240 MB, not the 72 MB of its q.
        assert_eq!(memory_bytes(1, 3_000_000), 3_000_001 * 80 + 448);
        assert_eq!(memory_bytes(usize::MAX, 1), usize::MAX);
        assert_eq!(memory_bytes(1, usize::MAX), usize::MAX);
        assert_eq!(MAX_HALF_WIDTH, 7_456_539);
        assert_eq!(MAX_HEIGHT, 13_421_766);
    }

    #[test]
    fn to_builder_round_trips() {
        let p = Params::builder()
            .with_height(7)
            .with_alpha(0.2)
            .build()
            .unwrap();
        assert_eq!(p.to_builder().build().unwrap(), p);
    }
}
