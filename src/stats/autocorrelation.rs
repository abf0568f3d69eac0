//! The integrated autocorrelation time of a stored series (Sokal's window).

// The statistics share one namespace, `stats`: each file reaches its siblings' items
// through it.
#[allow(unused_imports)]
use super::*;

/// The integrated autocorrelation time of a stored series with its window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutocorrelationTime {
    /// `tau = 1/2 + sum_{t=1}^{W} rho(t)`, in steps of the series.
    pub tau: f64,
    /// Sokal's self-consistent window `W`, the smallest with `W >= 6 tau(W)`.
    pub window: usize,
}

/// The integrated autocorrelation time of `xs` by Sokal's self-consistent window (see
/// the [module docs](crate::stats)), in steps of the series.
///
/// Returns `None` when the series is constant, has fewer than two values, or no window
/// up to its length satisfies `W >= 6 tau(W)` (the series is too short for its
/// correlations). The cost is `O(n W)`.
///
/// # Example
///
/// ```
/// use arching::stats::integrated_time;
///
/// // Independent values (a xorshift generator): tau = 1/2.
/// let mut u = 88172645463325252u64;
/// let xs: Vec<f64> = (0..10_000)
///     .map(|_| { u ^= u << 13; u ^= u >> 7; u ^= u << 17; (u >> 11) as f64 })
///     .collect();
/// let t = integrated_time(&xs).unwrap();
/// assert!((t.tau - 0.5).abs() < 0.1, "{t:?}");
/// ```
#[must_use]
pub fn integrated_time(xs: &[f64]) -> Option<AutocorrelationTime> {
    let n = xs.len();
    if n < 2 {
        return None;
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    let d: Vec<f64> = xs.iter().map(|x| x - mean).collect();
    let c0 = d.iter().map(|x| x * x).sum::<f64>() / n as f64;
    if c0 <= 0.0 || !c0.is_finite() {
        return None;
    }
    let mut tau = 0.5;
    for t in 1..n {
        let ct = d[..n - t]
            .iter()
            .zip(&d[t..])
            .map(|(a, b)| a * b)
            .sum::<f64>()
            / n as f64;
        tau += ct / c0;
        if t as f64 >= SOKAL_WINDOW * tau {
            return Some(AutocorrelationTime { tau, window: t });
        }
    }
    None
}
