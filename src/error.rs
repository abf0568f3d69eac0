//! The crate's error type.
//!
//! Every constructor and entry point validates its input and answers with a typed
//! [`Error`](enum@Error) whose message names the parameter, the offending value and the allowed
//! range. No user input makes the library panic.

use thiserror::Error;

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
    /// The force step `dF` is not a positive finite number.
    #[error("force step dF = {value} is out of range: allowed finite dF > 0")]
    ForceStep {
        /// The value given.
        value: f64,
    },
    /// The time step `dt` is not a positive finite number.
    #[error("time step dt = {value} is out of range: allowed finite dt > 0")]
    TimeStep {
        /// The value given.
        value: f64,
    },
    /// The lattice would hold more grains than the crate allows itself to allocate.
    #[error("lattice of (2L + 1)(H + 1) = {grains} grains is too large: allowed at most {max}")]
    LatticeTooLarge {
        /// The number of grains asked for (saturated at `usize::MAX`).
        grains: usize,
        /// The largest allowed number of grains.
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
    #[error("wall rule returned wall fraction {value}: allowed 0 <= fraction <= 1")]
    WallFraction {
        /// The value the rule returned.
        value: f64,
    },
    /// The applied force is negative, NaN or above `1e300`.
    #[error("applied force F = {value} is out of range: allowed 0 <= F <= 1e300")]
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
    /// Reading or writing a sweep's results file failed.
    #[error("I/O error on {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What the operating system said.
        message: String,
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
    /// A checkpoint (a saved process or accumulator) could not be written or read
    /// back: malformed JSON, or contents that fail validation (the message says which
    /// value and why).
    #[error("checkpoint: {message}")]
    Checkpoint {
        /// What went wrong, as the JSON layer or the validation said it.
        message: String,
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
    /// An estimator was given too little usable data (too few points, or degenerate ones).
    #[error("{estimator} needs at least {needed} usable {what}, got {got}")]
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
}

impl Error {
    /// An [`Error::Io`] for `path`.
    #[must_use]
    pub fn io(path: &std::path::Path, err: &std::io::Error) -> Self {
        Error::Io {
            path: path.display().to_string(),
            message: err.to_string(),
        }
    }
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
