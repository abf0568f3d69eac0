//! Streaming batch means with the batch length and burn-in chosen from the data.

// The statistics share one namespace, `stats`: each file reaches its siblings' items
// through it.
#[allow(unused_imports)]
use super::*;

/// One dyadic segment's blocking hierarchy: `levels[k]` holds the means of its
/// consecutive blocks of `2^k` base batches; `pending[k]` the first block of a pair not
/// yet complete.
///
/// A saved `Segment` is checked on the way in: one pending entry per level, level
/// `k + 1` holding half (rounded down) of level `k`'s blocks, a pending block exactly
/// where a level holds an odd number, and no more base batches than values.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "SegmentRepr"))]
struct Segment {
    /// Every single value of the segment.
    values: Moments,
    levels: Vec<Moments>,
    #[cfg_attr(feature = "serde", serde(serialize_with = "serialize_pending"))]
    pending: Vec<Option<f64>>,
}

/// An `f64` saved through [`crate::serde_f64`] (NaN and infinities included).
#[cfg(feature = "serde")]
#[derive(Clone, Copy, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
struct SavedF64(#[serde(with = "crate::serde_f64")] f64);

/// Writes the pending block means, `null` for none and every `f64` through
/// [`crate::serde_f64`].
#[cfg(feature = "serde")]
fn serialize_pending<S: serde::Serializer>(
    pending: &[Option<f64>],
    serializer: S,
) -> core::result::Result<S::Ok, S::Error> {
    serializer.collect_seq(pending.iter().map(|x| x.map(SavedF64)))
}

saved_form! {
    /// The serialized form of a `Segment`, checked on the way in.
    struct SegmentRepr {
        values: Moments,
        levels: Vec<Moments>,
        pending: Vec<Option<SavedF64>>,
    }
    => Segment, |r| {
        let corrupt = |m: String| Error::corrupt("batch means segment", m);
        if r.pending.len() != r.levels.len() {
            return Err(corrupt(format!(
                "{} pending blocks for {} levels (expected one per level)",
                r.pending.len(),
                r.levels.len()
            )));
        }
        if let Some(k) = r.levels.iter().position(|l| l.count() == 0) {
            return Err(corrupt(format!("level {k} holds no blocks")));
        }
        for (k, (level, pending)) in r.levels.iter().zip(&r.pending).enumerate() {
            let n = level.count();
            if pending.is_some() != (n % 2 == 1) {
                return Err(corrupt(format!(
                    "level {k} holds {n} blocks but {} pending (expected one exactly \
                     when odd)",
                    if pending.is_some() { "one" } else { "none" }
                )));
            }
            if let Some(up) = r.levels.get(k + 1)
                && up.count() != n / 2
            {
                return Err(corrupt(format!(
                    "level {} holds {} blocks, level {k} {n} (expected {})",
                    k + 1,
                    up.count(),
                    n / 2
                )));
            }
        }
        if let Some(first) = r.levels.first()
            && first.count() > r.values.count()
        {
            return Err(corrupt(format!(
                "{} base batches of {} values",
                first.count(),
                r.values.count()
            )));
        }
        Ok(Segment {
            values: r.values,
            levels: r.levels,
            pending: r.pending.into_iter().map(|x| x.map(|v| v.0)).collect(),
        })
    }
}

impl Segment {
    fn add_batch(&mut self, mut mean: f64) {
        let mut k = 0;
        loop {
            if k == self.levels.len() {
                self.levels.push(Moments::new());
                self.pending.push(None);
            }
            self.levels[k].add(mean);
            match self.pending[k].take() {
                None => {
                    self.pending[k] = Some(mean);
                    return;
                }
                Some(first) => {
                    mean = 0.5 * (first + mean);
                    k += 1;
                }
            }
        }
    }
}

/// What one analysis of kept data found.
///
/// The standard error from batches of length `B` is
/// `sqrt(s_B^2 B / n * (1 + tau / B) * nu / (nu - 2))`, `nu` = batches - 1.
#[derive(Debug, Clone, Copy)]
struct Analysis {
    mean: f64,
    std_error: f64,
    /// In values.
    tau: f64,
    effective_samples: f64,
    batches: u64,
    batch_len: u64,
    reliability: Reliability,
}

/// The mean of a correlated series with a batch-means error that needs no tuning: the
/// batch length and the burn-in are chosen from the data (see the
/// [module docs](crate::stats)). Memory grows like `(log2 n)^2`, not with `n`.
///
/// A saved `BatchMeans` (`serde` feature) is checked on the way in against everything
/// [`with_base`](Self::with_base) and [`add`](Self::add) keep: a base of at least 1, a
/// partial batch shorter than the base, one segment per dyadic range of base batches
/// reached, each holding exactly its share of the values, batches and blocks, and sums
/// that are not NaN (or infinite) where the values they add up are finite.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "BatchMeansRepr"))]
pub struct BatchMeans {
    /// Values per base batch (the shortest batch considered).
    base: u64,
    count: u64,
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    partial_sum: f64,
    partial_count: u64,
    /// Segment 0 holds base batch 0; segment `s >= 1` the base batches `[2^(s-1), 2^s)`.
    segments: Vec<Segment>,
}

/// The serialized form of [`BatchMeans`], checked on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct BatchMeansRepr {
    base: u64,
    count: u64,
    #[serde(with = "crate::serde_f64")]
    partial_sum: f64,
    partial_count: u64,
    segments: Vec<Segment>,
}

