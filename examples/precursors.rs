//! Precursors: do slips announce themselves, and under which noise rule?
//!
//! The paper ends: "our model fails to capture 'precursor' effects before the slip ...
//! This is related to our simple rule where each grain can 'move' under the influence
//! of the external noise with equal probability." This study tests that sentence. At
//! the paper's point (L = 30, b = 1, R_c = 0.5, p = 0.01) it runs the paper's uniform
//! noise and four other rules (docs/MODEL.md, "Noise rules"): load-dependent with
//! gamma = +2 and gamma = -1, walls only, and a depth profile rising from 0 at the
//! bottom to 2p at the top. For each rule it finds alpha_c (`analysis::alpha_c` with
//! the rule), then runs the process at that alpha_c and at a common alpha (the
//! uniform rule's alpha_c), and measures:
//! - the hazard h(j) (is it flat after j = 1, as the two-state picture says?);
//! - superposed epochs of four signals of the stuck configuration before each slip,
//!   against their baseline;
//! - the ROC area of each signal for "the next test slips", and its correlation with
//!   the size of the slip event that follows;
//! - the cost to the critical laws: alpha_c, the tail exponent of P(tau >= x)
//!   (1/2 for a random walk; from replicas started at F = 0), and the two-state
//!   prediction h(0) + q_s = 1 at alpha_c.
//!
//! Writes `precursors_summary.csv`, `precursors_hazard.csv`/`.svg` and
//! `precursors_epochs.csv`/`.svg` (the load front) into the output folder, and prints
//! the tables of RESULTS.md ("Precursors").
//!
//! ```text
//! cargo run --release --example precursors -- --quick   # within a minute
//! cargo run --release --example precursors              # the numbers of RESULTS.md
//! ```

use std::process::ExitCode;
use std::time::Instant;

use arching::analysis::alpha_c;
use arching::analysis::tails::{TailRange, power_law_tail};
use arching::noise::NoiseRule;
use arching::precursors::{self, Epochs, Flatness, Hazard, Signal};
use arching::{
    DepthNoise, Estimate, LoadNoise, Params, ReturnTimes, StickSlipProcess, UniformNoise, WallNoise,
};
use common::{BoxResult, Ctx, Plot, Scale, Series, Style, plot_svg, write_csv};

/// Ages of the hazard shown; lags of the epochs.
const MAX_AGE: usize = 40;
const MAX_LAG: usize = 10;

/// What one run of a rule at one alpha measured.
struct Run {
    alpha: f64,
    hazard: Hazard,
    /// The flatness test of the hazard, or why it could not be made.
    flat: Result<Flatness, String>,
    epochs: Epochs,
    /// The return-time tail exponent at alpha_c, or why it was not measured.
    tail: Result<Estimate, String>,
    share: Estimate,
    steps: u64,
}

/// One rule: its alpha_c and its two runs.
struct RuleStudy {
    name: String,
    alpha_c: Estimate,
    at_critical: Run,
    at_common: Run,
}

fn fmt(e: &Estimate) -> String {
    if e.value.is_nan() {
        return "n/a".to_string();
    }
    if e.std_error == 0.0 {
        return format!("{:.6} (exact)", e.value);
    }
    let digits = if e.std_error > 0.0 && e.std_error.is_finite() {
        (-(e.std_error.log10().floor()) as i32 + 1).clamp(1, 6) as usize
    } else {
        4
    };
    let mark = if e.is_reliable() { "" } else { " (unreliable)" };
    format!("{:.*} ± {:.*}{mark}", digits, e.value, digits, e.std_error)
}

fn measure<N: NoiseRule + Clone>(
    params: &Params,
    rule: &N,
    alpha: f64,
    steps: u64,
    seed: u64,
) -> BoxResult<Run> {
    let p = params.to_builder().with_alpha(alpha).build()?;
    let mut process = StickSlipProcess::new(p, seed)?.with_noise(rule.clone())?;
    let mut hazard = Hazard::new(MAX_AGE)?;
    let mut epochs = Epochs::new(&p, &Signal::ALL, MAX_LAG)?;
    precursors::run(&mut process, steps, &mut epochs, &mut hazard)?;
    Ok(Run {
        alpha,
        flat: hazard.flatness().map_err(|e| e.to_string()),
        hazard,
        epochs,
        tail: Err("not measured at this alpha".to_string()),
        share: process.redraw_share(),
        steps,
    })
}

