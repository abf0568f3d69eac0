//! The fingerprint of a saved sweep: what makes it, compared field by field, and its
//! stable hash.

use core::fmt;
use core::fmt::Write as _;
use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::Shard;
use crate::error::{Error, Result};
use crate::process::STREAM_VERSION;

/// The layout of the results files written now: a header line, then one line per
/// point, bound to its sweep by `sweep_hash` and `point`.
pub(super) const FILE_FORMAT: u32 = 3;

/// The oldest layout still read: format 2, whose result lines carry no binding.
pub(super) const OLDEST_FORMAT: u32 = 2;

/// The first layout whose result lines all carry their binding.
pub(super) const BOUND_FORMAT: u32 = 3;

/// What makes a sweep: its points, its run settings and parameters, its base seed
/// and the crate's random stream ([`STREAM_VERSION`]). The first line of every
/// results file holds it, so that the file says which sweep it belongs to; a file
/// whose fingerprint differs from the sweep reading it is refused with an error
/// that lists what differs. Its [`digest`](Self::digest) binds every result line
/// to it.
///
/// The points and settings are kept as they serialize (JSON), compared exactly
/// (every `f64` bit for bit) and printed by [`Display`](fmt::Display).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fingerprint {
    pub(super) format: u32,
    pub(super) stream: u32,
    pub(super) base_seed: u64,
    pub(super) points: u64,
    pub(super) settings: Value,
    pub(super) point_values: Value,
}

