//! The estimators of the configuration chain's stick fraction `pi_J`: batch means over
//! the tested steps ([`StickFraction`]) and the regenerative ratio over the cycles
//! between slips ([`StickCycles`]).

#[cfg(feature = "serde")]
use crate::error::Error;
use crate::error::Result;
use crate::events::{Observer, Phase, Step};
use crate::stats::{BatchMeans, Estimate};

/// The stick fraction `pi_J` over tested steps, with a batch-means standard error whose
/// batch length and burn-in are chosen from the data ([`BatchMeans`]).
///
/// The steps of the process are correlated (a stuck configuration is only partly
/// redrawn, and near the critical point the memory is long), and a chain started from a
/// fresh configuration is not yet typical. So the estimate discards a burn-in of 20 to
/// 40 integrated autocorrelation times `tau`, takes batches of at least `10 tau`, and
/// says it is not reliable ([`Reliability::TooFewBatches`](crate::stats::Reliability::TooFewBatches), "not enough samples") with
/// fewer than 20 such batches; `tau`, the burn-in and the effective sample size are all
/// reported.
///
/// A saved `StickFraction` is checked on the way in: its shortest batch is its series'
/// base, and the series holds only stick indicators (every mean in `0..=1`).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "StickFractionRepr"))]
pub struct StickFraction {
    batch: u64,
    series: BatchMeans,
}

saved_form! {
    /// The serialized form of [`StickFraction`], checked on the way in.
    struct StickFractionRepr {
        batch: u64,
        series: BatchMeans,
    }
    => StickFraction, |r| {
        let corrupt = |m: String| Error::corrupt("stick fraction", m);
        if r.batch != r.series.base() {
            return Err(corrupt(format!(
                "batch {} but its series' base {} (expected equal, >= 1)",
                r.batch,
                r.series.base()
            )));
        }
        r.series
            .check_within(0.0, 1.0)
            .map_err(|m| corrupt(format!("stick indicators (0 or 1): {m}")))?;
        Ok(StickFraction {
            batch: r.batch,
            series: r.series,
        })
    }
}

impl StickFraction {
    /// An accumulator whose batches are `batch * 2^k` tested steps long, `k` chosen
    /// from the data. `batch = 1` lets the data choose any length; a longer shortest
    /// batch only saves a little work, and costs reliability for short runs (at least
    /// 20 batches are needed).
    ///
    /// # Errors
    ///
    /// [`Error::Setting`] if `batch` is 0.
    pub fn new(batch: u64) -> Result<Self> {
        crate::error::at_least_one("batch size", batch)?;
        Ok(Self {
            batch,
            series: BatchMeans::with_base(batch),
        })
    }

    /// Records one tested step (for [`ConfigurationChain`](crate::ConfigurationChain)).
    pub fn record(&mut self, phase: Phase) {
        self.series.add(f64::from(u8::from(phase == Phase::Stick)));
    }

    /// The number of tested steps.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.series.count()
    }

    /// The number of batches of the chosen length after the burn-in.
    #[must_use]
    pub fn batches(&self) -> u64 {
        self.series.batches()
    }

    /// The tested steps discarded as burn-in, chosen from the data.
    #[must_use]
    pub fn burn_in(&self) -> u64 {
        self.series.burn_in()
    }

    /// The integrated autocorrelation time of the stick indicator, in tested steps.
    #[must_use]
    pub fn autocorrelation_time(&self) -> f64 {
        self.series.autocorrelation_time()
    }

    /// `pi_J` over the recorded steps after the burn-in, with its batch-means standard
    /// error, the effective sample size and whether it is reliable.
    #[must_use]
    pub fn estimate(&self) -> Estimate {
        self.series.estimate()
    }

    /// The drift `2 pi_J - 1` of the unreflected force, with its standard error.
    #[must_use]
    pub fn drift(&self) -> Estimate {
        self.estimate().affine(-1.0, 2.0)
    }
}

/// An accumulator of the configuration chain's phases is an observer of the tested steps
/// (a step at `k = 0` sticks without a test, and is not a step of the chain).
macro_rules! observes_tested_phases {
    ($($t:ty),*) => {$(
        impl Observer for $t {
            fn on_stick(&mut self, step: &Step) {
                if step.tested {
                    self.record(Phase::Stick);
                }
            }
            fn on_slip(&mut self, step: &Step) {
                if step.tested {
                    self.record(Phase::Slip);
                }
            }
        }
    )*};
}

observes_tested_phases!(StickFraction, StickCycles);

