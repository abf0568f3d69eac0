//! Saving `f64` values that may be NaN or infinite (`serde` feature).
//!
//! JSON has no NaN and no infinity: `serde_json` writes them as `null`, and reading
//! `null` back into an `f64` fails, so one undefined standard error would make a whole
//! results file unreadable. Every `f64` the crate saves that can be non-finite goes
//! through this module: a finite value is written as a JSON number (bit for bit with
//! `serde_json`'s `float_roundtrip`, `-0.0` included), NaN as the string `"NaN"`, and
//! the infinities as `"inf"` and `"-inf"`. Reading accepts those, any JSON number, and
//! `null` as NaN (what earlier versions wrote). A NaN reads back as NaN (its sign and
//! payload bits are not kept).
//!
//! Use it on fields of your own results with `#[serde(with = "arching::serde_f64")]`:
//!
//! ```
//! #[derive(serde::Serialize, serde::Deserialize)]
//! struct Point {
//!     #[serde(with = "arching::serde_f64")]
//!     std_error: f64,
//! }
//!
//! let json = serde_json::to_string(&Point { std_error: f64::NAN })?;
//! assert_eq!(json, r#"{"std_error":"NaN"}"#);
//! let back: Point = serde_json::from_str(&json)?;
//! assert!(back.std_error.is_nan());
//! # Ok::<(), serde_json::Error>(())
//! ```
//!
//! [`analysis::shard::run_resumable`](crate::analysis::shard::run_resumable) checks
//! that every line it writes reads back, and refuses a result that would not (a plain
//! `f64` field holding NaN) before writing it.

use core::fmt;

use serde::de::{self, Visitor};
use serde::{Deserializer, Serializer};

/// Writes `x`: a number when finite, else `"NaN"`, `"inf"` or `"-inf"`.
///
/// # Errors
///
/// The serializer's own.
#[allow(clippy::trivially_copy_pass_by_ref)] // the signature `serde(with)` expects
pub fn serialize<S: Serializer>(x: &f64, serializer: S) -> Result<S::Ok, S::Error> {
    if x.is_finite() {
        serializer.serialize_f64(*x)
    } else if x.is_nan() {
        serializer.serialize_str("NaN")
    } else if *x > 0.0 {
        serializer.serialize_str("inf")
    } else {
        serializer.serialize_str("-inf")
    }
}

/// Reads what [`serialize`] writes, any number, or `null` (as NaN).
///
/// # Errors
///
/// A string other than `"NaN"`, `"inf"`, `"+inf"`, `"-inf"` (any case), or another
/// kind of value.
pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
    deserializer.deserialize_any(F64Visitor)
}

/// The string forms of the non-finite values, as [`serialize`] writes them (also read:
/// any case, and `+inf`, `infinity`, `-infinity`).
fn parse_special(s: &str) -> Option<f64> {
    match s.to_ascii_lowercase().as_str() {
        "nan" => Some(f64::NAN),
        "inf" | "+inf" | "infinity" | "+infinity" => Some(f64::INFINITY),
        "-inf" | "-infinity" => Some(f64::NEG_INFINITY),
        _ => None,
    }
}

struct F64Visitor;

impl<'de> Visitor<'de> for F64Visitor {
    type Value = f64;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(r#"a number, "NaN", "inf", "-inf" or null"#)
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
        Ok(v)
    }

    #[allow(clippy::cast_precision_loss)] // a JSON integer read as an f64, as serde does
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
        Ok(v as f64)
    }

    #[allow(clippy::cast_precision_loss)]
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
        Ok(v as f64)
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
        parse_special(v).ok_or_else(|| E::invalid_value(de::Unexpected::Str(v), &self))
    }

    fn visit_unit<E: de::Error>(self) -> Result<f64, E> {
        Ok(f64::NAN)
    }

    fn visit_none<E: de::Error>(self) -> Result<f64, E> {
        Ok(f64::NAN)
    }

    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<f64, D::Error> {
        deserialize(d)
    }
}
