//! The transition in large systems: `alpha_c(L)` by the drift zero for
//! `L` from 10 to 1000 (2000 on request) at `b = 1` and `b = 3` (`R_c = 0.5`, `p = 0.01`),
//! each to a target standard error, with what a user must know as `L` grows: the
//! autocorrelation time of the stick/slip sequence, the burn-in the estimator chose, the
//! loaded fraction of fresh configurations, and the compute time per point. The large
//! sizes use sparse stepping (`Stepping::for_params`), whose cost follows the loaded
//! grains.
//!
//! ```text
//! cargo run --release --features serde --example large_systems -- --sizes 10,20,30,60,120 --out output/large.jsonl
//! cargo run --release --features serde --example large_systems -- --sizes 250,500,1000 --shard 0/2 --out output/large-0.jsonl
//! cargo run --release --features serde --example large_systems -- --merge output/large*.jsonl
//! ```
//!
//! Every point is one line of a JSON-lines file, written as soon as it is done, under
//! the sweep's fingerprint (sizes, aspect ratios, target, seed, random stream): a killed
//! run restarted with the same arguments redoes nothing that was saved, shards of one
//! sweep can run anywhere (`docs/large_systems.sh` is a SLURM array job with one task
//! per size, and a GNU parallel line), and `--merge` refuses files of another sweep. The merge
//! prints the table and the fits of the candidate laws, and writes `large_systems.csv`
//! and `large_systems.svg` next to the first file.
//!
//! `--error-check L,b,alpha,replicas,steps` instead compares the spread of independent
//! chains' `pi_J` with the batch-means errors they report, at one size.
//!
//! Options: `--sizes L,L,...` (default `10,20,30,60,120,250,500,1000`), `--aspects
//! b,b` (default `1,3`), `--target E` (default 0.001), `--seed S` (default 2026),
//! `--diag S` steps of the diagnostic run at `alpha_c` (default 40,000).

use std::error::Error as StdError;
use std::path::{Path, PathBuf};
use std::time::Instant;

use arching::analysis::alpha_c;
use arching::analysis::fit::{Point, fit_line};
use arching::analysis::shard::{self, SavedSweep, Shard};
use arching::analysis::sweep::point_seed;
use arching::rand::SeedableRng;
use arching::{
    ConfigurationChain, DefaultRng, Estimate, Params, Propagator, SparseLattice, StickFraction,
    UniformQ,
};
use serde::{Deserialize, Serialize};

use common::{Plot, Scale, Series, Style, plot_svg, write_csv};

/// One size and aspect ratio.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct Size {
    half_width: usize,
    aspect: f64,
}

/// What one point measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Measured {
    half_width: usize,
    aspect: f64,
    height: usize,
    alpha_c: Estimate,
    target_met: bool,
    /// Chain steps of the search.
    steps: u64,
    /// Wall-clock seconds of the search (one thread).
    seconds: f64,
    /// The diagnostic run at `alpha_c`: integrated autocorrelation time of the stick
    /// indicator and the burn-in the batch-means estimator chose, in steps.
    tau: f64,
    burn_in: u64,
    /// The share of grains carrying load in fresh configurations at `alpha_c`, over the
    /// whole lattice and over its upper half.
    loaded: f64,
    loaded_upper: f64,
}

struct Args {
    sizes: Vec<usize>,
    aspects: Vec<f64>,
    target: f64,
    seed: u64,
    diag: u64,
    shard: Shard,
    out: PathBuf,
    merge: Vec<PathBuf>,
    /// `--error-check L,b,alpha,replicas,steps`.
    check: Option<Vec<f64>>,
}

fn list<T: std::str::FromStr>(s: &str) -> Result<Vec<T>, Box<dyn StdError + Send + Sync>>
where
    T::Err: StdError + Send + Sync + 'static,
{
    s.split(',')
        .map(|x| x.trim().parse::<T>().map_err(Into::into))
        .collect()
}

