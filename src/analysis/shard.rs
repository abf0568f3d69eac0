//! Sharded and resumable sweeps: spread one sweep over many processes, survive
//! interruptions, merge the pieces.
//!
//! A sweep is a list of points, measured by a function `measure(index, point, seed)`;
//! point `index` always gets the seed [`point_seed`]`(base_seed, index)`
//! (see [`sweep`](super::sweep)). A [`Shard`] `i/n` is the set of points whose index
//! is `i` modulo `n`; shards are disjoint, cover the sweep, and each can run as an
//! independent process (a SLURM array task, one GNU parallel job). Since a point's seed
//! depends only on its global index, merged shards give exactly the numbers of one
//! unsharded run, on any number of threads.
//!
//! With the `serde` feature, [`run_resumable`] appends each finished point to a
//! JSON-lines file as soon as it completes, and a restarted run skips the points already
//! there; [`merge`] reads the files of all shards back into one result list, checking
//! that no point is missing or saved with two different results. Every results file
//! begins with the [`Fingerprint`] of its sweep (points, settings, base seed, random
//! stream), and a file of another sweep is refused with an error listing what differs,
//! on resume and on merge alike.
//!
//! # Saved results
//!
//! A results file (format 3) is a header line `{"sweep": fingerprint, "sweep_hash":
//! hash}` and then one line per point; point 11 of `examples/sharded_sweep.rs --points
//! 12`:
//!
//! ```text
//! {"index":11,"seed":7991602811397582242,"sweep_hash":"61b13a66a576409e","point":0.88,"result":[0.88,{"value":0.7154,...},200000]}
//! ```
//!
//! Each line is bound to its sweep: `sweep_hash` is the sweep's
//! [`Fingerprint::digest`] (a stable FNV-1a hash of the fingerprint, in 16 hex digits)
//! and `point` is the point's own value as the fingerprint holds it (here its `alpha`).
//! On resume and on merge every line is checked against its file's header (which is
//! checked against the sweep): the index within the sweep, the seed of that index, the
//! hash, and the point value. A line pasted in from another sweep, even one with the
//! same base seed (so the same seeds), is refused with the file, the line and what
//! differs: the two hashes, and the two point values when they differ (other points),
//! or that the point agrees so the settings differ (other steps, another stepping).
//!
//! Every error names what it is about: [`Error::SavedResults`] a file and a 1-based
//! line (a corrupt line, a line of another sweep, a conflicting duplicate, and a point
//! that is missing because the last line that held it was cut mid-write by an
//! interruption); [`Error::SavedFile`] a whole file (no header: it is empty);
//! [`Error::OtherSweep`] a file whose header is another sweep's; [`Error::SavedSet`] the
//! set of files together (points that none of them holds, listed).
//!
//! [`Fingerprint::file_name`] gives each shard of each sweep a file name of its own
//! (`sweep-<hash>-shard-<i>-of-<n>.jsonl`), so that default names never collide.
//!
//! ## Files saved before the binding (format 2)
//!
//! Files written before this version (format 2) have result lines without
//! `sweep_hash` and `point`. They still read, resume and merge: their header must match
//! the sweep as before, and then their unbound lines are accepted (their index and seed
//! are still checked); such a file cannot reveal a line pasted from another sweep with
//! the same base seed. Lines a resume appends to such a file are bound and checked.
//! In a format-3 file a line without the binding is refused. A file of format 1, or
//! of a format newer than 3, is refused naming both formats.
//!
//! # Example: a SLURM array job
//!
//! ```text
//! #!/bin/bash
//! #SBATCH --array=0-15
//! #SBATCH --cpus-per-task=4
//! # Each task runs one shard of 16; rerunning a task resumes it.
//! cargo run --release --features serde --example sharded_sweep -- \
//!     --shard "$SLURM_ARRAY_TASK_ID/16" --out "results/shard-$SLURM_ARRAY_TASK_ID.jsonl"
//! ```
//!
//! and then `cargo run --release --features serde --example sharded_sweep -- --merge
//! results/shard-*.jsonl`. With GNU parallel on one machine:
//! `parallel cargo run --release --features serde --example sharded_sweep -- --shard {}/4
//! --out shard-{}.jsonl ::: 0 1 2 3`. The same script is in `docs/sharded_sweep.sh`.
//! Without `--out`, shard `i/n` writes `output/sweep-<hash>-shard-<i>-of-<n>.jsonl`
//! ([`Fingerprint::file_name`]), and `--merge` alone merges the files of this sweep
//! found there.

use core::fmt;
use core::str::FromStr;

use super::sweep::{map_in_order, point_seed};
use crate::error::{Error, Result};

