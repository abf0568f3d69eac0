//! Precursors: does a slip announce itself? ([docs/MODEL.md section 8](crate::model))
//!
//! The paper finds none, and blames its noise rule. Two ways to look, each with
//! error bars from the chain's regeneration at every slip (cycles "sticks, then a
//! slip" are independent and identically distributed):
//! - [`Hazard`]: `h(j)`, the probability that the configuration slips at its next
//!   test after `j` sticks since the last slip. A flat `h(j)` for `j >= 1` is the
//!   two-state picture (no memory, no precursor); a rising one means slips announce
//!   themselves.
//! - [`Epochs`]: superposed epochs of [`Signal`]s of the stuck configuration (its
//!   load front, the load in its top rows, the share of the force its upper walls hold,
//!   its loaded grains) over the `m` tests before each slip, against the same signal
//!   at random tested times; the skill of each signal at telling whether the next test
//!   slips (ROC area); and its correlation with the size of the slip event that
//!   follows.
//!
//! [`run`] feeds both from a process.
//!
//! ```
//! use arching::precursors::{self, Epochs, Hazard, Signal};
//! use arching::{Params, StickSlipProcess};
//!
//! let params = Params::builder().with_half_width(6).with_alpha(0.8).with_noise(0.05).build()?;
//! let mut process = StickSlipProcess::new(params, 3)?;
//! let mut hazard = Hazard::new(20)?;
//! let mut epochs = Epochs::new(&params, &Signal::ALL, 5)?;
//! precursors::run(&mut process, 5_000, &mut epochs, &mut hazard)?;
//! let h0 = hazard.hazard(0);
//! assert!(h0.value > 0.0 && h0.value < 1.0 && h0.std_error > 0.0);
//! let auc = epochs.roc_area(0);
//! assert!(auc.value >= 0.0 && auc.value <= 1.0);
//! # Ok::<(), arching::Error>(())
//! ```

use rand::Rng;

use crate::coefficients::QLaw;
use crate::error::{Error, Result};
use crate::events::{Observer, Phase, SlipEvent, Step};
use crate::geometry::Side;
use crate::noise::NoiseRule;
use crate::params::Params;
use crate::process::StickSlipProcess;
use crate::propagator::LoadField;
use crate::stats::{Estimate, MIN_EVENTS, Moments, Regenerative, Reliability, binomial};
use crate::wall::WallRule;

/// The hazard `h(j)`: among the tested configurations that followed `j` sticks since
/// the last slip, the share that slipped.
///
/// # Model
///
/// `j` counts the tested sticks since the last slip. An untested stick (at `k = 0`,
/// after a return to zero) redraws numbers of a configuration that is fresh (the slip
/// before it redrew everything) without testing it, which leaves it fresh: it stays at
/// `j = 0`, so that `h(j)` of the process is the hazard of the configuration chain.
/// Only tested steps are at risk. Each cycle "sticks,
/// then a slip" is at risk once at each `j` up to its length, and cycles are
/// independent, so `h(j) = d_j / n_j` (`d_j` slips among `n_j` configurations at risk)
/// has the binomial error `sqrt(h (1 - h) / n_j)`, and the estimates at different `j`
/// are asymptotically independent (as in survival analysis). Ages from `max_age` up
/// share the last bin. `h(0) = p_s`, the slip probability of a fresh configuration;
/// the two-state picture has `h(j) = q_s` for every `j >= 1`.
///
/// A fresh chain or process starts at a regeneration point: the count starts at the
/// first step.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Hazard {
    at_risk: Vec<u64>,
    slips: Vec<u64>,
    /// Sticks since the last slip.
    age: u64,
}

/// Whether `h(j)` is flat for `j >= 1`: the pooled hazard, the chi-square of the bins
/// about it, and the slope of a weighted line through them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flatness {
    /// `h(j)` pooled over the bins used (all configurations at risk at `j >= 1`).
    pub pooled: Estimate,
    /// `sum_j (d_j - n_j h)^2 / (n_j h (1 - h))` over the bins used, `h` the pooled
    /// hazard: about `dof` if `h(j)` is flat.
    pub chi2: f64,
    /// Degrees of freedom: bins used minus one.
    pub dof: usize,
    /// The slope `dh/dj` of the weighted line through the bins, with its error.
    pub slope: Estimate,
    /// The bins used: `j = 1 ..= last`, each with at least ten slips and ten sticks.
    pub last: usize,
}

