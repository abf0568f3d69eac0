//! Observers of the stick-slip process and streaming accumulators ([docs/MODEL.md section 5](crate::model)).
//!
//! An [`Observer`] implements only the hooks it cares about; the others default to
//! doing nothing. Observers combine in one pass as tuples `(a, b, ...)` or through the
//! [`Observables`] bundle, which collects everything the paper measures. Accumulators
//! stream: their memory does not grow with the length of the run (histograms have a
//! bounded number of bins), except for [`ForceTrace`], the one that is asked to keep a
//! trace.

#[cfg(feature = "serde")]
use crate::error::Error;
use crate::error::Result;
use crate::stats::BatchMeans;

pub use crate::events::Observer;
use crate::events::{Phase, Return, SlipEvent, Step};
pub use crate::stats::{Bin, Estimate, Histogram, Moments};

mod chain;
pub use chain::{StickCycles, StickFraction};

/// The force trace `F(t)`: `(t, k)` after every `every`-th stick step.
///
/// This accumulator keeps what it records, so its memory grows with the run; it stops
/// recording at a capacity limit (by default 2^24 samples, 256 MiB) and says so in
/// [`is_truncated`](Self::is_truncated).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "ForceTraceRepr"))]
pub struct ForceTrace {
    every: u64,
    limit: usize,
    samples: Vec<(u64, u64)>,
    truncated: bool,
}

saved_form! {
    /// The serialized form of a [`ForceTrace`], checked on the way in.
    struct ForceTraceRepr {
        every: u64,
        limit: usize,
        samples: Vec<(u64, u64)>,
        truncated: bool,
    }
    => ForceTrace, |r| {
        let corrupt = |m: String| Error::corrupt("force trace", m);
        let mut trace = ForceTrace::new(r.every)?.with_limit(r.limit);
        if r.samples.len() > r.limit {
            return Err(corrupt(format!(
                "{} samples beyond its limit of {}",
                r.samples.len(),
                r.limit
            )));
        }
        if r.truncated && r.samples.len() < r.limit {
            return Err(corrupt(format!(
                "truncated with {} samples, below its limit of {}",
                r.samples.len(),
                r.limit
            )));
        }
        if let Some(&(t, k)) = r
            .samples
            .iter()
            .find(|&&(t, k)| k > t || t == 0 || !t.is_multiple_of(r.every))
        {
            return Err(corrupt(format!(
                "sample (t, k) = ({t}, {k}): every sample has 1 <= t, k <= t and t a multiple of {}",
                r.every
            )));
        }
        if let Some(w) = r.samples.windows(2).find(|w| w[1].0 <= w[0].0) {
            return Err(corrupt(format!(
                "sample times {} then {}: they increase",
                w[0].0, w[1].0
            )));
        }
        trace.samples = r.samples;
        trace.truncated = r.truncated;
        Ok(trace)
    }
}

impl ForceTrace {
    /// The default capacity limit, in samples.
    pub const DEFAULT_LIMIT: usize = 1 << 24;

    /// A trace recording after every `every`-th stick (`every = 1`: every stick).
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] if `every` is 0.
    pub fn new(every: u64) -> Result<Self> {
        crate::error::at_least_one("trace decimation", every)?;
        Ok(Self {
            every,
            limit: Self::DEFAULT_LIMIT,
            samples: Vec::new(),
            truncated: false,
        })
    }

    /// Sets the capacity limit (default [`Self::DEFAULT_LIMIT`]).
    #[must_use]
    pub fn with_limit(mut self, limit: usize) -> Self {
        self.limit = limit;
        self
    }

    /// The samples `(t, k)`: time index and force index after the stick.
    #[must_use]
    pub fn samples(&self) -> &[(u64, u64)] {
        &self.samples
    }

    /// Whether samples were dropped at the capacity limit.
    #[must_use]
    pub fn is_truncated(&self) -> bool {
        self.truncated
    }
}

impl Observer for ForceTrace {
    fn on_stick(&mut self, step: &Step) {
        if step.t.is_multiple_of(self.every) {
            if self.samples.len() < self.limit {
                self.samples.push((step.t, step.k));
            } else {
                self.truncated = true;
            }
        }
    }
}

/// Return times `tau` of the force to zero: histogram, integrated histogram and mean.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "ReturnTimesRepr"))]
pub struct ReturnTimes {
    histogram: Histogram,
    moments: Moments,
}

