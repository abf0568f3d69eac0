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
#[cfg_attr(feature = "serde", serde(try_from = "ShardRepr"))]
pub struct Shard {
    index: u64,
    count: u64,
}

/// The serialized form of a [`Shard`], checked by [`Shard::new`] on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct ShardRepr {
    index: u64,
    count: u64,
}

#[cfg(feature = "serde")]
impl TryFrom<ShardRepr> for Shard {
    type Error = Error;
    fn try_from(r: ShardRepr) -> Result<Self> {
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
pub use saved::{Fingerprint, SavedSweep, merge, read_fingerprint, run_resumable};

#[cfg(feature = "serde")]
mod saved {
    use core::fmt;
    use std::collections::BTreeMap;
    use std::fs::{File, OpenOptions};
    use std::io::{Read, Seek, SeekFrom, Write};
    use std::path::Path;
    use std::sync::Mutex;

    use serde::de::DeserializeOwned;
    use serde::{Deserialize, Serialize};
    use serde_json::Value;

    use super::{Shard, point_seed, run_indices};
    use crate::error::{Error, Result};
    use crate::process::STREAM_VERSION;

    /// The layout of a results file: one header line, then one line per point.
    const FILE_FORMAT: u32 = 2;

    /// What makes a sweep: its points, its run settings and parameters, its base seed
    /// and the crate's random stream ([`STREAM_VERSION`]). The first line of every
    /// results file holds it, so that the file says which sweep it belongs to; a file
    /// whose fingerprint differs from the sweep reading it is refused with an error
    /// that lists what differs.
    ///
    /// The points and settings are kept as they serialize (JSON), compared exactly
    /// (every `f64` bit for bit) and printed by [`Display`](fmt::Display).
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    pub struct Fingerprint {
        format: u32,
        stream: u32,
        base_seed: u64,
        points: u64,
        settings: Value,
        point_values: Value,
    }

    impl Fingerprint {
        /// The fingerprint of the sweep of `points` with base seed `base_seed`, whose
        /// measurement depends on `settings` (anything serializable: a struct of run
        /// lengths, the [`Params`](crate::Params), a tuple of both).
        ///
        /// # Errors
        ///
        /// [`Error::SavedResults`] if the points or settings cannot be serialized.
        pub fn new<P: Serialize, S: Serialize + ?Sized>(
            points: &[P],
            base_seed: u64,
            settings: &S,
        ) -> Result<Self> {
            let json = |what: &str, e: serde_json::Error| Error::SavedResults {
                path: String::new(),
                line: 0,
                message: format!("the sweep's {what} cannot be serialized: {e}"),
            };
            Ok(Self {
                format: FILE_FORMAT,
                stream: STREAM_VERSION,
                base_seed,
                points: points.len() as u64,
                settings: serde_json::to_value(settings).map_err(|e| json("settings", e))?,
                point_values: serde_json::to_value(points).map_err(|e| json("points", e))?,
            })
        }

        /// The base seed.
        #[must_use]
        pub fn base_seed(&self) -> u64 {
            self.base_seed
        }

        /// The number of points.
        #[must_use]
        pub fn points(&self) -> u64 {
            self.points
        }

        /// The random stream's version ([`STREAM_VERSION`] when made by this crate).
        #[must_use]
        pub fn stream(&self) -> u32 {
            self.stream
        }

        /// The settings, as JSON.
        #[must_use]
        pub fn settings(&self) -> &Value {
            &self.settings
        }

        /// What differs between `self` (the sweep running) and `file` (a saved one),
        /// each as `what: file ..., this sweep ...`; empty when they are the same.
        #[must_use]
        pub fn differences(&self, file: &Fingerprint) -> Vec<String> {
            let mut out = Vec::new();
            let mut put = |what: String, theirs: &dyn fmt::Display, ours: &dyn fmt::Display| {
                out.push(format!("{what}: file {theirs}, this sweep {ours}"));
            };
            if file.format != self.format {
                put("file format".into(), &file.format, &self.format);
            }
            if file.stream != self.stream {
                put("random stream version".into(), &file.stream, &self.stream);
            }
            if file.base_seed != self.base_seed {
                put("base seed".into(), &file.base_seed, &self.base_seed);
            }
            if file.points != self.points {
                put("number of points".into(), &file.points, &self.points);
            }
            let mut diffs = Vec::new();
            diff_values("settings", &file.settings, &self.settings, &mut diffs);
            diff_values("points", &file.point_values, &self.point_values, &mut diffs);
            for (what, theirs, ours) in diffs.into_iter().take(8) {
                put(what, &theirs, &ours);
            }
            out
        }
    }

    /// The places where `a` (file) and `b` (ours) differ, as `(path, a, b)`.
    fn diff_values(path: &str, a: &Value, b: &Value, out: &mut Vec<(String, String, String)>) {
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
                for k in keys {
                    let none = Value::String("(absent)".into());
                    let (va, vb) = (x.get(k).unwrap_or(&none), y.get(k).unwrap_or(&none));
                    diff_values(&format!("{path}.{k}"), va, vb, out);
                }
            }
            (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
                for (j, (va, vb)) in x.iter().zip(y).enumerate() {
                    diff_values(&format!("{path}[{j}]"), va, vb, out);
                }
            }
            _ if a != b => out.push((path.to_string(), a.to_string(), b.to_string())),
            _ => {}
        }
    }

