//! Sharded and resumable sweeps: merged shards equal one unsharded run, on any number of
//! threads; an interrupted run resumes without redoing or losing points.
#![cfg(feature = "parallel")]

#[cfg(feature = "serde")]
use std::sync::atomic::{AtomicUsize, Ordering};

#[cfg(feature = "serde")]
use arching::analysis::shard::SavedSweep;
use arching::analysis::shard::{self, Shard};
use arching::analysis::sweep;
use arching::{ConfigurationChain, Error, Params, Phase, Result};

/// A cheap but real measurement: the stick fraction of a short configuration chain.
fn measure(_index: u64, &alpha: &f64, seed: u64) -> Result<(u64, f64)> {
    let params = Params::builder()
        .with_half_width(6)
        .with_alpha(alpha)
        .with_noise(0.1)
        .build()?;
    let mut chain = ConfigurationChain::new(params, seed)?;
    let mut sticks = 0u64;
    for _ in 0..300 {
        sticks += u64::from(chain.step()? == Phase::Stick);
    }
    // An f64 with a full mantissa, to check that saved floats read back bit for bit.
    Ok((sticks, (sticks as f64 + 0.1) / 3.0))
}

fn alphas() -> Vec<f64> {
    (0..23).map(|i| 0.3 + 0.03 * f64::from(i)).collect()
}

const BASE_SEED: u64 = 20_261_213;

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn merged_shards_equal_one_run_on_any_thread_count() {
    let points = alphas();
    let whole = sweep::run(&points, BASE_SEED, measure).unwrap();
    for threads in [1, 2, 4] {
        for count in [1u64, 2, 3, 7, 40] {
            let mut merged: Vec<(u64, (u64, f64))> = in_pool(threads, || {
                (0..count)
                    .flat_map(|i| {
                        shard::run_shard(&points, BASE_SEED, Shard::new(i, count).unwrap(), measure)
                            .unwrap()
                    })
                    .collect()
            });
            merged.sort_by_key(|(i, _)| *i);
            let indices: Vec<u64> = merged.iter().map(|(i, _)| *i).collect();
            assert_eq!(indices, (0..points.len() as u64).collect::<Vec<_>>());
            let values: Vec<(u64, f64)> = merged.into_iter().map(|(_, v)| v).collect();
            assert_eq!(values, whole, "{count} shards on {threads} threads");
        }
    }
}

#[test]
fn shard_specs() {
    assert_eq!("2/5".parse::<Shard>().unwrap(), Shard::new(2, 5).unwrap());
    assert_eq!(Shard::new(2, 5).unwrap().to_string(), "2/5");
    for bad in ["5/5", "1/0"] {
        assert!(
            matches!(bad.parse::<Shard>(), Err(Error::Shard { .. })),
            "{bad}"
        );
    }
    // Text that is not a specification says so, quoting it (it was "shard 0/0").
    for bad in ["x/2", "3", "-1/4", "", "1/2/3"] {
        let err = bad.parse::<Shard>().unwrap_err();
        assert!(
            matches!(err, Error::ShardSpec { ref spec } if spec == bad),
            "{bad}"
        );
        assert!(err.to_string().contains(&format!("{bad:?}")), "{err}");
    }
    assert!(matches!(
        Shard::new(4, 4),
        Err(Error::Shard { index: 4, count: 4 })
    ));
    assert_eq!(Shard::WHOLE.indices(3).collect::<Vec<_>>(), vec![0, 1, 2]);
    assert_eq!(Shard::new(0, u64::MAX).unwrap().indices(5).count(), 1);
}

#[cfg(feature = "serde")]
mod saved {
    use super::*;
    use std::fs;
    use std::io::Write;
    use std::path::PathBuf;

    fn temp(name: &str) -> PathBuf {
        let p = std::env::temp_dir().join(format!("arching-{}-{name}.jsonl", std::process::id()));
        let _ = fs::remove_file(&p);
        p
    }

