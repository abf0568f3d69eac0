//! A sweep spread over many processes: the stick fraction `pi_J(alpha)` of the
//! configuration chain on a grid of `alpha`, run shard by shard, resumable, and merged.
//!
//! Each shard is an independent process (a SLURM array task, a GNU parallel job, or a
//! terminal of your own); every finished point is appended to the shard's JSON-lines
//! file at once, so a killed shard restarted with the same arguments redoes nothing that
//! was saved. Merging checks that all points are there exactly once and prints the table,
//! identical to what one unsharded run on any number of threads prints.
//!
//! ```text
//! cargo run --release --features serde --example sharded_sweep -- --shard 0/4
//! ... (shards 1/4, 2/4, 3/4, in any order, anywhere)
//! cargo run --release --features serde --example sharded_sweep -- --merge
//! ```
//!
//! Without `--out`, shard `i/n` writes `output/sweep-<hash>-shard-<i>-of-<n>.jsonl`,
//! where `<hash>` is the sweep's hash (`Fingerprint::digest`): two sweeps, or two
//! shards, or a shard and an unsharded run, never write one file. `--merge` alone
//! merges this sweep's files in `output/`; `--merge FILE...` merges the files named.
//! `--merge` takes neither `--shard` nor `--out` (it reads every shard, and prints the
//! table), and says so rather than ignore them.
//!
//! Options: `--points N` (default 24), `--steps S` chain steps per point (default
//! 200,000; at least 2), `--seed B` base seed (default 1998), `--stepping dense|sparse`
//! to force a stepping mode (default: the one the parameters choose). Use the same values
//! for every shard and for the merge: every results file starts with the sweep's
//! fingerprint (points, parameters, run settings, base seed, random stream) and every
//! result line carries the sweep's hash and its own `alpha`, so a file or a line of
//! another sweep is refused with a message saying where it is and what differs. The
//! merge prints the sweep's parameters above its table, and "not enough samples: ..."
//! (the estimate's reason) in place of a standard error the estimate cannot vouch for.
//! `docs/sharded_sweep.sh` is a sample SLURM array job.
//!
//! Measured on a 2-core machine (AMD EPYC) shared with other work (load average about
//! 2.4), 2026-12-21: the default sweep (24 points of 200,000 steps) took about 12 s of
//! wall time in one piece, each of three shards run one after another 2 to 6 s, the
//! merge under 0.1 s.

use std::error::Error as StdError;
use std::path::{Path, PathBuf};

use arching::analysis::critical::{ChainRun, stick_fraction};
use arching::analysis::shard::{self, Fingerprint, SavedSweep, Shard};
use arching::{Estimate, Params, Stepping};

/// One saved point: `(alpha, pi_J with its standard error, steps)`. (`Estimate` saves
/// an undefined standard error as "NaN" and reads it back.)
type Saved = (f64, Estimate, u64);

/// Where the results files go without `--out`, and where `--merge` alone looks.
const OUTPUT: &str = "output";

struct Args {
    shard: Option<Shard>,
    out: Option<PathBuf>,
    /// `Some` with `--merge`: the files named (none: this sweep's files in `output/`).
    merge: Option<Vec<PathBuf>>,
    points: usize,
    steps: u64,
    seed: u64,
    stepping: Option<Stepping>,
}

/// The value of option `name`, parsed, or an error naming the option and the value.
fn value<T>(parser: &mut lexopt::Parser, name: &str) -> Result<T, Box<dyn StdError>>
where
    T: std::str::FromStr,
    T::Err: std::fmt::Display,
{
    let raw = parser.value()?;
    let text = raw.to_string_lossy();
    text.parse()
        .map_err(|e| format!("--{name} {text:?}: {e}").into())
}

fn parse_args() -> Result<Args, Box<dyn StdError>> {
    use lexopt::prelude::*;
    let mut args = Args {
        shard: None,
        out: None,
        merge: None,
        points: 24,
        steps: 200_000,
        seed: 1998,
        stepping: None,
    };
    let mut parser = lexopt::Parser::from_env();
    while let Some(arg) = parser.next()? {
        match arg {
            Long("shard") => args.shard = Some(value(&mut parser, "shard")?),
            Long("out") => args.out = Some(PathBuf::from(parser.value()?)),
            Long("points") => args.points = value(&mut parser, "points")?,
            Long("steps") => args.steps = value(&mut parser, "steps")?,
            Long("seed") => args.seed = value(&mut parser, "seed")?,
            Long("stepping") => {
                let text: String = value(&mut parser, "stepping")?;
                args.stepping = match text.as_str() {
                    "dense" => Some(Stepping::Dense),
                    "sparse" => Some(Stepping::Sparse),
                    other => {
                        return Err(format!("--stepping {other:?}: allowed dense or sparse").into());
                    }
                }
            }
            // `--merge [FILE...]`: every file up to the next option; none: this sweep's
            // files in `output/`.
            Long("merge") => {
                let files: Vec<PathBuf> = match parser.values() {
                    Ok(values) => values.map(PathBuf::from).collect(),
                    Err(_) => Vec::new(),
                };
                args.merge.get_or_insert_with(Vec::new).extend(files);
            }
            Short('h') | Long("help") => {
                println!(
                    "sharded_sweep [--shard I/N] [--out FILE] | --merge [FILE...]   [--points N] [--steps S] [--seed B] [--stepping dense|sparse]"
                );
                std::process::exit(0);
            }
            _ => return Err(arg.unexpected().into()),
        }
    }
    if args.merge.is_some() {
        if let Some(shard) = args.shard {
            return Err(format!(
                "--merge does not take --shard (here {shard}): it merges the files of every \
                 shard; leave --shard out"
            )
            .into());
        }
        if let Some(out) = &args.out {
            return Err(format!(
                "--merge does not take --out (here {}): it prints the merged table; name the \
                 files to merge after --merge",
                out.display()
            )
            .into());
        }
    }
    if args.points == 0 {
        return Err("--points 0: a sweep needs points; allowed --points >= 1".into());
    }
    Ok(args)
}

