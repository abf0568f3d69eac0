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
//! that they belong to the same sweep and that no point is missing or repeated.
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
pub struct Shard {
    index: u64,
    count: u64,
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

    /// Parses `"i/n"`.
    fn from_str(s: &str) -> Result<Self> {
        let parse = |x: &str| x.trim().parse::<u64>().ok();
        match s.split_once('/').map(|(i, n)| (parse(i), parse(n))) {
            Some((Some(i), Some(n))) => Shard::new(i, n),
            _ => Err(Error::Shard { index: 0, count: 0 }),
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
pub use saved::{merge, run_resumable};

#[cfg(feature = "serde")]
mod saved {
    use std::collections::BTreeMap;
    use std::fs::{File, OpenOptions};
    use std::io::{BufRead, BufReader, Write};
    use std::path::Path;
    use std::sync::Mutex;

    use serde::de::DeserializeOwned;
    use serde::{Deserialize, Serialize};

    use super::{Shard, run_indices};
    use crate::error::{Error, Result};

    /// One line of a results file.
    #[derive(Serialize, Deserialize)]
    struct Line<T> {
        base_seed: u64,
        index: u64,
        seed: u64,
        result: T,
    }

    fn saved_error(path: &Path, line: usize, message: impl Into<String>) -> Error {
        Error::SavedResults {
            path: path.display().to_string(),
            line,
            message: message.into(),
        }
    }

    /// Reads the complete lines of a results file. A last line without its newline is
    /// the trace of an interrupted write: it is ignored, and its byte offset returned so
    /// that the file can be cut back before appending.
    fn read<T: DeserializeOwned>(path: &Path, base_seed: u64) -> Result<(BTreeMap<u64, T>, u64)> {
        let mut done = BTreeMap::new();
        let file = match File::open(path) {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((done, 0)),
            Err(e) => return Err(Error::io(path, &e)),
        };
        let mut reader = BufReader::new(file);
        let mut buf = String::new();
        let mut good_bytes = 0u64;
        let mut number = 0;
        loop {
            buf.clear();
            let n = reader
                .read_line(&mut buf)
                .map_err(|e| Error::io(path, &e))?;
            if n == 0 {
                break;
            }
            number += 1;
            if !buf.ends_with('\n') {
                break; // interrupted mid-write
            }
            let line: Line<T> = serde_json::from_str(buf.trim_end())
                .map_err(|e| saved_error(path, number, e.to_string()))?;
            if line.base_seed != base_seed {
                return Err(saved_error(
                    path,
                    number,
                    format!(
                        "written by a sweep with base seed {}, not {base_seed}",
                        line.base_seed
                    ),
                ));
            }
            if line.seed != super::point_seed(base_seed, line.index) {
                return Err(saved_error(
                    path,
                    number,
                    "the point's seed does not match its index",
                ));
            }
            if done.insert(line.index, line.result).is_some() {
                return Err(saved_error(
                    path,
                    number,
                    format!("point {} appears twice", line.index),
                ));
            }
            good_bytes += n as u64;
        }
        Ok((done, good_bytes))
    }

    /// Runs the points of `shard` that `path` does not hold yet, appending each result
    /// to `path` as soon as it is finished; returns all of the shard's results
    /// (saved and new) as `(index, result)` in increasing index order.
    ///
    /// Each line of the file is `{"base_seed", "index", "seed", "result"}` in JSON. A
    /// run that is interrupted loses only the points in flight; restarted with the same
    /// arguments it skips what is done, and its results equal those of an uninterrupted
    /// run (the seeds depend only on the indices).
    ///
    /// # Errors
    ///
    /// [`Error::Io`] if the file cannot be read or written; [`Error::SavedResults`] if it
    /// holds a corrupt line, a line of another sweep (other base seed), a repeated point,
    /// or a point outside this shard or this sweep; the first error of `measure` (the
    /// points finished before it are saved).
    pub fn run_resumable<P, T, F>(
        points: &[P],
        base_seed: u64,
        shard: Shard,
        path: &Path,
        measure: F,
    ) -> Result<Vec<(u64, T)>>
    where
        P: Sync,
        T: Serialize + DeserializeOwned + Send,
        F: Fn(u64, &P, u64) -> Result<T> + Sync + Send,
    {
        let (mut done, good_bytes) = read::<T>(path, base_seed)?;
        if let Some((&index, _)) = done
            .iter()
            .find(|&(&i, _)| !shard.contains(i) || i >= points.len() as u64)
        {
            return Err(saved_error(
                path,
                0,
                format!(
                    "point {index} is not in shard {shard} of a sweep of {} points",
                    points.len()
                ),
            ));
        }
        let todo: Vec<u64> = shard
            .indices(points.len() as u64)
            .filter(|i| !done.contains_key(i))
            .collect();
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| Error::io(path, &e))?;
        // Cut an interrupted last line away before appending.
        file.set_len(good_bytes).map_err(|e| Error::io(path, &e))?;
        let file = Mutex::new(file);
        let fresh = run_indices(points, &todo, base_seed, |index, point, seed| {
            let result = measure(index, point, seed)?;
            let line = serde_json::to_string(&Line {
                base_seed,
                index,
                seed,
                result: &result,
            })
            .map_err(|e| saved_error(path, 0, e.to_string()))?;
            // One whole line per write, flushed at once: an interruption loses at most
            // the points in flight and leaves at worst one partial last line.
            let mut f = file
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            writeln!(f, "{line}")
                .and_then(|()| f.flush())
                .map_err(|e| Error::io(path, &e))?;
            Ok(result)
        })?;
        done.extend(fresh);
        Ok(done.into_iter().collect())
    }

    /// Reads the results files of the shards of one sweep (base seed `base_seed`,
    /// `points` points) and returns every point's result in index order.
    ///
    /// # Errors
    ///
    /// [`Error::Io`] for an unreadable file; [`Error::SavedResults`] for a corrupt line, a
    /// line of another sweep, a point present twice (in one file or in two), a point
    /// index `>= points`, or a point missing from all files.
    pub fn merge<T: DeserializeOwned>(
        paths: &[&Path],
        base_seed: u64,
        points: u64,
    ) -> Result<Vec<T>> {
        let mut all = BTreeMap::new();
        for path in paths {
            let (done, _) = read::<T>(path, base_seed)?;
            for (index, result) in done {
                if index >= points {
                    return Err(saved_error(
                        path,
                        0,
                        format!("point {index} is beyond the sweep's {points} points"),
                    ));
                }
                if all.insert(index, result).is_some() {
                    return Err(saved_error(
                        path,
                        0,
                        format!("point {index} is also in another file"),
                    ));
                }
            }
        }
        if let Some(missing) = (0..points).find(|i| !all.contains_key(i)) {
            let path = paths
                .first()
                .map_or_else(|| Path::new("").to_path_buf(), |p| p.to_path_buf());
            return Err(saved_error(
                &path,
                0,
                format!("point {missing} is in none of the files"),
            ));
        }
        Ok(all.into_values().collect())
    }
}