impl Hazard {
    /// Bins for `j = 0 .. max_age`, and one for `j >= max_age`.
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] for `max_age` outside `1 ..= 100_000`.
    pub fn new(max_age: usize) -> Result<Self> {
        if !(1..=100_000).contains(&max_age) {
            return Err(Error::Setting {
                name: "hazard max_age",
                value: max_age as u64,
                allowed: "1 <= max_age <= 100000",
            });
        }
        Ok(Self {
            at_risk: vec![0; max_age + 1],
            slips: vec![0; max_age + 1],
            age: 0,
        })
    }

    /// Records one step: its phase, and whether it was tested.
    pub fn record(&mut self, phase: Phase, tested: bool) {
        if tested {
            let bin = usize::try_from(self.age)
                .unwrap_or(usize::MAX)
                .min(self.at_risk.len() - 1);
            self.at_risk[bin] += 1;
            self.slips[bin] += u64::from(phase == Phase::Slip);
        }
        match phase {
            Phase::Stick if tested => self.age += 1,
            Phase::Stick => {}
            Phase::Slip => self.age = 0,
        }
    }

    /// The number of bins below the last (`max_age`).
    #[must_use]
    pub fn max_age(&self) -> usize {
        self.at_risk.len() - 1
    }

    /// Configurations at risk at age `j` (the last bin for `j >= max_age`).
    #[must_use]
    pub fn at_risk(&self, j: usize) -> u64 {
        self.at_risk[j.min(self.max_age())]
    }

    /// `h(j)` with its binomial error (unreliable with fewer than ten slips or ten
    /// sticks in the bin; NaN for an empty bin).
    #[must_use]
    pub fn hazard(&self, j: usize) -> Estimate {
        let j = j.min(self.max_age());
        binomial(self.slips[j], self.at_risk[j])
    }

    /// The test of a flat hazard over `j >= 1` (see [`Flatness`]), on the bins from
    /// `j = 1` up to the first one with fewer than ten slips or ten sticks.
    ///
    /// # Errors
    ///
    /// [`Error::InsufficientData`] with fewer than three such bins.
    pub fn flatness(&self) -> Result<Flatness> {
        let usable = |j: usize| {
            let (n, d) = (self.at_risk[j], self.slips[j]);
            d >= MIN_EVENTS && n - d >= MIN_EVENTS
        };
        let last = (1..self.max_age())
            .take_while(|&j| usable(j))
            .last()
            .unwrap_or(0);
        if last < 3 {
            return Err(Error::InsufficientData {
                estimator: "hazard flatness",
                what: "ages j >= 1 with ten slips and ten sticks",
                needed: 3,
                got: last,
            });
        }
        let (n, d): (u64, u64) =
            (1..=last).fold((0, 0), |(n, d), j| (n + self.at_risk[j], d + self.slips[j]));
        let pooled = binomial(d, n);
        let h = pooled.value;
        let chi2 = (1..=last)
            .map(|j| {
                let nj = self.at_risk[j] as f64;
                let dev = self.slips[j] as f64 - nj * h;
                dev * dev / (nj * h * (1.0 - h))
            })
            .sum();
        let points: Vec<_> = (1..=last)
            .map(|j| crate::analysis::fit::Point::from_estimate(j as f64, self.hazard(j)))
            .collect();
        let slope = crate::analysis::fit::fit_line(&points)?.slope();
        Ok(Flatness {
            pooled,
            chi2,
            dof: last - 1,
            slope,
            last,
        })
    }
}

impl Observer for Hazard {
    fn on_stick(&mut self, step: &Step) {
        self.record(Phase::Stick, step.tested);
    }
    fn on_slip(&mut self, _step: &Step) {
        self.record(Phase::Slip, true);
    }
}

