//! What a step of the stick-slip process reports ([`Phase`], [`Step`], [`SlipEvent`],
//! [`Return`]) and the [`Observer`] hooks that receive it ([docs/MODEL.md section
//! 4](crate::model)).
//!
//! This module sits between the process, which produces these events, and the
//! accumulators of [`observables`](crate::observables), which consume them, so that
//! neither imports the other. The old paths (`arching::process::Step`,
//! `arching::observables::Observer`, ...) are re-exports of these.

/// Whether a step stuck or slipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Phase {
    /// No load reached the free surface: the force grows.
    Stick,
    /// Some load reached the free surface: the force drops.
    Slip,
}

/// What one step did, reported by [`StickSlipProcess::step`](crate::StickSlipProcess::step) and given to observers.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Step {
    /// Stick or slip.
    pub phase: Phase,
    /// Whether the configuration decided the phase: `true` when the force was positive
    /// before the step; a step taken at `k = 0` sticks without looking.
    pub tested: bool,
    /// The phase of the previous step when both it and this step were tested (the
    /// transitions that estimate `q_s` and `p_s`); `None` otherwise.
    pub previous: Option<Phase>,
    /// The force index `k` after the step (`F = k dF`).
    pub k: u64,
    /// The time index `t` after the step.
    pub t: u64,
    /// The force `k dF` after the step.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub force: f64,
    /// The time `t dt` after the step.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub time: f64,
    /// Whether this step was a slip that brought the force back to exactly zero.
    pub returned_to_zero: bool,
    /// The slip event that this step ended: by sticking after slips, or by reaching
    /// `k = 0`.
    pub ended_slip_event: Option<SlipEvent>,
    /// The return time `tau` (in units of `t`) when the force came back to zero.
    pub return_time: Option<u64>,
}

/// A run of consecutive slip steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SlipEvent {
    /// Its height: the number of `dF` decrements.
    pub height: u64,
    /// The time index at which it happened (slips take no time).
    pub t: u64,
    /// The force index just before it.
    pub k_before: u64,
    /// Whether it ended by reaching `k = 0`.
    pub reached_zero: bool,
}

/// A return of the force to zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Return {
    /// The time index of the return.
    pub t: u64,
    /// The time since the previous return (or since `t = 0` for the first one).
    pub tau: u64,
}

/// Hooks called by [`StickSlipProcess`](crate::StickSlipProcess) as it runs. Every hook
/// does nothing by default.
///
/// # Example
///
/// An observer that keeps the largest slip event, run together with the crate's own
/// accumulators in one pass (a tuple of observers is an observer):
///
/// ```
/// use arching::{Observer, Params, ReturnTimes, SlipEvent, StickSlipProcess};
///
/// #[derive(Default)]
/// struct LargestSlip(u64);
///
/// impl Observer for LargestSlip {
///     fn on_slip_event_end(&mut self, event: &SlipEvent) {
///         self.0 = self.0.max(event.height);
///     }
/// }
///
/// let params = Params::builder().with_half_width(8).with_alpha(0.5).build()?;
/// let mut process = StickSlipProcess::new(params, 11)?;
/// let (mut largest, mut returns) = (LargestSlip::default(), ReturnTimes::new());
/// process.run_until_time(2000, &mut (&mut largest, &mut returns))?;
/// assert!(largest.0 >= 1 && returns.count() >= 1);
/// # Ok::<(), arching::Error>(())
/// ```
pub trait Observer {
    /// After a stick step.
    fn on_stick(&mut self, _step: &Step) {}
    /// After a slip step.
    fn on_slip(&mut self, _step: &Step) {}
    /// When a slip event ends (by a stick, or by reaching zero force).
    fn on_slip_event_end(&mut self, _event: &SlipEvent) {}
    /// When the force comes back to exactly zero.
    fn on_return_to_zero(&mut self, _ret: &Return) {}
}

impl Observer for () {}

impl<O: Observer + ?Sized> Observer for &mut O {
    fn on_stick(&mut self, step: &Step) {
        (**self).on_stick(step);
    }
    fn on_slip(&mut self, step: &Step) {
        (**self).on_slip(step);
    }
    fn on_slip_event_end(&mut self, event: &SlipEvent) {
        (**self).on_slip_event_end(event);
    }
    fn on_return_to_zero(&mut self, ret: &Return) {
        (**self).on_return_to_zero(ret);
    }
}

macro_rules! tuple_observer {
    ($($name:ident $idx:tt),+) => {
        impl<$($name: Observer),+> Observer for ($($name,)+) {
            fn on_stick(&mut self, step: &Step) {
                $(self.$idx.on_stick(step);)+
            }
            fn on_slip(&mut self, step: &Step) {
                $(self.$idx.on_slip(step);)+
            }
            fn on_slip_event_end(&mut self, event: &SlipEvent) {
                $(self.$idx.on_slip_event_end(event);)+
            }
            fn on_return_to_zero(&mut self, ret: &Return) {
                $(self.$idx.on_return_to_zero(ret);)+
            }
        }
    };
}
tuple_observer!(A 0);
tuple_observer!(A 0, B 1);
tuple_observer!(A 0, B 1, C 2);
tuple_observer!(A 0, B 1, C 2, D 3);
tuple_observer!(A 0, B 1, C 2, D 3, E 4);
tuple_observer!(A 0, B 1, C 2, D 3, E 4, F 5);
tuple_observer!(A 0, B 1, C 2, D 3, E 4, F 5, G 6);
