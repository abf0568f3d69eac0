//! Least-squares straight lines with parameter standard errors, their roots, and power
//! laws fitted on log-log axes.

use crate::error::{Error, Result};
use crate::observables::Estimate;

/// One data point `(x, y +- sigma)` for a weighted fit.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Point {
    /// The abscissa (taken as exact).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub x: f64,
    /// The measured value.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub y: f64,
    /// The standard error of `y` (> 0 and finite for a weighted fit).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub sigma: f64,
}

impl Point {
    /// The point `(x, estimate.value +- estimate.std_error)`.
    #[must_use]
    pub fn from_estimate(x: f64, estimate: Estimate) -> Self {
        Self {
            x,
            y: estimate.value,
            sigma: estimate.std_error,
        }
    }
}

/// A fitted straight line `y = intercept + slope x` with the covariance of its two
/// parameters.
///
/// # Model
///
/// Weighted least squares ([`fit_line`]): minimises `chi2 = sum ((y - a - b x) / sigma)^2`;
/// the covariance is the inverse of the normal matrix, i.e. the errors are those implied
/// by the given `sigma` (not rescaled by `chi2 / dof`, which is reported so that the
/// caller can judge the fit). Unweighted ([`fit_line_unweighted`]): ordinary least
/// squares, errors from the residual variance `chi2 / (n - 2)`.
///
/// # Example
///
/// ```
/// use arching::analysis::fit::{fit_line, Point};
///
/// let pts: Vec<Point> = (0..5)
///     .map(|i| Point { x: i as f64, y: 1.0 + 2.0 * i as f64, sigma: 0.1 })
///     .collect();
/// let line = fit_line(&pts)?;
/// assert!((line.slope().value - 2.0).abs() < 1e-12);
/// let root = line.root()?; // where y = 0
/// assert!((root.value + 0.5).abs() < 1e-12);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::InsufficientData`] with fewer than two usable points or a degenerate set of
/// abscissae (a weighted fit uses only points with finite positive `sigma`; an
/// unweighted one needs three points to estimate its errors).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinearFit {
    /// The intercept `a`.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub intercept: f64,
    /// The slope `b`.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub slope: f64,
    /// `Var(a)`.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub var_intercept: f64,
    /// `Var(b)`.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub var_slope: f64,
    /// `Cov(a, b)`.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub covariance: f64,
    /// The chi-square of the weighted fit (the residual sum of squares when unweighted).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub chi2: f64,
    /// Degrees of freedom, `n - 2`.
    pub dof: usize,
}

impl LinearFit {
    /// The slope with its standard error.
    #[must_use]
    pub fn slope(&self) -> Estimate {
        Estimate::new(self.slope, self.var_slope.sqrt())
    }

    /// The intercept with its standard error.
    #[must_use]
    pub fn intercept(&self) -> Estimate {
        Estimate::new(self.intercept, self.var_intercept.sqrt())
    }

    /// The fitted `y` at `x` with its standard error.
    #[must_use]
    pub fn value_at(&self, x: f64) -> Estimate {
        let var = self.var_intercept + x * x * self.var_slope + 2.0 * x * self.covariance;
        Estimate::new(self.intercept + self.slope * x, var.max(0.0).sqrt())
    }

    /// Where the line crosses `y = level`, with the error propagated from the
    /// parameters' covariance (first order, delta method).
    ///
    /// # Errors
    ///
    /// [`Error::InsufficientData`] if the slope is zero or not finite.
    pub fn crossing(&self, level: f64) -> Result<Estimate> {
        let (a, b) = (self.intercept - level, self.slope);
        if b == 0.0 || !b.is_finite() {
            return Err(Error::InsufficientData {
                estimator: "line crossing",
                what: "non-zero slopes",
                needed: 1,
                got: 0,
            });
        }
        let x0 = -a / b;
        // x0 = -a / b: d x0 / da = -1 / b, d x0 / db = a / b^2.
        let (da, db) = (-1.0 / b, a / (b * b));
        let var = da * da * self.var_intercept
            + db * db * self.var_slope
            + 2.0 * da * db * self.covariance;
        Ok(Estimate::new(x0, var.max(0.0).sqrt()))
    }

