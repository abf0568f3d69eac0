//! Saved sweeps: results files of JSON lines, written as points finish, read back,
//! resumed and merged, each line bound to its sweep.

use core::fmt::Write as _;
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::Path;
use std::sync::Mutex;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::fingerprint::{BOUND_FORMAT, Fingerprint, hex, short};
use super::{Shard, point_seed, run_indices};
use crate::error::{Error, Result};

/// A sweep whose results are saved: its points and its [`Fingerprint`].
///
/// # Example
///
/// ```
/// use arching::analysis::shard::{self, SavedSweep, Shard};
///
/// let dir = std::env::temp_dir().join(format!("arching-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let points = [1.0, 2.0, 3.0];
/// let steps = 10u64; // a run setting: part of the fingerprint
/// let sweep = SavedSweep::new(&points, 7, &steps)?;
/// let path = dir.join(sweep.fingerprint().file_name(Shard::WHOLE));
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
    /// The fingerprint's digest in hex, for the eye: the result lines' `sweep_hash`
    /// (from format 3 on; checked when present).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sweep_hash: Option<String>,
}

/// One result line as written.
#[derive(Serialize)]
struct LineOut<'a, T> {
    index: u64,
    seed: u64,
    sweep_hash: &'a str,
    point: &'a Value,
    result: &'a T,
}

/// One result line as read.
struct LineIn {
    index: u64,
    seed: u64,
    /// `sweep_hash` and `point`: absent on the lines of format 2.
    binding: Option<(String, Value)>,
    result: Value,
}

/// The fields of a result line, in the order they are written.
const LINE_FIELDS: [&str; 5] = ["index", "seed", "sweep_hash", "point", "result"];

impl LineIn {
    /// Reads the fields of a result line; the error says what is wrong.
    fn new(value: Value) -> core::result::Result<Self, String> {
        let Value::Object(mut map) = value else {
            return Err(format!(
                "expected a result line {{\"index\", \"seed\", \"sweep_hash\", \"point\", \
                 \"result\"}}, found {}",
                short(&value)
            ));
        };
        if let Some(k) = map.keys().find(|k| !LINE_FIELDS.contains(&k.as_str())) {
            return Err(format!(
                "unknown field {k:?} in a result line (its fields are {})",
                LINE_FIELDS.join(", ")
            ));
        }
        let integer = |k: &str| match map.get(k) {
            Some(v) => v
                .as_u64()
                .ok_or_else(|| format!("{k} {} is not an integer from 0 to 2^64 - 1", short(v))),
            None => Err(format!("the result line has no field {k:?}")),
        };
        let index = integer("index")?;
        let seed = integer("seed")?;
        let binding = match (map.remove("sweep_hash"), map.remove("point")) {
            (None, None) => None,
            (Some(Value::String(hash)), Some(point)) => Some((hash, point)),
            (Some(Value::String(_)), None) => {
                return Err(format!("point {index}: a sweep_hash without its point"));
            }
            (None, Some(_)) => {
                return Err(format!("point {index}: a point without its sweep_hash"));
            }
            (Some(hash), _) => {
                return Err(format!(
                    "point {index}: sweep_hash {} is not a string",
                    short(&hash)
                ));
            }
        };
        let result = map
            .remove("result")
            .ok_or_else(|| format!("point {index}: the result line has no field \"result\""))?;
        Ok(Self {
            index,
            seed,
            binding,
            result,
        })
    }
}

/// The header of a file: its fingerprint, its hash in hex and its line number.
struct Head {
    sweep: Fingerprint,
    hash: String,
    line: usize,
}

