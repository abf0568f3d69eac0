//! Run time against error: how fast does each variant of the crate pin down the stick
//! fraction `pi_J` and the fresh-slip probability `p_s` at the paper's critical point
//! (L = 30, b = 1, R_c = 0.5, p = 0.01, alpha = 0.838)?
//!
//! For every variant the crate offers (eager or lazy drawing; loads are `f64` only) it
//! runs the configuration chain (for `pi_J`, batch-means errors) and a stream of fresh
//! configurations (for `p_s`, binomial errors), and at doubling sample sizes records the
//! wall time, the estimate, its standard error and its deviation from a long reference
//! run (lazy drawing, four times the longest run, another seed). Both errors should fall
//! like `time^(-1/2)`; the variant whose curves lie lower reaches a given error sooner.
//!
//! Writes `accuracy_vs_time.csv`
//! (`variant,observable,samples,seconds,estimate,std_error,deviation`) and
//! `accuracy_vs_time.svg` (log-log: lines are standard errors, dots are |deviation|)
//! into the output folder, and prints the table. Run:
//!
//! ```text
//! cargo run --release --example accuracy_vs_time -- [--quick] [--out DIR]
//! ```

mod common;

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use arching::{
    ConfigurationChain, DefaultRng, Drawing, Estimate, Lattice, Params, Propagator, StickFraction,
};
use common::{BoxResult, Plot, Scale, Series, Style, plot_svg};
use rand::SeedableRng;

/// One measured point of one curve.
struct Point {
    variant: &'static str,
    observable: &'static str,
    samples: u64,
    seconds: f64,
    estimate: Estimate,
}

fn params() -> BoxResult<Params> {
    Ok(Params::builder()
        .with_half_width(30)
        .with_aspect_ratio(1.0)
        .with_threshold(0.5)
        .with_alpha(0.838)
        .with_noise(0.01)
        .build()?)
}

/// `pi_J` from the configuration chain, recorded at each size in `sizes`.
fn pi_j(drawing: Drawing, seed: u64, sizes: &[u64]) -> BoxResult<Vec<(u64, f64, Estimate)>> {
    let mut chain = ConfigurationChain::new(params()?, seed)?.with_drawing(drawing);
    let mut pi = StickFraction::new(1000)?;
    let mut out = Vec::new();
    let start = Instant::now();
    let mut done = 0;
    for &n in sizes {
        while done < n {
            pi.record(chain.step()?);
            done += 1;
        }
        out.push((n, start.elapsed().as_secs_f64(), pi.estimate()));
    }
    Ok(out)
}

/// `p_s` from fresh configurations, recorded at each size in `sizes`.
fn p_s(drawing: Drawing, seed: u64, sizes: &[u64]) -> BoxResult<Vec<(u64, f64, Estimate)>> {
    let p = params()?;
    let mut rng = DefaultRng::seed_from_u64(seed);
    let mut lattice = Lattice::uniform(&p, &mut rng)?;
    let mut propagator = Propagator::new(&p);
    let (mut slips, mut done) = (0u64, 0u64);
    let mut out = Vec::new();
    let start = Instant::now();
    for &n in sizes {
        while done < n {
            lattice.redraw_all_with(drawing, &mut rng)?;
            slips += u64::from(propagator.transmits_with(&mut lattice, drawing, &mut rng)?);
            done += 1;
        }
        let f = slips as f64 / done as f64;
        let estimate = Estimate {
            value: f,
            std_error: (f * (1.0 - f) / done as f64).sqrt(),
        };
        out.push((n, start.elapsed().as_secs_f64(), estimate));
    }
    Ok(out)
}

/// `[--quick] [--out DIR]` (lexopt).
fn parse_args() -> BoxResult<(bool, PathBuf)> {
    use lexopt::prelude::*;
    let (mut quick, mut out_dir) = (false, PathBuf::from("output"));
    let mut parser = lexopt::Parser::from_env();
    while let Some(arg) = parser.next()? {
        match arg {
            Long("quick") => quick = true,
            Long("out") => out_dir = PathBuf::from(parser.value()?),
            Short('h') | Long("help") => {
                println!("accuracy_vs_time [--quick] [--out DIR]");
                std::process::exit(0);
            }
            _ => return Err(arg.unexpected().into()),
        }
    }
    Ok((quick, out_dir))
}

