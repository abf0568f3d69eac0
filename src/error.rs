//! The crate's error type.
//!
//! Every constructor and entry point validates its input and answers with a typed
//! [`Error`](enum@Error) whose message names the parameter, the offending value and the allowed
//! range. No user input makes the library panic.

use std::path::PathBuf;
use std::sync::Arc;

use thiserror::Error;

use crate::geometry::Side;

/// Everything that can go wrong in `arching`.
///
/// Each invalid parameter has its own variant, so a caller can match on what was wrong;
/// the `Display` text names the parameter, its value and the allowed range.
///
/// # Example
///
/// ```
/// use arching::{Error, Params};
///
/// let err = Params::builder().with_alpha(1.5).build().unwrap_err();
/// assert_eq!(err, Error::Alpha { value: 1.5 });
/// assert_eq!(
///     err.to_string(),
///     "jamming ability alpha = 1.5 is out of range: allowed 0 <= alpha <= 1"
/// );
/// match Params::builder().with_half_width(0).build() {
///     Err(Error::HalfWidth { value, .. }) => assert_eq!(value, 0),
///     other => panic!("expected a half-width error, got {other:?}"),
/// }
/// ```
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// The half-width `L` is zero or too large.
    #[error("half-width L = {value} is out of range: allowed 1..={max}")]
    HalfWidth {
        /// The value given.
        value: usize,
        /// The largest allowed value.
        max: usize,
    },
    /// The height `H` is zero or too large.
    #[error("height H = {value} is out of range: allowed 1..={max}")]
    Height {
        /// The value given (after rounding `2 b L` when it came from an aspect ratio).
        value: usize,
        /// The largest allowed value.
        max: usize,
    },
    /// The aspect ratio `b` is not a positive finite number.
    #[error(
        "aspect ratio b = {value} is out of range: allowed finite b > 0 with round(2 b L) >= 1"
    )]
    AspectRatio {
        /// The value given.
        value: f64,
    },
    /// The slip threshold `R_c` is negative or NaN.
    #[error(
        "slip threshold R_c = {value} is out of range: allowed 0 <= R_c <= +inf (R_c > 1 switches the arching rule off)"
    )]
    Threshold {
        /// The value given.
        value: f64,
    },
    /// The walls' jamming ability `alpha` is outside [0, 1].
    #[error("jamming ability alpha = {value} is out of range: allowed 0 <= alpha <= 1")]
    Alpha {
        /// The value given.
        value: f64,
    },
    /// The mechanical noise `p` is outside [0, 1].
    #[error("noise p = {value} is out of range: allowed 0 <= p <= 1")]
    Noise {
        /// The value given.
        value: f64,
    },
    /// A noise rule gave a number a redraw probability outside `[0, 1]` (or NaN).
    #[error(
        "noise rule: redraw probability of {number} = {value} is out of range: allowed 0 <= p_x <= 1"
    )]
    NoiseProbability {
        /// The number.
        number: crate::geometry::Number,
        /// The probability the rule gave.
        value: f64,
    },
    /// A parameter of a built-in noise rule is out of range.
    #[error("{rule} noise rule: {name} = {value} is out of range: allowed {allowed}")]
    NoiseParameter {
        /// The rule.
        rule: &'static str,
        /// The parameter's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A depth profile's probability for a row is outside `[0, 1]` (or NaN).
    #[error("depth noise rule: p(n = {row}) = {value} is out of range: allowed 0 <= p(n) <= 1")]
    NoiseRow {
        /// The row.
        row: usize,
        /// The value given.
        value: f64,
    },
    /// A depth profile does not have one probability per row of the lattice.
    #[error("depth noise rule: {rows} rows in the profile: allowed exactly H + 1 = {expected}")]
    NoiseProfile {
        /// The rows given.
        rows: usize,
        /// The rows of the lattice.
        expected: usize,
    },
    /// Sparse stepping was asked for with a noise rule that reads the whole
    /// configuration.
    #[error(
        "stepping Sparse with the {rule} noise rule: allowed Dense only (the rule gives \
         numbers their own probabilities; only a uniform rule steps sparsely)"
    )]
    SparseNoise {
        /// The rule's name.
        rule: &'static str,
    },
    /// The force step `dF` is outside `[1e-150, 1e150]` (or NaN).
    #[error("force step dF = {value} is out of range: allowed 1e-150 <= dF <= 1e150")]
    ForceStep {
        /// The value given.
        value: f64,
    },
    /// The time step `dt` is outside `[1e-150, 1e150]` (or NaN).
    #[error("time step dt = {value} is out of range: allowed 1e-150 <= dt <= 1e150")]
    TimeStep {
        /// The value given.
        value: f64,
    },
    /// The lattice and its propagator would take more memory than the crate allows
    /// itself ([`MAX_BYTES`](crate::params::MAX_BYTES)).
    #[error(
        "lattice of L = {half_width}, H = {height} would take {bytes} bytes with its propagator: allowed at most {max}"
    )]
    LatticeTooLarge {
        /// The half-width asked for.
        half_width: usize,
        /// The height asked for.
        height: usize,
        /// The bytes it would take (saturated at `usize::MAX`; see
        /// [`memory_bytes`](crate::params::memory_bytes)).
        bytes: usize,
        /// The largest allowed number of bytes.
        max: usize,
    },
    /// A q law produced a value outside [0, 1] (or NaN).
    #[error("q law produced q = {value}: allowed 0 <= q <= 1")]
    Coefficient {
        /// The value the law produced.
        value: f64,
    },
    /// The friction wall's fraction `mu` is outside [0, 1].
    #[error("wall friction mu = {value} is out of range: allowed 0 <= mu <= 1")]
    Friction {
        /// The value given.
        value: f64,
    },
    /// A user-written wall rule returned a wall fraction outside [0, 1] (or NaN).
    #[error(
        "wall rule returned wall fraction {value} at the {side:?} wall grain of row n = {row}: allowed 0 <= fraction <= 1"
    )]
    WallFraction {
        /// The value the rule returned.
        value: f64,
        /// The wall of the grain.
        side: Side,
        /// The row of the grain.
        row: usize,
    },
    /// The applied force is negative, NaN, above `1e300` or positive below `1e-300`.
    #[error("applied force F = {value} is out of range: allowed F = 0 or 1e-300 <= F <= 1e300")]
    Force {
        /// The value given.
        value: f64,
    },
    /// An integer counter (`k` or `t`) would overflow `u64`.
    #[error("{counter} would overflow u64 (current value {value})")]
    Overflow {
        /// Which counter: `"force index k"` or `"time index t"`.
        counter: &'static str,
        /// Its current value.
        value: u64,
    },
    /// Reading or writing a sweep's results file failed; the operating system's error is
    /// the [`source`](std::error::Error::source).
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: IoSource,
    },
    /// A saved results file does not belong to this sweep or is corrupt.
    #[error("results file {path}, line {line}: {message}")]
    SavedResults {
        /// The file.
        path: String,
        /// The 1-based line number.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// A saved results file as a whole, not one of its lines, is unusable: it has no
    /// header line (it is empty), or a result could not be written to it.
    #[error("results file {path}: {message}")]
    SavedFile {
        /// The file.
        path: String,
        /// What is wrong with it.
        message: String,
    },
    /// The saved results of a sweep taken together are unusable (a point that none of
    /// the files holds, no file given), or the sweep cannot be saved at all (settings
    /// that do not serialize); no one file or line is to blame.
    #[error("saved results: {message}")]
    SavedSet {
        /// What is wrong, naming the files concerned.
        message: String,
    },
    /// A saved results file was written by another sweep (other points, settings, base
    /// seed or random stream) than the one reading it.
    #[error("results file {path} belongs to another sweep: {differences}")]
    OtherSweep {
        /// The file.
        path: String,
        /// What differs, each as `what: file ..., this sweep ...`.
        differences: String,
    },
    /// A checkpoint (a saved process or accumulator) could not be written or read
    /// back: malformed JSON, or contents that fail validation (the message says which
    /// value and why).
    #[error("checkpoint: {message}")]
    Checkpoint {
        /// What went wrong, as the JSON layer or the validation said it.
        message: String,
    },
    /// A shard specification is not of the form `i/n` with two integers.
    #[error("shard specification {spec:?} is not of the form i/n (two integers, 0 <= i < n)")]
    ShardSpec {
        /// The text given.
        spec: String,
    },
    /// A shard specification `i/n` is out of range.
    #[error("shard {index}/{count} is out of range: allowed count >= 1 and 0 <= index < count")]
    Shard {
        /// The shard's index.
        index: u64,
        /// The number of shards.
        count: u64,
    },
    /// A step count, time or capacity given to a run or an accumulator is out of range.
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    Setting {
        /// The setting's name.
        name: &'static str,
        /// The value given.
        value: u64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A real-valued setting of an analysis (a bracket, a tolerance, a fit range) is out of
    /// range.
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    AnalysisSetting {
        /// The setting's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A fit's root lies outside what its points support (a nearly flat line puts it
    /// anywhere): the estimate is undetermined by the data.
    #[error(
        "{estimator}: the root {value} lies outside what the points support \
         ({lower} to {upper}): undetermined by the data (measure closer to the root, or longer)"
    )]
    Unsupported {
        /// The estimator.
        estimator: &'static str,
        /// The root the line gives.
        value: f64,
        /// The smallest supported root.
        lower: f64,
        /// The largest supported root.
        upper: f64,
    },
    /// A parameter of a q law is out of range.
    #[error("{law} law: {name} = {value} is out of range: allowed {allowed}")]
    LawParameter {
        /// The law.
        law: &'static str,
        /// The parameter's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// The kernel asked for needs an instruction set this CPU does not have.
    #[error(
        "kernel {kernel} is not available on this CPU: allowed the kernels this CPU has \
         (`Kernel::available()`; the fastest is {detected})"
    )]
    Kernel {
        /// The kernel asked for.
        kernel: crate::simd::path::Kernel,
        /// The fastest kernel this CPU has.
        detected: crate::simd::path::Kernel,
    },
    /// An estimator was given too little usable data (too few points, or degenerate ones).
    #[error("{estimator}: {got} usable {what}, at least {needed} needed")]
    InsufficientData {
        /// The estimator.
        estimator: &'static str,
        /// What it counts: points, samples, ...
        what: &'static str,
        /// How many it needs.
        needed: usize,
        /// How many usable ones it got.
        got: usize,
    },
    /// A wall number given to a lattice is outside [0, 1] (or NaN).
    #[error("wall number a({side:?}, n = {row}) = {value} is out of range: allowed 0 <= a <= 1")]
    WallNumber {
        /// The wall.
        side: Side,
        /// The row.
        row: usize,
        /// The value given.
        value: f64,
    },
    /// A coefficient given to a grain of a lattice is outside [0, 1] (or NaN).
    #[error("coefficient q(i = {i}, n = {n}) = {value} is out of range: allowed 0 <= q <= 1")]
    GrainCoefficient {
        /// The grain's column.
        i: isize,
        /// The grain's row.
        n: usize,
        /// The value given.
        value: f64,
    },
    /// A grain `(i, n)` outside the lattice.
    #[error(
        "grain (i, n) = ({i}, {n}) is outside the lattice: allowed -{half_width} <= i <= {half_width} and 0 <= n <= {height}"
    )]
    GrainOutside {
        /// The column asked for.
        i: isize,
        /// The row asked for.
        n: usize,
        /// The lattice's half-width `L`.
        half_width: usize,
        /// The lattice's height `H`.
        height: usize,
    },
    /// A row `n` outside the lattice.
    #[error("row n = {row} is outside the lattice: allowed 0 <= n <= H = {height}")]
    RowOutside {
        /// The row asked for.
        row: usize,
        /// The lattice's height `H`.
        height: usize,
    },
    /// A row of a lazily redrawn lattice that is not drawn yet was read or written.
    #[error(
        "row n = {row} is not drawn yet (rows 0..{drawn} are): draw it first (`Lattice::draw_rows`), or give the propagator `(&mut lattice, &mut rng)` to draw rows as the load reaches them"
    )]
    RowNotDrawn {
        /// The row asked for.
        row: usize,
        /// The number of rows drawn.
        drawn: usize,
    },
    /// A configuration given in parts has the wrong number of values.
    #[error("{what}: {len} given, the lattice's geometry needs exactly {expected}")]
    PartsLength {
        /// Which part: the `q` coefficients or the wall-number pairs.
        what: &'static str,
        /// The number given.
        len: usize,
        /// The number the geometry needs.
        expected: usize,
    },
    /// Saved state (a checkpoint, saved observables, a lattice) breaks an invariant that
    /// every state the crate produces keeps: it was edited, truncated or made by another
    /// program.
    #[error("saved {what} is inconsistent: {message}")]
    Corrupt {
        /// What was being read: `"process checkpoint"`, `"histogram"`, ...
        what: &'static str,
        /// Which invariant fails, with the values.
        message: String,
    },
    /// A saved generator state is one no generator can be in.
    #[error("generator state: {name} = {value} is impossible: allowed {allowed}")]
    GeneratorState {
        /// The part of the state.
        name: &'static str,
        /// The value found.
        value: u64,
        /// What is allowed, in words.
        allowed: &'static str,
    },
}