/// The exponent of `P(tau >= x) ~ x^-gamma` at `alpha` (1/2 for a random walk at its
/// critical point), or why it was not measured.
///
/// Below a few stick runs, `P(tau >= x)` is the survival of one run of sticks, which
/// falls like `(1 - q_s)^x`: the random-walk law holds only for `x` well beyond
/// `1 / q_s`. The fit range is `5 / q_s ..= 50 / q_s` (cut lower where fewer than 30
/// return times reach `x`), on `replicas` processes started at `F = 0` and run for
/// `500 / q_s` time units each, so that a small error in alpha_c (a drift `d`) bends
/// the tail only beyond `x ~ 1 / d^2`.
fn tail_exponent<N: NoiseRule + Clone>(
    params: &Params,
    rule: &N,
    alpha: f64,
    q_s: f64,
    replicas: u64,
    seed: u64,
) -> BoxResult<Result<Estimate, String>> {
    if !(q_s > 0.0 && q_s < 1.0) {
        return Ok(Err(format!("no q_s to set the range (q_s = {q_s})")));
    }
    let x_min = (5.0 / q_s).ceil() as u64;
    let length = 100 * x_min;
    let p = params.to_builder().with_alpha(alpha).build()?;
    let mut returns = ReturnTimes::new();
    for r in 0..replicas {
        let mut process = StickSlipProcess::new(p, seed + r)?.with_noise(rule.clone())?;
        process.run_until_time(length, &mut returns)?;
    }
    let h = returns.histogram();
    let xmax = h
        .bins()
        .map(|b| b.lower)
        .filter(|&x| h.count_at_least(x) >= 30)
        .max()
        .unwrap_or(0)
        .min(10 * x_min);
    if xmax < 4 * x_min {
        return Ok(Err(format!(
            "too few long returns: 30 reach only x = {xmax}, the range starts at {x_min}"
        )));
    }
    Ok(power_law_tail(
        h,
        TailRange {
            min: x_min,
            max: Some(xmax),
        },
    )
    .map_err(|e| e.to_string()))
}

fn study<N: NoiseRule + Clone + 'static>(
    ctx: &Ctx,
    params: &Params,
    name: &str,
    rule: N,
    common_alpha: Option<f64>,
    index: u64,
) -> BoxResult<RuleStudy> {
    let start = Instant::now();
    let target = ctx.mode.pick(0.004, 0.0015, 0.0005);
    let steps = ctx.mode.pick(40_000, 600_000, 6_000_000);
    let found = alpha_c(params)
        .with_noise(rule.clone())
        .with_target_error(target)
        .with_seed(ctx.seed + 100 * index)
        .run()?;
    let ac = found.alpha_c;
    if !ac.value.is_finite() || !(0.0..=1.0).contains(&ac.value) {
        return Err(format!("{name}: alpha_c = {} outside [0, 1]", ac.value).into());
    }
    let mut at_critical = measure(params, &rule, ac.value, steps, ctx.seed + 100 * index + 1)?;
    let q_s = at_critical
        .flat
        .as_ref()
        .map_or(f64::NAN, |f| f.pooled.value);
    at_critical.tail = tail_exponent(
        params,
        &rule,
        ac.value,
        q_s,
        ctx.mode.pick(10, 60, 300),
        ctx.seed + 100 * index + 50_000,
    )?;
    let common = common_alpha.unwrap_or(ac.value);
    let at_common = measure(params, &rule, common, steps, ctx.seed + 100 * index + 2)?;
    eprintln!(
        "{name}: alpha_c = {} in {:.1} s",
        fmt(&ac),
        start.elapsed().as_secs_f64()
    );
    Ok(RuleStudy {
        name: name.to_string(),
        alpha_c: ac,
        at_critical,
        at_common,
    })
}

