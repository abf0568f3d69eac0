//! Everything the crate saves reads back, NaN and infinities included; a file of another
//! sweep is refused with what differs; saved state that breaks an invariant is refused
//! (`serde` feature). Regression tests of issue 10, items 2 and 5 to 7, and the
//! adversarial round trip of every serialized type.
#![cfg(feature = "serde")]

use std::fs;
use std::path::{Path, PathBuf};

use arching::analysis::critical::{
    ChainRun, CriticalEstimate, DriftPoint, ProcessRun, measure_process,
};
use arching::analysis::fit::{LinearFit, Point};
use arching::analysis::mean_field::MeanFieldPoint;
use arching::analysis::shard::{self, Fingerprint, SavedSweep, Shard};
use arching::observables::Bin;
use arching::stats::{BatchMeans, Reliability};
use arching::{
    AnchoringWall, ConstantQ, DefaultRng, Drawing, Error, Estimate, ForceTrace, FrictionWall,
    Histogram, Lattice, Moments, Observables, Observer, Params, PeriodicSides, Phase,
    ReflectingWall, Return, ReturnTimes, Side, SlipEvent, SlipStats, Slope, Step, Stepping,
    StickFraction, StickSlipProcess, Transitions, UniformQ,
};
use proptest::prelude::*;
use rand::SeedableRng;
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Value, json};

fn temp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("arching-saved-{}-{name}.jsonl", std::process::id()));
    let _ = fs::remove_file(&p);
    p
}

/// A cheap measurement whose result has an undefined standard error (one sample).
fn measure(_: u64, &x: &f64, seed: u64) -> arching::Result<(f64, Estimate)> {
    let mut m = Moments::new();
    m.add(x + (seed % 7) as f64);
    Ok((x, m.estimate()))
}

const SEED: u64 = 99;

// ------------------------------------------------------------------ item 2: fingerprints

#[test]
fn resume_with_other_points_settings_or_seed_is_refused_with_what_differs() {
    let points = [0.5, 0.6, 0.7];
    let path = temp("fingerprint");
    let sweep = SavedSweep::new(&points, SEED, &json!({"steps": 100})).unwrap();
    shard::run_resumable(&sweep, Shard::WHOLE, &path, measure).unwrap();

    // On main these three came back with the old values.
    let other_points = [0.5, 0.65, 0.7];
    let cases: Vec<(SavedSweep<'_, f64>, &str)> = vec![
        (
            SavedSweep::new(&other_points, SEED, &json!({"steps": 100})).unwrap(),
            "points[1]: file 0.6, this sweep 0.65",
        ),
        (
            SavedSweep::new(&points, SEED, &json!({"steps": 200})).unwrap(),
            "settings.steps: file 100, this sweep 200",
        ),
        (
            SavedSweep::new(&points, SEED + 1, &json!({"steps": 100})).unwrap(),
            "base seed: file 99, this sweep 100",
        ),
        (
            SavedSweep::new(&points[..2], SEED, &json!({"steps": 100})).unwrap(),
            "number of points: file 3, this sweep 2",
        ),
    ];
    for (other, what) in &cases {
        let err = shard::run_resumable(other, Shard::WHOLE, &path, measure).unwrap_err();
        assert!(matches!(err, Error::OtherSweep { .. }), "{err:?}");
        assert!(err.to_string().contains(what), "{err} should say {what}");
        let err = shard::merge::<(f64, Estimate)>(other.fingerprint(), &[&path]).unwrap_err();
        assert!(err.to_string().contains(what), "merge: {err}");
    }
    // The right sweep merges, and its fingerprint says what it was.
    let merged: Vec<(f64, Estimate)> = shard::merge(sweep.fingerprint(), &[&path]).unwrap();
    assert_eq!(merged.len(), 3);
    let read = shard::read_fingerprint(&path).unwrap();
    assert_eq!(&read, sweep.fingerprint());
    let shown = read.to_string();
    for word in [
        "3 points",
        "base seed 99",
        r#"{"steps":100}"#,
        "[0.5,0.6,0.7]",
    ] {
        assert!(shown.contains(word), "{shown} should show {word}");
    }
    assert_eq!(read.stream(), arching::process::STREAM_VERSION);
    fs::remove_file(&path).unwrap();
}

#[test]
fn merge_refuses_shards_of_different_settings() {
    let points = [1.0, 2.0, 3.0, 4.0];
    let (a, b) = (temp("merge-a"), temp("merge-b"));
    let run = ChainRun {
        burn_in: 1,
        steps: 10,
        batch: 2,
        stepping: None,
    };
    let other = ChainRun { steps: 20, ..run };
    let s1 = SavedSweep::new(&points, SEED, &run).unwrap();
    let s2 = SavedSweep::new(&points, SEED, &other).unwrap();
    shard::run_resumable(&s1, Shard::new(0, 2).unwrap(), &a, measure).unwrap();
    shard::run_resumable(&s2, Shard::new(1, 2).unwrap(), &b, measure).unwrap();
    let err = shard::merge::<(f64, Estimate)>(s1.fingerprint(), &[&a, &b]).unwrap_err();
    assert!(
        err.to_string()
            .contains("settings.steps: file 20, this sweep 10"),
        "{err}"
    );
    fs::remove_file(&a).unwrap();
    fs::remove_file(&b).unwrap();
}

#[test]
fn resume_with_another_stepping_is_refused_naming_it() {
    let points = [0.5, 0.6];
    let path = temp("stepping");
    let run = ChainRun::for_noise(0.01, 2000);
    let sweep = |stepping| SavedSweep::new(&points, SEED, &ChainRun { stepping, ..run }).unwrap();
    let dense = sweep(Some(Stepping::Dense));
    shard::run_resumable(&dense, Shard::WHOLE, &path, measure).unwrap();
    for (other, what) in [
        (
            Some(Stepping::Sparse),
            r#"settings.stepping: file "Dense", this sweep "Sparse""#,
        ),
        (
            None,
            r#"settings.stepping: file "Dense", this sweep does not set it (the default)"#,
        ),
    ] {
        let err = shard::run_resumable(&sweep(other), Shard::WHOLE, &path, measure).unwrap_err();
        assert!(matches!(err, Error::OtherSweep { .. }), "{err:?}");
        assert!(err.to_string().contains(what), "{err} should say {what}");
        let err =
            shard::merge::<(f64, Estimate)>(sweep(other).fingerprint(), &[&path]).unwrap_err();
        assert!(err.to_string().contains(what), "merge: {err}");
    }
    // The same stepping resumes (nothing left to do) and merges.
    assert_eq!(
        shard::run_resumable(&dense, Shard::WHOLE, &path, measure)
            .unwrap()
            .len(),
        2
    );
    assert_eq!(
        shard::merge::<(f64, Estimate)>(dense.fingerprint(), &[&path])
            .unwrap()
            .len(),
        2
    );
    fs::remove_file(&path).unwrap();
}

#[test]
fn chain_runs_saved_before_the_stepping_field_read_back_and_resume() {
    // A ChainRun as files saved it before `stepping` existed: read as `None`, and the
    // default run's fingerprint is the one those files begin with.
    let old = json!({"burn_in": 1000, "steps": 2000, "batch": 100});
    let run: ChainRun = serde_json::from_value(old.clone()).unwrap();
    assert_eq!(
        run,
        ChainRun {
            burn_in: 1000,
            steps: 2000,
            batch: 100,
            stepping: None
        }
    );
    assert_eq!(serde_json::to_value(run).unwrap(), old);
    let forced = serde_json::to_value(run.with_stepping(Stepping::Sparse)).unwrap();
    assert_eq!(forced["stepping"], json!("Sparse"));

    let points = [0.5, 0.6];
    let path = temp("stepping-old");
    let saved = SavedSweep::new(&points, SEED, &old).unwrap();
    let first = shard::run_resumable(&saved, Shard::WHOLE, &path, measure).unwrap();
    let now = SavedSweep::new(&points, SEED, &run).unwrap();
    assert_eq!(now.fingerprint(), saved.fingerprint());
    assert_eq!(
        shard::run_resumable(&now, Shard::WHOLE, &path, measure).unwrap(),
        first
    );
    let err = shard::run_resumable(
        &SavedSweep::new(&points, SEED, &run.with_stepping(Stepping::Dense)).unwrap(),
        Shard::WHOLE,
        &path,
        measure,
    )
    .unwrap_err();
    assert!(
        err.to_string().contains(
            r#"settings.stepping: file does not set it (the default), this sweep "Dense""#
        ),
        "{err}"
    );
    fs::remove_file(&path).unwrap();
}

