//! Checkpoints as JSON, with the crate's own [`Error`](enum@Error) (feature `serde`).
//!
//! Processes ([`StickSlipProcess`](crate::StickSlipProcess), with their generator's
//! state), observables, parameters and lattices serialize with serde; these helpers
//! write and read them as JSON and turn every failure into
//! [`Error::Checkpoint`] (malformed or invalid contents) or [`Error::Io`] (the file),
//! so a caller's `?` needs no conversion. Every `f64` reads back bit for bit
//! (`serde_json`'s `float_roundtrip`), and a checkpoint is validated on the way in.
//!
//! # Example
//!
//! ```
//! use arching::{Observables, Params, StickSlipProcess, checkpoint};
//!
//! let params = Params::builder().with_half_width(8).build()?;
//! let mut process = StickSlipProcess::new(params, 1)?;
//! let mut obs = Observables::new();
//! process.run_steps(500, &mut obs)?;
//!
//! let saved = checkpoint::to_json(&(&process, &obs))?;
//! let (mut resumed, mut obs2): (StickSlipProcess, Observables) = checkpoint::from_json(&saved)?;
//! process.run_steps(500, &mut obs)?;
//! resumed.run_steps(500, &mut obs2)?;
//! assert_eq!((resumed.k(), resumed.t()), (process.k(), process.t()));
//! assert_eq!(obs2.returns.count(), obs.returns.count());
//! # Ok::<(), arching::Error>(())
//! ```

use std::fs;
use std::io::Write;
use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::{Error, Result};

fn checkpoint_error(err: &serde_json::Error) -> Error {
    Error::Checkpoint {
        message: err.to_string(),
    }
}

/// `value` as a JSON string.
///
/// # Errors
///
/// [`Error::Checkpoint`] if `value` refuses to serialize.
pub fn to_json<T: Serialize + ?Sized>(value: &T) -> Result<String> {
    serde_json::to_string(value).map_err(|e| checkpoint_error(&e))
}

/// A value read back from the JSON of [`to_json`] (validated on the way in).
///
/// # Errors
///
/// [`Error::Checkpoint`] for malformed JSON or contents that fail validation; the
/// message names the value and why.
pub fn from_json<T: DeserializeOwned>(json: &str) -> Result<T> {
    serde_json::from_str(json).map_err(|e| checkpoint_error(&e))
}

/// Writes `value` as JSON to `path`: first to `path` with `.tmp` appended, then renamed
/// over `path`, so a crash while writing never leaves a half-written checkpoint.
///
/// # Errors
///
/// [`Error::Io`] if the file cannot be written; [`Error::Checkpoint`] if `value`
/// refuses to serialize.
pub fn save<T: Serialize + ?Sized>(value: &T, path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    let json = to_json(value)?;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = Path::new(&tmp);
    let write = || -> std::io::Result<()> {
        let mut file = fs::File::create(tmp)?;
        file.write_all(json.as_bytes())?;
        file.sync_all()?;
        fs::rename(tmp, path)
    };
    write().map_err(|e| Error::io(path, e))
}

/// Reads a value written by [`save`].
///
/// # Errors
///
/// [`Error::Io`] if the file cannot be read; [`Error::Checkpoint`] as in
/// [`from_json`].
pub fn load<T: DeserializeOwned>(path: impl AsRef<Path>) -> Result<T> {
    let path = path.as_ref();
    let json = fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    from_json(&json)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Params, StickSlipProcess};

    #[test]
    fn bad_json_and_bad_contents_are_checkpoint_errors() {
        let e = from_json::<Params>("{not json").unwrap_err();
        assert!(matches!(e, Error::Checkpoint { .. }), "{e}");
        let e = from_json::<Params>(r#"{"half_width": 0}"#).unwrap_err();
        assert!(e.to_string().contains("half-width L = 0"), "{e}");
    }

    #[test]
    fn save_and_load_round_trip_and_io_errors_name_the_file() {
        let dir = std::env::temp_dir().join(format!("arching-ckpt-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.json");
        let mut p = StickSlipProcess::new(Params::builder().with_half_width(5).build().unwrap(), 3)
            .unwrap();
        p.run_steps(300, &mut ()).unwrap();
        p.save(&path).unwrap();
        let mut q = StickSlipProcess::load(&path).unwrap();
        p.run_steps(300, &mut ()).unwrap();
        q.run_steps(300, &mut ()).unwrap();
        assert_eq!((p.k(), p.t()), (q.k(), q.t()));
        let missing = dir.join("missing.json");
        let e = load::<Params>(&missing).unwrap_err();
        assert!(
            matches!(e, Error::Io { .. }) && e.to_string().contains("missing.json"),
            "{e}"
        );
        fs::remove_dir_all(&dir).unwrap();
    }
}