/// A number read off the stuck configuration's load field, in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Signal {
    /// The load front: the highest row that carries load, over `H` (0 for a
    /// configuration whose load dies in the bottom row, 1 for one that transmits).
    LoadFront,
    /// The share of the force carried by the grains of the top quarter of the rows
    /// (`n > 3H/4`).
    TopLoad,
    /// The share of the force the walls take in the upper half of the rows (`n > H/2`).
    UpperWalls,
    /// The share of the grains that carry load.
    LoadedGrains,
}

impl Signal {
    /// The four signals.
    pub const ALL: [Signal; 4] = [
        Signal::LoadFront,
        Signal::TopLoad,
        Signal::UpperWalls,
        Signal::LoadedGrains,
    ];

    /// A short name, for tables and files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Signal::LoadFront => "load front",
            Signal::TopLoad => "top-quarter load",
            Signal::UpperWalls => "upper-wall share",
            Signal::LoadedGrains => "loaded grains",
        }
    }

    /// The signal of `field` (any force `F > 0`; shares are of `F`).
    #[must_use]
    pub fn measure(self, field: &LoadField) -> f64 {
        let (l, h) = (field.half_width(), field.height());
        let force = field.balance().applied();
        let width = field.width();
        let rows = 0..=h;
        match self {
            Signal::LoadFront => {
                let front = rows
                    .rev()
                    .find(|&n| (-(l as isize)..=l as isize).any(|i| field.is_loaded(i, n)))
                    .unwrap_or(0);
                if h == 0 { 0.0 } else { front as f64 / h as f64 }
            }
            Signal::TopLoad => {
                let load: f64 = rows
                    .filter(|&n| 4 * n > 3 * h)
                    .flat_map(|n| field.row(n))
                    .sum();
                (load / force).clamp(0.0, 1.0)
            }
            Signal::UpperWalls => {
                let load: f64 = rows
                    .filter(|&n| 2 * n > h)
                    .map(|n| field.wall_load(Side::Left, n) + field.wall_load(Side::Right, n))
                    .sum();
                (load / force).clamp(0.0, 1.0)
            }
            Signal::LoadedGrains => {
                let loaded = rows
                    .flat_map(|n| (-(l as isize)..=l as isize).map(move |i| (i, n)))
                    .filter(|&(i, n)| field.is_loaded(i, n))
                    .count();
                loaded as f64 / (width * (h + 1)) as f64
            }
        }
    }
}

/// Bins of the ROC histograms on `[0, 1]`.
const ROC_BINS: usize = 4096;
/// Interleaved batches of cycles for the jackknife error of the ROC area and the
/// correlation: cycle `c` goes to batch `c mod BATCHES`, so the batches are
/// independent and identically distributed.
const BATCHES: usize = 20;

/// Superposed epochs, ROC areas and slip-size correlations of [`Signal`]s.
///
/// # Model
///
/// Fed, before each tested step, the signals of the configuration about to be tested
/// ([`before_test`](Self::before_test)), and, as an [`Observer`], the step that
/// follows. Within a cycle "sticks, then a slip" the tested configurations are
/// `c_0, ..., c_S`; `c_S` slips.
/// - **Epochs**: for each lag `m = 1 ..= max_lag`, the mean of the signal of
///   `c_{S - m}` over the cycles with `S >= m` (one value per cycle: independent
///   values, a plain standard error), against the **baseline**, the mean over every
///   stuck tested configuration (a ratio over cycles: the regenerative error bar).
/// - **ROC area** `A`: the probability that a stuck configuration whose next test
///   slips has a higher signal than one whose next test sticks (ties count half; the
///   signal binned in 4096 bins). 0.5 is no skill; 1 and 0 are perfect prediction.
///   Its error is the jackknife over 20 interleaved batches of cycles.
/// - **Slip size**: the correlation between the signal of the last stuck configuration
///   before a slip event and the event's height (jackknife error as above).
#[derive(Debug, Clone)]
pub struct Epochs {
    signals: Vec<Signal>,
    max_lag: usize,
    /// Signals of the configuration about to be tested.
    pending: Vec<f64>,
    has_pending: bool,
    /// Signals of the stuck tested configurations of the open cycle, newest last, at
    /// most `max_lag` of them (`open_len` in all), as a ring.
    window: Vec<f64>,
    open_len: usize,
    /// Signals of the last stuck tested configuration (the one the next test judges).
    last_stuck: Vec<f64>,
    has_last_stuck: bool,
    /// `[lag - 1][signal]`.
    lags: Vec<Moments>,
    /// Per signal: the regenerative mean over stuck tested configurations, and the
    /// open cycle's sum.
    baseline: Vec<Regenerative>,
    baseline_open: Vec<f64>,
    /// Per signal, per batch, the ROC histograms: `[signal][batch][bin]` for
    /// configurations whose next test slipped (`positive`) or stuck.
    positive: Vec<u32>,
    negative: Vec<u32>,
    cycle: u64,
    /// Per signal, per batch: sums for the correlation `(n, x, y, xx, yy, xy)`.
    size: Vec<[f64; 6]>,
    /// The signals before the current slip event, if its start had a stuck tested
    /// configuration before it.
    event_start: Option<(u64, Vec<f64>)>,
}

