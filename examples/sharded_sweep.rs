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
//! cargo run --release --features serde --example sharded_sweep -- --shard 0/4 --out output/shard-0.jsonl
//! ... (shards 1/4, 2/4, 3/4, in any order, anywhere)
//! cargo run --release --features serde --example sharded_sweep -- --merge output/shard-*.jsonl
//! ```
//!
//! Options: `--points N` (default 24), `--steps S` chain steps per point (default
//! 200,000), `--seed B` base seed (default 1998), `--stepping dense|sparse` to force a
//! stepping mode (default: the one the parameters choose). Use the same values for every shard
//! and for the merge: every results file starts with the sweep's fingerprint (points,
//! parameters, run settings, base seed, random stream), and a file of another sweep is
//! refused with a message saying what differs. The merge prints the sweep's parameters
//! above its table. `docs/sharded_sweep.sh` is a sample SLURM array job.

use std::error::Error as StdError;
use std::path::PathBuf;

use arching::analysis::critical::{ChainRun, stick_fraction};
use arching::analysis::shard::{self, SavedSweep, Shard};
use arching::{Estimate, Params, Stepping};

/// One saved point: `(alpha, pi_J with its standard error, steps)`. (`Estimate` saves
/// an undefined standard error as "NaN" and reads it back.)
type Saved = (f64, Estimate, u64);

struct Args {
    shard: Shard,
    out: Option<PathBuf>,
    merge: Vec<PathBuf>,
    points: usize,
    steps: u64,
    seed: u64,
    stepping: Option<Stepping>,
}

fn parse_args() -> Result<Args, Box<dyn StdError>> {
    use lexopt::prelude::*;
    let mut args = Args {
        shard: Shard::WHOLE,
        out: None,
        merge: Vec::new(),
        points: 24,
        steps: 200_000,
        seed: 1998,
        stepping: None,
    };
    let mut parser = lexopt::Parser::from_env();
    while let Some(arg) = parser.next()? {
        match arg {
            Long("shard") => args.shard = parser.value()?.parse()?,
            Long("out") => args.out = Some(PathBuf::from(parser.value()?)),
            Long("points") => args.points = parser.value()?.parse()?,
            Long("steps") => args.steps = parser.value()?.parse()?,
            Long("seed") => args.seed = parser.value()?.parse()?,
            Long("stepping") => {
                args.stepping = match parser.value()?.to_str() {
                    Some("dense") => Some(Stepping::Dense),
                    Some("sparse") => Some(Stepping::Sparse),
                    other => {
                        return Err(format!("--stepping {other:?}: allowed dense or sparse").into());
                    }
                }
            }
            // `--merge FILE...`: every file up to the next option.
            Long("merge") => args.merge.extend(parser.values()?.map(PathBuf::from)),
            Short('h') | Long("help") => {
                println!(
                    "sharded_sweep --shard I/N --out FILE | --merge FILE... [--points N] [--steps S] [--seed B] [--stepping dense|sparse]"
                );
                std::process::exit(0);
            }
            _ => return Err(arg.unexpected().into()),
        }
    }
    Ok(args)
}

fn alphas(points: usize) -> Vec<f64> {
    (0..points)
        .map(|j| 0.80 + 0.08 * j as f64 / (points.max(2) - 1) as f64)
        .collect()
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
        ..ChainRun::for_noise(base.noise(), args.steps)
    };
    // Everything the numbers depend on goes into the results files' fingerprint.
    let sweep = SavedSweep::new(&points, args.seed, &(base, run))?;
    if !args.merge.is_empty() {
        let paths: Vec<&std::path::Path> = args.merge.iter().map(PathBuf::as_path).collect();
        let merged: Vec<Saved> = shard::merge(sweep.fingerprint(), &paths)?;
        println!(
            "# {}",
            sweep.fingerprint().to_string().replace('\n', "\n# ")
        );
        println!("alpha,pi_J,std_error,steps");
        for (alpha, pi, steps) in merged {
            println!("{alpha:.4},{:.6},{:.6},{steps}", pi.value, pi.std_error);
        }
        return Ok(());
    }
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from(format!("output/shard-{}.jsonl", args.shard.index())));
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let results = shard::run_resumable(&sweep, args.shard, &out, |_, &alpha, seed| {
        let params = base.to_builder().with_alpha(alpha).build()?;
        let point = stick_fraction(&params, &run, seed)?;
        Ok::<Saved, arching::Error>((alpha, point.stick_fraction, point.steps))
    })?;
    println!(
        "shard {}: {} points done, saved in {}",
        args.shard,
        results.len(),
        out.display()
    );
    Ok(())
}