impl Head {
    /// Checks that `line` belongs to this sweep: its point is in it, its seed is
    /// the point's, and (format 3 on) its sweep hash and point value are the
    /// sweep's. The error says what differs.
    fn check(&self, line: &LineIn) -> core::result::Result<(), String> {
        let (sweep, index) = (&self.sweep, line.index);
        if index >= sweep.points {
            return Err(format!(
                "point {index} is beyond the sweep's {} points (0 to {})",
                sweep.points,
                sweep.points.saturating_sub(1)
            ));
        }
        let seed = point_seed(sweep.base_seed, index);
        if line.seed != seed {
            return Err(format!(
                "point {index} has the seed {} on this line, {seed} in this sweep (base \
                 seed {}): a line of a sweep with another base seed?",
                line.seed, sweep.base_seed
            ));
        }
        let Some((hash, point)) = &line.binding else {
            if sweep.format >= BOUND_FORMAT {
                return Err(format!(
                    "point {index}: the line has no sweep_hash and point, which every result \
                     line of a format-{} file carries (header, line {}): a line copied from \
                     a file saved before format {BOUND_FORMAT}?",
                    sweep.format, self.line
                ));
            }
            return Ok(()); // format 2: lines are not bound; the header is checked
        };
        let ours = sweep.point_values.get(index as usize);
        let theirs = short(point);
        let ours_text = ours.map_or_else(|| "missing from the header".to_string(), short);
        match (*hash != self.hash, ours != Some(point)) {
            (false, false) => Ok(()),
            (true, true) => Err(format!(
                "point {index} belongs to another sweep: sweep hash {hash} on this line, {} \
                 in the header (line {}); point value {theirs} on this line, {ours_text} in \
                 this sweep",
                self.hash, self.line
            )),
            (true, false) => Err(format!(
                "point {index} belongs to another sweep: sweep hash {hash} on this line, {} \
                 in the header (line {}); its point value {theirs} and its seed are this \
                 sweep's, so the two sweeps differ in their settings (run lengths, \
                 stepping, parameters), their other points or their random stream",
                self.hash, self.line
            )),
            (false, true) => Err(format!(
                "point {index} has the point value {theirs} on this line, {ours_text} in the \
                 sweep (header, line {}), under the same sweep hash {hash}: the line was \
                 edited",
                self.line
            )),
        }
    }
}

fn saved_error(path: &Path, line: usize, message: impl Into<String>) -> Error {
    Error::SavedResults {
        path: path.display().to_string(),
        line,
        message: message.into(),
    }
}

fn file_error(path: &Path, message: impl Into<String>) -> Error {
    Error::SavedFile {
        path: path.display().to_string(),
        message: message.into(),
    }
}

/// A point's result as saved, and the line it is on.
struct Saved {
    value: Value,
    line: usize,
}

/// A last line without its newline: the trace of an interrupted write.
#[derive(Clone, Copy)]
struct Cut {
    /// Its 1-based line number.
    line: usize,
    /// The point it held, when its index was written in full.
    index: Option<u64>,
}