// ------------------------------------------------------------- item 5: NaN and inf saved

#[test]
fn undefined_standard_errors_read_back_on_resume_and_merge() {
    let points = [0.1, 0.2];
    let path = temp("nan");
    let sweep = SavedSweep::new(&points, SEED, &()).unwrap();
    let first = shard::run_resumable(&sweep, Shard::WHOLE, &path, measure).unwrap();
    assert!(first.iter().all(|(_, (_, e))| e.std_error.is_nan()));
    assert!(
        fs::read_to_string(&path)
            .unwrap()
            .contains(r#""std_error":"NaN""#)
    );
    // On main this line could not be read back and every point was lost.
    let again: Vec<(u64, (f64, Estimate))> =
        shard::run_resumable(&sweep, Shard::WHOLE, &path, |_, _, _| {
            panic!("nothing left to measure")
        })
        .unwrap();
    assert_eq!(again.len(), 2);
    let merged: Vec<(f64, Estimate)> = shard::merge(sweep.fingerprint(), &[&path]).unwrap();
    assert!(merged[1].1.std_error.is_nan() && merged[1].1.value.is_finite());
    fs::remove_file(&path).unwrap();
}

#[test]
fn a_result_that_would_not_read_back_is_refused_before_it_is_written() {
    let points = [0.0, 1.0];
    let path = temp("plain-nan");
    let sweep = SavedSweep::new(&points, SEED, &()).unwrap();
    // A plain f64 holding NaN becomes `null`, which does not read back as an f64.
    let err = shard::run_resumable(&sweep, Shard::WHOLE, &path, |_, &x, _| Ok(x / x)).unwrap_err();
    assert!(err.to_string().contains("serde_f64"), "{err}");
    // Nothing unreadable was written: the file resumes, with point 1 (1 / 1) saved.
    let done = shard::run_resumable(&sweep, Shard::WHOLE, &path, |_, &x, _| Ok(x + 1.0)).unwrap();
    assert_eq!(done, vec![(0, 1.0), (1, 1.0)]);
    fs::remove_file(&path).unwrap();
}

// ------------------------------------------------------------ item 6: fragile shard files

fn results_file(path: &Path, lines: &[&str]) -> (Fingerprint, Vec<u8>) {
    let points = [10.0, 20.0, 30.0];
    let sweep = SavedSweep::new(&points, SEED, &"s").unwrap();
    let header = serde_json::to_string(&json!({ "sweep": sweep.fingerprint() })).unwrap();
    let mut text = format!("{header}\n");
    for l in lines {
        text.push_str(l);
        text.push('\n');
    }
    fs::write(path, &text).unwrap();
    (sweep.fingerprint().clone(), text.into_bytes())
}

/// A result line of the sweep of `results_file`, bound to it (its hash and point).
fn line(index: u64, result: f64) -> String {
    let seed = arching::analysis::sweep::point_seed(SEED, index);
    let sweep = SavedSweep::new(&[10.0, 20.0, 30.0], SEED, &"s").unwrap();
    let hash = format!("{:016x}", sweep.fingerprint().digest());
    let point = 10.0 * (index + 1) as f64;
    format!(
        r#"{{"index":{index},"seed":{seed},"sweep_hash":"{hash}","point":{point:?},"result":{result}}}"#
    )
}

#[test]
fn blank_lines_and_identical_duplicates_are_accepted_conflicts_refused() {
    let path = temp("blank");
    let (l0, l1, l2) = (line(0, 1.5), line(1, 2.5), line(2, 3.5));
    // Trailing blank line, a blank line in the middle, a duplicate of point 1.
    let (fp, _) = results_file(&path, &[&l0, "", &l1, "   ", &l1, &l2, ""]);
    let merged: Vec<f64> = shard::merge(&fp, &[&path]).unwrap();
    assert_eq!(merged, vec![1.5, 2.5, 3.5]);
    // The same point in two files, identically, is fine too.
    let copy = temp("blank-copy");
    fs::copy(&path, &copy).unwrap();
    assert_eq!(shard::merge::<f64>(&fp, &[&path, &copy]).unwrap().len(), 3);
    // A conflicting duplicate is refused, naming both results.
    let conflicting = line(1, 9.5);
    results_file(&path, &[&l0, &l1, &conflicting, &l2]);
    let err = shard::merge::<f64>(&fp, &[&path]).unwrap_err();
    assert!(
        matches!(err, Error::SavedResults { line: 4, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("2.5") && err.to_string().contains("9.5"));
    fs::remove_file(&path).unwrap();
    fs::remove_file(&copy).unwrap();
}

#[test]
fn invalid_utf8_is_a_saved_results_error_not_io() {
    let path = temp("utf8");
    let (fp, mut bytes) = results_file(&path, &[]);
    bytes.extend_from_slice(b"{\"index\":0,\xff\xfe}\n");
    fs::write(&path, &bytes).unwrap();
    let err = shard::merge::<f64>(&fp, &[&path]).unwrap_err();
    assert!(
        matches!(err, Error::SavedResults { line: 2, ref message, .. } if message.contains("UTF-8")),
        "{err:?}"
    );
    fs::remove_file(&path).unwrap();
}

#[test]
fn concurrent_runs_of_one_shard_append_whole_lines() {
    // A requeued batch task: the same shard runs four times at once on one file.
    let points: Vec<f64> = (0..40).map(f64::from).collect();
    let path = temp("concurrent");
    let sweep = SavedSweep::new(&points, SEED, &"concurrent").unwrap();
    let results: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| {
                s.spawn(|| {
                    shard::run_resumable(&sweep, Shard::WHOLE, &path, |_, &x, seed| {
                        // Long enough results that a torn write would show.
                        Ok(vec![x; 50 + (seed % 50) as usize])
                    })
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for r in &results {
        assert_eq!(r.as_ref().unwrap().len(), 40);
    }
    let text = fs::read_to_string(&path).unwrap();
    assert!(text.ends_with('\n'));
    for l in text.lines() {
        serde_json::from_str::<Value>(l).unwrap_or_else(|e| panic!("torn line {l:?}: {e}"));
    }
    // Every later resume and merge reads it (on main: "point 0 appears twice").
    let merged: Vec<Vec<f64>> = shard::merge(sweep.fingerprint(), &[&path]).unwrap();
    assert_eq!(merged.len(), 40);
    assert!(merged.iter().enumerate().all(|(i, v)| v[0] == i as f64));
    shard::run_resumable(
        &sweep,
        Shard::WHOLE,
        &path,
        |_, _, _| -> arching::Result<Vec<f64>> { panic!("all saved") },
    )
    .unwrap();
    fs::remove_file(&path).unwrap();
}

#[test]
fn an_interrupted_last_line_is_cut_away() {
    let points = [1.0, 2.0];
    let path = temp("cut");
    let sweep = SavedSweep::new(&points, SEED, &()).unwrap();
    shard::run_resumable(&sweep, Shard::new(0, 2).unwrap(), &path, |_, &x, _| Ok(x)).unwrap();
    let mut bytes = fs::read(&path).unwrap();
    bytes.extend_from_slice(br#"{"index":1,"se"#);
    fs::write(&path, &bytes).unwrap();
    let done = shard::run_resumable(&sweep, Shard::WHOLE, &path, |_, &x, _| Ok(x)).unwrap();
    assert_eq!(done, vec![(0, 1.0), (1, 2.0)]);
    assert_eq!(fs::read_to_string(&path).unwrap().lines().count(), 3);
    fs::remove_file(&path).unwrap();
}

// ------------------------------ issue 25: every line bound to its sweep, errors in place

/// The grid of `alpha` of `examples/sharded_sweep.rs`.
fn grid(points: usize) -> Vec<f64> {
    (0..points)
        .map(|j| 0.80 + 0.08 * j as f64 / (points.max(2) - 1) as f64)
        .collect()
}

/// A cheap measurement that, like a real one, depends on the run length.
fn by_steps(steps: u64) -> impl Fn(u64, &f64, u64) -> arching::Result<(f64, u64)> + Sync + Send {
    move |_, &alpha, seed| Ok((alpha, seed % 1000 + steps))
}

/// The 1-based number of the line of `path` that holds point `index`.
fn line_of(path: &Path, index: u64) -> usize {
    let key = format!(r#"{{"index":{index},"#);
    fs::read_to_string(path)
        .unwrap()
        .lines()
        .position(|l| l.starts_with(&key))
        .unwrap_or_else(|| panic!("point {index} is not in {}", path.display()))
        + 1
}

/// `path` with the line of point `index` replaced by that of `donor` (the line keeps
/// its place).
fn splice(path: &Path, donor: &Path, index: u64) {
    let key = format!(r#"{{"index":{index},"#);
    let donor = fs::read_to_string(donor).unwrap();
    let pasted = donor.lines().find(|l| l.starts_with(&key)).unwrap();
    let text: String = fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| if l.starts_with(&key) { pasted } else { l })
        .map(|l| format!("{l}\n"))
        .collect();
    fs::write(path, text).unwrap();
}

/// The files of the 12-point sweep at `run`, in three shards.
fn three_shards(name: &str, run: &ChainRun) -> (Vec<f64>, Vec<PathBuf>) {
    let points = grid(12);
    let sweep = SavedSweep::new(&points, SEED, run).unwrap();
    let paths: Vec<PathBuf> = (0..3).map(|i| temp(&format!("{name}-{i}"))).collect();
    for (i, path) in paths.iter().enumerate() {
        let shard = Shard::new(i as u64, 3).unwrap();
        shard::run_resumable(&sweep, shard, path, by_steps(run.steps)).unwrap();
    }
    (points, paths)
}

fn refs(paths: &[PathBuf]) -> Vec<&Path> {
    paths.iter().map(PathBuf::as_path).collect()
}

#[test]
fn a_line_spliced_from_another_sweep_with_the_same_seed_is_refused_where_it_is() {
    // Issue 25: point 11 of shard 2 replaced by point 11 of `--points 13 --steps 40000`
    // (same base seed, so the same seed): on main the merge printed the other sweep's
    // number. And its variants: other steps, other points, another stepping.
    let run = ChainRun::for_noise(0.01, 200_000);
    let (points, paths) = three_shards("splice", &run);
    let sweep = SavedSweep::new(&points, SEED, &run).unwrap();
    let ours = format!("{:016x}", sweep.fingerprint().digest());
    let steps = ChainRun::for_noise(0.01, 40_000);
    let variants: [(&str, usize, ChainRun, Option<&str>); 4] = [
        (
            "13 points, 40000 steps",
            13,
            steps,
            Some("0.8733333333333334"),
        ),
        ("other steps", 12, steps, None),
        ("other points", 13, run, Some("0.8733333333333334")),
        (
            "other stepping",
            12,
            run.with_stepping(Stepping::Sparse),
            None,
        ),
    ];
    for (what, count, other_run, other_point) in variants {
        let other_points = grid(count);
        let other = SavedSweep::new(&other_points, SEED, &other_run).unwrap();
        let theirs = format!("{:016x}", other.fingerprint().digest());
        assert_ne!(theirs, ours, "{what}");
        let donor = temp("splice-donor");
        shard::run_resumable(&other, Shard::WHOLE, &donor, by_steps(other_run.steps)).unwrap();
        let kept = fs::read(&paths[2]).unwrap();
        let at = line_of(&paths[2], 11);
        splice(&paths[2], &donor, 11);
        assert_eq!(line_of(&paths[2], 11), at);
        let file = paths[2].display().to_string();
        let expect = |err: Error, when: &str| {
            match &err {
                Error::SavedResults { path, line, .. } => {
                    assert_eq!(
                        (path.as_str(), *line),
                        (file.as_str(), at),
                        "{what}, {when}"
                    );
                }
                other => panic!("{what}, {when}: {other:?}"),
            }
            let text = err.to_string();
            assert!(text.contains(&format!("line {at}:")), "{text}");
            assert!(text.contains("point 11 belongs to another sweep"), "{text}");
            assert!(
                text.contains(&format!(
                    "sweep hash {theirs} on this line, {ours} in the header"
                )),
                "{what}, {when}: {text}"
            );
            match other_point {
                Some(p) => assert!(
                    text.contains(&format!("point value {p} on this line, 0.88 in this sweep")),
                    "{what}, {when}: {text}"
                ),
                None => assert!(
                    text.contains("its point value 0.88 and its seed are this sweep's"),
                    "{what}, {when}: {text}"
                ),
            }
        };
        expect(
            shard::merge::<(f64, u64)>(sweep.fingerprint(), &refs(&paths)).unwrap_err(),
            "merge",
        );
        let resumed = shard::run_resumable(
            &sweep,
            Shard::new(2, 3).unwrap(),
            &paths[2],
            by_steps(run.steps),
        );
        expect(resumed.unwrap_err(), "resume");
        fs::write(&paths[2], kept).unwrap();
        fs::remove_file(&donor).unwrap();
    }
    // Put back, the files merge into the sweep's own numbers.
    let merged: Vec<(f64, u64)> = shard::merge(sweep.fingerprint(), &refs(&paths)).unwrap();
    assert_eq!(merged[11].0, 0.88);
    for p in &paths {
        fs::remove_file(p).unwrap();
    }
}

#[test]
fn a_line_whose_point_value_was_edited_is_refused() {
    let path = temp("edited-point");
    let edited = line(1, 2.5).replace(r#""point":20.0"#, r#""point":21.0"#);
    let (fp, _) = results_file(&path, &[&line(0, 1.5), &edited, &line(2, 3.5)]);
    let err = shard::merge::<f64>(&fp, &[&path]).unwrap_err();
    assert!(
        matches!(err, Error::SavedResults { line: 3, .. }),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .contains("point 1 has the point value 21.0 on this line, 20.0 in the sweep"),
        "{err}"
    );
    fs::remove_file(&path).unwrap();
}

/// `path` with its last line cut after `keep` bytes (no newline).
fn cut_last_line(path: &Path, keep: usize) -> (u64, usize) {
    let text = fs::read_to_string(path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let last = lines[lines.len() - 1];
    let index: u64 = serde_json::from_str::<Value>(last).unwrap()["index"]
        .as_u64()
        .unwrap();
    let mut cut = String::new();
    for l in &lines[..lines.len() - 1] {
        cut.push_str(l);
        cut.push('\n');
    }
    cut.push_str(&last[..keep]);
    fs::write(path, cut).unwrap();
    (index, lines.len())
}

#[test]
fn a_point_lost_in_a_cut_last_line_is_blamed_on_that_line() {
    // On main: "results file shard-0.jsonl, line 0: point 4 is in none of the files".
    let run = ChainRun::for_noise(0.01, 1000);
    let (points, paths) = three_shards("cut-point", &run);
    let sweep = SavedSweep::new(&points, SEED, &run).unwrap();
    let kept = fs::read(&paths[1]).unwrap();
    // Cut after `{"index":N,"se`: the point is known, its line is not complete.
    let key_len = |p: &Path| {
        let text = fs::read_to_string(p).unwrap();
        let last = text.lines().last().unwrap().to_string();
        last.find(r#""seed""#).unwrap() + 3
    };
    let keep = key_len(&paths[1]);
    let (index, number) = cut_last_line(&paths[1], keep);
    let err = shard::merge::<(f64, u64)>(sweep.fingerprint(), &refs(&paths)).unwrap_err();
    let file = paths[1].display().to_string();
    assert!(
        matches!(&err, Error::SavedResults { path, line, .. } if *path == file && *line == number),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(
        text.contains(&format!(
            "point {index} is missing: this last line of the file held it but was cut"
        )),
        "{text}"
    );
    // Cut inside `"index"`: which point it held is unknown; the set is blamed, and the
    // cut file named with its line.
    fs::write(&paths[1], &kept).unwrap();
    let (index, number) = cut_last_line(&paths[1], 5);
    let err = shard::merge::<(f64, u64)>(sweep.fingerprint(), &refs(&paths)).unwrap_err();
    assert!(matches!(err, Error::SavedSet { .. }), "{err:?}");
    let text = err.to_string();
    assert!(
        text.contains(&format!(
            "point {index} of the sweep's 12 points is in none of the 3 files given"
        )),
        "{text}"
    );
    assert!(
        text.contains(&format!(
            "the last line of {file} (line {number}) was cut mid-write"
        )),
        "{text}"
    );
    // A cut line whose point another file holds costs nothing: merged, and resumed (the
    // cut line cut away and its point measured again).
    let whole = temp("cut-point-whole");
    shard::run_resumable(&sweep, Shard::WHOLE, &whole, by_steps(run.steps)).unwrap();
    let mut with_whole = refs(&paths);
    with_whole.push(&whole);
    assert_eq!(
        shard::merge::<(f64, u64)>(sweep.fingerprint(), &with_whole)
            .unwrap()
            .len(),
        12
    );
    let again = shard::run_resumable(
        &sweep,
        Shard::new(1, 3).unwrap(),
        &paths[1],
        by_steps(run.steps),
    )
    .unwrap();
    assert!(again.iter().any(|&(i, _)| i == index));
    assert_eq!(fs::read(&paths[1]).unwrap().last(), Some(&b'\n'));
    let merged: Vec<(f64, u64)> = shard::merge(sweep.fingerprint(), &refs(&paths)).unwrap();
    assert_eq!(merged.len(), 12);
    for p in paths.iter().chain([&whole]) {
        fs::remove_file(p).unwrap();
    }
}

#[test]
fn points_missing_from_every_file_are_listed_for_the_set() {
    let run = ChainRun::for_noise(0.01, 1000);
    let (points, paths) = three_shards("missing", &run);
    let sweep = SavedSweep::new(&points, SEED, &run).unwrap();
    let err = shard::merge::<(f64, u64)>(sweep.fingerprint(), &refs(&paths[..2])).unwrap_err();
    assert!(matches!(err, Error::SavedSet { .. }), "{err:?}");
    let text = err.to_string();
    assert!(
        text.contains("4 of the sweep's 12 points are in none of the 2 files given")
            && text.contains("missing 2, 5, 8, 11"),
        "{text}"
    );
    assert!(!text.contains("line 0"), "{text}");
    let err = shard::merge::<(f64, u64)>(sweep.fingerprint(), &[]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "saved results: no results files given: all 12 points of the sweep are missing"
    );
    for p in &paths {
        fs::remove_file(p).unwrap();
    }
}

#[test]
fn a_file_without_a_header_says_so_not_that_points_are_missing() {
    // On main an empty file merged alone gave "line 0: point 0 is in none of the files".
    let points = [10.0, 20.0, 30.0];
    let sweep = SavedSweep::new(&points, SEED, &"s").unwrap();
    let path = temp("no-header");
    for (bytes, words) in [
        (&b""[..], "no header line: the file is empty"),
        (
            &b"\n  \n\n"[..],
            "no header line: the file holds only blank lines",
        ),
    ] {
        fs::write(&path, bytes).unwrap();
        for err in [
            shard::merge::<f64>(sweep.fingerprint(), &[&path]).unwrap_err(),
            shard::read_fingerprint(&path).unwrap_err(),
        ] {
            assert!(
                matches!(&err, Error::SavedFile { path: p, .. } if *p == path.display().to_string()),
                "{err:?}"
            );
            assert!(err.to_string().contains(words), "{err}");
        }
    }
    // A header cut mid-write: its line is named.
    let header = serde_json::to_string(&json!({ "sweep": sweep.fingerprint() })).unwrap();
    fs::write(&path, format!("\n{}", &header[..40])).unwrap();
    let err = shard::merge::<f64>(sweep.fingerprint(), &[&path]).unwrap_err();
    assert!(
        matches!(err, Error::SavedResults { line: 2, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("no header line"), "{err}");
    // An empty file next to complete ones is refused too, by name.
    let full = temp("no-header-full");
    shard::run_resumable(&sweep, Shard::WHOLE, &full, |_, &x, _| Ok(x)).unwrap();
    fs::write(&path, "").unwrap();
    let err = shard::merge::<f64>(sweep.fingerprint(), &[&full, &path]).unwrap_err();
    assert!(matches!(err, Error::SavedFile { .. }), "{err:?}");
    // Resuming it writes the header: it is the start of a run.
    shard::run_resumable(&sweep, Shard::WHOLE, &path, |_, &x, _| Ok(x)).unwrap();
    assert_eq!(
        shard::merge::<f64>(sweep.fingerprint(), &[&path])
            .unwrap()
            .len(),
        3
    );
    fs::remove_file(&path).unwrap();
    fs::remove_file(&full).unwrap();
}

#[test]
fn every_error_about_a_line_gives_its_1_based_number() {
    let path = temp("line-numbers");
    let other = temp("line-numbers-other");
    let (l0, l1, l2) = (line(0, 1.5), line(1, 2.5), line(2, 3.5));
    let seed0 = arching::analysis::sweep::point_seed(SEED, 0);
    let wrong_seed = l0.replace(&format!(r#""seed":{seed0}"#), r#""seed":5"#);
    let beyond = line(7, 1.0);
    let unbound = format!(r#"{{"index":0,"seed":{seed0},"result":1.5}}"#);
    let conflicting = line(1, 9.0);
    let cases: Vec<(Vec<&str>, usize, &str)> = vec![
        (vec![&l0, "", "not json"], 4, "not a line of JSON"),
        (
            vec![&l0, &wrong_seed],
            3,
            "point 0 has the seed 5 on this line",
        ),
        (
            vec![&beyond],
            2,
            "point 7 is beyond the sweep's 3 points (0 to 2)",
        ),
        (
            vec![&l1, &unbound],
            3,
            "the line has no sweep_hash and point",
        ),
        (
            vec![&l0, r#"{"index":1,"seed":2,"result":1,"extra":0}"#],
            3,
            "unknown field \"extra\"",
        ),
        (
            vec![&l0, &l1, &conflicting],
            4,
            "point 1 appears twice with different results: 2.5 on line 3 and 9 on this line",
        ),
    ];
    for (lines, number, words) in cases {
        let (fp, _) = results_file(&path, &lines);
        let err = shard::merge::<f64>(&fp, &[&path]).unwrap_err();
        assert!(
            matches!(err, Error::SavedResults { line, .. } if line == number),
            "{words}: {err:?}"
        );
        let text = err.to_string();
        assert!(text.contains(&format!("line {number}: ")), "{text}");
        assert!(text.contains(words), "{text}");
    }
    // A result that does not read back as the sweep's type: its line.
    let (fp, _) = results_file(&path, &[&l0, &line(1, 2.5).replace("2.5", "\"x\""), &l2]);
    let err = shard::merge::<f64>(&fp, &[&path]).unwrap_err();
    assert!(
        matches!(err, Error::SavedResults { line: 3, .. }),
        "{err:?}"
    );
    // A conflict between two files: this line, and the other file's line.
    results_file(&path, &[&l0, &l1, &l2]);
    results_file(&other, &[&l2, "", &line(1, 9.0), &l0]);
    let err = shard::merge::<f64>(&fp, &[&path, &other]).unwrap_err();
    assert!(
        matches!(err, Error::SavedResults { line: 4, .. }),
        "{err:?}"
    );
    assert!(
        err.to_string().contains(&format!(
            "point 1 has the result 9 on this line and 2.5 in {}, line 3",
            path.display()
        )),
        "{err}"
    );
    // A resume of another shard's file: the line of the first point outside it.
    let sweep = SavedSweep::new(&[10.0, 20.0, 30.0], SEED, &"s").unwrap();
    results_file(&path, &[&l0, &l1]);
    let err = shard::run_resumable(&sweep, Shard::new(0, 2).unwrap(), &path, |_, &x, _| Ok(x))
        .unwrap_err();
    assert!(
        matches!(err, Error::SavedResults { line: 3, .. }),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .contains("point 1 is not in shard 0/2, this run's shard (points 0, 2, ...)"),
        "{err}"
    );
    fs::remove_file(&path).unwrap();
    fs::remove_file(&other).unwrap();
}

#[test]
fn a_result_that_would_not_read_back_names_the_file_not_a_line() {
    let points = [0.0, 1.0];
    let path = temp("not-saved");
    let sweep = SavedSweep::new(&points, SEED, &()).unwrap();
    let err = shard::run_resumable(&sweep, Shard::WHOLE, &path, |_, &x, _| Ok(x / x)).unwrap_err();
    assert!(
        matches!(&err, Error::SavedFile { path: p, message } if *p == path.display().to_string()
            && message.contains("the result of point 0 was not saved")),
        "{err:?}"
    );
    fs::remove_file(&path).unwrap();
}

#[test]
fn the_sweep_hash_is_stable_and_survives_a_file() {
    // Pinned to its documented definition (64-bit FNV-1a of the canonical JSON), so
    // that files written by one version are read by the next.
    let fp = Fingerprint::new(&[0.5, 0.6], 7, &json!({"steps": 100, "batch": 10})).unwrap();
    let canonical = format!(
        r#"{{"base_seed":7,"point_values":[0.5,0.6],"points":2,"settings":{{"batch":10,"steps":100}},"stream":{}}}"#,
        arching::process::STREAM_VERSION
    );
    let fnv1a = canonical.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    });
    assert_eq!(fp.digest(), fnv1a);
    if arching::process::STREAM_VERSION == 3 {
        assert_eq!(format!("{:016x}", fp.digest()), "b41cba69b4718ecd");
    }
    // Only what the sweep is enters it: not the order of keys, not the file format.
    let mut value = serde_json::to_value(&fp).unwrap();
    value["settings"] = serde_json::from_str(r#"{"batch": 10, "steps": 100}"#).unwrap();
    value["format"] = json!(2);
    let old: Fingerprint = serde_json::from_value(value).unwrap();
    assert_eq!(old.digest(), fp.digest());
    for other in [
        Fingerprint::new(&[0.5, 0.6], 8, &json!({"steps": 100, "batch": 10})).unwrap(),
        Fingerprint::new(&[0.5, 0.61], 7, &json!({"steps": 100, "batch": 10})).unwrap(),
        Fingerprint::new(&[0.5, 0.6], 7, &json!({"steps": 101, "batch": 10})).unwrap(),
        Fingerprint::new(&[0.5], 7, &json!({"steps": 100, "batch": 10})).unwrap(),
    ] {
        assert_ne!(other.digest(), fp.digest(), "{other}");
    }
    // Written and read back: the same hash, on the header and on every line.
    let points = grid(7);
    let sweep = SavedSweep::new(&points, SEED, &ChainRun::for_noise(0.01, 1000)).unwrap();
    let path = temp("hash");
    shard::run_resumable(&sweep, Shard::WHOLE, &path, by_steps(1000)).unwrap();
    let read = shard::read_fingerprint(&path).unwrap();
    assert_eq!(read.digest(), sweep.fingerprint().digest());
    let hash = format!("{:016x}", read.digest());
    let text = fs::read_to_string(&path).unwrap();
    assert_eq!(
        text.matches(&format!(r#""sweep_hash":"{hash}""#)).count(),
        1 + 7
    );
    assert!(
        read.to_string()
            .starts_with(&format!("sweep {hash} of 7 points"))
    );
    // An edited header hash is refused on its line.
    let edited = text.replacen(&hash, "0000000000000000", 1);
    fs::write(&path, edited).unwrap();
    let err = shard::read_fingerprint(&path).unwrap_err();
    assert!(
        matches!(err, Error::SavedResults { line: 1, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("the header was edited"), "{err}");
    // So is a header whose number of points is not its number of point values.
    fs::write(&path, text.replacen(r#""points":7"#, r#""points":8"#, 1)).unwrap();
    let err = shard::read_fingerprint(&path).unwrap_err();
    assert!(
        matches!(err, Error::SavedResults { line: 1, .. }),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .contains("the header's sweep has 8 points but 7 point values"),
        "{err}"
    );
    fs::remove_file(&path).unwrap();
}

/// A file as this crate wrote them before lines were bound: format 2, no `sweep_hash`.
fn format_2_file(path: &Path, sweep: &Fingerprint, lines: &[(u64, f64)]) {
    let mut header = serde_json::to_value(sweep).unwrap();
    header["format"] = json!(2);
    let mut text = format!("{}\n", json!({ "sweep": header }));
    for &(index, result) in lines {
        let seed = arching::analysis::sweep::point_seed(sweep.base_seed(), index);
        text.push_str(&format!(
            "{{\"index\":{index},\"seed\":{seed},\"result\":{result:?}}}\n"
        ));
    }
    fs::write(path, text).unwrap();
}

#[test]
fn files_saved_before_the_binding_read_resume_and_merge() {
    let points = [10.0, 20.0, 30.0];
    let sweep = SavedSweep::new(&points, SEED, &"s").unwrap();
    let fp = sweep.fingerprint();
    let path = temp("format-2");
    format_2_file(&path, fp, &[(0, 10.0), (2, 30.0)]);
    // Its header matches the sweep (the format aside): read, resumed, merged.
    assert_eq!(
        shard::read_fingerprint(&path).unwrap().digest(),
        fp.digest()
    );
    assert!(
        fp.differences(&shard::read_fingerprint(&path).unwrap())
            .is_empty()
    );
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let done = shard::run_resumable(&sweep, Shard::WHOLE, &path, |_, &x, _| {
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Ok(x)
    })
    .unwrap();
    assert_eq!(done, vec![(0, 10.0), (1, 20.0), (2, 30.0)]);
    assert_eq!(calls.into_inner(), 1, "only point 1 was missing");
    let text = fs::read_to_string(&path).unwrap();
    assert!(
        text.lines().last().unwrap().contains(r#""point":20.0"#),
        "{text}"
    );
    assert_eq!(
        shard::merge::<f64>(fp, &[&path]).unwrap(),
        vec![10.0, 20.0, 30.0]
    );
    // Its header still has to be this sweep's.
    let other = SavedSweep::new(&points, SEED, &"t").unwrap();
    let err = shard::merge::<f64>(other.fingerprint(), &[&path]).unwrap_err();
    assert!(matches!(err, Error::OtherSweep { .. }), "{err:?}");
    // A format it does not read is refused naming both.
    let mut header = serde_json::to_value(fp).unwrap();
    header["format"] = json!(1);
    fs::write(&path, format!("{}\n", json!({ "sweep": header }))).unwrap();
    let err = shard::merge::<f64>(fp, &[&path]).unwrap_err();
    assert!(
        err.to_string()
            .contains("file format: file 1, this sweep 3 (this version reads formats 2 to 3)"),
        "{err}"
    );
    fs::remove_file(&path).unwrap();
}

#[test]
fn shards_and_sweeps_have_default_file_names_of_their_own() {
    // On main an unsharded run and shard 0/2 both wrote `output/shard-0.jsonl`.
    let points = grid(12);
    let a = Fingerprint::new(&points, SEED, &ChainRun::for_noise(0.01, 1000)).unwrap();
    let b = Fingerprint::new(&points, SEED, &ChainRun::for_noise(0.01, 2000)).unwrap();
    let shards = [
        Shard::WHOLE,
        Shard::new(0, 2).unwrap(),
        Shard::new(1, 2).unwrap(),
        Shard::new(0, 3).unwrap(),
    ];
    let mut names = std::collections::BTreeSet::new();
    for fp in [&a, &b] {
        for shard in shards {
            let name = fp.file_name(shard);
            assert!(
                name.contains(&format!("{:016x}", fp.digest()))
                    && name.contains(&format!("shard-{}-of-{}", shard.index(), shard.count())),
                "{name}"
            );
            assert!(names.insert(name));
        }
    }
    assert_eq!(
        a.file_name(Shard::new(1, 2).unwrap()),
        format!("sweep-{:016x}-shard-1-of-2.jsonl", a.digest())
    );
}

// --------------------------------------------- item 7: deserialization keeps invariants

fn refused<T: DeserializeOwned + core::fmt::Debug>(v: Value, words: &[&str]) {
    let r = serde_json::from_value::<T>(v.clone());
    let err = r.expect_err(&format!("{v} should be refused"));
    let text = err.to_string();
    for w in words {
        assert!(text.contains(w), "{text:?} should say {w:?} (input {v})");
    }
}

#[test]
fn shards_that_load_are_valid() {
    // On main {0, 0} loaded and then `contains` panicked; {4, 3} ran another shard.
    refused::<Shard>(json!({"index": 0, "count": 0}), &["0/0"]);
    refused::<Shard>(json!({"index": 4, "count": 3}), &["4/3"]);
    let s: Shard = serde_json::from_value(json!({"index": 2, "count": 3})).unwrap();
    assert!(s.contains(5));
}

fn checkpoint() -> Value {
    let params = Params::builder()
        .with_half_width(4)
        .with_height(6)
        .with_alpha(0.85)
        .build()
        .unwrap();
    let mut p = StickSlipProcess::new(params, 3).unwrap();
    // Stop inside a slip event.
    loop {
        let s = p.step().unwrap();
        if s.phase == Phase::Slip && s.k > 0 && s.t > 50 {
            break;
        }
    }
    serde_json::to_value(&p).unwrap()
}

fn with(mut v: Value, edits: &[(&str, Value)]) -> Value {
    for (k, x) in edits {
        v[*k] = x.clone();
    }
    v
}

#[test]
fn process_checkpoints_that_no_run_reaches_are_refused() {
    let good = checkpoint();
    let back: StickSlipProcess = serde_json::from_value(good.clone()).unwrap();
    assert!(back.k() <= back.t());
    let (k, t) = (good["k"].as_u64().unwrap(), good["t"].as_u64().unwrap());
    let h = good["slip_height"].as_u64().unwrap();
    type P = StickSlipProcess;
    // On main this loaded and run_until_time(1) needed 1e15 slips.
    refused::<P>(
        with(good.clone(), &[("k", json!(1e15 as u64)), ("t", json!(0))]),
        &["k = 1000000000000000", "t = 0"],
    );
    refused::<P>(
        with(good.clone(), &[("last_return", json!(t + 1))]),
        &["last return"],
    );
    // An impossible slip event: its start does not match the current force.
    refused::<P>(
        with(good.clone(), &[("slip_k_before", json!(k + h + 1))]),
        &["slip event"],
    );
    refused::<P>(
        with(
            good.clone(),
            &[("slip_height", json!(0)), ("slip_k_before", json!(0))],
        ),
        &["last tested step"],
    );
    refused::<P>(
        with(good.clone(), &[("last_tested", json!("Stick"))]),
        &["slip event"],
    );
    refused::<P>(with(good.clone(), &[("k", json!(0))]), &["k = 0"]);
    // A height mismatch names both heights (on main: only the lattice's).
    let mut bad = good.clone();
    bad["params"]["height"] = json!(7);
    refused::<P>(bad, &["H = 6", "H = 7"]);
    // A tampered q names the grain (on main: "q law produced q = 1.5").
    let mut bad = good.clone();
    bad["lattice"]["q"][17] = json!(1.5); // row 1 starts at 16 (W = 9, stride 16)
    refused::<P>(bad, &["q(i = -3, n = 1) = 1.5"]);
    let mut bad = good.clone();
    bad["lattice"]["walls"][2][1] = json!(-0.5);
    refused::<P>(bad, &["wall number a(Right, n = 2) = -0.5"]);
    let mut bad = good;
    bad["lattice"]["q"][9] = json!(0.25); // the padding of row 0
    refused::<P>(bad, &["padding of row 0"]);
}

/// Observables after a real run, as JSON.
fn observed() -> Value {
    let params = Params::builder()
        .with_half_width(5)
        .with_alpha(0.6)
        .build()
        .unwrap();
    let mut p = StickSlipProcess::new(params, 8).unwrap();
    let mut obs = Observables::new()
        .with_trace(2)
        .unwrap()
        .with_batch(7)
        .unwrap();
    p.run_until_time(500, &mut obs).unwrap();
    assert!(obs.returns.count() > 2 && obs.slips.events() > 2);
    serde_json::to_value(&obs).unwrap()
}

#[test]
fn observables_that_no_run_produces_are_refused() {
    let good = observed();
    let _: Observables = serde_json::from_value(good.clone()).unwrap();
    let sf = good["stick_fraction"].clone();
    assert_eq!(sf["batch"], json!(7));
    // On main: pi_J = 3.
    let mut bad = sf.clone();
    bad["series"]["segments"][0]["values"]["mean"] = json!(3.0);
    refused::<StickFraction>(bad, &["stick indicators", "outside the range"]);
    let mut bad = sf.clone();
    bad["series"]["segments"][1]["levels"][0]["mean"] = json!(-0.5);
    refused::<StickFraction>(bad, &["stick indicators", "-0.5"]);
    refused::<StickFraction>(with(sf.clone(), &[("batch", json!(0))]), &["batch 0"]);
    refused::<StickFraction>(with(sf.clone(), &[("batch", json!(3))]), &["base 7"]);
    let mut bad = sf.clone();
    bad["series"]["count"] = json!(sf["series"]["count"].as_u64().unwrap() + 7);
    refused::<StickFraction>(bad, &["segment"]);
    let mut bad = sf;
    bad["series"]["partial_count"] = json!(7);
    refused::<StickFraction>(bad, &["partial batch of 7"]);
    refused::<Reliability>(
        json!({"TooFewSamples": {"samples": 20, "needed": 20}}),
        &["20 samples but 20 needed"],
    );
    refused::<Reliability>(
        json!({"TooFewEvents": {"events": 11, "needed": 10}}),
        &["11 events"],
    );
    refused::<Reliability>(
        json!({"TooFewBatches": {"batches": 0, "needed": 0}}),
        &["0 batches"],
    );
    refused::<Reliability>(json!({"UnreliableInputs": {"count": 0}}), &["0 unreliable"]);
    let r: Reliability =
        serde_json::from_value(json!({"TooFewBatches": {"batches": 19, "needed": 20}})).unwrap();
    assert!(!r.is_reliable());

    let tr = good["trace"].clone();
    let n = tr["samples"].as_array().unwrap().len();
    // On main a trace could hold more than its limit.
    refused::<ForceTrace>(
        with(tr.clone(), &[("limit", json!(n - 1))]),
        &["beyond its limit"],
    );
    refused::<ForceTrace>(
        with(tr.clone(), &[("truncated", json!(true))]),
        &["truncated"],
    );
    refused::<ForceTrace>(with(tr.clone(), &[("every", json!(3))]), &["multiple of 3"]);
    refused::<ForceTrace>(with(tr.clone(), &[("every", json!(0))]), &["decimation"]);
    let mut bad = tr.clone();
    bad["samples"][0] = json!([2, 3]);
    refused::<ForceTrace>(bad, &["k <= t"]);
    let mut bad = tr;
    bad["samples"][1] = bad["samples"][0].clone();
    refused::<ForceTrace>(bad, &["increase"]);

    let slips = good["slips"].clone();
    let last = slips["last"].as_u64().unwrap();
    // Intervals beyond the last event's time (on main: a mean interval of 3.8e15).
    refused::<SlipStats>(
        with(slips.clone(), &[("last", json!(last / 1000))]),
        &["beyond"],
    );
    refused::<SlipStats>(
        with(slips.clone(), &[("last", Value::Null)]),
        &["last event"],
    );
    let mut bad = slips.clone();
    let mut one = BatchMeans::new();
    one.add(1.0);
    bad["height_series"] = serde_json::to_value(&one).unwrap();
    refused::<SlipStats>(bad, &["holds"]);
    let mut bad = slips.clone();
    bad["interval_series"]["segments"][0]["values"]["mean"] = json!(1e12);
    refused::<SlipStats>(bad, &["intervals", "outside the range"]);
    // Heights are at least 1: a series of smaller ones is not theirs.
    let mut bad = slips;
    bad["height_series"]["segments"][1]["levels"][0]["mean"] = json!(0.5);
    refused::<SlipStats>(bad, &["heights", "outside the range"]);

    let ret = good["returns"].clone();
    let mut bad = ret.clone();
    bad["moments"]["count"] = json!(u64::MAX);
    refused::<ReturnTimes>(bad, &["holds"]);
    refused::<ReturnTimes>(
        json!({"histogram": {"counts": [1], "total": 1}, "moments": {"count": 1, "mean": 0.0, "m2": 0.0}}),
        &["return time of 0"],
    );
    refused::<Transitions>(json!({"counts": [[u64::MAX, 1], [0, 0]]}), &["u64::MAX"]);
    refused::<Slope>(json!({"force": -1.0, "time": 2.0}), &["force -1"]);
    refused::<Slope>(json!({"force": 1.0, "time": 0.0}), &["time 0"]);
    refused::<Slope>(json!({"force": "inf", "time": 2.0}), &["force inf"]);
    refused::<Moments>(json!({"count": 0, "mean": 1.0, "m2": 0.0}), &["no values"]);
    refused::<Moments>(json!({"count": 3, "mean": 1.0, "m2": -1.0}), &["negative"]);
    refused::<Histogram>(
        json!({"counts": [1, 0], "total": 1}),
        &["last bin is empty"],
    );
    refused::<Histogram>(
        json!({"counts": [u64::MAX, 2], "total": 1}),
        &["over u64::MAX"],
    );
    refused::<Histogram>(
        json!({"counts": vec![1; 5000], "total": 5000}),
        &["5000 bins"],
    );
    refused::<Histogram>(json!({"counts": [1, 2], "total": 4}), &["not the sum"]);
}

/// A `BatchMeans` of 20 values with base 3: 6 base batches and a partial one of 2, in
/// segments of 1, 1, 2 and 2 base batches (the last with the partial one).
fn batch_means() -> Value {
    let mut b = BatchMeans::with_base(3);
    (0..20).for_each(|i| b.add(0.5 * f64::from(i)));
    let v = serde_json::to_value(&b).unwrap();
    assert_eq!(v["segments"].as_array().unwrap().len(), 4, "{v}");
    v
}

#[test]
fn batch_means_that_no_series_produces_are_refused() {
    let good = batch_means();
    let back: BatchMeans = serde_json::from_value(good.clone()).unwrap();
    assert_eq!(back.count(), 20);
    let edit = |path: &[&str], x: Value| {
        let mut v = good.clone();
        let mut at = &mut v;
        for p in path {
            at = match p.parse::<usize>() {
                Ok(i) => &mut at[i],
                Err(_) => &mut at[*p],
            };
        }
        *at = x;
        v
    };
    refused::<BatchMeans>(edit(&["base"], json!(0)), &["base 0"]);
    refused::<BatchMeans>(edit(&["partial_count"], json!(3)), &["partial batch of 3"]);
    refused::<BatchMeans>(edit(&["count"], json!(21)), &["21 values", "expected 0"]);
    refused::<BatchMeans>(edit(&["partial_sum"], json!("NaN")), &["partial sum NaN"]);
    refused::<BatchMeans>(edit(&["partial_sum"], json!("-inf")), &["partial sum -inf"]);
    let mut bad = good.clone();
    bad["segments"].as_array_mut().unwrap().pop();
    refused::<BatchMeans>(bad, &["3 segments", "expected 4"]);
    refused::<BatchMeans>(
        edit(&["segments", "3", "values", "count"], json!(7)),
        &["segment 3 holds 7 values"],
    );
    let mut bad = good.clone();
    bad["segments"][3]["levels"].as_array_mut().unwrap().pop();
    bad["segments"][3]["pending"].as_array_mut().unwrap().pop();
    refused::<BatchMeans>(bad, &["segment 3 has 1 levels", "expected 2"]);
    let mut bad = good.clone();
    bad["segments"][3]["pending"].as_array_mut().unwrap().pop();
    refused::<BatchMeans>(bad, &["1 pending blocks for 2 levels"]);
    refused::<BatchMeans>(
        edit(&["segments", "3", "pending", "1"], Value::Null),
        &["level 1 holds 1 blocks but none pending"],
    );
    refused::<BatchMeans>(
        edit(&["segments", "3", "pending", "0"], json!(1.0)),
        &["level 0 holds 2 blocks but one pending"],
    );
    let mut bad = good.clone();
    bad["segments"][3]["levels"][1] = json!({"count": 0, "mean": 0.0, "m2": 0.0});
    bad["segments"][3]["pending"][1] = Value::Null;
    refused::<BatchMeans>(bad, &["level 1 holds no blocks"]);
    let mut bad = good.clone();
    bad["segments"][3]["levels"][0]["count"] = json!(4);
    refused::<BatchMeans>(bad, &["level 1 holds 1 blocks, level 0 4 (expected 2)"]);
    refused::<BatchMeans>(
        edit(&["segments", "3", "values", "count"], json!(1)),
        &["2 base batches of 1 values"],
    );
    refused::<BatchMeans>(
        edit(&["segments", "1", "levels", "0", "count"], json!(3)),
        &["segment 1 holds 3 base batches (expected 1)"],
    );
    refused::<BatchMeans>(
        edit(&["segments", "2", "levels", "0", "mean"], json!("NaN")),
        &["segment 2", "not finite"],
    );
    refused::<BatchMeans>(
        edit(&["segments", "3", "pending", "1"], json!("inf")),
        &["segment 3", "not finite"],
    );
    // No partial batch: its sum is 0.
    let mut b = BatchMeans::with_base(4);
    (0..20).for_each(|i| b.add(f64::from(i)));
    let mut bad = serde_json::to_value(&b).unwrap();
    bad["partial_sum"] = json!(1.0);
    refused::<BatchMeans>(bad, &["partial sum 1 of no values"]);
    // Huge finite values may overflow the sums: those still load.
    let mut b = BatchMeans::with_base(2);
    [f64::MAX, f64::MAX, 1.0, f64::MAX, f64::MAX]
        .into_iter()
        .for_each(|x| b.add(x));
    // (NaN third moments: `round_trip` compares the text.)
    assert_eq!(round_trip(&b).count(), 5);
    // -MAX then MAX overflow the running mean to inf and m2 to -inf: that loads too.
    let mut m = Moments::new();
    [-f64::MAX, f64::MAX].into_iter().for_each(|x| m.add(x));
    assert_eq!(m.mean(), f64::INFINITY);
    assert_eq!(round_trip(&m).mean(), f64::INFINITY);
    let mut b = BatchMeans::new();
    [-f64::MAX, f64::MAX, 1.0]
        .into_iter()
        .for_each(|x| b.add(x));
    round_trip(&b);
}

#[test]
fn loaded_accumulators_never_panic_or_wrap_when_fed() {
    // Moments at count = u64::MAX wrapped on main (a panic with overflow checks).
    let mut m: Moments =
        serde_json::from_value(json!({"count": u64::MAX, "mean": 2.0, "m2": 1.0})).unwrap();
    m.add(4.0);
    assert_eq!(m.count(), u64::MAX);
    assert!(m.mean().is_finite());
    // A SlipStats whose last event lies beyond the process feeding it (on main: an
    // overflow panic, or a huge interval).
    let mut one = BatchMeans::new();
    one.add(1.0);
    let mut s: SlipStats = serde_json::from_value(json!({
        "heights": {"counts": [0, 1], "total": 1},
        "height_series": one,
        "intervals": {"counts": [], "total": 0},
        "interval_series": BatchMeans::new(),
        "last": 1_000_000_000_000_000u64
    }))
    .unwrap();
    s.on_slip_event_end(&SlipEvent {
        height: 2,
        t: 10,
        k_before: 3,
        reached_zero: false,
    });
    assert_eq!(s.events(), 2);
    assert_eq!(s.intervals().total(), 0);
    let mut t: Transitions =
        serde_json::from_value(json!({"counts": [[u64::MAX - 1, 0], [0, 0]]})).unwrap();
    let step = Step {
        phase: Phase::Stick,
        tested: true,
        previous: Some(Phase::Stick),
        k: 2,
        t: 2,
        force: 2.0,
        time: 2.0,
        returned_to_zero: false,
        ended_slip_event: None,
        return_time: None,
    };
    t.on_stick(&step);
    t.on_stick(&step);
    assert_eq!(t.count(Phase::Stick, Phase::Stick), u64::MAX);
    assert!(t.q_s().value.is_finite());
}

// -------------------------------------- the round trip of every serialized type

/// Serializes, reads back, serializes again: the same text (exact for every value,
/// NaN included), and the value read back is returned.
fn round_trip<T: Serialize + DeserializeOwned>(x: &T) -> T {
    let a = serde_json::to_string(x).unwrap();
    let back: T =
        serde_json::from_str(&a).unwrap_or_else(|e| panic!("{a} does not read back: {e}"));
    let b = serde_json::to_string(&back).unwrap();
    assert_eq!(a, b);
    back
}

fn same_f64(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(-f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(5e-324),
        1 => Just(-5e-324),
        1 => Just(f64::MIN_POSITIVE / 3.0),
        1 => Just(f64::MAX),
        1 => Just(f64::MIN),
        1 => Just(f64::EPSILON),
    ]
}

fn any_u64() -> impl Strategy<Value = u64> {
    prop_oneof![
        3 => any::<u64>(),
        1 => Just(0),
        1 => Just(1),
        1 => Just(u64::MAX),
        1 => Just(u64::MAX - 1),
        1 => Just(1 << 53),
        1 => Just((1 << 53) + 1),
    ]
}

fn unit() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => 0.0..=1.0f64,
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(1.0),
        1 => Just(5e-324),
        1 => Just(1.0 - f64::EPSILON / 2.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 400,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5a7e_0010),
        ..ProptestConfig::default()
    })]

    #[test]
    fn plain_values_round_trip(
        a in any_f64(), b in any_f64(), xs in proptest::collection::vec(any_f64(), 0..6),
        k in any_u64(), t in any_u64(), h in any_u64(), tested in any::<bool>(),
        ys in proptest::collection::vec(any_f64(), 0..40),
    ) {
        // Streaming batch means fed NaN, +-inf, 0, -0, subnormals and extremes, in
        // several segments and with a partial batch: the same text back, the same
        // estimate, and the same state after one more value.
        let mut bm = BatchMeans::with_base(1 + h % 3);
        let mut sf = StickFraction::new(1 + k % 3).unwrap();
        for &y in &ys {
            bm.add(y);
            sf.record(if y > 0.0 { Phase::Stick } else { Phase::Slip });
        }
        let mut back = round_trip(&bm);
        let (e, eb) = (bm.estimate(), back.estimate());
        prop_assert!(same_f64(e.value, eb.value) && same_f64(e.std_error, eb.std_error));
        prop_assert_eq!(e.reliability, eb.reliability);
        prop_assert_eq!(back.count(), bm.count());
        let mut more = bm.clone();
        more.add(a);
        back.add(a);
        prop_assert_eq!(serde_json::to_string(&back).unwrap(), serde_json::to_string(&more).unwrap());
        let sf_back = round_trip(&sf);
        prop_assert_eq!(&sf_back, &sf);
        prop_assert_eq!(sf_back.estimate(), sf.estimate());
        let mut slips = SlipStats::new();
        let mut times = [k, t, h];
        times.sort_unstable();
        for (i, &time) in times.iter().enumerate() {
            let height = [h, t, k][i].max(1);
            slips.on_slip_event_end(&SlipEvent { height, t: time, k_before: k, reached_zero: tested });
        }
        let slips_back = round_trip(&slips);
        prop_assert_eq!(&slips_back, &slips);
        let saved = Estimate::new(a, b).with_effective_samples(xs.first().copied().unwrap_or(f64::NAN));
        let e = round_trip(&saved);
        prop_assert!(same_f64(e.value, a) && same_f64(e.std_error, b));
        prop_assert!(same_f64(e.effective_samples, saved.effective_samples));
        prop_assert_eq!(e.reliability, saved.reliability);
        let mut m = Moments::new();
        for &x in &xs { m.add(x); }
        let back = round_trip(&m);
        prop_assert_eq!(back.count(), m.count());
        prop_assert!(same_f64(back.mean(), m.mean()) && same_f64(back.variance(), m.variance()));
        let step = Step {
            phase: if tested { Phase::Slip } else { Phase::Stick },
            tested,
            previous: tested.then_some(Phase::Stick),
            k, t, force: a, time: b,
            returned_to_zero: tested,
            ended_slip_event: Some(SlipEvent { height: h, t, k_before: k, reached_zero: tested }),
            return_time: Some(h),
        };
        let s = round_trip(&step);
        prop_assert!(same_f64(s.force, a) && same_f64(s.time, b));
        prop_assert_eq!((s.k, s.t, s.ended_slip_event, s.return_time), (k, t, step.ended_slip_event, Some(h)));
        prop_assert_eq!(round_trip(&Return { t, tau: h }), Return { t, tau: h });
        prop_assert_eq!(round_trip(&Bin { lower: k, upper: t, count: h }), Bin { lower: k, upper: t, count: h });
        let mut hist = Histogram::new();
        for v in [k, t, h, u64::MAX, 0] { hist.add(v); }
        prop_assert_eq!(round_trip(&hist), hist);
        if k < t {
            let s = Shard::new(k, t).unwrap();
            prop_assert_eq!(round_trip(&s), s);
        }
        for side in [Side::Left, Side::Right] { prop_assert_eq!(round_trip(&side), side); }
        for d in [Drawing::Eager, Drawing::Lazy] { prop_assert_eq!(round_trip(&d), d); }
        for stepping in [None, Some(Stepping::Dense), Some(Stepping::Sparse)] {
            let run = ChainRun { burn_in: k, steps: t, batch: h, stepping };
            prop_assert_eq!(round_trip(&run), run);
        }
        let pr = ProcessRun { t_end: t, replicas: h as usize };
        prop_assert_eq!(round_trip(&pr), pr);
        // The analysis results, with undefined errors and infinite variances.
        let est = Estimate::new(a, b);
        let dp = round_trip(&DriftPoint { alpha: a, stick_fraction: est, steps: k });
        prop_assert!(same_f64(dp.alpha, a) && same_f64(dp.stick_fraction.std_error, b));
        let mf = round_trip(&MeanFieldPoint { alpha: b, p_s: est, q_s: est });
        prop_assert!(same_f64(mf.q_s.value, a) && same_f64(mf.alpha, b));
        let fit = LinearFit {
            intercept: a, slope: b, var_intercept: a, var_slope: b, covariance: a, chi2: b,
            dof: h as usize,
        };
        let pt = Point { x: a, y: b, sigma: a };
        let ce = round_trip(&CriticalEstimate { alpha_c: est, fit, points: vec![pt; xs.len()] });
        prop_assert!(same_f64(ce.fit.chi2, b) && same_f64(ce.fit.covariance, a));
        prop_assert_eq!(ce.points.len(), xs.len());
        // Fingerprints, with points that are not finite.
        let fp = Fingerprint::new(&xs, k, &(t, h)).unwrap();
        prop_assert_eq!(round_trip(&fp), fp);
    }

    #[test]
    fn model_state_round_trips(
        l in 1usize..12, hh in 1usize..12, rc in prop_oneof![Just(0.0), Just(5e-324), Just(1.0), Just(f64::INFINITY), 0.0..2.0f64],
        alpha in unit(), p in unit(), q in unit(), mu in unit(),
        df in prop_oneof![Just(arching::params::MIN_STEP), Just(arching::params::MAX_STEP), 0.5..2.0f64],
        dt in prop_oneof![Just(arching::params::MIN_STEP), Just(arching::params::MAX_STEP), 0.5..2.0f64],
        seed in any::<u64>(), steps in 0u64..300, lazy in any::<bool>(),
    ) {
        let params = Params::builder().with_half_width(l).with_height(hh).with_threshold(rc)
            .with_alpha(alpha).with_noise(p).with_force_step(df).with_time_step(dt).build().unwrap();
        let back = round_trip(&params);
        prop_assert_eq!(back, params);
        prop_assert_eq!(params.threshold().to_bits(), back.threshold().to_bits());
        let c = ConstantQ::new(q).unwrap();
        prop_assert_eq!(round_trip(&c).value().to_bits(), q.to_bits());
        let f = FrictionWall::new(mu).unwrap();
        prop_assert_eq!(round_trip(&f).mu().to_bits(), mu.to_bits());
        prop_assert_eq!(round_trip(&UniformQ), UniformQ);
        prop_assert_eq!(round_trip(&AnchoringWall), AnchoringWall);
        prop_assert_eq!(round_trip(&ReflectingWall), ReflectingWall);
        prop_assert_eq!(round_trip(&PeriodicSides), PeriodicSides);
        // A process run for a while (lazily drawn rows included), and what it observed.
        let drawing = if lazy { Drawing::Lazy } else { Drawing::Eager };
        let mut process = StickSlipProcess::new(params, seed).unwrap().with_drawing(drawing);
        let mut obs = Observables::new().with_trace(1 + seed % 3).unwrap().with_batch(1 + seed % 5).unwrap();
        process.run_steps(steps, &mut obs).unwrap();
        let mut resumed: StickSlipProcess = round_trip(&process);
        prop_assert_eq!(resumed.lattice(), process.lattice());
        prop_assert_eq!((resumed.k(), resumed.t()), (process.k(), process.t()));
        prop_assert!(resumed.force().is_finite() && resumed.time().is_finite());
        let obs_back: Observables = round_trip(&obs);
        prop_assert_eq!(&obs_back.returns, &obs.returns);
        prop_assert_eq!(&obs_back.slips, &obs.slips);
        prop_assert_eq!(obs_back.transitions, obs.transitions);
        prop_assert_eq!(obs_back.trace.as_ref(), obs.trace.as_ref());
        for _ in 0..20 {
            prop_assert_eq!(resumed.step().unwrap(), process.step().unwrap());
        }
        // A process point (one replica: an undefined slope error).
        let pp = measure_process(&params, &ProcessRun { t_end: 1 + steps, replicas: 1 }, seed).unwrap();
        let pp_back = round_trip(&pp);
        prop_assert_eq!(&pp_back.returns, &pp.returns);
        prop_assert!(pp_back.slope.std_error.is_nan() && same_f64(pp_back.slope.value, pp.slope.value));
        // A lattice with constant q (ties) and its law.
        let mut rng = DefaultRng::seed_from_u64(seed);
        let lattice = Lattice::new(&params, c, &mut rng).unwrap();
        prop_assert_eq!(round_trip(&lattice), lattice);
        prop_assert_eq!(round_trip(process.rng()), process.rng().clone());
    }
}