fn parse_args() -> Result<Args, Box<dyn StdError + Send + Sync>> {
    use lexopt::prelude::*;
    let mut args = Args {
        sizes: vec![10, 20, 30, 60, 120, 250, 500, 1000],
        aspects: vec![1.0, 3.0],
        target: 1e-3,
        seed: 2026,
        diag: 40_000,
        shard: Shard::WHOLE,
        out: PathBuf::from("output/large_systems.jsonl"),
        merge: Vec::new(),
        check: None,
    };
    let mut parser = lexopt::Parser::from_env();
    while let Some(arg) = parser.next()? {
        match arg {
            Long("sizes") => args.sizes = list(&parser.value()?.string()?)?,
            Long("aspects") => args.aspects = list(&parser.value()?.string()?)?,
            Long("target") => args.target = parser.value()?.parse()?,
            Long("seed") => args.seed = parser.value()?.parse()?,
            Long("diag") => args.diag = parser.value()?.parse()?,
            Long("shard") => args.shard = parser.value()?.parse()?,
            Long("out") => args.out = PathBuf::from(parser.value()?),
            Long("merge") => args.merge.extend(parser.values()?.map(PathBuf::from)),
            Long("error-check") => args.check = Some(list(&parser.value()?.string()?)?),
            Short('h') | Long("help") => {
                println!(
                    "large_systems [--sizes L,..] [--aspects b,..] [--target E] [--seed S] [--diag S] [--shard I/N] [--out FILE] | --merge FILE..."
                );
                std::process::exit(0);
            }
            _ => return Err(arg.unexpected().into()),
        }
    }
    Ok(args)
}

fn main() -> std::process::ExitCode {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        return std::process::ExitCode::FAILURE;
    }
    std::process::ExitCode::SUCCESS
}

/// The parameters of one point (`alpha` is searched for).
fn params(size: Size) -> arching::Result<Params> {
    Params::builder()
        .with_half_width(size.half_width)
        .with_aspect_ratio(size.aspect)
        .with_threshold(0.5)
        .with_noise(0.01)
        .build()
}

/// The first bracket of the search: wide for small lattices; for large ones, above the
/// values of the small ones (`alpha_c` rises with `L`; a bracket that misses the root
/// moves to the neighbouring interval).
fn bracket(size: Size) -> (f64, f64) {
    match (size.half_width >= 200, size.aspect > 2.0) {
        (false, _) => (0.6, 1.0),
        (true, false) => (0.85, 1.0),
        (true, true) => (0.38, 0.55),
    }
}

fn measure(size: Size, target: f64, diag: u64, seed: u64) -> Result<Measured, arching::Error> {
    let base = params(size)?;
    let (lower, upper) = bracket(size);
    let start = Instant::now();
    let found = alpha_c(&base)
        .with_target_error(target)
        .with_bracket(lower, upper)
        .with_seed(seed)
        .run()?;
    let seconds = start.elapsed().as_secs_f64();
    let at = base
        .to_builder()
        .with_alpha(found.alpha_c.value.clamp(0.0, 1.0))
        .build()?;
    // The diagnostic run: the stick/slip sequence at alpha_c.
    let mut chain = ConfigurationChain::new(at, point_seed(seed, 1))?;
    let mut pi = StickFraction::new(1)?;
    for _ in 0..diag {
        pi.record(chain.step()?);
    }
    // Fresh configurations: which grains carry load.
    let mut rng = DefaultRng::seed_from_u64(point_seed(seed, 2));
    let mut propagator = Propagator::new(&at);
    let (mut loaded, mut upper, mut upper_grains) = (0usize, 0usize, 0usize);
    let samples = 8;
    for _ in 0..samples {
        let mut lattice = SparseLattice::unknown(&at, UniformQ)?;
        let field = propagator.field((&mut lattice, &mut rng), 1.0)?;
        for n in 0..=at.height() {
            let count = field.row(n).filter(|&w| w > 0.0).count();
            loaded += count;
            if 2 * n > at.height() {
                upper += count;
                upper_grains += 2 * size.half_width + 1;
            }
        }
    }
    let grains = (2 * size.half_width + 1) * (at.height() + 1) * samples;
    Ok(Measured {
        half_width: size.half_width,
        aspect: size.aspect,
        height: at.height(),
        alpha_c: found.alpha_c,
        target_met: found.target_met,
        steps: found.steps,
        seconds,
        tau: pi.autocorrelation_time(),
        burn_in: pi.burn_in(),
        loaded: loaded as f64 / grains as f64,
        loaded_upper: upper as f64 / upper_grains.max(1) as f64,
    })
}