    #[test]
    fn interrupted_run_resumes_without_redoing_points() {
        let points = alphas();
        let whole = sweep::run(&points, BASE_SEED, measure).unwrap();
        let shard = Shard::new(1, 2).unwrap();
        let sweep = SavedSweep::new(&points, BASE_SEED, &"300 chain steps").unwrap();
        let path = temp("resume");
        // First attempt: point 13 fails (as if its process were killed).
        let calls = AtomicUsize::new(0);
        let first = in_pool(1, || {
            shard::run_resumable(&sweep, shard, &path, |i, p, s| {
                calls.fetch_add(1, Ordering::Relaxed);
                if i == 13 {
                    return Err(Error::Setting {
                        name: "simulated interruption",
                        value: i,
                        allowed: "",
                    });
                }
                measure(i, p, s)
            })
        });
        assert!(first.is_err());
        let saved_lines = fs::read_to_string(&path).unwrap().lines().count();
        // Every point of the shard but the failed one was measured and saved, after the
        // header line.
        assert_eq!(calls.load(Ordering::Relaxed), 11);
        assert_eq!(saved_lines, 1 + 10);
        // A write cut off mid-line by the interruption.
        fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .unwrap()
            .write_all(br#"{"index":15,"se"#)
            .unwrap();
        // Second attempt: finishes, measuring only what was missing.
        let calls = AtomicUsize::new(0);
        let resumed = in_pool(2, || {
            shard::run_resumable(&sweep, shard, &path, |i, p, s| {
                calls.fetch_add(1, Ordering::Relaxed);
                measure(i, p, s)
            })
        })
        .unwrap();
        assert_eq!(
            calls.load(Ordering::Relaxed),
            1,
            "only point 13 is measured again"
        );
        let expect: Vec<(u64, (u64, f64))> = shard
            .indices(points.len() as u64)
            .map(|i| (i, whole[i as usize]))
            .collect();
        assert_eq!(resumed, expect);
        // Third attempt: nothing left to do.
        let again = shard::run_resumable(&sweep, shard, &path, |_, _, _| -> Result<(u64, f64)> {
            panic!("no point should be measured again")
        })
        .unwrap();
        assert_eq!(again, expect);
        fs::remove_file(&path).unwrap();
    }

    #[test]
    fn merged_files_equal_one_run() {
        let points = alphas();
        let whole = sweep::run(&points, BASE_SEED, measure).unwrap();
        let sweep = SavedSweep::new(&points, BASE_SEED, &"300 chain steps").unwrap();
        let paths: Vec<PathBuf> = (0..3).map(|i| temp(&format!("merge-{i}"))).collect();
        for (i, path) in paths.iter().enumerate() {
            shard::run_resumable(&sweep, Shard::new(i as u64, 3).unwrap(), path, measure).unwrap();
        }
        let refs: Vec<&std::path::Path> = paths.iter().map(PathBuf::as_path).collect();
        let merged: Vec<(u64, f64)> = shard::merge(sweep.fingerprint(), &refs).unwrap();
        assert_eq!(merged, whole);
        // A missing shard and another sweep's seed are refused; a file given twice holds
        // the same results twice, which is accepted.
        assert!(shard::merge::<(u64, f64)>(sweep.fingerprint(), &refs[..2]).is_err());
        let twice = [refs[0], refs[1], refs[2], refs[0]];
        assert_eq!(
            shard::merge::<(u64, f64)>(sweep.fingerprint(), &twice).unwrap(),
            whole
        );
        let other = SavedSweep::new(&points, BASE_SEED + 1, &"300 chain steps").unwrap();
        assert!(matches!(
            shard::merge::<(u64, f64)>(other.fingerprint(), &refs),
            Err(Error::OtherSweep { .. })
        ));
        // Resuming shard 0 from shard 1's file is refused (points outside the shard).
        assert!(
            shard::run_resumable(&sweep, Shard::new(0, 3).unwrap(), &paths[1], measure).is_err()
        );
        for p in &paths {
            fs::remove_file(p).unwrap();
        }
    }

    #[test]
    fn corrupt_file_is_an_error_not_a_panic() {
        let points = alphas();
        let path = temp("corrupt");
        fs::write(&path, "not json\n").unwrap();
        let sweep = SavedSweep::new(&points, BASE_SEED, &()).unwrap();
        let err = shard::run_resumable(&sweep, Shard::WHOLE, &path, measure).unwrap_err();
        assert!(matches!(err, Error::SavedResults { line: 1, .. }), "{err}");
        fs::remove_file(&path).unwrap();
    }
}