impl Epochs {
    /// For `signals` of a lattice of `params`, with lags `1 ..= max_lag`.
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] for no signal, or `max_lag` outside `1 ..= 1000`.
    pub fn new(params: &Params, signals: &[Signal], max_lag: usize) -> Result<Self> {
        let _ = params;
        if signals.is_empty() || signals.len() > 16 {
            return Err(Error::Setting {
                name: "epoch signals",
                value: signals.len() as u64,
                allowed: "1 to 16 signals",
            });
        }
        if !(1..=1000).contains(&max_lag) {
            return Err(Error::Setting {
                name: "epoch max_lag",
                value: max_lag as u64,
                allowed: "1 <= max_lag <= 1000",
            });
        }
        let s = signals.len();
        Ok(Self {
            signals: signals.to_vec(),
            max_lag,
            pending: vec![0.0; s],
            has_pending: false,
            window: vec![0.0; s * max_lag],
            open_len: 0,
            last_stuck: vec![0.0; s],
            has_last_stuck: false,
            lags: vec![Moments::new(); s * max_lag],
            baseline: vec![Regenerative::new(); s],
            baseline_open: vec![0.0; s],
            positive: vec![0; s * BATCHES * ROC_BINS],
            negative: vec![0; s * BATCHES * ROC_BINS],
            cycle: 0,
            size: vec![[0.0; 6]; s * BATCHES],
            event_start: None,
        })
    }

    /// The signals, in the order of the indices of the other methods.
    #[must_use]
    pub fn signals(&self) -> &[Signal] {
        &self.signals
    }

    /// The largest lag.
    #[must_use]
    pub fn max_lag(&self) -> usize {
        self.max_lag
    }

    /// Records the signals of `field`, the configuration the next step tests.
    pub fn before_test(&mut self, field: &LoadField) {
        for (v, s) in self.pending.iter_mut().zip(&self.signals) {
            *v = s.measure(field);
        }
        self.has_pending = true;
    }

    /// Records the signals given (in the order of [`signals`](Self::signals)) as
    /// those of the configuration the next step tests: for signals of your own.
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] if `values` has not one value per signal.
    pub fn before_test_values(&mut self, values: &[f64]) -> Result<()> {
        if values.len() != self.signals.len() {
            return Err(Error::Setting {
                name: "epoch values",
                value: values.len() as u64,
                allowed: "one value per signal",
            });
        }
        self.pending.copy_from_slice(values);
        self.has_pending = true;
        Ok(())
    }

    fn bin(v: f64) -> usize {
        if v.is_nan() {
            return 0;
        }
        ((v.clamp(0.0, 1.0) * ROC_BINS as f64) as usize).min(ROC_BINS - 1)
    }

    fn tested(&mut self, phase: Phase) {
        if !self.has_pending {
            return;
        }
        self.has_pending = false;
        let s = self.signals.len();
        let batch = (self.cycle % BATCHES as u64) as usize;
        // The last stuck configuration is judged by this test.
        if self.has_last_stuck {
            let hist = match phase {
                Phase::Slip => &mut self.positive,
                Phase::Stick => &mut self.negative,
            };
            for (k, &v) in self.last_stuck.iter().enumerate() {
                hist[(k * BATCHES + batch) * ROC_BINS + Self::bin(v)] += 1;
            }
        }
        match phase {
            Phase::Stick => {
                let slot = self.open_len % self.max_lag;
                self.window[slot * s..(slot + 1) * s].copy_from_slice(&self.pending);
                self.open_len += 1;
                for (b, &v) in self.baseline_open.iter_mut().zip(&self.pending) {
                    *b += v;
                }
                self.last_stuck.copy_from_slice(&self.pending);
                self.has_last_stuck = true;
            }
            Phase::Slip => {
                if self.has_last_stuck && self.event_start.is_none() {
                    self.event_start = Some((self.cycle, self.last_stuck.clone()));
                }
                self.close_cycle();
            }
        }
    }

    fn close_cycle(&mut self) {
        let s = self.signals.len();
        for m in 1..=self.max_lag.min(self.open_len) {
            let slot = (self.open_len - m) % self.max_lag;
            for k in 0..s {
                self.lags[(m - 1) * s + k].add(self.window[slot * s + k]);
            }
        }
        for (r, open) in self.baseline.iter_mut().zip(&mut self.baseline_open) {
            r.add(*open, self.open_len as f64);
            *open = 0.0;
        }
        self.open_len = 0;
        self.has_last_stuck = false;
        self.cycle += 1;
    }

    /// The mean of signal `k` at lag `m` (`1 ..= max_lag`) before a slip, with its
    /// error; NaN outside.
    #[must_use]
    pub fn epoch(&self, k: usize, m: usize) -> Estimate {
        let s = self.signals.len();
        if k >= s || m == 0 || m > self.max_lag {
            return Estimate::new(f64::NAN, f64::NAN).with_reliability(Reliability::Undefined);
        }
        self.lags[(m - 1) * s + k].estimate()
    }

    /// The mean of signal `k` over all stuck tested configurations (the baseline of
    /// random times), with its regenerative error.
    #[must_use]
    pub fn baseline(&self, k: usize) -> Estimate {
        self.baseline
            .get(k)
            .map_or(Estimate::new(f64::NAN, f64::NAN), Regenerative::estimate)
    }

    /// Complete cycles recorded.
    #[must_use]
    pub fn cycles(&self) -> u64 {
        self.cycle
    }

    /// The ROC area of signal `k` for "the next test slips", with its jackknife
    /// error; NaN without both outcomes.
    #[must_use]
    pub fn roc_area(&self, k: usize) -> Estimate {
        if k >= self.signals.len() {
            return Estimate::new(f64::NAN, f64::NAN).with_reliability(Reliability::Undefined);
        }
        let batch = |b: usize, h: &[u32]| -> Vec<f64> {
            let at = (k * BATCHES + b) * ROC_BINS;
            h[at..at + ROC_BINS].iter().map(|&c| f64::from(c)).collect()
        };
        let sum = |h: &[u32], skip: Option<usize>| -> Vec<f64> {
            let mut out = vec![0.0; ROC_BINS];
            for b in (0..BATCHES).filter(|&b| Some(b) != skip) {
                for (o, v) in out.iter_mut().zip(batch(b, h)) {
                    *o += v;
                }
            }
            out
        };
        let area =
            |skip: Option<usize>| auc(&sum(&self.positive, skip), &sum(&self.negative, skip));
        let whole = area(None);
        let parts: Vec<f64> = (0..BATCHES).map(|b| area(Some(b))).collect();
        let mut e = jackknife(whole, &parts);
        let (pos, neg) = (
            self.positive[k * BATCHES * ROC_BINS..(k + 1) * BATCHES * ROC_BINS]
                .iter()
                .map(|&c| u64::from(c))
                .sum::<u64>(),
            self.negative[k * BATCHES * ROC_BINS..(k + 1) * BATCHES * ROC_BINS]
                .iter()
                .map(|&c| u64::from(c))
                .sum::<u64>(),
        );
        if pos.min(neg) < 100 {
            e = e.with_reliability(Reliability::TooFewEvents {
                events: pos.min(neg),
                needed: 100,
            });
        }
        e
    }

    /// The correlation between signal `k` of the last stuck configuration before a slip
    /// event and the event's height, with its jackknife error.
    #[must_use]
    pub fn size_correlation(&self, k: usize) -> Estimate {
        if k >= self.signals.len() {
            return Estimate::new(f64::NAN, f64::NAN).with_reliability(Reliability::Undefined);
        }
        let sums = |skip: Option<usize>| {
            let mut t = [0.0; 6];
            for b in (0..BATCHES).filter(|&b| Some(b) != skip) {
                for (a, v) in t.iter_mut().zip(self.size[k * BATCHES + b]) {
                    *a += v;
                }
            }
            correlation(&t)
        };
        let whole = sums(None);
        let parts: Vec<f64> = (0..BATCHES).map(|b| sums(Some(b))).collect();
        let mut e = jackknife(whole, &parts);
        let events: f64 = (0..BATCHES).map(|b| self.size[k * BATCHES + b][0]).sum();
        if events < 100.0 {
            e = e.with_reliability(Reliability::TooFewEvents {
                events: events as u64,
                needed: 100,
            });
        }
        e
    }
}