/// The operating system's error inside [`Error::Io`], shared so that [`Error`](enum@Error) stays
/// `Clone`; two compare equal when their kind and message are the same.
#[derive(Debug, Clone)]
pub struct IoSource(Arc<std::io::Error>);

impl IoSource {
    /// The [`std::io::Error`] itself.
    #[must_use]
    pub fn get_ref(&self) -> &std::io::Error {
        &self.0
    }

    /// Its kind.
    #[must_use]
    pub fn kind(&self) -> std::io::ErrorKind {
        self.0.kind()
    }
}

impl From<std::io::Error> for IoSource {
    fn from(e: std::io::Error) -> Self {
        Self(Arc::new(e))
    }
}

impl PartialEq for IoSource {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
            || (self.0.kind() == other.0.kind() && self.0.to_string() == other.0.to_string())
    }
}

impl core::fmt::Display for IoSource {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for IoSource {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

impl Error {
    /// An [`Error::Io`] for `path`, keeping `err` as its source.
    #[must_use]
    pub fn io(path: &std::path::Path, err: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            source: err.into(),
        }
    }

    /// An [`Error::Corrupt`] for saved `what`.
    #[must_use]
    pub fn corrupt(what: &'static str, message: impl Into<String>) -> Self {
        Error::Corrupt {
            what,
            message: message.into(),
        }
    }
}

/// `Ok` for a count of at least one; [`Error::Setting`] naming the count (of value 0)
/// otherwise.
pub(crate) fn at_least_one<T: PartialEq + Default>(name: &'static str, value: T) -> Result<()> {
    if value == T::default() {
        return Err(Error::Setting {
            name,
            value: 0,
            allowed: ">= 1",
        });
    }
    Ok(())
}

/// `Result` with the crate's [`Error`](enum@Error) by default; a second parameter
/// names another error type, so that `Result<T, E>` still works after
/// `use arching::*`.
///
/// ```
/// use arching::*;
///
/// fn height(l: usize) -> Result<usize> {
///     Ok(Params::builder().with_half_width(l).build()?.height())
/// }
/// let parsed: Result<u8, std::num::ParseIntError> = "7".parse();
/// assert_eq!(height(10)?, 20);
/// assert_eq!(parsed, Ok(7));
/// # Ok::<(), Error>(())
/// ```
pub type Result<T, E = Error> = core::result::Result<T, E>;