    /// Where the line crosses `y = 0` (see [`crossing`](Self::crossing)).
    ///
    /// # Errors
    ///
    /// As [`crossing`](Self::crossing).
    pub fn root(&self) -> Result<Estimate> {
        self.crossing(0.0)
    }

    /// `chi2 / dof` (NaN with no degree of freedom).
    #[must_use]
    pub fn reduced_chi2(&self) -> f64 {
        if self.dof == 0 {
            f64::NAN
        } else {
            self.chi2 / self.dof as f64
        }
    }
}

fn solve(s: f64, sx: f64, sxx: f64) -> Option<(f64, f64, f64)> {
    let det = s * sxx - sx * sx;
    if det <= 0.0 || !det.is_finite() || det <= 1e-14 * s * sxx {
        return None;
    }
    // Inverse of [[s, sx], [sx, sxx]].
    Some((sxx / det, s / det, -sx / det))
}

/// Weighted least-squares line through `points` (those with finite positive `sigma`).
///
/// # Example
///
/// ```
/// use arching::analysis::fit::{Point, fit_line};
///
/// let points: Vec<Point> = [(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)]
///     .iter()
///     .map(|&(x, y)| Point { x, y, sigma: 0.1 })
///     .collect();
/// let line = fit_line(&points)?;
/// assert!((line.slope().value - 2.0).abs() < 1e-12);
/// assert!((line.root()?.value + 0.5).abs() < 1e-12); // y = 0 at x = -1/2
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::InsufficientData`] with fewer than two usable points or all `x` equal.
pub fn fit_line(points: &[Point]) -> Result<LinearFit> {
    let usable: Vec<&Point> = points
        .iter()
        .filter(|p| p.sigma.is_finite() && p.sigma > 0.0 && p.x.is_finite() && p.y.is_finite())
        .collect();
    let insufficient = Error::InsufficientData {
        estimator: "weighted line fit",
        what: "points with distinct x and finite positive sigma",
        needed: 2,
        got: usable.len(),
    };
    if usable.len() < 2 {
        return Err(insufficient);
    }
    // Centre x and scale it to [-1, 1], and scale the weights so that the largest is 1,
    // for numerical stability at any magnitude of x and sigma (1e-160 and 1e200 alike);
    // the covariance is scaled back at the end.
    let n = usable.len() as f64;
    let xm = usable.iter().map(|p| p.x / n).sum::<f64>();
    let xs = usable.iter().map(|p| (p.x - xm).abs()).fold(0.0, f64::max);
    let smin = usable.iter().map(|p| p.sigma).fold(f64::INFINITY, f64::min);
    if !(xs > 0.0 && xs.is_finite()) {
        return Err(insufficient);
    }
    let (mut s, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for p in &usable {
        let r = smin / p.sigma;
        let w = r * r;
        let x = (p.x - xm) / xs;
        s += w;
        sx += w * x;
        sy += w * p.y;
        sxx += w * x * x;
        sxy += w * x * p.y;
    }
    let (v_a, v_b, c_ab) = solve(s, sx, sxx).ok_or(insufficient)?;
    let a_c = v_a * sy + c_ab * sxy;
    let b_scaled = c_ab * sy + v_b * sxy;
    let chi2 = usable
        .iter()
        .map(|p| ((p.y - a_c - b_scaled * ((p.x - xm) / xs)) / p.sigma).powi(2))
        .sum();
    // Back to the true weights 1 / sigma^2 (= w / smin^2) and to x: the inverse of the
    // normal matrix scales by smin^2, the slope by 1 / xs.
    // (smin / xs first: each factor stays representable where the product does.)
    let r = smin / xs;
    Ok(shift(
        a_c,
        b_scaled / xs,
        v_a * smin * smin,
        v_b * r * r,
        c_ab * r * smin,
        xm,
        chi2,
        usable.len() - 2,
    ))
}

/// Ordinary least-squares line through `(xs[j], ys[j])`, with errors estimated from the
/// scatter of the residuals.
///
/// # Example
///
/// ```
/// use arching::analysis::fit::fit_line_unweighted;
///
/// let line = fit_line_unweighted(&[1.0, 2.0, 3.0], &[2.0, 4.1, 5.9])?;
/// assert!((line.slope().value - 1.95).abs() < 1e-12);
/// assert!(line.slope().std_error > 0.0);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::InsufficientData`] with fewer than three finite points, mismatched lengths,
/// or all `x` equal.
pub fn fit_line_unweighted(xs: &[f64], ys: &[f64]) -> Result<LinearFit> {
    let pts: Vec<(f64, f64)> = xs
        .iter()
        .zip(ys)
        .map(|(&x, &y)| (x, y))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let insufficient = Error::InsufficientData {
        estimator: "unweighted line fit",
        what: "finite points with distinct x",
        needed: 3,
        got: if xs.len() == ys.len() { pts.len() } else { 0 },
    };
    if xs.len() != ys.len() || pts.len() < 3 {
        return Err(insufficient);
    }
    let n = pts.len() as f64;
    let xm = pts.iter().map(|p| p.0 / n).sum::<f64>();
    // x centred and scaled to [-1, 1] (as in `fit_line`).
    let xs = pts.iter().map(|p| (p.0 - xm).abs()).fold(0.0, f64::max);
    if !(xs > 0.0 && xs.is_finite()) {
        return Err(insufficient);
    }
    let (mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0);
    for &(x, y) in &pts {
        let x = (x - xm) / xs;
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
    }
    let (v_a, v_b, c_ab) = solve(n, sx, sxx).ok_or(insufficient)?;
    let a_c = v_a * sy + c_ab * sxy;
    let b_scaled = c_ab * sy + v_b * sxy;
    let rss: f64 = pts
        .iter()
        .map(|&(x, y)| (y - a_c - b_scaled * ((x - xm) / xs)).powi(2))
        .sum();
    let s2 = rss / (n - 2.0);
    Ok(shift(
        a_c,
        b_scaled / xs,
        v_a * s2,
        v_b * s2 / (xs * xs),
        c_ab * s2 / xs,
        xm,
        rss,
        pts.len() - 2,
    ))
}