fn alphas(points: usize) -> Vec<f64> {
    (0..points)
        .map(|j| 0.80 + 0.08 * j as f64 / (points.max(2) - 1) as f64)
        .collect()
}

/// The chain run of `--steps steps` at noise `p`, or an error with the numbers compared:
/// a run needs at least two batches.
fn chain_run(p: f64, steps: u64) -> Result<ChainRun, Box<dyn StdError>> {
    let run = ChainRun::for_noise(p, steps);
    if steps / 2 >= run.batch {
        return Ok(run);
    }
    let least = (1..=u64::MAX)
        .find(|&s| s / 2 >= ChainRun::for_noise(p, s).batch)
        .unwrap_or(u64::MAX);
    let count = |n: u64, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    Err(format!(
        "--steps {steps}: a chain run needs at least 2 batches, but at noise p = {p} a run of \
         {} has batches of {} (max(1000, 50 / p) steps, capped at steps / 20), which makes {}; \
         allowed --steps >= {least}",
        count(steps, "step", "steps"),
        count(run.batch, "step", "steps"),
        count(steps / run.batch, "batch", "batches"),
    )
    .into())
}

/// This sweep's results files in `dir` (the default names of its shards).
fn default_files(dir: &Path, sweep: &Fingerprint) -> Result<Vec<PathBuf>, Box<dyn StdError>> {
    let whole = sweep.file_name(Shard::WHOLE);
    // `sweep-<hash>-shard-`: the names of every shard of this sweep begin so.
    let prefix = whole.strip_suffix("0-of-1.jsonl").unwrap_or(&whole);
    let mut files: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with(prefix) && n.ends_with(".jsonl"))
            })
            .collect(),
        Err(_) => Vec::new(),
    };
    if files.is_empty() {
        return Err(format!(
            "--merge: no results files of this sweep ({prefix}*.jsonl) in {}/: run its shards \
             first (with these --points, --steps, --seed and --stepping), or name the files \
             after --merge",
            dir.display()
        )
        .into());
    }
    files.sort();
    Ok(files)
}

/// Prints an error with `Display` (not `Debug`) and exits with code 1.
fn main() -> std::process::ExitCode {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        return std::process::ExitCode::FAILURE;
    }
    std::process::ExitCode::SUCCESS
}

fn run() -> Result<(), Box<dyn StdError>> {
    let args = parse_args()?;
    let points = alphas(args.points);
    let base = Params::default();
    let run = ChainRun {
        stepping: args.stepping,
        ..chain_run(base.noise(), args.steps)?
    };
    // Everything the numbers depend on goes into the results files' fingerprint.
    let sweep = SavedSweep::new(&points, args.seed, &(base, run))?;
    if let Some(files) = &args.merge {
        let files = if files.is_empty() {
            default_files(Path::new(OUTPUT), sweep.fingerprint())?
        } else {
            files.clone()
        };
        let paths: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
        let merged: Vec<Saved> = shard::merge(sweep.fingerprint(), &paths)?;
        println!(
            "# {}",
            sweep.fingerprint().to_string().replace('\n', "\n# ")
        );
        println!("alpha,pi_J,std_error,steps");
        for (alpha, pi, steps) in merged {
            // An estimate without a reliable error bar says why, as its `Display` does.
            let error = if pi.is_reliable() {
                format!("{:.6}", pi.std_error)
            } else {
                format!("\"{}\"", pi.reliability)
            };
            println!("{alpha:.4},{:.6},{error},{steps}", pi.value);
        }
        return Ok(());
    }
    let shard = args.shard.unwrap_or(Shard::WHOLE);
    let out = args
        .out
        .unwrap_or_else(|| Path::new(OUTPUT).join(sweep.fingerprint().file_name(shard)));
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let results = shard::run_resumable(&sweep, shard, &out, |_, &alpha, seed| {
        let params = base.to_builder().with_alpha(alpha).build()?;
        let point = stick_fraction(&params, &run, seed)?;
        Ok::<Saved, arching::Error>((alpha, point.stick_fraction, point.steps))
    })?;
    println!(
        "shard {shard}: {} points done, saved in {}",
        results.len(),
        out.display()
    );
    Ok(())
}