/// What a results file holds.
struct Contents {
    header: Option<Head>,
    /// Each point's result, as saved.
    results: BTreeMap<u64, Saved>,
    /// Bytes up to the end of the last complete line.
    complete: u64,
    /// The last line, if it was cut.
    cut: Option<Cut>,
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

/// The point a cut line held: the digits after its `"index":`, if they are all
/// there (followed by something that is not a digit).
fn cut_index(raw: &[u8]) -> Option<u64> {
    let key = br#""index":"#;
    let at = raw.windows(key.len()).position(|w| w == key)? + key.len();
    let rest = &raw[at..];
    let rest = &rest[rest.iter().take_while(|b| b.is_ascii_whitespace()).count()..];
    let digits = rest.iter().take_while(|b| b.is_ascii_digit()).count();
    if digits == 0 || digits == rest.len() {
        return None; // cut inside the number
    }
    core::str::from_utf8(&rest[..digits]).ok()?.parse().ok()
}

/// Parses a results file's bytes. Blank lines are skipped; a repeated header or
/// point is accepted when identical and refused otherwise; a last line without its
/// newline is the trace of an interrupted write and not read (but remembered).
/// Every result line is checked against the file's header ([`Head::check`]).
fn parse(path: &Path, bytes: &[u8]) -> Result<Contents> {
    let mut contents = Contents {
        header: None,
        results: BTreeMap::new(),
        complete: 0,
        cut: None,
    };
    let mut offset = 0usize;
    for (k, raw) in bytes.split_inclusive(|&b| b == b'\n').enumerate() {
        let number = k + 1;
        if raw.last() != Some(&b'\n') {
            contents.cut = Some(Cut {
                line: number,
                index: contents.header.as_ref().and_then(|_| cut_index(raw)),
            });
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
        let value: Value = serde_json::from_str(text)
            .map_err(|e| saved_error(path, number, format!("not a line of JSON: {e}")))?;
        let Some(head) = &contents.header else {
            let header: Header = serde_json::from_value(value).map_err(|e| {
                saved_error(
                    path,
                    number,
                    format!(
                        "expected the header line {{\"sweep\": ...}} first (a file written \
                         by an earlier version or another program?): {e}"
                    ),
                )
            })?;
            let values = header.sweep.point_values.as_array().map(Vec::len);
            if values != usize::try_from(header.sweep.points).ok() {
                return Err(saved_error(
                    path,
                    number,
                    format!(
                        "the header's sweep has {} points but {} point values: the header \
                         was edited",
                        header.sweep.points,
                        values.map_or_else(|| "no list of".to_string(), |n| n.to_string())
                    ),
                ));
            }
            let hash = hex(header.sweep.digest());
            if let Some(written) = header.sweep_hash.filter(|h| *h != hash) {
                return Err(saved_error(
                    path,
                    number,
                    format!(
                        "the header's sweep_hash {written} is not the hash of its \
                         fingerprint, {hash}: the header was edited"
                    ),
                ));
            }
            contents.header = Some(Head {
                sweep: header.sweep,
                hash,
                line: number,
            });
            continue;
        };
        if value.get("sweep").is_some() {
            let header: Header = serde_json::from_value(value)
                .map_err(|e| saved_error(path, number, format!("a second header: {e}")))?;
            let differences = head.sweep.differences(&header.sweep);
            if !differences.is_empty() {
                return Err(saved_error(
                    path,
                    number,
                    format!(
                        "a second header, of another sweep than the first (line {}): {}",
                        head.line,
                        differences.join("; ")
                    ),
                ));
            }
            continue;
        }
        let line = LineIn::new(value).map_err(|m| saved_error(path, number, m))?;
        head.check(&line)
            .map_err(|m| saved_error(path, number, m))?;
        match contents.results.get(&line.index) {
            Some(earlier) if earlier.value != line.result => {
                return Err(saved_error(
                    path,
                    number,
                    format!(
                        "point {} appears twice with different results: {} on line {} and \
                         {} on this line",
                        line.index,
                        short(&earlier.value),
                        earlier.line,
                        short(&line.result)
                    ),
                ));
            }
            Some(_) => {} // the same point saved twice (a shard run twice at once)
            None => {
                contents.results.insert(
                    line.index,
                    Saved {
                        value: line.result,
                        line: number,
                    },
                );
            }
        }
    }
    Ok(contents)
}

/// The error of a file without a header: empty, blank, or cut in its first line.
fn no_header(path: &Path, bytes: &[u8], cut: Option<&Cut>) -> Error {
    match cut {
        Some(cut) => saved_error(
            path,
            cut.line,
            "no header line: this line, the file's first that is not blank, was cut \
             mid-write (it ends without a newline) before the header was complete",
        ),
        None if bytes.is_empty() => file_error(
            path,
            "no header line: the file is empty (a run that stopped before it wrote \
             anything, or not a results file)",
        ),
        None => file_error(path, "no header line: the file holds only blank lines"),
    }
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

fn decode<T: DeserializeOwned>(path: &Path, line: usize, index: u64, value: Value) -> Result<T> {
    serde_json::from_value(value).map_err(|e| {
        saved_error(
            path,
            line,
            format!("the result of point {index} does not read back as this sweep's results: {e}"),
        )
    })
}

/// The fingerprint of the sweep whose results `path` holds (to merge files without
/// knowing their settings, or to print them).
///
/// # Errors
///
/// [`Error::Io`] if the file cannot be read; [`Error::SavedResults`] if a line is
/// corrupt or of another sweep; [`Error::SavedFile`] if the file has no header line
/// (it is empty).
pub fn read_fingerprint(path: &Path) -> Result<Fingerprint> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let contents = parse(path, &bytes)?;
    match contents.header {
        Some(head) => Ok(head.sweep),
        None => Err(no_header(path, &bytes, contents.cut.as_ref())),
    }
}

/// Runs the points of `shard` that `path` does not hold yet, appending each result
/// to `path` as soon as it is finished; returns all of the shard's results (saved
/// and new) as `(index, result)` in increasing index order.
///
/// # File
///
/// JSON lines: first the header `{"sweep": fingerprint, "sweep_hash": hash}`
/// ([`Fingerprint`], [`Fingerprint::digest`] in hex), then one
/// `{"index", "seed", "sweep_hash", "point", "result"}` per point, where `point` is
/// the point's value as the fingerprint holds it (its `alpha`, say). Every line is
/// checked against the header when the file is read (see the
/// [module docs](crate::analysis::shard#saved-results)). A run that is interrupted loses only the
/// points in flight; restarted with the same sweep it skips what is done, and its
/// results equal those of an uninterrupted run (the seeds depend only on the
/// indices). Each line is appended by one write to the file opened for appending,
/// under the file's advisory lock (where the platform has one), so runs of the same
/// shard at once (a requeued batch task) interleave whole lines; the points they
/// both measured appear twice, identically, which is accepted. Blank lines are
/// skipped. Every result is checked to read back before it is written.
/// [`Fingerprint::file_name`] is a name that no other sweep or shard uses.
///
/// # Errors
///
/// [`Error::Io`] if the file cannot be read or written; [`Error::OtherSweep`] if it
/// belongs to another sweep (the message lists what differs);
/// [`Error::SavedResults`] (with the 1-based line) if it holds a corrupt line
/// (invalid UTF-8 or JSON), a line of another sweep, a point saved twice with
/// different results, or a point outside this shard; [`Error::SavedFile`] if a
/// result would not read back (an `f64` holding NaN or an infinity needs
/// [`serde_f64`](crate::serde_f64)) and is not written; the first error of
/// `measure` (the points finished before it are saved).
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
    let hash = hex(fingerprint.digest());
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
        match &contents.header {
            Some(head) => check_sweep(path, fingerprint, &head.sweep)?,
            None => {
                let header = serde_json::to_string(&Header {
                    sweep: fingerprint.clone(),
                    sweep_hash: Some(hash.clone()),
                })
                .map_err(|e| file_error(path, format!("the header cannot be serialized: {e}")))?;
                (&file)
                    .write_all(format!("{header}\n").as_bytes())
                    .map_err(|e| Error::io(path, e))?;
            }
        }
        contents
    };
    let mut done = BTreeMap::new();
    for (index, Saved { value, line }) in contents.results {
        if !shard.contains(index) {
            let ours: Vec<String> = shard
                .indices(fingerprint.points)
                .take(4)
                .map(|i| i.to_string())
                .collect();
            return Err(saved_error(
                path,
                line,
                format!(
                    "point {index} is not in shard {shard}, this run's shard (points {}, \
                     ...): the file holds the points of another shard; give each shard a \
                     file of its own (the default names say the shard and the sweep)",
                    ours.join(", ")
                ),
            ));
        }
        done.insert(index, decode::<T>(path, line, index, value)?);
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
            let not_saved = |why: String| {
                file_error(
                    path,
                    format!("the result of point {index} was not saved: {why}"),
                )
            };
            let mut line = serde_json::to_string(&LineOut {
                index,
                seed,
                sweep_hash: &hash,
                point: fingerprint
                    .point_values
                    .get(index as usize)
                    .unwrap_or(&Value::Null),
                result: &result,
            })
            .map_err(|e| not_saved(format!("it cannot be serialized ({e})")))?;
            // Everything written must read back.
            let mut back: Value = serde_json::from_str(&line)
                .map_err(|e| not_saved(format!("its line does not read back ({e})")))?;
            let back = back.get_mut("result").map(Value::take).unwrap_or_default();
            serde_json::from_value::<T>(back).map_err(|e| {
                not_saved(format!(
                    "it would not read back ({e}); an f64 that may be NaN or infinite \
                     needs #[serde(with = \"arching::serde_f64\")]"
                ))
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

/// Where a point's result was found: the value, the file and the line.
type Found<'p> = BTreeMap<u64, (Value, &'p Path, usize)>;

/// Reads the results files of the shards of the sweep `sweep` and returns every
/// point's result in index order.
///
/// # Errors
///
/// [`Error::Io`] for an unreadable file; [`Error::OtherSweep`] for a file of another
/// sweep (the message lists what differs); [`Error::SavedResults`], naming the file
/// and the 1-based line, for a corrupt line, a line of another sweep, a point saved
/// with different results (in one file or in two: both places are named), or a
/// missing point whose line was cut mid-write (the cut line); [`Error::SavedFile`]
/// for a file without a header (an empty one); [`Error::SavedSet`] for points that
/// none of the files holds (listed, with the files).
pub fn merge<T: DeserializeOwned>(sweep: &Fingerprint, paths: &[&Path]) -> Result<Vec<T>> {
    let mut all: Found<'_> = BTreeMap::new();
    let mut cuts: Vec<(&Path, Cut)> = Vec::new();
    for &path in paths {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let contents = parse(path, &bytes)?;
        let Some(head) = &contents.header else {
            return Err(no_header(path, &bytes, contents.cut.as_ref()));
        };
        check_sweep(path, sweep, &head.sweep)?;
        cuts.extend(contents.cut.map(|cut| (path, cut)));
        for (index, Saved { value, line }) in contents.results {
            match all.get(&index) {
                Some((earlier, other, other_line)) if *earlier != value => {
                    return Err(saved_error(
                        path,
                        line,
                        format!(
                            "point {index} has the result {} on this line and {} in {}, \
                             line {other_line}",
                            short(&value),
                            short(earlier),
                            other.display()
                        ),
                    ));
                }
                Some(_) => {}
                None => {
                    all.insert(index, (value, path, line));
                }
            }
        }
    }
    if (all.len() as u64) < sweep.points {
        return Err(missing(sweep, paths, &all, &cuts));
    }
    all.into_iter()
        .map(|(index, (value, path, line))| decode(path, line, index, value))
        .collect()
}

/// The error for points that none of `paths` holds: the cut line that held one, or
/// the list of what is missing.
fn missing(sweep: &Fingerprint, paths: &[&Path], all: &Found<'_>, cuts: &[(&Path, Cut)]) -> Error {
    let count = sweep.points - all.len() as u64;
    let absent: Vec<String> = (0..sweep.points)
        .filter(|i| !all.contains_key(i))
        .take(10)
        .map(|i| i.to_string())
        .collect();
    let listed = if count > 10 {
        format!("{}, ... ({count} in all)", absent.join(", "))
    } else {
        absent.join(", ")
    };
    let files = |n: usize| {
        let names: Vec<String> = paths
            .iter()
            .take(n)
            .map(|p| p.display().to_string())
            .collect();
        let more = if paths.len() > n { ", ..." } else { "" };
        format!("{}{more}", names.join(", "))
    };
    let given = match paths.len() {
        1 => "the file given".to_string(),
        n => format!("the {n} files given"),
    };
    for &(path, cut) in cuts {
        if let Some(index) = cut.index
            && !all.contains_key(&index)
        {
            let also = if count > 1 {
                format!(" ({count} points are missing in all: {listed})")
            } else {
                String::new()
            };
            return saved_error(
                path,
                cut.line,
                format!(
                    "point {index} is missing: this last line of the file held it but was cut \
                     mid-write (it ends without a newline: an interrupted run), and none of \
                     {given} holds it; resume this file's shard to measure it again{also}"
                ),
            );
        }
    }
    let mut message = if paths.is_empty() {
        format!(
            "no results files given: all {} points of the sweep are missing",
            sweep.points
        )
    } else if count == 1 {
        format!(
            "point {listed} of the sweep's {} points is in none of {given} ({})",
            sweep.points,
            files(6)
        )
    } else {
        format!(
            "{count} of the sweep's {} points are in none of {given} ({}): missing {listed}",
            sweep.points,
            files(6)
        )
    };
    for (path, cut) in cuts {
        let _ = write!(
            message,
            "; the last line of {} (line {}) was cut mid-write and may have held one",
            path.display(),
            cut.line
        );
    }
    if !paths.is_empty() {
        message.push_str("; was a shard not run to its end, or its file left out?");
    }
    Error::SavedSet { message }
}
