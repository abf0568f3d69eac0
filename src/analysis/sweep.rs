//! Parallel sweeps over independent parameter points, reproducible on any number of
//! threads.
//!
//! A sweep is a slice of points (parameter sets, replicas, ...) and a function that
//! measures one point from a seed. Point number `index` always gets the seed
//! [`point_seed`]`(base_seed, index)`, whatever thread runs it and in whatever order,
//! and the results come back in point order: the numbers are the same on one thread,
//! on four, and with the `parallel` feature off.
//!
//! The index is global: [`run_range`] runs points `first_index ..` of a larger sweep,
//! so a sweep cut into shards (or resumed after an interruption) gives each point the
//! seed it would have had in one piece.

use crate::error::Result;

/// The SplitMix64 finaliser: a bijective 64-bit mixer with full avalanche.
///
/// # Example
///
/// ```
/// use arching::analysis::sweep::splitmix64;
///
/// // The first output of the SplitMix64 generator seeded with 0.
/// assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
/// # Ok::<(), arching::Error>(())
/// ```
#[must_use]
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of point `index` of a sweep with base seed `base_seed`.
///
/// # Model
///
/// `splitmix64(splitmix64(base_seed) ^ splitmix64(index ^ K))` with a fixed odd constant
/// `K`: nearby base seeds and nearby indices give unrelated seeds, and distinct indices
/// of one sweep give distinct seeds (the map `index -> seed` is a bijection for a fixed
/// base seed). This function is part of the crate's reproducibility promise: it will
/// not change without a breaking-change note.
///
/// # Example
///
/// ```
/// use arching::analysis::sweep::point_seed;
///
/// assert_eq!(point_seed(7, 3), point_seed(7, 3));
/// assert_ne!(point_seed(7, 3), point_seed(7, 4));
/// assert_ne!(point_seed(7, 3), point_seed(8, 3));
/// ```
#[must_use]
pub fn point_seed(base_seed: u64, index: u64) -> u64 {
    const K: u64 = 0xD1B5_4A32_D192_ED03;
    splitmix64(splitmix64(base_seed) ^ splitmix64(index ^ K))
}

/// Measures every point of `points` with `measure(index, point, seed)`, in parallel when
/// the `parallel` feature is on, and returns the results in point order.
///
/// Point `j` has index `j` and seed [`point_seed`]`(base_seed, j)`. Equivalent to
/// [`run_range`]`(points, 0, base_seed, measure)`.
///
/// # Example
///
/// ```
/// use arching::analysis::sweep;
/// use arching::{ConfigurationChain, Params, Phase};
///
/// let alphas = [0.3, 0.9];
/// let sticks = sweep::run(&alphas, 11, |_, &alpha, seed| {
///     let params = Params::builder().with_half_width(5).with_alpha(alpha).build()?;
///     let mut chain = ConfigurationChain::new(params, seed)?;
///     let mut n = 0;
///     for _ in 0..200 {
///         n += u32::from(chain.step()? == Phase::Stick);
///     }
///     Ok(n)
/// })?;
/// assert_eq!(sticks.len(), 2);
/// assert!(sticks[0] <= sticks[1]); // higher alpha sticks more
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// The error of the first point (in point order) whose measurement failed.
pub fn run<P, T, F>(points: &[P], base_seed: u64, measure: F) -> Result<Vec<T>>
where
    P: Sync,
    T: Send,
    F: Fn(u64, &P, u64) -> Result<T> + Sync + Send,
{
    run_range(points, 0, base_seed, measure)
}

/// Like [`run`], for the points `first_index, first_index + 1, ...` of a larger sweep:
/// `points[j]` has index `first_index + j` and seed
/// [`point_seed`]`(base_seed, first_index + j)`.
///
/// # Example
///
/// ```
/// use arching::analysis::sweep::{run, run_range};
///
/// let square = |_: u64, x: &f64, _seed: u64| Ok(x * x);
/// let whole = run(&[1.0, 2.0, 3.0, 4.0], 7, square)?;
/// // The last two points on their own, as a second batch of the same sweep.
/// let tail = run_range(&[3.0, 4.0], 2, 7, square)?;
/// assert_eq!(&whole[2..], &tail[..]);
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::Setting`](crate::Error::Setting) if the last index, `first_index +
/// points.len() - 1`, would overflow `u64`; the error of the first point (in point
/// order) whose measurement failed.
pub fn run_range<P, T, F>(
    points: &[P],
    first_index: u64,
    base_seed: u64,
    measure: F,
) -> Result<Vec<T>>
where
    P: Sync,
    T: Send,
    F: Fn(u64, &P, u64) -> Result<T> + Sync + Send,
{
    if let Some(extra) = (points.len() as u64).checked_sub(1)
        && first_index.checked_add(extra).is_none()
    {
        return Err(crate::Error::Setting {
            name: "first point index",
            value: first_index,
            allowed: "first_index + number of points - 1 <= u64::MAX",
        });
    }
    // Counted from 0 so that the index after the last is never formed.
    let indexed: Vec<(u64, &P)> = points
        .iter()
        .enumerate()
        .map(|(j, p)| (first_index + j as u64, p))
        .collect();
    map_in_order(&indexed, |&(index, point)| {
        measure(index, point, point_seed(base_seed, index))
    })
}

/// `f` over `items`, in parallel when the `parallel` feature is on, results in the
/// order of `items`; the error returned is the first in that order whatever the
/// scheduling (every result is collected first). The one parallel loop of the sweeps.
pub(crate) fn map_in_order<I, T, F>(items: &[I], f: F) -> Result<Vec<T>>
where
    I: Sync,
    T: Send,
    F: Fn(&I) -> Result<T> + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        let all: Vec<Result<T>> = items.par_iter().map(f).collect();
        all.into_iter().collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        items.iter().map(f).collect()
    }
}

/// The number of threads a sweep runs on here (1 without the `parallel` feature).
///
/// # Example
///
/// ```
/// // 1 without the `parallel` feature; rayon's pool size with it.
/// assert!(arching::analysis::sweep::threads() >= 1);
/// # Ok::<(), arching::Error>(())
/// ```
#[must_use]
pub fn threads() -> usize {
    #[cfg(feature = "parallel")]
    {
        rayon::current_num_threads()
    }
    #[cfg(not(feature = "parallel"))]
    {
        1
    }
}
