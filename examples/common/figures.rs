//! The figures: each function measures, writes CSV and SVG into `ctx.out`, and returns
//! what `reproduce.rs` puts in its table.

use arching::analysis::critical::{
    ChainRun, CriticalEstimate, ProcessPoint, ProcessRun, drift_zero_fit, measure_process_sweep,
    slope_fit, stick_fraction_with, tau_fit,
};
use arching::analysis::fit::{Point, fit_power_law};
use arching::analysis::mean_field::{
    mean_field_sweep, p_s, q_s_fresh, stick_autocorrelation, two_state_alpha_c,
};
use arching::analysis::sweep;
use arching::analysis::tails::{TailRange, exponential_tail, power_law_tail, random_walk_survival};
use arching::{
    AnchoringWall, DefaultRng, Estimate, Lattice, Observables, Params, Propagator, SlipStats,
    StickSlipProcess, UniformQ, WallGrain, WallRule,
};
use rand::SeedableRng;

use super::{BoxResult, Ctx, Plot, Scale, Series, Style, bar, plot_svg, spinner, write_csv};

/// The paper's reference point: `L = 30`, `b = 1`, `R_c = 0.5`, `p = 0.01`.
pub fn paper_params() -> Params {
    Params::builder()
        .with_half_width(30)
        .with_aspect_ratio(1.0)
        .with_threshold(0.5)
        .with_noise(0.01)
        .build()
        .expect("valid parameters")
}

/// The three estimates of `alpha_c` at the paper's point, with the points behind them.
#[derive(Debug, Clone)]
pub struct CriticalPoint {
    /// Drift zero of the configuration chain.
    pub drift: CriticalEstimate,
    /// The number of chain steps it used in total.
    pub drift_steps: u64,
    /// `1/<tau>` fit (sliding side).
    pub tau: CriticalEstimate,
    /// `<s>` fit (jammed side).
    pub slope: CriticalEstimate,
    /// The sliding-side process points.
    pub sliding: Vec<ProcessPoint>,
    /// The jammed-side process points.
    pub jammed: Vec<ProcessPoint>,
}