/// The stick fraction `pi_J` by the regenerative method: the configuration chain
/// starts afresh at every slip, so its steps fall into i.i.d. cycles of `S` sticks and
/// one slip ([docs/MODEL.md section 8](crate::model)), and `pi_J = E[S] / (E[S] + 1)`
/// has an exact central limit theorem ([`Regenerative`](crate::stats::Regenerative)):
/// error bars with no batch length, burn-in or autocorrelation window to choose,
/// reliable from a few hundred cycles.
///
/// A fresh chain starts at a regeneration point, so [`new`](Self::new) counts from the
/// first step; [`from_next_slip`](Self::from_next_slip) ignores the steps up to the
/// first slip, for a chain that has run before. The steps after the last slip (an
/// unfinished cycle) are not in the estimate.
///
/// # Example
///
/// ```
/// use arching::{ConfigurationChain, Params, StickCycles};
///
/// let params = Params::builder().with_half_width(10).with_alpha(0.75).build()?;
/// let mut chain = ConfigurationChain::new(params, 5)?;
/// let mut pi = StickCycles::new();
/// for _ in 0..20_000 {
///     pi.record(chain.step()?);
/// }
/// let e = pi.estimate();
/// assert!(e.is_reliable() && e.value > 0.0 && e.value < 1.0);
/// // The drift zero is E[S] = 1.
/// assert!(pi.mean_sticks().value >= 0.0);
/// # Ok::<(), arching::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StickCycles {
    /// Sticks since the last slip.
    open: u64,
    /// Whether the current cycle began at a regeneration point.
    counting: bool,
    /// Steps recorded, complete cycles or not, and the sticks among them.
    steps: u64,
    sticks_recorded: u64,
    /// Steps and sticks from the first regeneration point on (the open cycle included).
    counted: u64,
    counted_sticks: u64,
    /// Cycles as (sticks, sticks + 1).
    cycles: crate::stats::Regenerative,
    /// Cycles as (sticks, 1): the mean number of sticks per cycle.
    sticks: crate::stats::Regenerative,
}

impl Default for StickCycles {
    fn default() -> Self {
        Self::new()
    }
}

impl StickCycles {
    /// Counting from the first step (a fresh chain).
    #[must_use]
    pub fn new() -> Self {
        Self {
            open: 0,
            counting: true,
            steps: 0,
            sticks_recorded: 0,
            counted: 0,
            counted_sticks: 0,
            cycles: crate::stats::Regenerative::new(),
            sticks: crate::stats::Regenerative::new(),
        }
    }

    /// Counting from the first slip recorded (a chain that has run before).
    #[must_use]
    pub fn from_next_slip() -> Self {
        Self {
            counting: false,
            ..Self::new()
        }
    }

    /// Records one step of the configuration chain.
    pub fn record(&mut self, phase: Phase) {
        self.steps += 1;
        self.sticks_recorded += u64::from(phase == Phase::Stick);
        if self.counting {
            self.counted += 1;
            self.counted_sticks += u64::from(phase == Phase::Stick);
        }
        match phase {
            Phase::Stick => self.open += 1,
            Phase::Slip => {
                if self.counting {
                    let s = self.open as f64;
                    self.cycles.add(s, s + 1.0);
                    self.sticks.add(s, 1.0);
                }
                self.counting = true;
                self.open = 0;
            }
        }
    }

    /// Steps recorded.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Complete cycles (slips counted).
    #[must_use]
    pub fn cycles(&self) -> u64 {
        self.cycles.cycles()
    }

    /// `pi_J` with its regenerative standard error (`effective_samples` is the number
    /// of cycles): the ratio estimator over the complete cycles. Before the first
    /// complete cycle, the stick fraction of the steps recorded (1 when the chain never
    /// slipped, NaN before any step), so that a jammed chain reads as jammed, with no
    /// error bar.
    #[must_use]
    pub fn estimate(&self) -> Estimate {
        let mut e = self.cycles.estimate();
        e.value = if self.cycles.cycles() > 0 {
            // The ratio over complete cycles: the unfinished one is a run of sticks cut
            // at an arbitrary time, longer than a typical cycle (length-biased), and
            // counting it would bias pi_J up by about its length over the run's.
            e.value
        } else if self.counted > 0 {
            self.counted_sticks as f64 / self.counted as f64
        } else if self.steps > 0 {
            // No regeneration point yet (no slip since the burn-in): every step stuck.
            self.sticks_recorded as f64 / self.steps as f64
        } else {
            f64::NAN
        };
        e
    }

    /// The mean number of sticks per cycle `E[S]`, with its standard error; the drift
    /// `2 pi_J - 1` has the sign of `E[S] - 1`.
    #[must_use]
    pub fn mean_sticks(&self) -> Estimate {
        self.sticks.estimate()
    }

    /// The drift `2 pi_J - 1` of the unreflected force, with its standard error.
    #[must_use]
    pub fn drift(&self) -> Estimate {
        self.estimate().affine(-1.0, 2.0)
    }
}