/// The area under the ROC curve from the binned signals of positives and negatives.
fn auc(pos: &[f64], neg: &[f64]) -> f64 {
    let (np, nn): (f64, f64) = (pos.iter().sum(), neg.iter().sum());
    if np == 0.0 || nn == 0.0 {
        return f64::NAN;
    }
    let mut below = 0.0;
    let mut a = 0.0;
    for (&p, &q) in pos.iter().zip(neg) {
        a += p * (below + 0.5 * q);
        below += q;
    }
    a / (np * nn)
}

/// Pearson's correlation from `(n, sum x, sum y, sum xx, sum yy, sum xy)`.
fn correlation(t: &[f64; 6]) -> f64 {
    let [n, x, y, xx, yy, xy] = *t;
    let cov = xy - x * y / n;
    let (vx, vy) = (xx - x * x / n, yy - y * y / n);
    // A signal (or a height) that never varies has no correlation; rounding leaves
    // its variance a few ulps from zero.
    if !(vx > 1e-12 * xx && vy > 1e-12 * yy) {
        return f64::NAN;
    }
    cov / (vx * vy).sqrt()
}

/// The delete-one jackknife: `whole` on all batches, `parts[b]` without batch `b`.
fn jackknife(whole: f64, parts: &[f64]) -> Estimate {
    let b = parts.len() as f64;
    let mean = parts.iter().sum::<f64>() / b;
    let var = (b - 1.0) / b * parts.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>();
    let mut e = Estimate::new(whole, var.sqrt());
    if !whole.is_finite() || !var.is_finite() {
        e = e.with_reliability(Reliability::Undefined);
    }
    e
}