#[allow(clippy::too_many_arguments)]
fn shift(
    a_c: f64,
    b: f64,
    v_a: f64,
    v_b: f64,
    c_ab: f64,
    xm: f64,
    chi2: f64,
    dof: usize,
) -> LinearFit {
    // a = a_c - b xm.
    LinearFit {
        intercept: a_c - b * xm,
        slope: b,
        var_intercept: v_a + xm * xm * v_b - 2.0 * xm * c_ab,
        var_slope: v_b,
        covariance: c_ab - xm * v_b,
        chi2,
        dof,
    }
}

/// A power law `y = prefactor * x^exponent` fitted as a straight line in `ln x, ln y`
/// (weighted by the relative errors `sigma / y`); only points with `x > 0`, `y > 0` are
/// used.
///
/// # Example
///
/// ```
/// use arching::analysis::fit::{fit_power_law, Point};
///
/// let pts: Vec<Point> = [1.0, 2.0, 4.0, 8.0]
///     .iter()
///     .map(|&x: &f64| Point { x, y: 3.0 * x.powf(-1.5), sigma: 0.01 * 3.0 * x.powf(-1.5) })
///     .collect();
/// let fit = fit_power_law(&pts)?;
/// assert!((fit.slope().value + 1.5).abs() < 1e-12);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// As [`fit_line`].
pub fn fit_power_law(points: &[Point]) -> Result<LinearFit> {
    let logs: Vec<Point> = points
        .iter()
        .filter(|p| p.x > 0.0 && p.y > 0.0)
        .map(|p| Point {
            x: p.x.ln(),
            y: p.y.ln(),
            sigma: p.sigma / p.y,
        })
        .collect();
    fit_line(&logs)
}