fn run() -> Result<(), Box<dyn StdError + Send + Sync>> {
    let args = parse_args()?;
    let points: Vec<Size> = args
        .aspects
        .iter()
        .flat_map(|&aspect| {
            args.sizes
                .iter()
                .map(move |&half_width| Size { half_width, aspect })
        })
        .collect();
    if let Some(c) = &args.check {
        return error_check(c, args.seed);
    }
    let sweep = SavedSweep::new(&points, args.seed, &(args.target, args.diag))?;
    if !args.merge.is_empty() {
        let paths: Vec<&Path> = args.merge.iter().map(PathBuf::as_path).collect();
        return report(&args.merge[0], &merge_all(&paths)?);
    }
    if let Some(dir) = args.out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let (target, diag) = (args.target, args.diag);
    let results = shard::run_resumable(&sweep, args.shard, &args.out, |_, &size, seed| {
        let m = measure(size, target, diag, seed)?;
        eprintln!(
            "L = {}, b = {}: alpha_c = {:.4} +- {:.4} in {:.0} s ({} steps), tau = {:.1}",
            m.half_width, m.aspect, m.alpha_c.value, m.alpha_c.std_error, m.seconds, m.steps, m.tau
        );
        Ok::<Measured, arching::Error>(m)
    })?;
    println!(
        "shard {}: {} points done, saved in {}",
        args.shard,
        results.len(),
        args.out.display()
    );
    let results: Vec<Measured> = results.into_iter().map(|(_, m)| m).collect();
    report(&args.out, &results)
}

/// The points of several files: the files of one sweep (its shards) merged together,
/// checked against their fingerprint; sweeps over different size lists side by side.
fn merge_all(paths: &[&Path]) -> Result<Vec<Measured>, Box<dyn StdError + Send + Sync>> {
    let mut groups: Vec<(shard::Fingerprint, Vec<&Path>)> = Vec::new();
    for &path in paths {
        let fingerprint = shard::read_fingerprint(path)?;
        match groups
            .iter_mut()
            .find(|(f, _)| f.differences(&fingerprint).is_empty())
        {
            Some((_, members)) => members.push(path),
            None => groups.push((fingerprint, vec![path])),
        }
    }
    let mut all: Vec<Measured> = Vec::new();
    for (fingerprint, members) in &groups {
        let points: Vec<Measured> = shard::merge(fingerprint, members)?;
        for m in points {
            if !all
                .iter()
                .any(|o| o.half_width == m.half_width && o.aspect == m.aspect)
            {
                all.push(m);
            }
        }
    }
    all.sort_by(|a, b| {
        (a.aspect, a.half_width)
            .partial_cmp(&(b.aspect, b.half_width))
            .unwrap_or(core::cmp::Ordering::Equal)
    });
    Ok(all)
}