/// Checks that a histogram and the moments of the same values agree: the same count,
/// and the mean within the range of the histogram's bins.
#[cfg(feature = "serde")]
fn check_paired(hist: &Histogram, moments: &Moments, what: &'static str) -> Result<()> {
    if hist.total() != moments.count() {
        return Err(Error::corrupt(
            what,
            format!(
                "the histogram holds {} values but the moments {}",
                hist.total(),
                moments.count()
            ),
        ));
    }
    let (Some(first), Some(last)) = (hist.bins().next(), hist.bins().last()) else {
        return Ok(());
    };
    let mean = moments.mean();
    // The running mean may round a little outside the values' range.
    let slack = 1e-9 * (last.upper as f64).max(1.0);
    if !(mean >= first.lower as f64 - slack && mean <= last.upper as f64 + slack) {
        return Err(Error::corrupt(
            what,
            format!(
                "mean {mean} outside the range {}..={} of the values",
                first.lower, last.upper
            ),
        ));
    }
    Ok(())
}

saved_form! {
    /// The serialized form of [`ReturnTimes`], checked on the way in.
    struct ReturnTimesRepr {
        histogram: Histogram,
        moments: Moments,
    }
    => ReturnTimes, |r| {
        check_paired(&r.histogram, &r.moments, "return times")?;
        if r.histogram.count_at_least(1) != r.histogram.total() {
            return Err(Error::corrupt(
                "return times",
                "a return time of 0 (every return takes at least one step)",
            ));
        }
        Ok(ReturnTimes {
            histogram: r.histogram,
            moments: r.moments,
        })
    }
}

impl ReturnTimes {
    /// No returns yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The number of returns.
    #[must_use]
    pub fn count(&self) -> u64 {
        self.moments.count()
    }

    /// `<tau>` with its standard error (return times of a renewal process are
    /// independent).
    #[must_use]
    pub fn mean(&self) -> Estimate {
        self.moments.estimate()
    }

    /// The histogram of `tau`.
    #[must_use]
    pub fn histogram(&self) -> &Histogram {
        &self.histogram
    }

    /// `P(tau >= x)` at the histogram's bin edges.
    #[must_use]
    pub fn survival(&self) -> Vec<(u64, f64)> {
        self.histogram.survival()
    }
}

impl Observer for ReturnTimes {
    fn on_return_to_zero(&mut self, ret: &Return) {
        self.histogram.add(ret.tau);
        self.moments.add(ret.tau as f64);
    }
}

/// The slope `s = F(t) / t` at the last step seen.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "SlopeRepr"))]
pub struct Slope {
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    force: f64,
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    time: f64,
}

saved_form! {
    /// The serialized form of [`Slope`], checked on the way in.
    struct SlopeRepr {
        #[serde(with = "crate::serde_f64")]
        force: f64,
        #[serde(with = "crate::serde_f64")]
        time: f64,
    }
    => Slope, |r| {
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        if !(ok(r.force) && ok(r.time)) || (r.time == 0.0 && r.force != 0.0) {
            return Err(Error::corrupt(
                "slope",
                format!(
                    "force {} at time {}: both finite and >= 0, the force 0 at time 0",
                    r.force, r.time
                ),
            ));
        }
        Ok(Slope {
            force: r.force,
            time: r.time,
        })
    }
}

impl Slope {
    /// Nothing seen yet.
    #[must_use]
    pub fn new() -> Self {
        Self {
            force: 0.0,
            time: 0.0,
        }
    }

    /// `s = F / t` (NaN before the first stick).
    #[must_use]
    pub fn slope(&self) -> f64 {
        if self.time > 0.0 {
            self.force / self.time
        } else {
            f64::NAN
        }
    }
}

impl Default for Slope {
    fn default() -> Self {
        Self::new()
    }
}

impl Observer for Slope {
    fn on_stick(&mut self, step: &Step) {
        self.force = step.force;
        self.time = step.time;
    }
    fn on_slip(&mut self, step: &Step) {
        self.force = step.force;
        self.time = step.time;
    }
}

