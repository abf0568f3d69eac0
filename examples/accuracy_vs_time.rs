//! Run time against error: how fast does each variant of the crate pin down the stick
//! fraction `pi_J` and the fresh-slip probability `p_s` at the paper's critical point
//! (L = 30, b = 1, R_c = 0.5, p = 0.01, alpha = 0.838)?
//!
//! For every variant the crate offers (eager or lazy drawing; loads are `f64` only) it
//! runs the configuration chain (for `pi_J`: batch means with the batch length and the
//! burn-in chosen from the data) and a stream of fresh configurations (for `p_s`,
//! binomial errors), and at doubling sample sizes records the wall time, the estimate,
//! its standard error, its effective sample size and its deviation from a long reference
//! run (lazy drawing, four times the longest run, another seed), also in units of the
//! error (`z = deviation / sqrt(std_error^2 + reference std_error^2)`). Both errors
//! should fall like `time^(-1/2)`; the variant whose curves lie lower reaches a given
//! error sooner. Where `|z|` stays of order 1 the error bars can be trusted; where an
//! estimate has too few samples for an honest error it says so ("not enough samples")
//! instead of printing one.
//!
//! Writes `accuracy_vs_time.csv` (`variant,observable,samples,seconds,estimate,
//! std_error,deviation,z,effective_samples,reliability`), `accuracy_vs_time.svg`
//! (log-log: lines are standard errors, dots are |deviation|) and
//! `accuracy_vs_time_z.svg` (|z| against the sample size, reliable estimates only) into
//! the output folder, and prints the table. Run:
//!
//! ```text
//! cargo run --release --example accuracy_vs_time -- [--quick] [--out DIR]
//! ```

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use arching::stats::binomial;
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
    // Batch lengths and burn-in chosen from the data (shortest batch: one step).
    let mut pi = StickFraction::new(1)?;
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
        let estimate = binomial(slips, done);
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
    let mut csv = String::from(
        "variant,observable,samples,seconds,estimate,std_error,deviation,z,effective_samples,reliability\n",
    );
    println!("variant observable  samples   seconds  deviation        z    n_eff  estimate");
    for pt in &points {
        let reference = reference_of(pt, reference_pi, reference_ps);
        let dev = pt.estimate.value - reference.value;
        let z = z_score(pt, reference);
        let reliability = if pt.estimate.is_reliable() {
            "reliable".to_string()
        } else {
            pt.estimate.reliability.to_string()
        };
        csv.push_str(&format!(
            "{},{},{},{:.6},{:.6},{:.6},{:.6},{:.3},{:.1},\"{}\"\n",
            pt.variant,
            pt.observable,
            pt.samples,
            pt.seconds,
            pt.estimate.value,
            pt.estimate.std_error,
            dev,
            z,
            pt.estimate.effective_samples,
            reliability
        ));
        let z_text = if z.is_nan() {
            "-".to_string()
        } else {
            format!("{z:+.2}")
        };
        println!(
            "{:7} {:10} {:8} {:9.4} {:+10.5} {:>8} {:8.0}  {:.5}",
            pt.variant,
            pt.observable,
            pt.samples,
            pt.seconds,
            dev,
            z_text,
            pt.estimate.effective_samples,
            pt.estimate
        );
    }
    let csv_path = out_dir.join("accuracy_vs_time.csv");
    fs::write(&csv_path, csv)?;
    let svg_path = out_dir.join("accuracy_vs_time.svg");
    plot(&svg_path, &points, reference_pi.value, reference_ps.value)?;
    let z_path = out_dir.join("accuracy_vs_time_z.svg");
    plot_z(&z_path, &points, reference_pi, reference_ps)?;
    println!(
        "wrote {}, {} and {}",
        csv_path.display(),
        svg_path.display(),
        z_path.display()
    );
    Ok(())
}

fn reference_of(pt: &Point, pi: Estimate, ps: Estimate) -> Estimate {
    if pt.observable == "pi_J" { pi } else { ps }
}

/// The deviation from the reference in units of the combined error; NaN when the
/// estimate (or the reference) claims no reliable error bar.
fn z_score(pt: &Point, reference: Estimate) -> f64 {
    if !pt.estimate.is_reliable() || !reference.is_reliable() {
        return f64::NAN;
    }
    (pt.estimate.value - reference.value) / pt.estimate.std_error.hypot(reference.std_error)
}

/// |z| against the sample size (log-log), with the lines |z| = 1 and 2: the error bars
/// are trustworthy where the dots scatter below 2 about 95% of the time.
fn plot_z(path: &Path, points: &[Point], ref_pi: Estimate, ref_ps: Estimate) -> BoxResult<()> {
    let mut series = Vec::new();
    let (lo, hi) = points.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
        (lo.min(p.samples as f64), hi.max(p.samples as f64))
    });
    for k in [1.0, 2.0] {
        series.push(Series::new(
            format!("|z| = {k}"),
            vec![(lo, k, 0.0), (hi, k, 0.0)],
            Style::Thin,
        ));
    }
    for (variant, observable) in [
        ("eager", "pi_J"),
        ("lazy", "pi_J"),
        ("eager", "p_s"),
        ("lazy", "p_s"),
    ] {
        let curve: Vec<(f64, f64, f64)> = points
            .iter()
            .filter(|p| p.variant == variant && p.observable == observable)
            .map(|p| {
                (
                    p.samples as f64,
                    z_score(p, reference_of(p, ref_pi, ref_ps)).abs(),
                    0.0,
                )
            })
            .filter(|&(_, z, _)| z.is_finite() && z > 0.0)
            .collect();
        series.push(Series::new(
            format!("{variant} {observable}: |deviation| / error"),
            curve,
            Style::Points,
        ));
    }
    plot_svg(
        path,
        &Plot {
            title: "deviation in units of the reported error (reliable estimates only)",
            x: "samples",
            y: "|z|",
            x_scale: Scale::Log,
            y_scale: Scale::Log,
        },
        &series,
    )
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