/// alpha_c at the paper's point by the three estimators.
pub fn critical_point(ctx: &Ctx) -> BoxResult<CriticalPoint> {
    let params = paper_params();
    let m = ctx.mode;
    let pb = spinner("critical point: drift zero of the configuration chain");
    let found = arching::analysis::alpha_c(&params)
        .with_target_error(m.pick(0.002, 0.0005, 0.0002))
        .with_seed(sweep::point_seed(ctx.seed, 1))
        .run()?;
    let drift_steps = found.steps;
    // Every point the search measured: the bracket's probes and the refine points.
    let mut measured: Vec<(&str, &arching::analysis::critical::DriftPoint)> = found
        .bracket
        .points
        .iter()
        .map(|d| ("bracket", d))
        .chain(found.points.iter().map(|d| ("refine", d)))
        .collect();
    measured.sort_by(|a, b| a.1.alpha.total_cmp(&b.1.alpha));
    let rows: Vec<Vec<f64>> = measured
        .iter()
        .map(|(stage, d)| {
            vec![
                d.alpha,
                d.stick_fraction.value,
                d.stick_fraction.std_error,
                d.steps as f64,
                f64::from(u8::from(*stage == "refine")),
            ]
        })
        .collect();
    write_csv(
        &ctx.out.join("drift_zero.csv"),
        "alpha,pi_J,pi_J_err,steps,refine",
        &rows,
    )?;
    let fit = found.fit.fit;
    let ac = found.alpha_c;
    let (a_lo, a_hi) = (ac.value - 0.02, ac.value + 0.02);
    let inside = |d: &&arching::analysis::critical::DriftPoint| (a_lo..=a_hi).contains(&d.alpha);
    plot_svg(
        &ctx.out.join("drift_zero.svg"),
        &Plot {
            title: "Stick fraction of the configuration chain (L=30, b=1, R_c=0.5, p=0.01)",
            x: "alpha",
            y: "pi_J",
            x_scale: Scale::Lin,
            y_scale: Scale::Lin,
        },
        &[
            Series::new(
                "pi_J, refine points (regenerative errors)",
                found
                    .points
                    .iter()
                    .filter(inside)
                    .map(|d| (d.alpha, d.stick_fraction.value, d.stick_fraction.std_error))
                    .collect(),
                Style::Points,
            ),
            Series::new(
                format!("fit, pi_J = 1/2 at alpha = {ac:.4}"),
                [a_lo, a_hi]
                    .iter()
                    .map(|&a| (a, fit.intercept + fit.slope * a, 0.0))
                    .collect(),
                Style::Thin,
            ),
            Series::new("1/2", vec![(a_lo, 0.5, 0.0), (a_hi, 0.5, 0.0)], Style::Thin),
        ],
    )?;
    pb.finish_with_message(format!("drift zero: alpha_c = {ac:.4}"));
    let dz = found.fit;

    let pb = spinner("critical point: stick-slip runs on both sides (1/<tau>, <s>)");
    // Far enough from alpha_c that the return times' tail is cut off within the runs
    // (their mean has a reliable error), near enough for the straight line; the jammed
    // side's <s> is a mean over replicas, which needs at least 20 of them.
    let sliding_alphas = [0.79, 0.80, 0.81, 0.82];
    let jammed_alphas = [0.85, 0.86, 0.87, 0.88];
    let sliding = measure_process_sweep(
        &params,
        &sliding_alphas,
        &ProcessRun {
            t_end: m.pick(150_000, 400_000, 4_000_000),
            replicas: m.pick(2, 2, 8),
        },
        sweep::point_seed(ctx.seed, 2),
    )?;
    let jammed = measure_process_sweep(
        &params,
        &jammed_alphas,
        &ProcessRun {
            t_end: m.pick(4_000, 20_000, 200_000),
            replicas: m.pick(24, 32, 64),
        },
        sweep::point_seed(ctx.seed, 3),
    )?;
    let tau = tau_fit(&sliding)?;
    let slope = slope_fit(&jammed)?;
    let rows: Vec<Vec<f64>> = sliding
        .iter()
        .chain(&jammed)
        .map(|p| {
            let t = p.mean_tau();
            vec![
                p.alpha,
                t.value,
                t.std_error,
                p.returns.count() as f64,
                p.slope.value,
                p.slope.std_error,
            ]
        })
        .collect();
    write_csv(
        &ctx.out.join("critical_fits.csv"),
        "alpha,mean_tau,mean_tau_err,returns,mean_s,mean_s_err",
        &rows,
    )?;
    let line = |f: &CriticalEstimate, a: &[f64]| -> Vec<(f64, f64, f64)> {
        a.iter()
            .map(|&x| (x, f.fit.intercept + f.fit.slope * x, 0.0))
            .collect()
    };
    plot_svg(
        &ctx.out.join("critical_fits.svg"),
        &Plot {
            title: "Paper's estimators: 1/<tau> (sliding) and <s> (jammed)",
            x: "alpha",
            y: "1/<tau>  or  <s>",
            x_scale: Scale::Lin,
            y_scale: Scale::Lin,
        },
        &[
            Series::new(
                "1/<tau>",
                tau.points.iter().map(|p| (p.x, p.y, p.sigma)).collect(),
                Style::Points,
            ),
            Series::new(
                format!("fit: alpha_c = {:.4}", tau.alpha_c),
                line(&tau, &[0.79, tau.alpha_c.value]),
                Style::Thin,
            ),
            Series::new(
                "<s>",
                slope.points.iter().map(|p| (p.x, p.y, p.sigma)).collect(),
                Style::Points,
            ),
            Series::new(
                format!("fit: alpha_c = {:.4}", slope.alpha_c),
                line(&slope, &[slope.alpha_c.value, 0.88]),
                Style::Thin,
            ),
        ],
    )?;
    pb.finish_with_message(format!(
        "1/<tau>: alpha_c = {:.4}; <s>: alpha_c = {:.4}",
        tau.alpha_c, slope.alpha_c
    ));
    Ok(CriticalPoint {
        drift: dz,
        drift_steps,
        tau,
        slope,
        sliding,
        jammed,
    })
}