/// The table, the fits, the CSV and the figure.
fn report(first: &Path, points: &[Measured]) -> Result<(), Box<dyn StdError + Send + Sync>> {
    println!("L,b,H,alpha_c,std_error,target_met,steps,seconds,tau,burn_in,loaded,loaded_upper");
    for m in points {
        println!(
            "{},{},{},{:.5},{:.5},{},{},{:.1},{:.2},{},{:.4},{:.4}",
            m.half_width,
            m.aspect,
            m.height,
            m.alpha_c.value,
            m.alpha_c.std_error,
            m.target_met,
            m.steps,
            m.seconds,
            m.tau,
            m.burn_in,
            m.loaded,
            m.loaded_upper
        );
    }
    let mut series = Vec::new();
    for aspect in [1.0, 3.0] {
        let pts: Vec<&Measured> = points.iter().filter(|m| m.aspect == aspect).collect();
        if pts.len() < 3 {
            continue;
        }
        println!("\nb = {aspect}:");
        fits(&pts);
        series.push(Series::new(
            format!("b = {aspect}"),
            pts.iter()
                .map(|m| {
                    (
                        1.0 / m.half_width as f64,
                        m.alpha_c.value,
                        m.alpha_c.std_error,
                    )
                })
                .collect(),
            Style::Points,
        ));
    }
    let dir = first.parent().unwrap_or(Path::new("."));
    if series.is_empty() {
        return Ok(());
    }
    let rows: Vec<Vec<f64>> = points
        .iter()
        .map(|m| {
            vec![
                m.half_width as f64,
                m.aspect,
                m.alpha_c.value,
                m.alpha_c.std_error,
                m.seconds,
                m.tau,
                m.loaded,
            ]
        })
        .collect();
    write_csv(
        &dir.join("large_systems.csv"),
        "L,b,alpha_c,alpha_c_err,seconds,tau,loaded",
        &rows,
    )?;
    plot_svg(
        &dir.join("large_systems.svg"),
        &Plot {
            title: "alpha_c(L), R_c = 0.5, p = 0.01 (drift zero)",
            x: "1/L",
            y: "alpha_c",
            x_scale: Scale::Lin,
            y_scale: Scale::Lin,
        },
        &series,
    )?;
    Ok(())
}

/// The candidate laws, fitted with the points' errors:
/// 1. `1 - alpha_c = A L^-x` (no transition at finite alpha: alpha_c -> 1), a straight
///    line in `log(1 - alpha_c)` against `log L`;
/// 2. `alpha_c = alpha_inf - B L^-x` with `alpha_inf < 1`: for each `x` on a grid a
///    straight line in `L^-x`, the best `x` by chi^2, its interval where chi^2 has risen
///    by 1 (times the reduced chi^2 when above 1), and the error of `alpha_inf` from the
///    line at the best `x` combined with its change across that interval;
///
/// Each over all sizes and over `L >= 30` (where the small-size corrections are smaller).
fn fits(points: &[&Measured]) {
    for min_l in [10usize, 30] {
        let pts: Vec<&&Measured> = points.iter().filter(|m| m.half_width >= min_l).collect();
        if pts.len() < 3 {
            continue;
        }
        let log_pts: Vec<Point> = pts
            .iter()
            .map(|m| {
                let gap = 1.0 - m.alpha_c.value;
                Point {
                    x: (m.half_width as f64).ln(),
                    y: gap.ln(),
                    sigma: m.alpha_c.std_error / gap,
                }
            })
            .collect();
        if let Ok(f) = fit_line(&log_pts) {
            println!(
                "  L >= {min_l}: 1 - alpha_c = A L^-x: x = {:.3} +- {:.3}, chi2/dof = {:.2}",
                -f.slope().value,
                f.slope().std_error,
                f.reduced_chi2()
            );
        }
        let at = |x: f64| {
            let p: Vec<Point> = pts
                .iter()
                .map(|m| Point {
                    x: (m.half_width as f64).powf(-x),
                    y: m.alpha_c.value,
                    sigma: m.alpha_c.std_error,
                })
                .collect();
            fit_line(&p).ok()
        };
        let chi2 =
            |x: f64| at(x).map_or(f64::INFINITY, |f| f.reduced_chi2() * (pts.len() - 2) as f64);
        let grid: Vec<f64> = (1..=3000).map(|k| k as f64 * 0.001).collect();
        let Some(&best) = grid.iter().min_by(|a, b| {
            chi2(**a)
                .partial_cmp(&chi2(**b))
                .unwrap_or(core::cmp::Ordering::Equal)
        }) else {
            continue;
        };
        let Some(f) = at(best) else { continue };
        let c_min = chi2(best);
        let dof = (pts.len() as f64 - 3.0).max(1.0);
        let scale = (c_min / dof).max(1.0);
        let inside: Vec<f64> = grid
            .iter()
            .copied()
            .filter(|&x| chi2(x) <= c_min + scale)
            .collect();
        let (lo, hi) = (
            inside.first().copied().unwrap_or(best),
            inside.last().copied().unwrap_or(best),
        );
        let inf = f.intercept();
        // alpha_inf over the x interval: the error that x's uncertainty adds.
        let ends: Vec<f64> = [lo, hi]
            .iter()
            .filter_map(|&x| at(x).map(|f| f.intercept().value))
            .collect();
        let spread = ends
            .iter()
            .map(|e| (e - inf.value).abs())
            .fold(0.0f64, f64::max);
        let total = (inf.std_error.powi(2) * scale + spread.powi(2)).sqrt();
        println!(
            "  L >= {min_l}: alpha_c = alpha_inf - B L^-x: alpha_inf = {:.4} +- {total:.4} ({:.4} at the best x, {spread:.4} from x), B = {:.3}, x = {best:.3} in [{lo:.3}, {hi:.3}], chi2/dof = {:.2}",
            inf.value,
            inf.std_error * scale.sqrt(),
            -f.slope().value,
            c_min / dof
        );
    }
}