impl Fingerprint {
    /// The fingerprint of the sweep of `points` with base seed `base_seed`, whose
    /// measurement depends on `settings` (anything serializable: a struct of run
    /// lengths, the [`Params`](crate::Params), a tuple of both).
    ///
    /// # Errors
    ///
    /// [`Error::SavedSet`] if the points or settings cannot be serialized.
    pub fn new<P: Serialize, S: Serialize + ?Sized>(
        points: &[P],
        base_seed: u64,
        settings: &S,
    ) -> Result<Self> {
        let json = |what: &str, e: serde_json::Error| Error::SavedSet {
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

    /// The sweep's hash, which every result line carries (as 16 lowercase hex
    /// digits, its `sweep_hash`) to say which sweep it belongs to.
    ///
    /// It is the 64-bit FNV-1a hash of the fingerprint's canonical JSON: the
    /// object `{"base_seed", "point_values", "points", "settings", "stream"}` (all
    /// of the fingerprint but the file format, which describes the file, not the
    /// sweep), with the keys of every object in byte order, no whitespace, and
    /// numbers and strings as `serde_json` writes them (an `f64` in the shortest
    /// form that reads back bit for bit). So it does not depend on the platform,
    /// on the order of a file's fields or on the version of the file's layout, and
    /// a fingerprint read back from a file has the hash it was written with. It
    /// guards against mistakes (a line pasted from another sweep's file), not
    /// against forgery.
    ///
    /// # Example
    ///
    /// ```
    /// use arching::analysis::shard::Fingerprint;
    ///
    /// let a = Fingerprint::new(&[0.5, 0.6], 7, &"100 steps")?;
    /// let b = Fingerprint::new(&[0.5, 0.6], 7, &"200 steps")?;
    /// assert_ne!(a.digest(), b.digest());
    /// assert_eq!(a.digest(), Fingerprint::new(&[0.5, 0.6], 7, &"100 steps")?.digest());
    /// # Ok::<(), arching::Error>(())
    /// ```
    #[must_use]
    pub fn digest(&self) -> u64 {
        let mut text = String::new();
        let _ = write!(text, "{{\"base_seed\":{},\"point_values\":", self.base_seed);
        canonical(&self.point_values, &mut text);
        let _ = write!(text, ",\"points\":{},\"settings\":", self.points);
        canonical(&self.settings, &mut text);
        let _ = write!(text, ",\"stream\":{}}}", self.stream);
        fnv1a(text.as_bytes())
    }

    /// The default name of the results file of `shard` of this sweep,
    /// `sweep-<hash>-shard-<i>-of-<n>.jsonl` with the [`digest`](Self::digest) as 16
    /// hex digits: files of two sweeps, or of two shards (the whole sweep is shard
    /// `0/1`), never share a name.
    ///
    /// # Example
    ///
    /// ```
    /// use arching::analysis::shard::{Fingerprint, Shard};
    ///
    /// let sweep = Fingerprint::new(&[0.5, 0.6], 7, &"100 steps")?;
    /// let name = sweep.file_name(Shard::new(1, 4)?);
    /// assert_eq!(name, format!("sweep-{:016x}-shard-1-of-4.jsonl", sweep.digest()));
    /// assert_ne!(sweep.file_name(Shard::WHOLE), sweep.file_name(Shard::new(0, 2)?));
    /// # Ok::<(), arching::Error>(())
    /// ```
    #[must_use]
    pub fn file_name(&self, shard: Shard) -> String {
        format!(
            "sweep-{}-shard-{}-of-{}.jsonl",
            hex(self.digest()),
            shard.index(),
            shard.count()
        )
    }

    /// What differs between `self` (the sweep running) and `file` (a saved one),
    /// each as `what: file ..., this sweep ...` (a setting one side leaves out
    /// reads `does not set it (the default)`); empty when they are the same. The
    /// file formats this version reads (2 and 3) are not a difference.
    #[must_use]
    pub fn differences(&self, file: &Fingerprint) -> Vec<String> {
        let mut out = Vec::new();
        let mut put = |what: &str, theirs: Option<String>, ours: Option<String>| {
            out.push(format!(
                "{what}: {}, {}",
                side("file", theirs),
                side("this sweep", ours)
            ));
        };
        let readable = |f: u32| (OLDEST_FORMAT..=FILE_FORMAT).contains(&f);
        if file.format != self.format && !(readable(file.format) && readable(self.format)) {
            put(
                "file format",
                Some(file.format.to_string()),
                Some(format!(
                    "{} (this version reads formats {OLDEST_FORMAT} to {FILE_FORMAT})",
                    self.format
                )),
            );
        }
        let mut number = |what: &str, theirs: u64, ours: u64| {
            if theirs != ours {
                put(what, Some(theirs.to_string()), Some(ours.to_string()));
            }
        };
        number(
            "random stream version",
            file.stream.into(),
            self.stream.into(),
        );
        number("base seed", file.base_seed, self.base_seed);
        number("number of points", file.points, self.points);
        let mut diffs = Vec::new();
        diff_values(
            "settings",
            Some(&file.settings),
            Some(&self.settings),
            &mut diffs,
        );
        diff_values(
            "points",
            Some(&file.point_values),
            Some(&self.point_values),
            &mut diffs,
        );
        let more = diffs.len().saturating_sub(8);
        for (what, theirs, ours) in diffs.into_iter().take(8) {
            put(&what, theirs, ours);
        }
        if more > 0 {
            out.push(format!("and {more} more differences"));
        }
        out
    }
}

/// `who value`, or that `who` leaves the setting out.
fn side(who: &str, value: Option<String>) -> String {
    match value {
        Some(v) => format!("{who} {v}"),
        None => format!("{who} does not set it (the default)"),
    }
}

/// The places where `a` (file) and `b` (ours) differ, as `(path, a, b)`; `None`
/// where one side has no such field.
fn diff_values(
    path: &str,
    a: Option<&Value>,
    b: Option<&Value>,
    out: &mut Vec<(String, Option<String>, Option<String>)>,
) {
    match (a, b) {
        (Some(Value::Object(x)), Some(Value::Object(y))) => {
            let keys: BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            for k in keys {
                diff_values(&format!("{path}.{k}"), x.get(k), y.get(k), out);
            }
        }
        (Some(Value::Array(x)), Some(Value::Array(y))) if x.len() == y.len() => {
            for (j, (va, vb)) in x.iter().zip(y).enumerate() {
                diff_values(&format!("{path}[{j}]"), Some(va), Some(vb), out);
            }
        }
        _ if a != b => out.push((
            path.to_string(),
            a.map(Value::to_string),
            b.map(Value::to_string),
        )),
        _ => {}
    }
}

/// `value` as canonical JSON: object keys in byte order, no whitespace.
fn canonical(value: &Value, out: &mut String) {
    match value {
        Value::Object(map) => {
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            out.push('{');
            for (j, k) in keys.into_iter().enumerate() {
                if j > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(k.clone()).to_string());
                out.push(':');
                canonical(&map[k], out);
            }
            out.push('}');
        }
        Value::Array(items) => {
            out.push('[');
            for (j, v) in items.iter().enumerate() {
                if j > 0 {
                    out.push(',');
                }
                canonical(v, out);
            }
            out.push(']');
        }
        scalar => out.push_str(&scalar.to_string()),
    }
}

/// 64-bit FNV-1a.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// A digest as it is written: 16 lowercase hex digits.
pub(super) fn hex(digest: u64) -> String {
    format!("{digest:016x}")
}

/// A JSON value for a message, shortened to about 80 characters.
pub(super) fn short(value: &Value) -> String {
    let text = value.to_string();
    match text.char_indices().nth(80) {
        Some((at, _)) => format!("{}...", &text[..at]),
        None => text,
    }
}

impl fmt::Display for Fingerprint {
    /// The sweep in a few lines: hash, points, base seed, stream, settings, point
    /// values.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "sweep {} of {} points, base seed {}, random stream version {}",
            hex(self.digest()),
            self.points,
            self.base_seed,
            self.stream
        )?;
        writeln!(f, "settings: {}", self.settings)?;
        write!(f, "points: {}", self.point_values)
    }
}
