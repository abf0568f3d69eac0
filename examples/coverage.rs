//! Do the crate's error bars mean what they say? For every estimator that returns a
//! value with an error, many independent replicas at a small and a large sample size,
//! on laws with an exactly known answer and on the model (L = 5) against a long
//! reference run; for each, the z-scores `(estimate - truth) / std_error`: their mean
//! (ideal 0) and standard deviation (ideal 1), and the fractions within 1 and 2 standard
//! errors (ideal 68.3% and 95.4%).
//!
//! The cases are those of `tests/coverage.rs` (which runs the small sizes in
//! `cargo test`). Replica `j` of a case is seeded by `point_seed(seed, j)` and replicas
//! run in parallel, so the table is the same on any number of threads. Replicas whose
//! estimate says it is not reliable claim no error bar: they are counted ("used" is the
//! rest) and left out of the statistics.
//!
//! Each statistic's sampling error follows from the number `m` of replicas used:
//! `1/sqrt(m)` for the mean z, `1/sqrt(2(m-1))` for its standard deviation,
//! `sqrt(c(1-c)/m)` for a coverage `c`. The last column is the largest deviation of the
//! four from the ideal, in those units.
//!
//! Writes `coverage.md` (the table) into the output folder and prints it. Run:
//!
//! ```text
//! cargo run --release --example coverage -- [--replicas N] [--quick] [--only TEXT] [--out DIR]
//! ```
//!
//! `--quick` runs the small sizes only; `--only TEXT` the cases whose estimator names
//! contain `TEXT` (each row's seed depends only on its place in the full list, so the
//! rows are those of the full table). The default, 400 replicas of both sizes, takes
//! a few minutes on two cores.

#[path = "../tests/common/coverage_cases.rs"]
mod cases;

use std::fs;
use std::path::PathBuf;
use std::time::Instant;

use cases::{Sized, coverage, exact_cases, model_cases};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut replicas = 400u64;
    let mut quick = false;
    let mut only = String::new();
    let mut out_dir = PathBuf::from("output");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--replicas" => {
                replicas = args.next().ok_or("--replicas needs a number")?.parse()?;
            }
            "--quick" => quick = true,
            "--only" => only = args.next().ok_or("--only needs a text")?,
            "--out" => out_dir = PathBuf::from(args.next().ok_or("--out needs a folder")?),
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    if replicas < 3 {
        return Err("--replicas must be at least 3".into());
    }
    let mut table = String::from(
        "| estimator | data | sample size | used / replicas | mean z | sd of z | 1-sigma | 2-sigma | worst (sigma) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let start = Instant::now();
    let groups: [(&str, Vec<Sized>); 2] = [("exact", exact_cases()), ("model", model_cases())];
    for (g, (_, group)) in groups.iter().enumerate() {
        for (j, sized) in group.iter().enumerate() {
            if !sized.case.estimator.contains(only.as_str()) {
                continue;
            }
            let sizes: &[u64] = if quick {
                &[sized.small]
            } else {
                &[sized.small, sized.large]
            };
            for (k, &size) in sizes.iter().enumerate() {
                let seed = 10_000 * (g as u64 + 1) + 10 * j as u64 + k as u64;
                let (c, _) = coverage(&sized.case, size, replicas, seed);
                let row = if c.used() >= 3 {
                    format!(
                        "| {} | {} | {} {} | {} / {} | {:+.3} | {:.3} | {:.3} | {:.3} | {:.1} |\n",
                        sized.case.estimator,
                        sized.case.law,
                        size,
                        sized.case.unit,
                        c.used(),
                        c.replicas(),
                        c.mean_z().value,
                        c.sd_z().value,
                        c.one_sigma().value,
                        c.two_sigma().value,
                        c.worst_deviation(),
                    )
                } else {
                    format!(
                        "| {} | {} | {} {} | {} / {} | - | - | - | - | (not enough samples) |\n",
                        sized.case.estimator,
                        sized.case.law,
                        size,
                        sized.case.unit,
                        c.used(),
                        c.replicas(),
                    )
                };
                print!("{row}");
                table.push_str(&row);
            }
        }
    }
    let sd_z = 1.0 / (2.0 * (replicas as f64 - 1.0)).sqrt();
    let note = format!(
        "\n{replicas} replicas per row; with all of them used the sampling errors are \
         {:.3} (mean z), {sd_z:.3} (sd of z), {:.3} (1-sigma) and {:.3} (2-sigma). \
         {:.0} s.\n",
        1.0 / (replicas as f64).sqrt(),
        (0.6827f64 * 0.3173 / replicas as f64).sqrt(),
        (0.9545f64 * 0.0455 / replicas as f64).sqrt(),
        start.elapsed().as_secs_f64()
    );
    print!("{note}");
    table.push_str(&note);
    fs::create_dir_all(&out_dir)?;
    let path = out_dir.join("coverage.md");
    fs::write(&path, table)?;
    println!("wrote {}", path.display());
    Ok(())
}
