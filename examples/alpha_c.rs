//! What is `alpha_c` for my parameters, and how long does it take to get it to a given
//! error?
//!
//! Runs `arching::analysis::alpha_c` once per target error with a progress bar
//! (indicatif, driven by the search's progress callback) and prints a table of the
//! target, the estimate, its error, the chain steps and the wall time: the table of
//! BENCHMARKS.md ("alpha_c in one call").
//!
//! ```text
//! cargo run --release --example alpha_c                            # the paper's point, +-0.0005
//! cargo run --release --example alpha_c -- --target 0.002,0.001,0.0005 --seeds 3
//! cargo run --release --example alpha_c -- -L 20 -b 3 --rc 0.5 -p 0.1 --budget 10
//! ```
//!
//! Options: `-L` half-width (30), `-b` aspect ratio (1), `--rc` slip threshold (0.5),
//! `-p` noise (0.01), `--target` comma-separated target errors (0.0005), `--budget`
//! seconds of wall time per estimate (none), `--seeds` estimates per target with seeds
//! 1, 2, ... (1), `--quiet` no progress bar.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use arching::Params;
use arching::analysis::alpha_c;
use arching::analysis::alpha_c::{Progress, Stage};
use indicatif::{ProgressBar, ProgressStyle};

struct Args {
    half_width: usize,
    aspect: f64,
    threshold: f64,
    noise: f64,
    targets: Vec<f64>,
    budget: Option<f64>,
    seeds: u64,
    quiet: bool,
}

fn parse() -> Result<Args, lexopt::Error> {
    use lexopt::prelude::*;
    let mut a = Args {
        half_width: 30,
        aspect: 1.0,
        threshold: 0.5,
        noise: 0.01,
        targets: vec![0.0005],
        budget: None,
        seeds: 1,
        quiet: false,
    };
    let mut parser = lexopt::Parser::from_env();
    while let Some(arg) = parser.next()? {
        match arg {
            Short('L') => a.half_width = parser.value()?.parse()?,
            Short('b') => a.aspect = parser.value()?.parse()?,
            Long("rc") => a.threshold = parser.value()?.parse()?,
            Short('p') => a.noise = parser.value()?.parse()?,
            Long("target") => {
                let v = parser.value()?.string()?;
                a.targets = v
                    .split(',')
                    .map(str::parse)
                    .collect::<Result<_, _>>()
                    .map_err(|e| lexopt::Error::ParsingFailed {
                        value: v.clone(),
                        error: Box::new(e),
                    })?;
            }
            Long("budget") => a.budget = Some(parser.value()?.parse()?),
            Long("seeds") => a.seeds = parser.value()?.parse()?,
            Long("quiet") => a.quiet = true,
            Short('h') | Long("help") => {
                println!(
                    "alpha_c [-L N] [-b B] [--rc R] [-p P] [--target E,E,...] [--budget SECONDS] [--seeds N] [--quiet]"
                );
                std::process::exit(0);
            }
            _ => return Err(arg.unexpected()),
        }
    }
    Ok(a)
}

fn bar(quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(1);
    pb.set_style(
        ProgressStyle::with_template("[{elapsed_precise}] {bar:30} {percent:>3}% {msg}")
            .expect("a valid template"),
    );
    pb
}

fn show(pb: &ProgressBar, p: &Progress) {
    pb.set_length(p.planned_steps.max(1));
    pb.set_position(p.steps);
    let stage = match p.stage {
        Stage::Bracket => "bracket".to_string(),
        _ => format!("refine round {}", p.round),
    };
    match p.estimate {
        Some(e) => pb.set_message(format!("{stage}: alpha_c = {e:.4} (target +-{})", p.target)),
        None => pb.set_message(stage),
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = parse()?;
    let params = Params::builder()
        .with_half_width(args.half_width)
        .with_aspect_ratio(args.aspect)
        .with_threshold(args.threshold)
        .with_noise(args.noise)
        .build()?;
    println!("alpha_c at {params}");
    println!(
        "| target error | seed | alpha_c | error | target met | refine rounds | chain steps | wall time (s) |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for &target in &args.targets {
        for seed in 1..=args.seeds {
            let pb = bar(args.quiet);
            let mut search = alpha_c(&params)
                .with_target_error(target)
                .with_seed(seed)
                .with_progress(|p| show(&pb, p));
            if let Some(s) = args.budget {
                search = search.with_time_budget(Duration::from_secs_f64(s));
            }
            let start = Instant::now();
            let found = search.run()?;
            let wall = start.elapsed().as_secs_f64();
            pb.finish_and_clear();
            println!(
                "| {target} | {seed} | {:.5} | {:.5} | {} | {} | {:.2} M | {wall:.2} |",
                found.alpha_c.value,
                found.alpha_c.std_error,
                if found.target_met { "yes" } else { "no" },
                found.rounds,
                found.steps as f64 / 1e6,
            );
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