/// Slip events: heights (in `dF`) and the intervals of time between consecutive events.
///
/// Fed by one process, events come in time order; an event earlier than the last one
/// seen (from another process) records its height but no interval.
///
/// Consecutive events are correlated (a configuration that has stuck for long is
/// robust, and the next event's height depends on it), so the means' errors come from
/// [`BatchMeans`] over the sequence of events, not from the spread of single events:
/// in the model at L = 5 the independent-sample error was 25-35% too small
/// (RESULTS.md, "Are the error bars right?").
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "SlipStatsRepr"))]
pub struct SlipStats {
    heights: Histogram,
    height_series: BatchMeans,
    intervals: Histogram,
    interval_series: BatchMeans,
    last: Option<u64>,
}

saved_form! {
    /// The serialized form of [`SlipStats`], checked on the way in.
    struct SlipStatsRepr {
        heights: Histogram,
        height_series: BatchMeans,
        intervals: Histogram,
        interval_series: BatchMeans,
        last: Option<u64>,
    }
    => SlipStats, |r| {
        let corrupt = |m: String| Error::corrupt("slip statistics", m);
        for (hist, series, what) in [
            (&r.heights, &r.height_series, "heights"),
            (&r.intervals, &r.interval_series, "intervals"),
        ] {
            if hist.total() != series.count() {
                return Err(corrupt(format!(
                    "the histogram of {what} holds {} values but their series {}",
                    hist.total(),
                    series.count()
                )));
            }
        }
        let events = r.height_series.count();
        if r.last.is_some() != (events > 0) {
            return Err(corrupt(format!(
                "{events} events but the last event's time is {:?}",
                r.last
            )));
        }
        if r.interval_series.count() > events.saturating_sub(1) {
            return Err(corrupt(format!(
                "{} intervals between {events} events",
                r.interval_series.count()
            )));
        }
        if r.heights.total() > 0 && r.heights.count_at_least(1) != r.heights.total() {
            return Err(corrupt("a slip event of height 0".to_string()));
        }
        // Each series holds the values its histogram counts: its means lie in their range.
        for (hist, series, what) in [
            (&r.heights, &r.height_series, "heights"),
            (&r.intervals, &r.interval_series, "intervals"),
        ] {
            if let (Some(first), Some(last)) = (hist.bins().next(), hist.bins().last()) {
                series
                    .check_within(first.lower as f64, last.upper as f64)
                    .map_err(|m| corrupt(format!("the series of {what}: {m}")))?;
            }
        }
        // The intervals add up to at most the time of the last event.
        let span: f64 = r
            .intervals
            .bins()
            .map(|b| b.lower as f64 * b.count as f64)
            .sum();
        if span > r.last.unwrap_or(0) as f64 * (1.0 + 1e-9) + 1.0 {
            return Err(corrupt(format!(
                "intervals adding up to at least {span}, beyond the last event's time {:?}",
                r.last
            )));
        }
        Ok(SlipStats {
            heights: r.heights,
            height_series: r.height_series,
            intervals: r.intervals,
            interval_series: r.interval_series,
            last: r.last,
        })
    }
}

impl SlipStats {
    /// No events yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The number of slip events.
    #[must_use]
    pub fn events(&self) -> u64 {
        self.height_series.count()
    }

    /// Histogram of slip heights.
    #[must_use]
    pub fn heights(&self) -> &Histogram {
        &self.heights
    }

    /// Mean slip height with its batch-means standard error over the sequence of
    /// events (after a burn-in chosen from the data; see [`BatchMeans`]).
    #[must_use]
    pub fn mean_height(&self) -> Estimate {
        self.height_series.estimate()
    }

    /// Histogram of intervals (in units of `t`) between consecutive slip events.
    #[must_use]
    pub fn intervals(&self) -> &Histogram {
        &self.intervals
    }

    /// Mean interval between slip events with its batch-means standard error over the
    /// sequence of intervals (after a burn-in chosen from the data).
    #[must_use]
    pub fn mean_interval(&self) -> Estimate {
        self.interval_series.estimate()
    }
}

impl Observer for SlipStats {
    fn on_slip_event_end(&mut self, event: &SlipEvent) {
        self.heights.add(event.height);
        self.height_series.add(event.height as f64);
        if let Some(dt) = self.last.and_then(|last| event.t.checked_sub(last)) {
            self.intervals.add(dt);
            self.interval_series.add(dt as f64);
        }
        self.last = Some(event.t);
    }
}