fn run() -> BoxResult<()> {
    let ctx = common::parse_args("precursors")?;
    let start = Instant::now();
    let params = common::figures::paper_params();
    let p = params.noise();
    let mut rules = Vec::new();
    let uniform = study(&ctx, &params, "uniform (paper)", UniformNoise, None, 0)?;
    let common_alpha = uniform.alpha_c.value;
    rules.push(uniform);
    rules.push(study(
        &ctx,
        &params,
        "load, gamma = +2",
        LoadNoise::new(2.0, p)?,
        Some(common_alpha),
        1,
    )?);
    rules.push(study(
        &ctx,
        &params,
        "load, gamma = -1",
        LoadNoise::new(-1.0, p)?,
        Some(common_alpha),
        2,
    )?);
    rules.push(study(
        &ctx,
        &params,
        "walls only",
        WallNoise,
        Some(common_alpha),
        3,
    )?);
    rules.push(study(
        &ctx,
        &params,
        "depth, 0 to 2p",
        DepthNoise::linear(&params, 0.0, 2.0 * p)?,
        Some(common_alpha),
        4,
    )?);

    report(&ctx, &rules, common_alpha)?;
    println!(
        "\n{} mode, {:.0} s in all",
        ctx.mode.name(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

fn report(ctx: &Ctx, rules: &[RuleStudy], common_alpha: f64) -> BoxResult<()> {
    println!("Precursors at L = 30, b = 1, R_c = 0.5, p = 0.01 (each rule at its own alpha_c)\n");
    println!(
        "| rule | share redrawn per stick | alpha_c | h(0) = p_s | q_s (h pooled, j >= 1) | h(0) + q_s (two-state: 1) | slope dh/dj | chi2 / dof | tail exponent |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut summary = Vec::new();
    for (r_index, r) in rules.iter().enumerate() {
        let run = &r.at_critical;
        let h0 = run.hazard.hazard(0);
        let (pooled, sum, slope, chi) = match &run.flat {
            Ok(f) => {
                let sum = Estimate::new(
                    h0.value + f.pooled.value,
                    (h0.std_error.powi(2) + f.pooled.std_error.powi(2)).sqrt(),
                );
                (
                    fmt(&f.pooled),
                    fmt(&sum),
                    fmt(&f.slope),
                    format!("{:.1} / {} (j = 1..={})", f.chi2, f.dof, f.last),
                )
            }
            Err(why) => {
                let none = format!("not measured: {why}");
                (none.clone(), none.clone(), none.clone(), none)
            }
        };
        let tail = match &run.tail {
            Ok(t) => fmt(t),
            Err(why) => format!("not measured: {why}"),
        };
        println!(
            "| {} | {} | {} | {} | {pooled} | {sum} | {slope} | {chi} | {tail} |",
            r.name,
            fmt(&run.share),
            fmt(&r.alpha_c),
            fmt(&h0),
        );
        summary.push(vec![
            r_index as f64,
            r.alpha_c.value,
            r.alpha_c.std_error,
            run.share.value,
            h0.value,
            h0.std_error,
            run.flat.as_ref().map_or(f64::NAN, |f| f.pooled.value),
            run.flat.as_ref().map_or(f64::NAN, |f| f.pooled.std_error),
            run.flat.as_ref().map_or(f64::NAN, |f| f.slope.value),
            run.flat.as_ref().map_or(f64::NAN, |f| f.slope.std_error),
            run.tail.as_ref().map_or(f64::NAN, |t| t.value),
            run.tail.as_ref().map_or(f64::NAN, |t| t.std_error),
        ]);
    }
    write_csv(
        &ctx.out.join("precursors_summary.csv"),
        "rule,alpha_c,alpha_c_err,share,h0,h0_err,q_s,q_s_err,slope,slope_err,tail,tail_err",
        &summary,
    )?;

    for (label, pick) in [
        ("at its own alpha_c", 0usize),
        (&*format!("at the common alpha = {common_alpha:.4}"), 1),
    ] {
        println!(
            "\nSkill of each signal {label}: ROC area for \"the next test slips\" (0.5: none), and the correlation with the size of the slip event that follows\n"
        );
        let names: Vec<&str> = Signal::ALL.iter().map(|s| s.name()).collect();
        println!(
            "| rule | alpha | {} | size correlation, load front |",
            names.join(" | ")
        );
        println!("|---|---|{}---|", "---|".repeat(names.len()));
        for r in rules {
            let run = if pick == 0 {
                &r.at_critical
            } else {
                &r.at_common
            };
            let aucs: Vec<String> = (0..Signal::ALL.len())
                .map(|k| fmt(&run.epochs.roc_area(k)))
                .collect();
            println!(
                "| {} | {:.4} | {} | {} |",
                r.name,
                run.alpha,
                aucs.join(" | "),
                fmt(&run.epochs.size_correlation(0))
            );
        }
    }

    println!(
        "\nSuperposed epochs at alpha_c: load front m tests before a slip, minus its baseline (mean over all stuck tested configurations)\n"
    );
    println!("| rule | baseline | m = 1 | m = 2 | m = 5 | m = 10 |");
    println!("|---|---|---|---|---|---|");
    let mut epoch_rows = Vec::new();
    let mut epoch_series = Vec::new();
    let mut hazard_rows = Vec::new();
    let mut hazard_series = Vec::new();
    for (r_index, r) in rules.iter().enumerate() {
        let e = &r.at_critical.epochs;
        let base = e.baseline(0);
        let diff = |m: usize| {
            let v = e.epoch(0, m);
            let mut d = Estimate::new(
                v.value - base.value,
                (v.std_error.powi(2) + base.std_error.powi(2)).sqrt(),
            );
            if !v.is_reliable() {
                d = d.with_reliability(v.reliability);
            }
            d
        };
        println!(
            "| {} | {} | {} | {} | {} | {} |",
            r.name,
            fmt(&base),
            fmt(&diff(1)),
            fmt(&diff(2)),
            fmt(&diff(5)),
            fmt(&diff(10))
        );
        let mut pts = Vec::new();
        for m in 1..=MAX_LAG {
            let d = diff(m);
            for k in 0..Signal::ALL.len() {
                let v = e.epoch(k, m);
                let b = e.baseline(k);
                epoch_rows.push(vec![
                    r_index as f64,
                    k as f64,
                    m as f64,
                    v.value,
                    v.std_error,
                    b.value,
                    b.std_error,
                ]);
            }
            if d.value.is_finite() {
                pts.push((m as f64, d.value, d.std_error));
            }
        }
        epoch_series.push(Series::new(r.name.clone(), pts, Style::Points));
        let h = &r.at_critical.hazard;
        let mut pts = Vec::new();
        for j in 0..MAX_AGE {
            let e = h.hazard(j);
            hazard_rows.push(vec![
                r_index as f64,
                j as f64,
                h.at_risk(j) as f64,
                e.value,
                e.std_error,
            ]);
            if e.is_reliable() {
                pts.push((j as f64, e.value, e.std_error));
            }
        }
        hazard_series.push(Series::new(r.name.clone(), pts, Style::Points));
    }
    write_csv(
        &ctx.out.join("precursors_epochs.csv"),
        "rule,signal,lag,mean,mean_err,baseline,baseline_err",
        &epoch_rows,
    )?;
    write_csv(
        &ctx.out.join("precursors_hazard.csv"),
        "rule,j,at_risk,h,h_err",
        &hazard_rows,
    )?;
    plot_svg(
        &ctx.out.join("precursors_hazard.svg"),
        &Plot {
            title: "hazard h(j) at alpha_c: slip probability after j sticks",
            x: "j (sticks since the last slip)",
            y: "h(j)",
            x_scale: Scale::Lin,
            y_scale: Scale::Lin,
        },
        &hazard_series,
    )?;
    plot_svg(
        &ctx.out.join("precursors_epochs.svg"),
        &Plot {
            title: "load front m tests before a slip, minus its baseline (alpha_c)",
            x: "m (tests before the slip)",
            y: "front(m) - baseline",
            x_scale: Scale::Lin,
            y_scale: Scale::Lin,
        },
        &epoch_series,
    )?;
    let steps: u64 = rules
        .iter()
        .map(|r| r.at_critical.steps + r.at_common.steps)
        .sum();
    println!(
        "\n{steps} process steps in all (alpha_c searches apart); files in {}",
        ctx.out.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    common::exit_on_error(run())
}