impl Observer for Epochs {
    fn on_stick(&mut self, step: &Step) {
        if step.tested {
            self.tested(Phase::Stick);
        }
    }
    fn on_slip(&mut self, _step: &Step) {
        self.tested(Phase::Slip);
    }
    fn on_slip_event_end(&mut self, event: &SlipEvent) {
        if let Some((cycle, values)) = self.event_start.take() {
            let batch = (cycle % BATCHES as u64) as usize;
            let y = event.height as f64;
            for (k, &x) in values.iter().enumerate() {
                let t = &mut self.size[k * BATCHES + batch];
                t[0] += 1.0;
                t[1] += x;
                t[2] += y;
                t[3] += x * x;
                t[4] += y * y;
                t[5] += x * y;
            }
        }
    }
}

/// Runs `steps` steps of `process`, feeding `epochs` and `observer` (a [`Hazard`], or a
/// tuple of observers): before each tested step the load field of the configuration it
/// tests (at `F = 1`) is measured for `epochs`, which costs a full propagation.
///
/// # Errors
///
/// The process's own ([`StickSlipProcess::step`], [`StickSlipProcess::field`]).
pub fn run<D, W, R, N, O>(
    process: &mut StickSlipProcess<D, W, R, N>,
    steps: u64,
    epochs: &mut Epochs,
    observer: &mut O,
) -> Result<()>
where
    D: QLaw + Clone,
    W: WallRule,
    R: Rng + Clone,
    N: NoiseRule,
    O: Observer + ?Sized,
{
    for _ in 0..steps {
        if process.k() > 0 {
            let field = process.field(1.0)?;
            epochs.before_test(&field);
        }
        process.step_observed(&mut (&mut *epochs, &mut *observer))?;
    }
    Ok(())
}