/// Counts of transitions between consecutive tested steps (both at positive force).
///
/// After a slip every number is redrawn, so the configuration tested next is fresh:
/// the fraction of slips after a slip estimates `p_s`. After a stick only a fraction
/// `p` is redrawn: the fraction of slips after a stick estimates `q_s(p)`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "TransitionsRepr"))]
pub struct Transitions {
    /// `counts[from][to]`, index 0 = stick, 1 = slip.
    counts: [[u64; 2]; 2],
}

fn phase_index(p: Phase) -> usize {
    match p {
        Phase::Stick => 0,
        Phase::Slip => 1,
    }
}

saved_form! {
    /// The serialized form of [`Transitions`], checked on the way in.
    struct TransitionsRepr {
        counts: [[u64; 2]; 2],
    }
    => Transitions, |r| {
        // One transition per step: they add up to at most the time index, a u64.
        if r.counts
            .iter()
            .flatten()
            .try_fold(0u64, |a, &c| a.checked_add(c))
            .is_none()
        {
            return Err(Error::corrupt(
                "transitions",
                format!("counts {:?} add up to more than u64::MAX", r.counts),
            ));
        }
        Ok(Transitions { counts: r.counts })
    }
}

impl Transitions {
    /// No transitions yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The number of `from -> to` transitions seen.
    #[must_use]
    pub fn count(&self, from: Phase, to: Phase) -> u64 {
        self.counts[phase_index(from)][phase_index(to)]
    }

    fn fraction_of_slips_after(&self, from: Phase) -> Estimate {
        let row = self.counts[phase_index(from)];
        crate::stats::binomial(row[1], row[0] + row[1])
    }

    /// Empirical `q_s`: the fraction of stick -> slip among transitions from a stick,
    /// with its binomial standard error.
    #[must_use]
    pub fn q_s(&self) -> Estimate {
        self.fraction_of_slips_after(Phase::Stick)
    }

    /// Empirical `p_s`: the fraction of slip -> slip among transitions from a slip, with
    /// its binomial standard error.
    #[must_use]
    pub fn p_s(&self) -> Estimate {
        self.fraction_of_slips_after(Phase::Slip)
    }
}

impl Observer for Transitions {
    fn on_stick(&mut self, step: &Step) {
        if let Some(prev) = step.previous {
            let c = &mut self.counts[phase_index(prev)][0];
            *c = c.saturating_add(1);
        }
    }
    fn on_slip(&mut self, step: &Step) {
        if let Some(prev) = step.previous {
            let c = &mut self.counts[phase_index(prev)][1];
            *c = c.saturating_add(1);
        }
    }
}

/// Everything the paper measures, collected in one pass.
///
/// # Example
///
/// ```
/// use arching::{Observables, Params, StickSlipProcess};
///
/// let params = Params::builder().with_half_width(8).with_alpha(0.3).build()?;
/// let mut obs = Observables::new().with_trace(10)?; // every 10th stick
/// let mut process = StickSlipProcess::new(params, 1)?;
/// process.run_until_time(500, &mut obs)?;
/// assert_eq!(obs.trace.as_ref().unwrap().samples().len(), 50);
/// # Ok::<(), arching::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Observables {
    /// The force trace, if asked for ([`with_trace`](Self::with_trace)).
    pub trace: Option<ForceTrace>,
    /// Return times to zero force.
    pub returns: ReturnTimes,
    /// The slope `F / t`.
    pub slope: Slope,
    /// Slip heights and intervals.
    pub slips: SlipStats,
    /// Transition counts (`q_s`, `p_s`).
    pub transitions: Transitions,
    /// The stick fraction `pi_J` of tested steps.
    pub stick_fraction: StickFraction,
}

impl Observables {
    /// The default shortest batch of [`StickFraction`] in the bundle: 1 tested step, so
    /// that the data choose the batch length.
    pub const DEFAULT_BATCH: u64 = 1;

    /// All accumulators, no trace. Nothing is allocated up front; the histograms grow
    /// to at most a few thousand bins.
    #[must_use]
    pub fn new() -> Self {
        Self {
            trace: None,
            returns: ReturnTimes::new(),
            slope: Slope::new(),
            slips: SlipStats::new(),
            transitions: Transitions::new(),
            stick_fraction: StickFraction::new(Self::DEFAULT_BATCH)
                .expect("the default batch size is positive"),
        }
    }