/// Whether the sums of a segment's values can be infinite or NaN although its moments
/// are finite: only when some value is within a factor `4 base` of `f64::MAX` (then
/// the moments bound no sum).
#[cfg(feature = "serde")]
fn sums_must_be_finite(values: &Moments, base: u64) -> bool {
    let n = values.count();
    let m2 = if n < 2 {
        0.0
    } else {
        values.variance() * (n - 1) as f64
    };
    // Every value lies within sqrt(m2) of the mean.
    let largest = values.mean().abs() + m2.sqrt();
    let cap = 4.0 * base as f64 * largest;
    n > 0 && cap.is_finite() && cap < f64::MAX
}

#[cfg(feature = "serde")]
impl TryFrom<BatchMeansRepr> for BatchMeans {
    type Error = Error;
    fn try_from(r: BatchMeansRepr) -> Result<Self> {
        let corrupt = |m: String| Error::corrupt("batch means", m);
        if r.base == 0 {
            return Err(corrupt("base 0 (expected >= 1)".to_string()));
        }
        if r.partial_count >= r.base {
            return Err(corrupt(format!(
                "partial batch of {} values with base {} (expected fewer than the base)",
                r.partial_count, r.base
            )));
        }
        let base = u128::from(r.base);
        let batches = u128::from(r.count / r.base);
        if u128::from(r.count) != batches * base + u128::from(r.partial_count) {
            return Err(corrupt(format!(
                "{} values with base {} but a partial batch of {} (expected {})",
                r.count,
                r.base,
                r.partial_count,
                r.count % r.base
            )));
        }
        if r.partial_count == 0 && r.partial_sum != 0.0 {
            return Err(corrupt(format!(
                "partial sum {} of no values (expected 0)",
                r.partial_sum
            )));
        }
        let expected = if r.count == 0 {
            0
        } else {
            Self::segment_of((r.count - 1) / r.base) + 1
        };
        if r.segments.len() != expected {
            return Err(corrupt(format!(
                "{} segments for {} values with base {} (expected {expected})",
                r.segments.len(),
                r.count,
                r.base
            )));
        }
        for (s, seg) in r.segments.iter().enumerate() {
            // Base batches [first, end) of segment s (at most 65 segments: u128 holds
            // 2^64 * base).
            let (first, end) = if s == 0 {
                (0u128, 1u128)
            } else {
                (1u128 << (s - 1), 1u128 << s)
            };
            let values = (u128::from(r.count).min(end * base) - first * base) as u64;
            if seg.values.count() != values {
                return Err(corrupt(format!(
                    "segment {s} holds {} values (expected {values})",
                    seg.values.count()
                )));
            }
            let complete = (batches.min(end) - first.min(batches)) as u64;
            let levels = (64 - complete.leading_zeros()) as usize;
            if seg.levels.len() != levels {
                return Err(corrupt(format!(
                    "segment {s} has {} levels for {complete} base batches (expected \
                     {levels})",
                    seg.levels.len()
                )));
            }
            // The segment's own check makes the other levels follow from level 0.
            if let Some(level) = seg.levels.first()
                && level.count() != complete
            {
                return Err(corrupt(format!(
                    "segment {s} holds {} base batches (expected {complete})",
                    level.count()
                )));
            }
            if sums_must_be_finite(&seg.values, r.base) {
                let bad = seg.levels.iter().any(|l| !l.mean().is_finite())
                    || seg.pending.iter().flatten().any(|x| !x.is_finite());
                if bad {
                    return Err(corrupt(format!(
                        "segment {s} has a batch mean that is not finite although its \
                         values are (mean {}, variance {})",
                        seg.values.mean(),
                        seg.values.variance()
                    )));
                }
            }
        }
        if r.partial_count > 0
            && let Some(last) = r.segments.last()
            && !r.partial_sum.is_finite()
            && (r.partial_sum.is_nan() && last.values.mean().is_finite()
                || sums_must_be_finite(&last.values, r.base))
        {
            return Err(corrupt(format!(
                "partial sum {} although the last segment's values are finite (mean {}, \
                 variance {})",
                r.partial_sum,
                last.values.mean(),
                last.values.variance()
            )));
        }
        Ok(BatchMeans {
            base: r.base,
            count: r.count,
            partial_sum: r.partial_sum,
            partial_count: r.partial_count,
            segments: r.segments,
        })
    }
}