fn main() -> std::process::ExitCode {
    common::exit_on_error(run())
}

fn run() -> BoxResult<()> {
    let (quick, out_dir) = parse_args()?;
    let doublings = if quick { 6 } else { 9 };
    let sizes: Vec<u64> = (0..=doublings).map(|k| 2000u64 << k).collect();
    let longest = *sizes.last().ok_or("no sizes")?;

    // The long reference run.
    let reference_pi = pi_j(Drawing::Lazy, 999, &[4 * longest])?[0].2;
    let reference_ps = p_s(Drawing::Lazy, 998, &[4 * longest])?[0].2;
    println!(
        "reference (lazy, {} samples): pi_J = {reference_pi}, p_s = {reference_ps}",
        4 * longest
    );

    let mut points = Vec::new();
    for (variant, drawing) in [("eager", Drawing::Eager), ("lazy", Drawing::Lazy)] {
        for (samples, seconds, estimate) in pi_j(drawing, 1, &sizes)? {
            points.push(Point {
                variant,
                observable: "pi_J",
                samples,
                seconds,
                estimate,
            });
        }
        for (samples, seconds, estimate) in p_s(drawing, 2, &sizes)? {
            points.push(Point {
                variant,
                observable: "p_s",
                samples,
                seconds,
                estimate,
            });
        }
    }

    fs::create_dir_all(&out_dir)?;
    let mut csv = String::from("variant,observable,samples,seconds,estimate,std_error,deviation\n");
    println!("variant observable  samples   seconds  estimate  std_error  deviation");
    for pt in &points {
        let reference = if pt.observable == "pi_J" {
            reference_pi
        } else {
            reference_ps
        };
        let dev = pt.estimate.value - reference.value;
        csv.push_str(&format!(
            "{},{},{},{:.6},{:.6},{:.6},{:.6}\n",
            pt.variant,
            pt.observable,
            pt.samples,
            pt.seconds,
            pt.estimate.value,
            pt.estimate.std_error,
            dev
        ));
        println!(
            "{:7} {:10} {:8} {:9.4} {:9.5} {:10.5} {:10.5}",
            pt.variant,
            pt.observable,
            pt.samples,
            pt.seconds,
            pt.estimate.value,
            pt.estimate.std_error,
            dev
        );
    }
    let csv_path = out_dir.join("accuracy_vs_time.csv");
    fs::write(&csv_path, csv)?;
    let svg_path = out_dir.join("accuracy_vs_time.svg");
    plot(&svg_path, &points, reference_pi.value, reference_ps.value)?;
    println!("wrote {} and {}", csv_path.display(), svg_path.display());
    Ok(())
}

/// Log-log plot (the shared figure code): lines are standard errors, dots
/// |deviation from the reference|.
fn plot(path: &Path, points: &[Point], ref_pi: f64, ref_ps: f64) -> BoxResult<()> {
    let mut series = Vec::new();
    for (variant, observable) in [
        ("eager", "pi_J"),
        ("lazy", "pi_J"),
        ("eager", "p_s"),
        ("lazy", "p_s"),
    ] {
        let reference = if observable == "pi_J" { ref_pi } else { ref_ps };
        let curve: Vec<&Point> = points
            .iter()
            .filter(|p| p.variant == variant && p.observable == observable)
            .collect();
        series.push(Series::new(
            format!("{variant} {observable}: std error"),
            curve
                .iter()
                .map(|p| (p.seconds, p.estimate.std_error, 0.0))
                .collect(),
            Style::Line,
        ));
        series.push(Series::new(
            format!("{variant} {observable}: |deviation|"),
            curve
                .iter()
                .map(|p| (p.seconds, (p.estimate.value - reference).abs(), 0.0))
                .collect(),
            Style::Points,
        ));
    }
    plot_svg(
        path,
        &Plot {
            title: "error against run time at the critical point (L = 30)",
            x: "wall time [s]",
            y: "error",
            x_scale: Scale::Log,
            y_scale: Scale::Log,
        },
        &series,
    )
}