/// Return-time distributions approaching alpha_c from below, with the tail exponent.
/// Returns the exponent at the alpha closest to alpha_c.
pub fn return_times(ctx: &Ctx, sliding: &[ProcessPoint], alpha_c: f64) -> BoxResult<Estimate> {
    let mut series = Vec::new();
    let mut rows = Vec::new();
    let mut closest = None;
    for p in sliding {
        let surv = p.returns.survival();
        for &(x, s) in &surv {
            rows.push(vec![p.alpha, x as f64, s]);
        }
        series.push(Series::new(
            format!("alpha = {}", p.alpha),
            surv.iter().map(|&(x, s)| (x as f64, s, 0.0)).collect(),
            Style::Line,
        ));
        closest = Some(p);
    }
    write_csv(
        &ctx.out.join("return_times.csv"),
        "alpha,x,P_tau_ge_x",
        &rows,
    )?;
    let p = closest.ok_or("no sliding points")?;
    // The power law holds between a few steps and the crossover ~ 1/drift^2.
    // Upper cut: the largest x still reached by 30 return times.
    let h = p.returns.histogram();
    let xmax = h
        .bins()
        .map(|b| b.lower)
        .filter(|&x| h.count_at_least(x) >= 30)
        .max()
        .unwrap_or(30)
        .max(30);
    let gamma = power_law_tail(
        h,
        TailRange {
            min: 3,
            max: Some(xmax),
        },
    )?;
    let xs: Vec<f64> = (0..40).map(|k| 10f64.powf(k as f64 * 0.1)).collect();
    series.push(Series::new(
        "random walk, exact",
        xs.iter()
            .map(|&x| (x, random_walk_survival(x.round() as u64), 0.0))
            .collect(),
        Style::Thin,
    ));
    plot_svg(
        &ctx.out.join("return_times.svg"),
        &Plot {
            title: &format!(
                "P(tau >= x) below alpha_c = {alpha_c:.3}; tail exponent at alpha = {}: {:.3}",
                p.alpha, gamma
            ),
            x: "x",
            y: "P(tau >= x)",
            x_scale: Scale::Log,
            y_scale: Scale::Log,
        },
        &series,
    )?;
    Ok(gamma)
}

/// Points closer to alpha_c than this are left out of the exponent fits: there the
/// finite run, not the distance to alpha_c, limits `<tau>` and `<s>`.
const MIN_DISTANCE: f64 = 0.005;

/// `<tau>` against `alpha_c - alpha` and `<s>` against `alpha - alpha_c`, exponents.
pub fn critical_laws(
    ctx: &Ctx,
    sliding: &[ProcessPoint],
    jammed: &[ProcessPoint],
    alpha_c: f64,
) -> BoxResult<(Estimate, Estimate)> {
    let tau_pts: Vec<Point> = sliding
        .iter()
        .filter(|p| p.alpha < alpha_c - MIN_DISTANCE)
        .map(|p| Point::from_estimate(alpha_c - p.alpha, p.mean_tau()))
        .collect();
    let s_pts: Vec<Point> = jammed
        .iter()
        .filter(|p| p.alpha > alpha_c + MIN_DISTANCE)
        .map(|p| Point::from_estimate(p.alpha - alpha_c, p.slope))
        .collect();
    let ft = fit_power_law(&tau_pts)?;
    let fs = fit_power_law(&s_pts)?;
    let rows: Vec<Vec<f64>> = tau_pts
        .iter()
        .map(|p| vec![0.0, p.x, p.y, p.sigma])
        .chain(s_pts.iter().map(|p| vec![1.0, p.x, p.y, p.sigma]))
        .collect();
    write_csv(
        &ctx.out.join("critical_laws.csv"),
        "kind(0=tau;1=s),distance,value,err",
        &rows,
    )?;
    plot_svg(
        &ctx.out.join("critical_laws.svg"),
        &Plot {
            title: &format!(
                "<tau> ~ |d|^-{:.2}, <s> ~ d^{:.2} (d = alpha - {alpha_c:.4})",
                -ft.slope, fs.slope
            ),
            x: "|alpha - alpha_c|",
            y: "<tau>  or  <s>",
            x_scale: Scale::Log,
            y_scale: Scale::Log,
        },
        &[
            Series::new(
                "<tau>",
                tau_pts.iter().map(|p| (p.x, p.y, p.sigma)).collect(),
                Style::Points,
            ),
            Series::new(
                "<s>",
                s_pts.iter().map(|p| (p.x, p.y, p.sigma)).collect(),
                Style::Points,
            ),
        ],
    )?;
    let neg = ft.slope();
    Ok((neg.affine(0.0, -1.0), fs.slope()))
}