impl Default for BatchMeans {
    fn default() -> Self {
        Self::new()
    }
}

impl BatchMeans {
    /// An accumulator considering every batch length `2^k` (fully automatic).
    #[must_use]
    pub fn new() -> Self {
        Self::with_base(1)
    }

    /// An accumulator whose batches are `base * 2^k` values long (`base` is raised to 1
    /// if 0). `base > 1` only saves work; it never changes which batch length is
    /// chosen by more than the rounding to a multiple of `base`.
    #[must_use]
    pub fn with_base(base: u64) -> Self {
        Self {
            base: base.max(1),
            count: 0,
            partial_sum: 0.0,
            partial_count: 0,
            segments: Vec::new(),
        }
    }

    /// The shortest batch length considered.
    #[must_use]
    pub fn base(&self) -> u64 {
        self.base
    }

    fn segment_of(batch: u64) -> usize {
        (64 - batch.leading_zeros()) as usize
    }

    /// Adds one value.
    pub fn add(&mut self, x: f64) {
        let batch = self.count / self.base;
        let s = Self::segment_of(batch);
        if s >= self.segments.len() {
            self.segments.resize_with(s + 1, Segment::default);
        }
        self.count += 1;
        self.segments[s].values.add(x);
        self.partial_sum += x;
        self.partial_count += 1;
        if self.partial_count == self.base {
            let mean = self.partial_sum / self.base as f64;
            self.segments[s].add_batch(mean);
            self.partial_sum = 0.0;
            self.partial_count = 0;
        }
    }

    /// The number of values added.
    #[must_use]
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The values discarded as burn-in by [`estimate`](Self::estimate).
    #[must_use]
    pub fn burn_in(&self) -> u64 {
        self.choose().0
    }

    /// The integrated autocorrelation time (in values) from the chosen batch length,
    /// `B s_B^2 / (2 s_1^2)`; NaN when it cannot be estimated.
    #[must_use]
    pub fn autocorrelation_time(&self) -> f64 {
        self.choose().1.tau
    }

    /// The number of batches of the chosen length after the burn-in.
    #[must_use]
    pub fn batches(&self) -> u64 {
        self.choose().1.batches
    }

    /// The chosen batch length, in values (0 when none could be chosen).
    #[must_use]
    pub fn batch_len(&self) -> u64 {
        self.choose().1.batch_len
    }

    /// The mean after the burn-in, its batch-means standard error, the effective sample
    /// size `n / (2 tau)` and whether it is reliable: [`Reliability::TooFewBatches`]
    /// when the series is too short for [`MIN_BATCHES`] batches of [`BATCH_TAUS`]
    /// autocorrelation times after a burn-in of [`BURN_IN_TAUS`]. An unreliable
    /// estimate carries the error from the longest batches available, a lower bound at
    /// best.
    #[must_use]
    pub fn estimate(&self) -> Estimate {
        let a = self.choose().1;
        Estimate {
            value: a.mean,
            std_error: a.std_error,
            effective_samples: a.effective_samples,
            reliability: a.reliability,
        }
    }

    /// Checks, for a saved accumulator, that the values it holds could all lie in
    /// `lo ..= hi`: every mean it keeps (of the values, of the batches and blocks, and
    /// the partial batch's sum) lies in that range, to a relative `1e-9` of rounding.
    /// Returns what lies outside.
    #[cfg(feature = "serde")]
    pub(crate) fn check_within(&self, lo: f64, hi: f64) -> core::result::Result<(), String> {
        let slack = 1e-9 * lo.abs().max(hi.abs()).max(1.0);
        let inside = |x: f64| x >= lo - slack && x <= hi + slack;
        for (s, seg) in self.segments.iter().enumerate() {
            let means = core::iter::once(&seg.values)
                .chain(&seg.levels)
                .map(Moments::mean)
                .chain(seg.pending.iter().flatten().copied());
            for x in means {
                if !inside(x) {
                    return Err(format!(
                        "segment {s} has a mean {x} outside the range {lo}..={hi} of the values"
                    ));
                }
            }
        }
        let n = self.partial_count as f64;
        if self.partial_count > 0
            && !(self.partial_sum >= n * (lo - slack) && self.partial_sum <= n * (hi + slack))
        {
            return Err(format!(
                "the partial batch of {} values adds up to {}, outside {}..={}",
                self.partial_count,
                self.partial_sum,
                n * lo,
                n * hi
            ));
        }
        Ok(())
    }