/// Shard `index` of `count`: the points whose index is `index` modulo `count`.
///
/// Round-robin rather than contiguous blocks, so that a sweep whose cost varies
/// smoothly along its points (say, with `alpha`) is spread evenly over the shards.
///
/// # Example
///
/// ```
/// use arching::analysis::shard::Shard;
///
/// let shard: Shard = "1/3".parse()?;
/// assert_eq!(shard.indices(8).collect::<Vec<_>>(), vec![1, 4, 7]);
/// assert!(Shard::new(3, 3).is_err());
/// # Ok::<(), arching::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "ShardRepr"))]
pub struct Shard {
    index: u64,
    count: u64,
}

saved_form! {
    /// The serialized form of a [`Shard`], checked by [`Shard::new`] on the way in.
    struct ShardRepr {
        index: u64,
        count: u64,
    }
    => Shard, |r| {
        Shard::new(r.index, r.count)
    }
}

impl Shard {
    /// The whole sweep as one shard, `0/1`.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index` of `count`.
    ///
    /// # Errors
    ///
    /// [`Error::Shard`] unless `count >= 1` and `index < count`.
    pub fn new(index: u64, count: u64) -> Result<Self> {
        if count == 0 || index >= count {
            return Err(Error::Shard { index, count });
        }
        Ok(Self { index, count })
    }

    /// The shard's index `i`.
    #[must_use]
    pub fn index(&self) -> u64 {
        self.index
    }

    /// The number of shards `n`.
    #[must_use]
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Whether point `point` belongs to this shard.
    #[must_use]
    pub fn contains(&self, point: u64) -> bool {
        point % self.count == self.index
    }

    /// The indices of this shard's points in a sweep of `points` points, increasing.
    pub fn indices(&self, points: u64) -> impl Iterator<Item = u64> + use<> {
        (self.index..points).step_by(usize::try_from(self.count).unwrap_or(usize::MAX))
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = Error;

    /// Parses `"i/n"`: [`Error::ShardSpec`] if it is not two integers around a `/`,
    /// [`Error::Shard`] if they are out of range.
    fn from_str(s: &str) -> Result<Self> {
        let parse = |x: &str| x.trim().parse::<u64>().ok();
        match s.split_once('/').map(|(i, n)| (parse(i), parse(n))) {
            Some((Some(i), Some(n))) => Shard::new(i, n),
            _ => Err(Error::ShardSpec {
                spec: s.to_string(),
            }),
        }
    }
}

/// Measures the points of `shard` with `measure(index, point, seed)`, in parallel when
/// the `parallel` feature is on; returns `(index, result)` in increasing index order.
///
/// Point `j` has seed [`point_seed`]`(base_seed, j)`, as in an unsharded
/// [`sweep::run`](super::sweep::run): the results of all shards, put together, are
/// those of one unsharded run.
///
/// # Example
///
/// ```
/// use arching::analysis::shard::{Shard, run_shard};
/// use arching::analysis::sweep::run;
///
/// let points = [0.1, 0.2, 0.3, 0.4, 0.5];
/// let measure = |_: u64, x: &f64, seed: u64| Ok(x + (seed % 7) as f64);
/// let whole = run(&points, 3, measure)?;
/// let mut joined = Vec::new();
/// for i in 0..2 {
///     joined.extend(run_shard(&points, 3, Shard::new(i, 2)?, measure)?);
/// }
/// joined.sort_by_key(|&(index, _)| index);
/// let joined: Vec<f64> = joined.into_iter().map(|(_, r)| r).collect();
/// assert_eq!(joined, whole); // two shards, put together, are one run
/// # Ok::<(), arching::Error>(())
/// ```
///
/// # Errors
///
/// The error of the first point (in index order) whose measurement failed.
pub fn run_shard<P, T, F>(
    points: &[P],
    base_seed: u64,
    shard: Shard,
    measure: F,
) -> Result<Vec<(u64, T)>>
where
    P: Sync,
    T: Send,
    F: Fn(u64, &P, u64) -> Result<T> + Sync + Send,
{
    let indices: Vec<u64> = shard.indices(points.len() as u64).collect();
    run_indices(points, &indices, base_seed, measure)
}

/// Runs `measure` on `points[i]` for each `i` of `indices`, with its sweep seed; results
/// in the order of `indices`.
fn run_indices<P, T, F>(
    points: &[P],
    indices: &[u64],
    base_seed: u64,
    measure: F,
) -> Result<Vec<(u64, T)>>
where
    P: Sync,
    T: Send,
    F: Fn(u64, &P, u64) -> Result<T> + Sync + Send,
{
    map_in_order(indices, |&index| {
        let point = &points[index as usize];
        measure(index, point, point_seed(base_seed, index)).map(|r| (index, r))
    })
}

#[cfg(feature = "serde")]
mod fingerprint;
#[cfg(feature = "serde")]
mod saved;

#[cfg(feature = "serde")]
pub use fingerprint::Fingerprint;
#[cfg(feature = "serde")]
pub use saved::{SavedSweep, merge, read_fingerprint, run_resumable};