/// `x` with `digits` significant digits (`0.00316` rather than `0.0031622776601683794`).
fn significant(x: f64, digits: i32) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (digits - 1 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

/// One phase-diagram curve: alpha_c over a list of (p, R_c), for one b.
fn phase_curve(
    ctx: &Ctx,
    b: f64,
    points: &[(f64, f64)],
    target: f64,
    tag: u64,
) -> BoxResult<Vec<Estimate>> {
    let pb = bar(points.len() as u64, &format!("phase diagram b = {b}"));
    let res = sweep::run(
        points,
        sweep::point_seed(ctx.seed, tag),
        |_, &(p, rc), seed| {
            let params = paper_params()
                .to_builder()
                .with_aspect_ratio(b)
                .with_noise(p)
                .with_threshold(rc)
                .build()?;
            let r = arching::analysis::alpha_c(&params)
                .with_target_error(target)
                .with_seed(seed)
                .run()?;
            pb.inc(1);
            Ok(r.alpha_c)
        },
    )?;
    pb.finish();
    Ok(res)
}

/// Phase diagrams alpha_c(p) (R_c = 0.5) and alpha_c(R_c) (p = 0.1), b = 1 and 3.
pub fn phase_diagram(ctx: &Ctx) -> BoxResult<Vec<String>> {
    let m = ctx.mode;
    let np = m.pick(4, 7, 13);
    let ps: Vec<f64> = (0..np)
        .map(|k| 10f64.powf(-3.0 + 3.0 * k as f64 / (np - 1) as f64))
        .collect();
    let nr = m.pick(3, 5, 10);
    let rcs: Vec<f64> = (0..nr)
        .map(|k| 0.05 + 0.95 * k as f64 / (nr - 1) as f64)
        .collect();
    // The target error of every point (analysis::alpha_c): the cost follows it, and
    // every point has its error bar.
    let target = m.pick(0.005, 0.002, 0.0005);
    let mut out = Vec::new();
    let mut rows = Vec::new();
    let mut s_p = Vec::new();
    let mut s_r = Vec::new();
    for (bi, &b) in [1.0, 3.0].iter().enumerate() {
        let by_p: Vec<(f64, f64)> = ps.iter().map(|&p| (p, 0.5)).collect();
        let ac = phase_curve(ctx, b, &by_p, target, 10 + bi as u64)?;
        for (&(p, rc), a) in by_p.iter().zip(&ac) {
            rows.push(vec![b, p, rc, a.value, a.std_error]);
        }
        s_p.push(Series::new(
            format!("b = {b}, R_c = 0.5"),
            ps.iter()
                .zip(&ac)
                .map(|(&p, a)| (p, a.value, a.std_error))
                .collect(),
            Style::Points,
        ));
        let by_r: Vec<(f64, f64)> = rcs.iter().map(|&r| (0.1, r)).collect();
        let ar = phase_curve(ctx, b, &by_r, target, 20 + bi as u64)?;
        for (&(p, rc), a) in by_r.iter().zip(&ar) {
            rows.push(vec![b, p, rc, a.value, a.std_error]);
        }
        s_r.push(Series::new(
            format!("b = {b}, p = 0.1"),
            rcs.iter()
                .zip(&ar)
                .map(|(&r, a)| (r, a.value, a.std_error))
                .collect(),
            Style::Points,
        ));
        let pairs = |xs: &[f64], ys: &[Estimate], name: &str| {
            xs.iter()
                .zip(ys)
                .map(|(x, y)| format!("{name} = {}: {y:.4}", significant(*x, 3)))
                .collect::<Vec<_>>()
                .join("; ")
        };
        out.push(format!(
            "alpha_c(p) at R_c = 0.5, b = {b}: {}",
            pairs(&ps, &ac, "p")
        ));
        out.push(format!(
            "alpha_c(R_c) at p = 0.1, b = {b}: {}",
            pairs(&rcs, &ar, "R_c")
        ));
    }
    write_csv(
        &ctx.out.join("phase_diagram.csv"),
        "b,p,R_c,alpha_c,alpha_c_err",
        &rows,
    )?;
    plot_svg(
        &ctx.out.join("phase_diagram_p.svg"),
        &Plot {
            title: "alpha_c(p), R_c = 0.5, L = 30 (drift zero)",
            x: "p",
            y: "alpha_c",
            x_scale: Scale::Log,
            y_scale: Scale::Lin,
        },
        &s_p,
    )?;
    plot_svg(
        &ctx.out.join("phase_diagram_rc.svg"),
        &Plot {
            title: "alpha_c(R_c), p = 0.1, L = 30 (drift zero)",
            x: "R_c",
            y: "alpha_c",
            x_scale: Scale::Lin,
            y_scale: Scale::Lin,
        },
        &s_r,
    )?;
    Ok(out)
}

/// Mean field: p_s(alpha), q_s(p) at alpha_c(p = 0.1), the two-state prediction and the
/// stick/slip autocorrelation.
pub fn mean_field(ctx: &Ctx, alpha_c_paper: f64) -> BoxResult<Vec<String>> {
    let m = ctx.mode;
    let samples = m.pick(1_000, 6_000, 50_000);
    let params = paper_params();
    let mut out = Vec::new();
    let pb = spinner("mean field: p_s(alpha)");
    let alphas: Vec<f64> = (0..=20).map(|k| k as f64 / 20.0).collect();
    let ps: Vec<Estimate> = sweep::run(&alphas, sweep::point_seed(ctx.seed, 30), |_, &a, s| {
        p_s(&params.to_builder().with_alpha(a).build()?, samples / 2, s)
    })?;
    pb.finish();
    // alpha_c at p = 0.1 by the drift zero.
    let pb = spinner("mean field: alpha_c(p = 0.1) and q_s(p)");
    let p01 = params.to_builder().with_noise(0.1).build()?;
    let ac01 = arching::analysis::alpha_c(&p01)
        .with_target_error(m.pick(0.002, 0.0005, 0.0002))
        .with_seed(sweep::point_seed(ctx.seed, 31))
        .run()?
        .alpha_c;
    let at = p01.to_builder().with_alpha(ac01.value).build()?;
    let noises: Vec<f64> = vec![0.0, 0.001, 0.003, 0.01, 0.03, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0];
    let qs: Vec<Estimate> = sweep::run(&noises, sweep::point_seed(ctx.seed, 32), |_, &p, s| {
        q_s_fresh(&at, p, samples, s)
    })?;
    let ps_at = p_s(&at, 4 * samples, sweep::point_seed(ctx.seed, 33))?;
    pb.finish();
    let q_at = |p: f64| qs[noises.iter().position(|&x| x == p).expect("listed")];
    out.push(format!("alpha_c(p = 0.1) by the drift zero: {ac01:.4}"));
    out.push(format!(
        "at that alpha: p_s = {ps_at:.4}, 1 - p_s = {:.4}",
        1.0 - ps_at.value
    ));
    out.push(format!("q_s(0) = {:.4} (exactly 0 expected)", q_at(0.0)));
    out.push(format!("q_s(1) = {:.4} (= p_s expected)", q_at(1.0)));
    out.push(format!(
        "q_s(0.1) = {:.4} vs 1 - p_s = {:.4} (equal if the two-state picture were exact)",
        q_at(0.1),
        1.0 - ps_at.value
    ));
    // Two-state predictions of alpha_c at p = 0.1 and p = 0.01.
    let mut two = Vec::new();
    for (k, &(p, lo, hi, measured)) in [
        (0.1, 0.80, 0.95, ac01.value),
        (0.01, 0.78, 0.90, alpha_c_paper),
    ]
    .iter()
    .enumerate()
    {
        let base = params.to_builder().with_noise(p).build()?;
        let grid: Vec<f64> = (0..7).map(|j| lo + (hi - lo) * j as f64 / 6.0).collect();
        let mf = mean_field_sweep(
            &base,
            &grid,
            samples,
            sweep::point_seed(ctx.seed, 34 + k as u64),
        )?;
        let pred = two_state_alpha_c(&mf);
        match pred {
            Ok(pr) => out.push(format!(
                "two-state prediction at p = {p}: alpha_c = {pr:.4} (measured {measured:.4})"
            )),
            Err(e) => out.push(format!("two-state prediction at p = {p}: {e}")),
        }
        two.push(mf);
    }
    // Autocorrelation of the stick/slip sequence at the paper's point.
    let lags = 200;
    let ac = stick_autocorrelation(
        &params.to_builder().with_alpha(alpha_c_paper).build()?,
        5_000,
        m.pick(50_000, 300_000, 3_000_000),
        lags,
        sweep::point_seed(ctx.seed, 36),
    )?;
    let tau_int = 0.5 + ac.iter().skip(1).take_while(|&&c| c > 0.0).sum::<f64>();
    out.push(format!(
        "stick/slip autocorrelation at alpha_c, p = 0.01: C(1) = {:.3}, C(10) = {:.3}, C(100) = {:.3}; integrated time ~ {tau_int:.1} steps",
        ac[1], ac[10], ac[100]
    ));
    let mut rows: Vec<Vec<f64>> = alphas
        .iter()
        .zip(&ps)
        .map(|(&a, e)| vec![0.0, a, e.value, e.std_error])
        .collect();
    rows.extend(
        noises
            .iter()
            .zip(&qs)
            .map(|(&p, e)| vec![1.0, p, e.value, e.std_error]),
    );
    rows.extend(
        ac.iter()
            .enumerate()
            .map(|(l, &c)| vec![2.0, l as f64, c, 0.0]),
    );
    write_csv(
        &ctx.out.join("mean_field.csv"),
        "kind(0=p_s(alpha);1=q_s(p);2=C(lag)),x,value,err",
        &rows,
    )?;
    plot_svg(
        &ctx.out.join("mean_field_ps.svg"),
        &Plot {
            title: "p_s(alpha), fresh configurations (L=30, b=1, R_c=0.5)",
            x: "alpha",
            y: "p_s",
            x_scale: Scale::Lin,
            y_scale: Scale::Lin,
        },
        &[Series::new(
            "p_s",
            alphas
                .iter()
                .zip(&ps)
                .map(|(&a, e)| (a, e.value, e.std_error))
                .collect(),
            Style::Points,
        )],
    )?;
    plot_svg(
        &ctx.out.join("mean_field_qs.svg"),
        &Plot {
            title: &format!("q_s(p) at alpha = {:.4} = alpha_c(p = 0.1)", ac01.value),
            x: "p",
            y: "q_s",
            x_scale: Scale::Lin,
            y_scale: Scale::Lin,
        },
        &[
            Series::new(
                "q_s (fresh stuck configuration)",
                noises
                    .iter()
                    .zip(&qs)
                    .map(|(&p, e)| (p, e.value, e.std_error))
                    .collect(),
                Style::Points,
            ),
            Series::new(
                "1 - p_s",
                vec![(0.0, 1.0 - ps_at.value, 0.0), (1.0, 1.0 - ps_at.value, 0.0)],
                Style::Thin,
            ),
            Series::new(
                "p_s",
                vec![(0.0, ps_at.value, 0.0), (1.0, ps_at.value, 0.0)],
                Style::Thin,
            ),
        ],
    )?;
    Ok(out)
}

/// Slip heights and intervals on both sides of the transition, exponential tail rates.
pub fn slip_statistics(ctx: &Ctx) -> BoxResult<Vec<String>> {
    let t_end = ctx.mode.pick(20_000, 200_000, 2_000_000);
    let alphas = [0.83, 0.85];
    let stats: Vec<SlipStats> =
        sweep::run(&alphas, sweep::point_seed(ctx.seed, 40), |_, &a, s| {
            let mut proc =
                StickSlipProcess::new(paper_params().to_builder().with_alpha(a).build()?, s)?;
            let mut st = SlipStats::new();
            proc.run_until_time(t_end, &mut st)?;
            Ok(st)
        })?;
    let mut out = Vec::new();
    let mut rows = Vec::new();
    let mut series = Vec::new();
    for (&a, st) in alphas.iter().zip(&stats) {
        let h = exponential_tail(st.heights(), TailRange { min: 1, max: None });
        let i = exponential_tail(st.intervals(), TailRange { min: 1, max: None });
        let fmt = |r: &arching::Result<Estimate>| match r {
            Ok(e) => format!("{e:.4}"),
            Err(e) => format!("({e})"),
        };
        out.push(format!(
            "alpha = {a}: {} slip events, <height> = {:.3}, height tail rate {}; <interval> = {:.3}, interval tail rate {}",
            st.events(),
            st.mean_height(),
            fmt(&h),
            st.mean_interval(),
            fmt(&i)
        ));
        for (kind, hist) in [(0.0, st.heights()), (1.0, st.intervals())] {
            let n = hist.total() as f64;
            for (x, s) in hist.survival() {
                rows.push(vec![a, kind, x as f64, s]);
            }
            series.push(Series::new(
                format!(
                    "{} at alpha = {a}",
                    if kind == 0.0 { "height" } else { "interval" }
                ),
                hist.survival()
                    .into_iter()
                    .map(|(x, s)| (x as f64, s, (s * (1.0 - s) / n).sqrt()))
                    .collect(),
                Style::Line,
            ));
        }
    }
    write_csv(
        &ctx.out.join("slip_statistics.csv"),
        "alpha,kind(0=height;1=interval),x,P_ge_x",
        &rows,
    )?;
    plot_svg(
        &ctx.out.join("slip_statistics.svg"),
        &Plot {
            title: "Slip heights and intervals between slips: P(X >= x)",
            x: "x",
            y: "P(X >= x)",
            x_scale: Scale::Lin,
            y_scale: Scale::Log,
        },
        &series,
    )?;
    Ok(out)
}

/// alpha_c(L) for L in {10, 20, 30, 60, 120} (b = 1, p = 0.01).
pub fn finite_size(ctx: &Ctx) -> BoxResult<Vec<(usize, Estimate)>> {
    let ls: Vec<usize> = ctx.mode.pick(
        vec![10, 20, 30],
        vec![10, 20, 30, 60, 120],
        vec![10, 20, 30, 60, 120],
    );
    let target = ctx.mode.pick(0.005, 0.002, 0.0005);
    let pb = bar(ls.len() as u64, "finite size");
    let res = sweep::run(&ls, sweep::point_seed(ctx.seed, 50), |_, &l, s| {
        // b = 1 at every size: H = 2L (`to_builder` alone would keep H = 60).
        let params = paper_params()
            .to_builder()
            .with_half_width(l)
            .with_aspect_ratio(1.0)
            .build()?;
        let r = arching::analysis::alpha_c(&params)
            .with_target_error(target)
            .with_seed(s)
            .run()?;
        pb.inc(1);
        Ok(r.alpha_c)
    })?;
    pb.finish();
    let rows: Vec<Vec<f64>> = ls
        .iter()
        .zip(&res)
        .map(|(&l, a)| vec![l as f64, a.value, a.std_error])
        .collect();
    write_csv(
        &ctx.out.join("finite_size.csv"),
        "L,alpha_c,alpha_c_err",
        &rows,
    )?;
    plot_svg(
        &ctx.out.join("finite_size.svg"),
        &Plot {
            title: "alpha_c(L), b = 1, R_c = 0.5, p = 0.01 (drift zero)",
            x: "1/L",
            y: "alpha_c",
            x_scale: Scale::Lin,
            y_scale: Scale::Lin,
        },
        &[Series::new(
            "alpha_c",
            ls.iter()
                .zip(&res)
                .map(|(&l, a)| (1.0 / l as f64, a.value, a.std_error))
                .collect(),
            Style::Points,
        )],
    )?;
    Ok(ls.into_iter().zip(res).collect())
}

/// Load fields of one sliding and one jammed configuration, log colour scale.
pub fn arches(ctx: &Ctx) -> BoxResult<Vec<String>> {
    let params = paper_params().to_builder().with_alpha(0.838).build()?;
    let mut rng = DefaultRng::seed_from_u64(sweep::point_seed(ctx.seed, 60));
    let mut prop = Propagator::new(&params);
    let mut out = Vec::new();
    let (mut found_slip, mut found_stick) = (false, false);
    let mut lattice = Lattice::uniform(&params, &mut rng)?;
    for _ in 0..10_000 {
        if found_slip && found_stick {
            break;
        }
        lattice.redraw_all(&mut rng)?;
        let field = prop.field(&lattice, 1.0)?;
        let slips = field.balance().transmits();
        let name = if slips { "sliding" } else { "jammed" };
        if (slips && found_slip) || (!slips && found_stick) {
            continue;
        }
        let l = params.half_width() as isize;
        let grid: Vec<Vec<f64>> = (0..=params.height())
            .map(|n| {
                (-l..=l)
                    .map(|i| {
                        field
                            .load(i, n)
                            .map_or(f64::NAN, |w| if w > 0.0 { w.log10() } else { f64::NAN })
                    })
                    .collect()
            })
            .collect();
        let rows: Vec<Vec<f64>> = (0..=params.height())
            .flat_map(|n| (-l..=l).map(move |i| (i, n)))
            .map(|(i, n)| vec![i as f64, n as f64, field.load(i, n).unwrap_or(0.0)])
            .collect();
        write_csv(
            &ctx.out.join(format!("arches_{name}.csv")),
            "i,n,load",
            &rows,
        )?;
        super::heatmap_svg(
            &ctx.out.join(format!("arches_{name}.svg")),
            &format!(
                "{name} configuration, alpha = 0.838, F = 1: F_fs = {:.2e}",
                field.balance().free_surface()
            ),
            &grid,
            "log10 load",
        )?;
        out.push(format!(
            "{name}: F_fs/F = {:.3e}",
            field.balance().transmitted_fraction()
        ));
        if slips {
            found_slip = true;
        } else {
            found_stick = true;
        }
    }
    Ok(out)
}

/// Force traces at alpha = 0.83 and 0.85 (the paper's figure 2), as SVG.
pub fn force_traces(ctx: &Ctx) -> BoxResult<Vec<String>> {
    let t_end = ctx.mode.pick(20_000, 100_000, 1_000_000);
    let alphas = [0.83, 0.85];
    let traces = sweep::run(&alphas, sweep::point_seed(ctx.seed, 70), |_, &a, s| {
        let mut proc =
            StickSlipProcess::new(paper_params().to_builder().with_alpha(a).build()?, s)?;
        let mut obs = Observables::new().with_trace((t_end / 20_000).max(1))?;
        proc.run_until_time(t_end, &mut obs)?;
        Ok(obs)
    })?;
    let series: Vec<Series> = alphas
        .iter()
        .zip(&traces)
        .map(|(a, o)| {
            let tr = o.trace.as_ref().expect("trace requested");
            Series::new(
                format!("alpha = {a}"),
                tr.samples()
                    .iter()
                    .map(|&(t, k)| (t as f64, k as f64, 0.0))
                    .collect(),
                Style::Line,
            )
        })
        .collect();
    let rows: Vec<Vec<f64>> = traces[0]
        .trace
        .as_ref()
        .expect("trace requested")
        .samples()
        .iter()
        .zip(traces[1].trace.as_ref().expect("trace requested").samples())
        .map(|(&(t, k83), &(_, k85))| vec![t as f64, k83 as f64, k85 as f64])
        .collect();
    write_csv(
        &ctx.out.join("force_trace.csv"),
        "t,F_alpha_0.83,F_alpha_0.85",
        &rows,
    )?;
    plot_svg(
        &ctx.out.join("force_trace.svg"),
        &Plot {
            title: "F(t), L = 30, b = 1, R_c = 0.5, p = 0.01",
            x: "t",
            y: "F",
            x_scale: Scale::Lin,
            y_scale: Scale::Lin,
        },
        &series,
    )?;
    Ok(alphas
        .iter()
        .zip(&traces)
        .map(|(a, o)| {
            format!(
                "alpha = {a}: s = F/t = {:.4}, {} returns to zero",
                o.slope.slope(),
                o.returns.count()
            )
        })
        .collect())
}

/// The paper's anchoring walls, except that the wall grains of some rows are never
/// anchored (they split with their own `q` like any unanchored wall grain).
#[derive(Debug, Clone)]
struct AnchoringExceptRows(Vec<usize>);

impl WallRule for AnchoringExceptRows {
    fn wall_fraction(&self, grain: &WallGrain) -> f64 {
        if self.0.contains(&grain.row) {
            grain.outward()
        } else {
            AnchoringWall.wall_fraction(grain)
        }
    }
}

/// How much a convention at the bottom or top row moves `alpha_c` (drift zero at the
/// paper's point): the wall grains of the bottom and/or top row not anchored, and one
/// row fewer or more (`H = 59`, `61` instead of `round(2 b L) = 60`). Every variant is
/// measured at the same `alpha` values with the same seeds (common random numbers), so
/// the differences are sharper than the errors of each value suggest.
pub fn conventions(ctx: &Ctx) -> BoxResult<Vec<(String, Estimate)>> {
    let steps = ctx.mode.pick(40_000, 150_000, 3_000_000);
    let run = ChainRun::for_noise(0.01, steps);
    // Wide enough for every variant's root (one moves it to about 0.86).
    let alphas: Vec<f64> = (0..12).map(|j| 0.80 + 0.0075 * f64::from(j)).collect();
    let h = paper_params().height();
    let variants: Vec<(&str, usize, Vec<usize>)> = vec![
        (
            "docs/MODEL.md conventions (H = 60, every wall grain may anchor)",
            h,
            vec![],
        ),
        ("bottom-row wall grains never anchored", h, vec![0]),
        ("top-row wall grains never anchored", h, vec![h]),
        (
            "bottom- and top-row wall grains never anchored",
            h,
            vec![0, h],
        ),
        ("one row fewer (H = 59)", h - 1, vec![]),
        ("one row more (H = 61)", h + 1, vec![]),
    ];
    let points: Vec<(usize, f64)> = (0..variants.len())
        .flat_map(|v| alphas.iter().map(move |&a| (v, a)))
        .collect();
    let pb = bar(points.len() as u64, "conventions");
    let base = sweep::point_seed(ctx.seed, 90);
    let measured = sweep::run(&points, base, |index, &(v, alpha), _| {
        let (_, height, ref rows) = variants[v];
        let params = paper_params()
            .to_builder()
            .with_height(height)
            .with_alpha(alpha)
            .build()?;
        // Common random numbers: the same seed for the same alpha in every variant.
        let seed = sweep::point_seed(base, index % alphas.len() as u64);
        let r = stick_fraction_with(
            &params,
            UniformQ,
            AnchoringExceptRows(rows.clone()),
            &run,
            seed,
        );
        pb.inc(1);
        r
    })?;
    pb.finish();
    let mut out = Vec::new();
    let mut rows = Vec::new();
    for (v, (name, _, _)) in variants.iter().enumerate() {
        let pts = &measured[v * alphas.len()..(v + 1) * alphas.len()];
        let ac = drift_zero_fit(pts)?.alpha_c;
        rows.push(vec![v as f64, ac.value, ac.std_error]);
        out.push(((*name).to_string(), ac));
    }
    write_csv(
        &ctx.out.join("conventions.csv"),
        "variant,alpha_c,alpha_c_err",
        &rows,
    )?;
    Ok(out)
}
