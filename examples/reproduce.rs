//! Reproduces Claudin & Bouchaud (1998) and the extensions of issue 4 in one command, and
//! prints the reproduced critical point next to the paper's.
//!
//! ```text
//! cargo run --release --example reproduce            # about 74 s on an idle 2-core machine
//! cargo run --release --example reproduce -- --quick # about 22 s
//! cargo run --release --example reproduce -- --full  # publication quality (hours)
//! cargo run --release --example reproduce -- --out DIR --seed S
//! ```
//!
//! Every figure is written as CSV and SVG into the output folder (default `output/`).
//! The numbers are the same on any number of threads: every parameter point is seeded
//! from the base seed and its index.

use std::time::Instant;

use common::{BoxResult, figures, parse_args};

/// The paper's values at L = 30, b = 1, R_c = 0.5, p = 0.01.
const PAPER_ALPHA_C: f64 = 0.838;
const PAPER_TAU: (f64, f64) = (0.839, 0.004);
const PAPER_S: (f64, f64) = (0.837, 0.004);

fn main() -> std::process::ExitCode {
    common::exit_on_error(run())
}

fn run() -> BoxResult<()> {
    let ctx = parse_args("reproduce")?;
    let start = Instant::now();
    println!(
        "reproduce ({} mode, seed {}, {} threads) -> {}",
        ctx.mode.name(),
        ctx.seed,
        arching::analysis::sweep::threads(),
        ctx.out.display()
    );
    println!("Each stage below prints its wall time when it is done; the figures go to");
    println!(
        "{} as CSV and SVG, and the summary follows at the end.",
        ctx.out.display()
    );
    let lap = |what: &str, t: Instant| println!("  [{what}: {:.1} s]", t.elapsed().as_secs_f64());

    let t = Instant::now();
    let cp = figures::critical_point(&ctx)?;
    lap("critical point", t);
    let ac = cp.drift.alpha_c;

    let t = Instant::now();
    let gamma = figures::return_times(&ctx, &cp.sliding, ac.value)?;
    let (nu_tau, nu_s) = figures::critical_laws(&ctx, &cp.sliding, &cp.jammed, ac.value)?;
    lap("return times, critical laws", t);

    let t = Instant::now();
    let traces = figures::force_traces(&ctx)?;
    let arches = figures::arches(&ctx)?;
    lap("force traces, arches", t);

    let t = Instant::now();
    let slips = figures::slip_statistics(&ctx)?;
    lap("slip statistics", t);

    let t = Instant::now();
    let mf = figures::mean_field(&ctx, ac.value)?;
    lap("mean field", t);

    let t = Instant::now();
    let fs = figures::finite_size(&ctx)?;
    lap("finite size", t);

    let t = Instant::now();
    let pd = figures::phase_diagram(&ctx)?;
    lap("phase diagrams", t);

    let t = Instant::now();
    let conv = figures::conventions(&ctx)?;
    lap("boundary conventions", t);

    println!();
    println!("Critical point at L = 30, b = 1, R_c = 0.5, p = 0.01 (the paper's figure 2)");
    println!("Each row: an estimator of alpha_c (or of an exponent) with its standard error,");
    println!("the paper's value, and this crate minus the paper, in brackets in units of the");
    println!("combined standard error (the drift zero is compared with the paper's 0.838,");
    println!("which has no error bar).");
    println!("| estimator | this crate | paper | difference (sigma) |");
    println!("|---|---|---|---|");
    let row = |name: &str, e: arching::Estimate, paper: Option<(f64, f64)>| {
        let (pv, pe) = paper.unwrap_or((PAPER_ALPHA_C, f64::NAN));
        let comb = if pe.is_finite() {
            e.std_error.hypot(pe)
        } else {
            e.std_error
        };
        let z = (e.value - pv) / comb;
        let paper_txt = if pe.is_finite() {
            format!("{pv:.3} +- {pe:.3}")
        } else {
            format!("{pv:.3}")
        };
        println!(
            "| {name} | {e:.4} | {paper_txt} | {:+.4} ({z:+.1}) |",
            e.value - pv
        );
        z
    };
    let z_drift = row(
        &format!("drift zero, pi_J = 1/2 ({} chain steps)", cp.drift_steps),
        ac,
        None,
    );
    let z_tau = row(
        "linear fit of 1/<tau>, sliding side",
        cp.tau.alpha_c,
        Some(PAPER_TAU),
    );
    let z_s = row(
        "linear fit of <s>, jammed side",
        cp.slope.alpha_c,
        Some(PAPER_S),
    );
    println!(
        "| tail exponent of P(tau >= x) at alpha = {} | {gamma:.3} | 1/2 | {:+.3} |",
        cp.sliding.last().map_or(f64::NAN, |p| p.alpha),
        gamma.value - 0.5
    );
    println!(
        "| exponent of <tau> ~ (alpha_c - alpha)^-x | {nu_tau:.3} | 1 | {:+.3} |",
        nu_tau.value - 1.0
    );
    println!(
        "| exponent of <s> ~ (alpha - alpha_c)^x | {nu_s:.3} | 1 | {:+.3} |",
        nu_s.value - 1.0
    );
    println!();
    println!("Agreement with the paper (more than 3 combined standard errors apart: DISAGREES):");
    for (name, z) in [("drift zero", z_drift), ("1/<tau>", z_tau), ("<s>", z_s)] {
        if z.abs() > 3.0 {
            println!(
                "DISAGREES: {name} differs from the paper by {z:+.1} combined standard errors. \
                 Expected, not a bug: the paper leaves some boundary conventions unstated, and \
                 the ones this crate fixes (docs/MODEL.md) put alpha_c a few thousandths \
                 lower; the table of boundary conventions below measures the shift of each, \
                 and RESULTS.md discusses the gap."
            );
        } else {
            println!(
                "agrees: {name} is within {:.1} combined standard errors of the paper",
                z.abs()
            );
        }
    }
    println!(
        "(reduced chi2 of the fits, near 1 when a straight line fits within the errors: \
         pi_J {:.2}, 1/<tau> {:.2}, <s> {:.2})",
        cp.drift.fit.reduced_chi2(),
        cp.tau.fit.reduced_chi2(),
        cp.slope.fit.reduced_chi2()
    );
    println!();
    println!("What each figure shows, in numbers:");
    for line in traces
        .iter()
        .chain(&arches)
        .chain(&slips)
        .chain(&mf)
        .chain(&pd)
    {
        println!("{line}");
    }
    for (l, a) in &fs {
        println!("finite size: L = {l}: alpha_c = {a:.4}");
    }
    println!();
    println!("How boundary conventions move alpha_c (drift zero, common random numbers):");
    println!("'shift' is the change from the first row (this crate's conventions); 'paper -");
    println!("this' is how far the paper's 0.838 lies above each variant.");
    println!("| convention | alpha_c | shift | paper - this |");
    println!("|---|---|---|---|");
    for (name, a) in &conv {
        println!(
            "| {name} | {a:.4} | {:+.4} | {:+.4} |",
            a.value - conv[0].1.value,
            PAPER_ALPHA_C - a.value
        );
    }
    println!();
    println!("total time {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}