    /// Also records the force trace, after every `every`-th stick.
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] if `every` is 0.
    pub fn with_trace(mut self, every: u64) -> Result<Self> {
        self.trace = Some(ForceTrace::new(every)?);
        Ok(self)
    }

    /// Considers only batches of `batch * 2^k` tested steps for the stick fraction's
    /// error (see [`StickFraction::new`]).
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] if `batch` is 0.
    pub fn with_batch(mut self, batch: u64) -> Result<Self> {
        self.stick_fraction = StickFraction::new(batch)?;
        Ok(self)
    }
}

impl Default for Observables {
    fn default() -> Self {
        Self::new()
    }
}

impl Observer for Observables {
    fn on_stick(&mut self, step: &Step) {
        if let Some(t) = self.trace.as_mut() {
            t.on_stick(step);
        }
        self.slope.on_stick(step);
        self.transitions.on_stick(step);
        self.stick_fraction.on_stick(step);
    }
    fn on_slip(&mut self, step: &Step) {
        self.slope.on_slip(step);
        self.transitions.on_slip(step);
        self.stick_fraction.on_slip(step);
    }
    fn on_slip_event_end(&mut self, event: &SlipEvent) {
        self.slips.on_slip_event_end(event);
    }
    fn on_return_to_zero(&mut self, ret: &Return) {
        self.returns.on_return_to_zero(ret);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn survival_is_exact_at_edges() {
        let mut h = Histogram::new();
        for v in [1, 1, 2, 5, 5000, 5001] {
            h.add(v);
        }
        let s = h.survival();
        assert_eq!(s[0], (1, 1.0));
        assert_eq!(s[1], (2, 4.0 / 6.0));
        assert_eq!(h.count_at_least(5), 3);
        assert_eq!(h.count_at_least(6), 2);
        assert_eq!(h.count_at_least(0), 6);
    }

    #[test]
    fn moments_match_two_pass() {
        let xs = [1.0, 4.0, 2.5, 8.0, -3.0];
        let mut m = Moments::new();
        xs.iter().for_each(|&x| m.add(x));
        let mean = xs.iter().sum::<f64>() / 5.0;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 4.0;
        assert!((m.mean() - mean).abs() < 1e-14);
        assert!((m.variance() - var).abs() < 1e-12);
    }

    #[test]
    fn stick_fraction_counts_and_rejects_zero_batches() {
        let mut s = StickFraction::new(2).unwrap();
        for p in [
            Phase::Stick,
            Phase::Slip,
            Phase::Stick,
            Phase::Stick,
            Phase::Slip,
        ] {
            s.record(p);
        }
        assert_eq!(s.steps(), 5);
        assert_eq!(s.estimate().value, 0.6);
        // Five steps cannot give 20 batches: no error bar.
        assert!(!s.estimate().is_reliable());
        assert!(StickFraction::new(0).is_err());
    }

    #[test]
    fn moments_merge_as_one() {
        let xs = [1.0, 4.0, 2.5, 8.0, -3.0, 0.5, 7.0];
        let (mut a, mut b, mut all) = (Moments::new(), Moments::new(), Moments::new());
        xs[..3].iter().for_each(|&x| a.add(x));
        xs[3..].iter().for_each(|&x| b.add(x));
        xs.iter().for_each(|&x| all.add(x));
        a.merge(&b);
        assert_eq!(a.count(), all.count());
        assert!((a.mean() - all.mean()).abs() < 1e-14);
        assert!((a.variance() - all.variance()).abs() < 1e-12);
        assert!((a.skewness() - all.skewness()).abs() < 1e-12);
        // Two-pass skewness.
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let m2: f64 = xs.iter().map(|x| (x - mean).powi(2)).sum();
        let m3: f64 = xs.iter().map(|x| (x - mean).powi(3)).sum();
        assert!((all.skewness() - n.sqrt() * m3 / m2.powf(1.5)).abs() < 1e-12);
    }

    #[test]
    fn estimates_display_why_they_have_no_error_bar() {
        assert_eq!(
            Moments::new().estimate().to_string().as_str(),
            "undefined (not enough samples: 0 independent samples, 20 needed)"
        );
        let mut m = Moments::new();
        (0..30).for_each(|j| m.add(f64::from(j)));
        assert_eq!(format!("{:.1}", m.estimate()), "14.5 +- 1.6");
        assert_eq!(format!("{:#.1}", m.estimate()), "14.5 +- 1.6 (n_eff = 30)");
        assert_eq!(
            Estimate::new(f64::NAN, f64::NAN).to_string(),
            "undefined (NaN)"
        );
    }
}