/// Are the batch-means errors still right at this size? `replicas` independent chains
/// of `steps` steps at one `alpha` (`--error-check L,b,alpha,replicas,steps`): the
/// spread of their `pi_J` against the errors they report (the reduced chi^2 of the
/// replicas about their weighted mean is 1 in law when the errors are right; with `R`
/// replicas its standard deviation is `sqrt(2 / (R - 1))`).
fn error_check(c: &[f64], seed: u64) -> Result<(), Box<dyn StdError + Send + Sync>> {
    let [l, b, alpha, replicas, steps] = c else {
        return Err("--error-check takes L,b,alpha,replicas,steps".into());
    };
    let size = Size {
        half_width: *l as usize,
        aspect: *b,
    };
    let p = params(size)?.to_builder().with_alpha(*alpha).build()?;
    let seeds: Vec<u64> = (0..*replicas as u64).collect();
    let estimates = arching::analysis::sweep::run(&seeds, seed, |_, _, s| {
        let mut chain = ConfigurationChain::new(p, s)?;
        let mut pi = StickFraction::new(1)?;
        for _ in 0..*steps as u64 {
            pi.record(chain.step()?);
        }
        Ok::<_, arching::Error>((pi.estimate(), pi.autocorrelation_time()))
    })?;
    let w: f64 = estimates.iter().map(|(e, _)| e.std_error.powi(-2)).sum();
    let mean: f64 = estimates
        .iter()
        .map(|(e, _)| e.value * e.std_error.powi(-2))
        .sum::<f64>()
        / w;
    let chi2: f64 = estimates
        .iter()
        .map(|(e, _)| ((e.value - mean) / e.std_error).powi(2))
        .sum::<f64>()
        / (estimates.len() as f64 - 1.0);
    let spread = (estimates
        .iter()
        .map(|(e, _)| (e.value - mean).powi(2))
        .sum::<f64>()
        / (estimates.len() as f64 - 1.0))
        .sqrt();
    let reported = estimates.iter().map(|(e, _)| e.std_error).sum::<f64>() / estimates.len() as f64;
    let tau = estimates.iter().map(|(_, t)| t).sum::<f64>() / estimates.len() as f64;
    println!(
        "L = {l}, b = {b}, alpha = {alpha}: {} replicas of {steps} steps: pi_J = {mean:.5}, spread {spread:.5}, mean reported error {reported:.5}, reduced chi2 {chi2:.2} (expected 1 +- {:.2}), tau = {tau:.2}",
        estimates.len(),
        (2.0 / (estimates.len() as f64 - 1.0)).sqrt()
    );
    Ok(())
}