    /// The start (in values) of segment `s`.
    fn start_of(&self, s: usize) -> u64 {
        if s == 0 { 0 } else { self.base << (s - 1) }
    }

    /// The burn-in and the analysis of what follows it.
    fn choose(&self) -> (u64, Analysis) {
        let all = self.analyse(0);
        if !all.reliability.is_reliable() {
            return (0, all);
        }
        for s in 1..self.segments.len() {
            let burn = self.start_of(s);
            let a = self.analyse(s);
            if !a.reliability.is_reliable() {
                // Too little left after this burn-in; the shorter one was not enough.
                let batches = a.batches.min(MIN_BATCHES - 1);
                return (
                    burn,
                    Analysis {
                        reliability: Reliability::TooFewBatches {
                            batches,
                            needed: MIN_BATCHES,
                        },
                        ..a
                    },
                );
            }
            if burn as f64 >= BURN_IN_TAUS * a.tau {
                return (burn, a);
            }
        }
        // No burn-in was long enough and still left enough batches.
        (
            0,
            Analysis {
                reliability: Reliability::TooFewBatches {
                    batches: 0,
                    needed: MIN_BATCHES,
                },
                ..all
            },
        )
    }

    /// The analysis of the segments from `first` on.
    fn analyse(&self, first: usize) -> Analysis {
        let mut values = Moments::new();
        let mut levels: Vec<Moments> = Vec::new();
        for seg in self.segments.iter().skip(first) {
            values.merge(&seg.values);
            if levels.len() < seg.levels.len() {
                levels.resize(seg.levels.len(), Moments::new());
            }
            for (l, m) in levels.iter_mut().zip(&seg.levels) {
                l.merge(m);
            }
        }
        let n = values.count();
        let mean = values.mean();
        let var1 = values.variance();
        let undefined = |reliability| Analysis {
            mean,
            std_error: values.std_error(),
            tau: f64::NAN,
            effective_samples: n as f64,
            batches: 0,
            batch_len: 0,
            reliability,
        };
        if n < 2 {
            return undefined(Reliability::TooFewBatches {
                batches: 0,
                needed: MIN_BATCHES,
            });
        }
        if var1 == 0.0 {
            return Analysis {
                tau: 0.5,
                ..undefined(Reliability::NoSpread)
            };
        }
        if !var1.is_finite() {
            return undefined(Reliability::Undefined);
        }
        let tau_at = |k: usize| -> Option<f64> {
            let level = levels.get(k).filter(|l| l.count() >= 2)?;
            Some((self.base << k) as f64 * level.variance() / (2.0 * var1))
        };
        let mut fallback: Option<Analysis> = None;
        for (k, level) in levels.iter().enumerate() {
            let nk = level.count();
            if nk < 2 {
                break;
            }
            let len = self.base << k;
            let vk = level.variance();
            // The window criterion looks one level up as well: the estimate at `len`
            // alone is biased low, and choosing the first `len` where it happens to be
            // low would pick error bars that are too small.
            let tau = tau_at(k)
                .unwrap_or(f64::NAN)
                .max(tau_at(k + 1).unwrap_or(0.0));
            // First-order correction of the batch-means deficit `tau / len` (exact for
            // exponential correlations), and the Student factor `nu / (nu - 2)` of
            // `nu = nk - 1` degrees of freedom, so that the z-scores have unit variance.
            let nu = (nk - 1) as f64;
            let student = if nu > 2.0 { nu / (nu - 2.0) } else { f64::NAN };
            let var_mean = vk * len as f64 / n as f64 * (1.0 + tau / len as f64) * student;
            let std_error = var_mean.sqrt();
            let a = Analysis {
                mean,
                std_error,
                tau,
                effective_samples: var1 / (std_error * std_error),
                batches: nk,
                batch_len: len,
                reliability: Reliability::Reliable,
            };
            if len as f64 >= BATCH_TAUS * tau {
                if nk >= MIN_BATCHES {
                    return a;
                }
                return Analysis {
                    reliability: Reliability::TooFewBatches {
                        batches: nk,
                        needed: MIN_BATCHES,
                    },
                    ..a
                };
            }
            fallback = Some(a);
        }
        let a = fallback.unwrap_or_else(|| undefined(Reliability::Undefined));
        Analysis {
            batches: 0,
            reliability: Reliability::TooFewBatches {
                batches: 0,
                needed: MIN_BATCHES,
            },
            ..a
        }
    }
}