    impl fmt::Display for Fingerprint {
        /// The sweep in a few lines: points, base seed, stream, settings, point values.
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            writeln!(
                f,
                "sweep of {} points, base seed {}, random stream version {}",
                self.points, self.base_seed, self.stream
            )?;
            writeln!(f, "settings: {}", self.settings)?;
            write!(f, "points: {}", self.point_values)
        }
    }

    /// A sweep whose results are saved: its points and its [`Fingerprint`].
    ///
    /// # Example
    ///
    /// ```
    /// use arching::analysis::shard::{self, SavedSweep, Shard};
    ///
    /// let dir = std::env::temp_dir().join(format!("arching-doc-{}", std::process::id()));
    /// std::fs::create_dir_all(&dir).unwrap();
    /// let path = dir.join("squares.jsonl");
    /// let points = [1.0, 2.0, 3.0];
    /// let steps = 10u64; // a run setting: part of the fingerprint
    /// let sweep = SavedSweep::new(&points, 7, &steps)?;
    /// let done = shard::run_resumable(&sweep, Shard::WHOLE, &path, |_, &x, _| Ok(x * x))?;
    /// assert_eq!(done, vec![(0, 1.0), (1, 4.0), (2, 9.0)]);
    /// // Other settings are refused, with what differs.
    /// let other = SavedSweep::new(&points, 7, &20u64)?;
    /// let err = shard::merge::<f64>(other.fingerprint(), &[&path]).unwrap_err();
    /// assert!(err.to_string().contains("settings: file 10, this sweep 20"));
    /// assert_eq!(shard::merge::<f64>(sweep.fingerprint(), &[&path])?, vec![1.0, 4.0, 9.0]);
    /// # std::fs::remove_dir_all(&dir).unwrap();
    /// # Ok::<(), arching::Error>(())
    /// ```
    #[derive(Debug, Clone)]
    pub struct SavedSweep<'a, P> {
        points: &'a [P],
        fingerprint: Fingerprint,
    }

    impl<'a, P: Serialize> SavedSweep<'a, P> {
        /// The sweep of `points` with base seed `base_seed` and the run settings and
        /// parameters `settings` (see [`Fingerprint::new`]).
        ///
        /// # Errors
        ///
        /// As [`Fingerprint::new`].
        pub fn new<S: Serialize + ?Sized>(
            points: &'a [P],
            base_seed: u64,
            settings: &S,
        ) -> Result<Self> {
            Ok(Self {
                points,
                fingerprint: Fingerprint::new(points, base_seed, settings)?,
            })
        }
    }

    impl<P> SavedSweep<'_, P> {
        /// The fingerprint.
        #[must_use]
        pub fn fingerprint(&self) -> &Fingerprint {
            &self.fingerprint
        }

        /// The points.
        #[must_use]
        pub fn points(&self) -> &[P] {
            self.points
        }
    }

    /// The first line of a results file.
    #[derive(Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Header {
        sweep: Fingerprint,
    }

    /// One result line.
    #[derive(Serialize)]
    struct LineOut<'a, T> {
        index: u64,
        seed: u64,
        result: &'a T,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct LineIn {
        index: u64,
        seed: u64,
        result: Value,
    }

    fn saved_error(path: &Path, line: usize, message: impl Into<String>) -> Error {
        Error::SavedResults {
            path: path.display().to_string(),
            line,
            message: message.into(),
        }
    }

    /// What a results file holds.
    struct Contents {
        sweep: Option<Fingerprint>,
        /// Each point's result, as saved.
        results: BTreeMap<u64, Value>,
        /// Bytes up to the end of the last complete line.
        complete: u64,
    }

    /// Takes the advisory lock of a results file for as long as it lives (where the
    /// platform has file locks; elsewhere nothing).
    struct Locked<'a>(&'a File);

    impl<'a> Locked<'a> {
        fn new(file: &'a File, path: &Path) -> Result<Self> {
            match file.lock() {
                Ok(()) => Ok(Self(file)),
                Err(e) if e.kind() == std::io::ErrorKind::Unsupported => Ok(Self(file)),
                Err(e) => Err(Error::io(path, e)),
            }
        }
    }

    impl Drop for Locked<'_> {
        fn drop(&mut self) {
            let _ = self.0.unlock();
        }
    }

    /// Parses a results file's bytes. Blank lines are skipped; a repeated header or
    /// point is accepted when identical and refused otherwise; a last line without its
    /// newline is the trace of an interrupted write and ignored.
    fn parse(path: &Path, bytes: &[u8]) -> Result<Contents> {
        let mut contents = Contents {
            sweep: None,
            results: BTreeMap::new(),
            complete: 0,
        };
        let mut offset = 0usize;
        for (k, raw) in bytes.split_inclusive(|&b| b == b'\n').enumerate() {
            let number = k + 1;
            if raw.last() != Some(&b'\n') {
                break; // interrupted mid-write
            }
            offset += raw.len();
            contents.complete = offset as u64;
            let text = core::str::from_utf8(raw).map_err(|e| {
                saved_error(
                    path,
                    number,
                    format!("not UTF-8 text (at byte {} of the line)", e.valid_up_to()),
                )
            })?;
            let text = text.trim();
            if text.is_empty() {
                continue;
            }
            let Some(sweep) = &contents.sweep else {
                let header: Header = serde_json::from_str(text).map_err(|e| {
                    saved_error(
                        path,
                        number,
                        format!(
                            "expected the header line {{\"sweep\": ...}} first (a file written \
                             by an earlier version or another program?): {e}"
                        ),
                    )
                })?;
                contents.sweep = Some(header.sweep);
                continue;
            };
            if text.starts_with(r#"{"sweep""#) {
                let header: Header = serde_json::from_str(text)
                    .map_err(|e| saved_error(path, number, e.to_string()))?;
                if &header.sweep != sweep {
                    return Err(saved_error(
                        path,
                        number,
                        format!(
                            "a second header of another sweep: {}",
                            header.sweep.differences(sweep).join("; ")
                        ),
                    ));
                }
                continue;
            }
            let line: LineIn =
                serde_json::from_str(text).map_err(|e| saved_error(path, number, e.to_string()))?;
            if line.index >= sweep.points {
                return Err(saved_error(
                    path,
                    number,
                    format!(
                        "point {} is beyond the sweep's {} points",
                        line.index, sweep.points
                    ),
                ));
            }
            if line.seed != point_seed(sweep.base_seed, line.index) {
                return Err(saved_error(
                    path,
                    number,
                    format!("the seed {} does not match point {}", line.seed, line.index),
                ));
            }
            match contents.results.get(&line.index) {
                Some(earlier) if earlier != &line.result => {
                    return Err(saved_error(
                        path,
                        number,
                        format!(
                            "point {} appears twice with different results: {earlier} and {}",
                            line.index, line.result
                        ),
                    ));
                }
                Some(_) => {} // the same point saved twice (a shard run twice at once)
                None => {
                    contents.results.insert(line.index, line.result);
                }
            }
        }
        Ok(contents)
    }

    fn read_all(mut file: &File, path: &Path) -> Result<Vec<u8>> {
        let mut bytes = Vec::new();
        file.seek(SeekFrom::Start(0))
            .and_then(|_| file.read_to_end(&mut bytes))
            .map_err(|e| Error::io(path, e))?;
        Ok(bytes)
    }

    /// Checks that a file's fingerprint is the sweep's.
    fn check_sweep(path: &Path, sweep: &Fingerprint, file: &Fingerprint) -> Result<()> {
        let differences = sweep.differences(file);
        if differences.is_empty() {
            Ok(())
        } else {
            Err(Error::OtherSweep {
                path: path.display().to_string(),
                differences: differences.join("; "),
            })
        }
    }

    fn decode<T: DeserializeOwned>(path: &Path, index: u64, value: Value) -> Result<T> {
        serde_json::from_value(value).map_err(|e| {
            saved_error(
                path,
                0,
                format!("the result of point {index} does not read back: {e}"),
            )
        })
    }

    /// The fingerprint of the sweep whose results `path` holds (to merge files without
    /// knowing their settings, or to print them).
    ///
    /// # Errors
    ///
    /// [`Error::Io`] if the file cannot be read; [`Error::SavedResults`] if it is
    /// corrupt or has no header line.
    pub fn read_fingerprint(path: &Path) -> Result<Fingerprint> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        parse(path, &bytes)?
            .sweep
            .ok_or_else(|| saved_error(path, 0, "no header line: the file holds no sweep"))
    }

    /// Runs the points of `shard` that `path` does not hold yet, appending each result
    /// to `path` as soon as it is finished; returns all of the shard's results (saved
    /// and new) as `(index, result)` in increasing index order.
    ///
    /// # File
    ///
    /// JSON lines: first the header `{"sweep": fingerprint}`
    /// ([`Fingerprint`]), then one `{"index", "seed", "result"}` per point. A run that
    /// is interrupted loses only the points in flight; restarted with the same sweep
    /// it skips what is done, and its results equal those of an uninterrupted run (the
    /// seeds depend only on the indices). Each line is appended by one write to the
    /// file opened for appending, under the file's advisory lock (where the platform
    /// has one), so runs of the same shard at once (a requeued batch task) interleave
    /// whole lines; the points they both measured appear twice, identically, which is
    /// accepted. Blank lines are skipped. Every result is checked to read back before
    /// it is written.
    ///
    /// # Errors
    ///
    /// [`Error::Io`] if the file cannot be read or written; [`Error::OtherSweep`] if it
    /// belongs to another sweep (the message lists what differs);
    /// [`Error::SavedResults`] if it holds a corrupt line (invalid UTF-8 or JSON), a
    /// point saved twice with different results, a point outside this shard, or if a
    /// result would not read back (an `f64` holding NaN or an infinity needs
    /// [`serde_f64`](crate::serde_f64)); the first error of `measure` (the points
    /// finished before it are saved).
    pub fn run_resumable<P, T, F>(
        sweep: &SavedSweep<'_, P>,
        shard: Shard,
        path: &Path,
        measure: F,
    ) -> Result<Vec<(u64, T)>>
    where
        P: Sync,
        T: Serialize + DeserializeOwned + Send,
        F: Fn(u64, &P, u64) -> Result<T> + Sync + Send,
    {
        let fingerprint = &sweep.fingerprint;
        let file = OpenOptions::new()
            .create(true)
            .read(true)
            .append(true)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        let contents = {
            let _lock = Locked::new(&file, path)?;
            let bytes = read_all(&file, path)?;
            let contents = parse(path, &bytes)?;
            if (contents.complete as usize) < bytes.len() {
                // A write cut off by an interruption (every live writer holds the lock
                // while it writes): cut it away before appending.
                file.set_len(contents.complete)
                    .map_err(|e| Error::io(path, e))?;
            }
            match &contents.sweep {
                Some(saved) => check_sweep(path, fingerprint, saved)?,
                None => {
                    let header = serde_json::to_string(&Header {
                        sweep: fingerprint.clone(),
                    })
                    .map_err(|e| saved_error(path, 0, e.to_string()))?;
                    (&file)
                        .write_all(format!("{header}\n").as_bytes())
                        .map_err(|e| Error::io(path, e))?;
                }
            }
            contents
        };
        let mut done = BTreeMap::new();
        for (index, value) in contents.results {
            if !shard.contains(index) {
                return Err(saved_error(
                    path,
                    0,
                    format!("point {index} is not in shard {shard}"),
                ));
            }
            done.insert(index, decode::<T>(path, index, value)?);
        }
        let todo: Vec<u64> = shard
            .indices(fingerprint.points)
            .filter(|i| !done.contains_key(i))
            .collect();
        let file = Mutex::new(file);
        let fresh = run_indices(
            sweep.points,
            &todo,
            fingerprint.base_seed,
            |index, point, seed| {
                let result = measure(index, point, seed)?;
                let mut line = serde_json::to_string(&LineOut {
                    index,
                    seed,
                    result: &result,
                })
                .map_err(|e| saved_error(path, 0, e.to_string()))?;
                // Everything written must read back.
                let back: LineIn =
                    serde_json::from_str(&line).map_err(|e| saved_error(path, 0, e.to_string()))?;
                serde_json::from_value::<T>(back.result).map_err(|e| {
                    saved_error(
                        path,
                        0,
                        format!(
                            "the result of point {index} would not read back ({e}); an f64 that \
                         may be NaN or infinite needs #[serde(with = \"arching::serde_f64\")]"
                        ),
                    )
                })?;
                line.push('\n');
                // One whole line per write, under the lock: concurrent runs interleave
                // whole lines, and an interruption leaves at worst one partial last line.
                let f = file
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                let _lock = Locked::new(&f, path)?;
                (&*f)
                    .write_all(line.as_bytes())
                    .map_err(|e| Error::io(path, e))?;
                Ok(result)
            },
        )?;
        done.extend(fresh);
        Ok(done.into_iter().collect())
    }

    /// Reads the results files of the shards of the sweep `sweep` and returns every
    /// point's result in index order.
    ///
    /// # Errors
    ///
    /// [`Error::Io`] for an unreadable file; [`Error::OtherSweep`] for a file of another
    /// sweep (the message lists what differs); [`Error::SavedResults`] for a corrupt
    /// line, a file without a header, a point saved with different results (in one
    /// file or in two), or a point missing from all files.
    pub fn merge<T: DeserializeOwned>(sweep: &Fingerprint, paths: &[&Path]) -> Result<Vec<T>> {
        let mut all: BTreeMap<u64, (Value, &Path)> = BTreeMap::new();
        for &path in paths {
            let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
            let contents = parse(path, &bytes)?;
            match &contents.sweep {
                Some(saved) => check_sweep(path, sweep, saved)?,
                None if contents.results.is_empty() => continue,
                None => return Err(saved_error(path, 1, "no header line")),
            }
            for (index, result) in contents.results {
                match all.get(&index) {
                    Some((earlier, other)) if earlier != &result => {
                        return Err(saved_error(
                            path,
                            0,
                            format!(
                                "point {index} has another result in {}: {earlier} and {result}",
                                other.display()
                            ),
                        ));
                    }
                    Some(_) => {}
                    None => {
                        all.insert(index, (result, path));
                    }
                }
            }
        }
        if let Some(missing) = (0..sweep.points).find(|i| !all.contains_key(i)) {
            let path = paths.first().copied().unwrap_or(Path::new(""));
            return Err(saved_error(
                path,
                0,
                format!("point {missing} is in none of the files"),
            ));
        }
        all.into_iter()
            .map(|(index, (value, path))| decode(path, index, value))
            .collect()
    }
}
