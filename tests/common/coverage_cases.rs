//! The coverage cases shared by `tests/coverage.rs` (small sizes, in `cargo test`) and
//! `examples/coverage.rs` (large sizes, the table in RESULTS.md): for every estimator of
//! the crate that returns a value with an error, a case whose answer is known exactly
//! and, where affordable, the model against a long reference run.
//!
//! A case is run as `replicas` independent replicas, replica `j` seeded by
//! `point_seed(base, j)` through the crate's sweep machinery (in parallel, the same
//! numbers on any thread count), and the z-scores `(estimate - truth) / std_error` are
//! collected by `arching::stats::Coverage`.

#![allow(dead_code)] // each includer uses a different part

use arching::analysis::critical::{
    ChainRun, DriftPoint, ProcessPoint, ProcessRun, drift_zero_fit, measure_process, slope_fit,
    stick_fraction, tau_fit,
};
use arching::analysis::mean_field::{self, MeanFieldPoint, q_s_fresh, two_state_alpha_c};
use arching::analysis::sweep;
use arching::analysis::tails::{TailRange, exponential_tail, power_law_tail};
use arching::stats::{Coverage, binomial};
use arching::{
    ConfigurationChain, DefaultRng, Estimate, Moments, Observables, Observer, Params, Phase,
    Return, ReturnTimes, SlipEvent, SlipStats, Slope, Step, StickFraction, StickSlipProcess,
    Transitions,
};
use rand::{RngExt, SeedableRng};

/// One estimator on one law.
pub struct Case {
    /// The estimator, as in the coverage table.
    pub estimator: &'static str,
    /// The law of the data, as in the coverage table.
    pub law: &'static str,
    /// What "sample size" counts.
    pub unit: &'static str,
    /// The exact answer, or a long reference run (`reference(seed)`).
    pub truth: Truth,
    /// One replica: the estimate from `size` samples with generator seed `seed`.
    pub replica: fn(u64, u64) -> Estimate,
}

/// Where a case's true value comes from.
pub enum Truth {
    /// Known exactly.
    Exact(f64),
    /// A long run of the same estimator, `run(size, seed)` at `size` samples (64 times
    /// the large size, for the alpha_c search a target 50 times finer than the small
    /// one): its error (an eighth of a replica's at the large size) shifts all z-scores
    /// alike and is added to the mean z-score's sampling error.
    Reference(fn(u64, u64) -> Estimate, u64),
}

/// Runs `replicas` replicas of `case` at `size` samples and returns their coverage
/// (and the truth used), against the case's full reference run.
pub fn coverage(case: &Case, size: u64, replicas: u64, seed: u64) -> (Coverage, f64) {
    coverage_against(case, size, replicas, seed, u64::MAX)
}

/// [`coverage`] with the reference run cut to at most `reference` samples (the tests at
/// the small sizes: 64 times the replicas' size, an eighth of a replica's error, as the
/// full reference is at the large size).
pub fn coverage_against(
    case: &Case,
    size: u64,
    replicas: u64,
    seed: u64,
    reference: u64,
) -> (Coverage, f64) {
    let (truth, truth_error) = match case.truth {
        Truth::Exact(x) => (x, 0.0),
        Truth::Reference(f, full) => {
            let r = f(full.min(reference), sweep::point_seed(seed, u64::MAX));
            (r.value, r.std_error)
        }
    };
    let idx: Vec<u64> = (0..replicas).collect();
    let estimates = sweep::run(&idx, seed, |_, _, s| Ok((case.replica)(size, s)))
        .expect("replicas do not fail");
    let mut c = Coverage::new().with_truth_error(truth_error);
    for e in &estimates {
        c.add(e, truth);
    }
    (c, truth)
}

fn rng(seed: u64) -> DefaultRng {
    DefaultRng::seed_from_u64(seed)
}

/// A geometric sample on `1, 2, ...` with mean `mean` (`P(k) = (1 - r) r^(k - 1)`,
/// `r = 1 - 1 / mean`).
fn geometric(rng: &mut DefaultRng, mean: f64) -> u64 {
    let r = 1.0 - 1.0 / mean;
    let u: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    1 + (u.ln() / r.ln()).floor() as u64
}

fn undefined() -> Estimate {
    Estimate::new(f64::NAN, f64::NAN)
}

// ---------------------------------------------------------------- Markov chains

/// The two-state chain: stick -> slip with probability `A`, slip -> stick with `B`,
/// started in the stick state (not the stationary law: the burn-in is the estimator's).
const A: f64 = 0.05;
const B: f64 = 0.08;

fn markov_steps(n: u64, seed: u64, mut f: impl FnMut(Phase, Option<Phase>)) {
    let mut r = rng(seed);
    let mut state = Phase::Stick;
    let mut prev = None;
    for _ in 0..n {
        let u: f64 = r.random();
        state = match state {
            Phase::Stick if u < A => Phase::Slip,
            Phase::Slip if u < B => Phase::Stick,
            s => s,
        };
        f(state, prev);
        prev = Some(state);
    }
}

fn step(phase: Phase, previous: Option<Phase>) -> Step {
    Step {
        phase,
        tested: true,
        previous,
        k: 1,
        t: 0,
        force: 1.0,
        time: 0.0,
        returned_to_zero: false,
        ended_slip_event: None,
        return_time: None,
    }
}

fn pi_markov(n: u64, seed: u64) -> Estimate {
    let mut pi = StickFraction::new(1).expect("batch 1");
    markov_steps(n, seed, |p, _| pi.record(p));
    pi.estimate()
}

fn transitions_markov(n: u64, seed: u64) -> Transitions {
    let mut t = Transitions::new();
    markov_steps(n, seed, |p, prev| {
        let s = step(p, prev);
        match p {
            Phase::Stick => t.on_stick(&s),
            Phase::Slip => t.on_slip(&s),
        }
    });
    t
}

fn p_s_markov(n: u64, seed: u64) -> Estimate {
    transitions_markov(n, seed).p_s()
}

fn q_s_markov(n: u64, seed: u64) -> Estimate {
    transitions_markov(n, seed).q_s()
}

// ---------------------------------------------------------------- i.i.d. samples

const TAU_MEAN: f64 = 5.0;

fn mean_tau_geometric(n: u64, seed: u64) -> Estimate {
    let mut r = rng(seed);
    let mut returns = ReturnTimes::new();
    let mut t = 0;
    for _ in 0..n {
        let tau = geometric(&mut r, TAU_MEAN);
        t += tau;
        returns.on_return_to_zero(&Return { t, tau });
    }
    returns.mean()
}

/// Slip heights geometric with mean `HEIGHT_MEAN`, intervals geometric with mean
/// `INTERVAL_MEAN`: `n` events.
const HEIGHT_MEAN: f64 = 3.0;
const INTERVAL_MEAN: f64 = 8.0;

fn slips_geometric(n: u64, seed: u64) -> SlipStats {
    let mut r = rng(seed);
    let mut slips = SlipStats::new();
    let mut t = 0;
    for _ in 0..n {
        t += geometric(&mut r, INTERVAL_MEAN);
        let height = geometric(&mut r, HEIGHT_MEAN);
        slips.on_slip_event_end(&SlipEvent {
            height,
            t,
            k_before: height,
            reached_zero: false,
        });
    }
    slips
}

fn mean_height_geometric(n: u64, seed: u64) -> Estimate {
    slips_geometric(n, seed).mean_height()
}

fn mean_interval_geometric(n: u64, seed: u64) -> Estimate {
    slips_geometric(n, seed).mean_interval()
}

/// The rate of a geometric law of mean `m` on `1, 2, ...`: `-ln(1 - 1/m)`.
fn geometric_rate(mean: f64) -> f64 {
    -(1.0 - 1.0 / mean).ln()
}

fn height_rate_geometric(n: u64, seed: u64) -> Estimate {
    let range = TailRange { min: 1, max: None };
    exponential_tail(slips_geometric(n, seed).heights(), range).unwrap_or_else(|_| undefined())
}

fn interval_rate_geometric(n: u64, seed: u64) -> Estimate {
    let range = TailRange { min: 1, max: None };
    exponential_tail(slips_geometric(n, seed).intervals(), range).unwrap_or_else(|_| undefined())
}

/// A Pareto law of exponent `GAMMA` truncated to `[9.5, 1000.5)`, rounded to integers:
/// the law `power_law_tail` assumes over `TailRange { min: 10, max: Some(1000) }`.
const GAMMA: f64 = 0.5;

fn gamma_pareto(n: u64, seed: u64) -> Estimate {
    let mut r = rng(seed);
    let (a, b) = (9.5f64, 1000.5f64);
    let span = 1.0 - (a / b).powf(GAMMA);
    let mut h = arching::Histogram::new();
    for _ in 0..n {
        let u: f64 = r.random();
        let x = a * (1.0 - u * span).powf(-1.0 / GAMMA);
        h.add(x.round() as u64);
    }
    let range = TailRange {
        min: 10,
        max: Some(1000),
    };
    power_law_tail(&h, range).unwrap_or_else(|_| undefined())
}

/// The slope `s = F(T) / T` of an unreflected walk of `SLOPE_T` steps, up with
/// probability `(1 + s) / 2`: `E[s] = s` exactly. `n` walks, their mean (as
/// `measure_process` averages replicas).
const SLOPE_T: u64 = 50;

fn walk_slope(r: &mut DefaultRng, drift: f64) -> f64 {
    let mut slope = Slope::new();
    let mut f = 0.0;
    for t in 1..=SLOPE_T {
        f += if r.random::<f64>() < 0.5 * (1.0 + drift) {
            1.0
        } else {
            -1.0
        };
        let mut s = step(Phase::Stick, None);
        s.force = f;
        s.time = t as f64;
        slope.on_stick(&s);
    }
    slope.slope()
}

fn slope_walk_estimate(n: u64, seed: u64, drift: f64) -> Estimate {
    let mut r = rng(seed);
    let mut m = Moments::new();
    for _ in 0..n {
        m.add(walk_slope(&mut r, drift));
    }
    m.estimate()
}

fn slope_walk(n: u64, seed: u64) -> Estimate {
    slope_walk_estimate(n, seed, 0.2)
}

// ---------------------------------------------------------------- fits

/// A chain with stationary stick fraction `pi` that keeps its state with probability
/// 0.8 and otherwise draws it afresh (`tau = (1 + 0.8) / (2 * 0.2) = 4.5`).
fn lazy_bernoulli(pi: f64, n: u64, seed: u64) -> Estimate {
    let mut r = rng(seed);
    let mut acc = StickFraction::new(1).expect("batch 1");
    let mut stick = r.random::<f64>() < pi;
    for _ in 0..n {
        if r.random::<f64>() >= 0.8 {
            stick = r.random::<f64>() < pi;
        }
        acc.record(if stick { Phase::Stick } else { Phase::Slip });
    }
    acc.estimate()
}

const FIT_ALPHAS: [f64; 5] = [0.3, 0.4, 0.5, 0.6, 0.7];

/// `pi(alpha) = 0.5 + 0.6 (alpha - 0.5)`: `alpha_c = 0.5`.
fn alpha_c_drift_synthetic(n: u64, seed: u64) -> Estimate {
    let points: Vec<DriftPoint> = FIT_ALPHAS
        .iter()
        .enumerate()
        .map(|(j, &alpha)| DriftPoint {
            alpha,
            stick_fraction: lazy_bernoulli(
                0.5 + 0.6 * (alpha - 0.5),
                n,
                sweep::point_seed(seed, j as u64),
            ),
            steps: n,
        })
        .collect();
    drift_zero_fit(&points).map_or_else(|_| undefined(), |e| e.alpha_c)
}

/// `<tau>(alpha) = 1 / (1 - alpha)` (geometric return times): `1/<tau>` vanishes at
/// `alpha_c = 1`.
fn alpha_c_tau_synthetic(n: u64, seed: u64) -> Estimate {
    let points: Vec<ProcessPoint> = [0.5, 0.6, 0.7, 0.8]
        .iter()
        .enumerate()
        .map(|(j, &alpha)| {
            let mut r = rng(sweep::point_seed(seed, j as u64));
            let mut returns = ReturnTimes::new();
            let mut t = 0;
            for _ in 0..n {
                let tau = geometric(&mut r, 1.0 / (1.0 - alpha));
                t += tau;
                returns.on_return_to_zero(&Return { t, tau });
            }
            ProcessPoint {
                alpha,
                returns,
                slope: undefined(),
            }
        })
        .collect();
    tau_fit(&points).map_or_else(|_| undefined(), |e| e.alpha_c)
}

/// `<s>(alpha) = alpha - 0.5` (walks of drift `alpha - 0.5`): `alpha_c = 0.5`.
fn alpha_c_slope_synthetic(n: u64, seed: u64) -> Estimate {
    let points: Vec<ProcessPoint> = [0.6, 0.7, 0.8, 0.9]
        .iter()
        .enumerate()
        .map(|(j, &alpha)| ProcessPoint {
            alpha,
            returns: ReturnTimes::new(),
            slope: slope_walk_estimate(n, sweep::point_seed(seed, j as u64), alpha - 0.5),
        })
        .collect();
    slope_fit(&points).map_or_else(|_| undefined(), |e| e.alpha_c)
}

/// Bernoulli counts with `p_s(alpha) = 0.9 - 0.5 alpha`, `q_s(alpha) = 0.5 - 0.3 alpha`:
/// `q_s + p_s - 1 = 0.4 - 0.8 alpha` vanishes at `alpha_c = 0.5`.
fn two_state_synthetic(n: u64, seed: u64) -> Estimate {
    let points: Vec<MeanFieldPoint> = FIT_ALPHAS
        .iter()
        .enumerate()
        .map(|(j, &alpha)| {
            let mut r = rng(sweep::point_seed(seed, j as u64));
            let mut count = |p: f64| (0..n).filter(|_| r.random::<f64>() < p).count() as u64;
            let ps = count(0.9 - 0.5 * alpha);
            let qs = count(0.5 - 0.3 * alpha);
            MeanFieldPoint {
                alpha,
                p_s: binomial(ps, n),
                q_s: binomial(qs, n),
            }
        })
        .collect();
    two_state_alpha_c(&points).unwrap_or_else(|_| undefined())
}

// ---------------------------------------------------------------- the model

/// A small lattice near its critical point (L = 5, b = 1, R_c = 0.5, p = 0.05).
fn model(alpha: f64) -> Params {
    Params::builder()
        .with_half_width(5)
        .with_aspect_ratio(1.0)
        .with_threshold(0.5)
        .with_noise(0.05)
        .with_alpha(alpha)
        .build()
        .expect("valid parameters")
}

/// The model's alpha for the pi_J, p_s and q_s cases (pi_J near 1/2 here).
const MODEL_ALPHA: f64 = 0.8;

fn pi_model(n: u64, seed: u64) -> Estimate {
    let mut chain = ConfigurationChain::new(model(MODEL_ALPHA), seed).expect("valid chain");
    let mut pi = StickFraction::new(1).expect("batch 1");
    for _ in 0..n {
        pi.record(chain.step().expect("chain step"));
    }
    pi.estimate()
}

fn pi_cycles_model(n: u64, seed: u64) -> Estimate {
    let mut chain = ConfigurationChain::new(model(MODEL_ALPHA), seed).expect("valid chain");
    let mut pi = arching::StickCycles::new();
    for _ in 0..n {
        pi.record(chain.step().expect("chain step"));
    }
    pi.estimate()
}

/// The one-call `alpha_c` at target error `1 / n` (the "size" is the inverse target).
fn alpha_c_model(n: u64, seed: u64) -> Estimate {
    arching::analysis::alpha_c(&model(0.5))
        .with_target_error(1.0 / n as f64)
        .with_seed(seed)
        .run()
        .map_or_else(|_| undefined(), |r| r.alpha_c)
}

fn p_s_model(n: u64, seed: u64) -> Estimate {
    mean_field::p_s(&model(MODEL_ALPHA), n, seed).unwrap_or_else(|_| undefined())
}

fn q_s_model(n: u64, seed: u64) -> Estimate {
    q_s_fresh(&model(MODEL_ALPHA), 0.05, n, seed).unwrap_or_else(|_| undefined())
}

/// The stick-slip process on the sliding side, run for `n` time units.
const PROCESS_ALPHA: f64 = 0.7;

fn process_observables(n: u64, seed: u64) -> Observables {
    let mut process = StickSlipProcess::new(model(PROCESS_ALPHA), seed).expect("valid process");
    let mut obs = Observables::new();
    process.run_until_time(n, &mut obs).expect("process runs");
    obs
}

fn mean_tau_model(n: u64, seed: u64) -> Estimate {
    process_observables(n, seed).returns.mean()
}

fn mean_height_model(n: u64, seed: u64) -> Estimate {
    process_observables(n, seed).slips.mean_height()
}

fn mean_interval_model(n: u64, seed: u64) -> Estimate {
    process_observables(n, seed).slips.mean_interval()
}

fn height_rate_model(n: u64, seed: u64) -> Estimate {
    let obs = process_observables(n, seed);
    exponential_tail(obs.slips.heights(), TailRange { min: 1, max: None })
        .unwrap_or_else(|_| undefined())
}

/// `<s>` over `n` replicas of the process on the jammed side (alpha = 0.95) until
/// `t = 200`.
fn slope_model(n: u64, seed: u64) -> Estimate {
    let run = ProcessRun {
        t_end: 200,
        replicas: n as usize,
    };
    measure_process(&model(0.95), &run, seed).map_or_else(|_| undefined(), |p| p.slope)
}

/// `alpha_c` by the drift zero of the model, from chains of `n` steps at five alphas.
fn alpha_c_drift_model(n: u64, seed: u64) -> Estimate {
    let run = ChainRun {
        burn_in: 0,
        steps: n,
        batch: 1,
        stepping: None,
    };
    let points: Vec<DriftPoint> = [0.70, 0.75, 0.80, 0.85, 0.90]
        .iter()
        .enumerate()
        .map(|(j, &alpha)| {
            stick_fraction(&model(alpha), &run, sweep::point_seed(seed, j as u64))
                .expect("chain runs")
        })
        .collect();
    drift_zero_fit(&points).map_or_else(|_| undefined(), |e| e.alpha_c)
}

/// The tail exponent of the model's return times near the critical point
/// (alpha = 0.75), over `TailRange { min: 2, max: Some(200) }`, from a run of `n` time
/// units.
fn gamma_model(n: u64, seed: u64) -> Estimate {
    let mut process = StickSlipProcess::new(model(0.75), seed).expect("valid process");
    let mut returns = ReturnTimes::new();
    process
        .run_until_time(n, &mut returns)
        .expect("process runs");
    let range = TailRange {
        min: 2,
        max: Some(200),
    };
    power_law_tail(returns.histogram(), range).unwrap_or_else(|_| undefined())
}

/// `alpha_c` by `1/<tau>` from one run of `n` time units at four sliding-side alphas.
fn alpha_c_tau_model(n: u64, seed: u64) -> Estimate {
    let run = ProcessRun {
        t_end: n,
        replicas: 1,
    };
    let points: Vec<ProcessPoint> = [0.50, 0.55, 0.60, 0.65]
        .iter()
        .enumerate()
        .map(|(j, &alpha)| {
            measure_process(&model(alpha), &run, sweep::point_seed(seed, j as u64))
                .expect("process runs")
        })
        .collect();
    tau_fit(&points).map_or_else(|_| undefined(), |e| e.alpha_c)
}

/// `alpha_c` by `<s>` from `n` replicas until `t = 200` at four jammed-side alphas
/// (below alpha = 1, where every replica sticks every step: `s = 1` with no spread).
fn alpha_c_slope_model(n: u64, seed: u64) -> Estimate {
    let run = ProcessRun {
        t_end: 200,
        replicas: n as usize,
    };
    let points: Vec<ProcessPoint> = [0.85, 0.88, 0.91, 0.94]
        .iter()
        .enumerate()
        .map(|(j, &alpha)| {
            measure_process(&model(alpha), &run, sweep::point_seed(seed, j as u64))
                .expect("process runs")
        })
        .collect();
    slope_fit(&points).map_or_else(|_| undefined(), |e| e.alpha_c)
}

/// The two-state prediction of the model from `n` configurations per alpha (p_s and
/// q_s at five alphas).
fn two_state_model(n: u64, seed: u64) -> Estimate {
    let points: Vec<MeanFieldPoint> = [0.70, 0.75, 0.80, 0.85, 0.90]
        .iter()
        .enumerate()
        .map(|(j, &alpha)| {
            let p = model(alpha);
            let s = sweep::point_seed(seed, j as u64);
            MeanFieldPoint {
                alpha,
                p_s: mean_field::p_s(&p, n, s).unwrap_or_else(|_| undefined()),
                q_s: q_s_fresh(&p, 0.05, n, s ^ 0x5555).unwrap_or_else(|_| undefined()),
            }
        })
        .collect();
    two_state_alpha_c(&points).unwrap_or_else(|_| undefined())
}

/// Every case. `small` is the size run in `cargo test`, `large` the one of the example.
///
/// The small sizes of the fitted `alpha_c` keep the slope's relative error near 5%: with
/// a noisier slope the delta-method error of a root (the fitted line's error at the
/// root over the slope) grows with the root's own deviation, so it over-covers (at 20%
/// relative error the 2-sigma coverage is about 98%, measured).
pub struct Sized {
    /// The case.
    pub case: Case,
    /// The small sample size.
    pub small: u64,
    /// The large sample size.
    pub large: u64,
}

/// The exact cases (cheap).
pub fn exact_cases() -> Vec<Sized> {
    vec![
        Sized {
            case: Case {
                estimator: "pi_J (StickFraction)",
                law: "two-state Markov chain, tau = 7.2, started off stationarity",
                unit: "steps",
                truth: Truth::Exact(B / (A + B)),
                replica: pi_markov,
            },
            small: 5_000,
            large: 200_000,
        },
        Sized {
            case: Case {
                estimator: "p_s (Transitions)",
                law: "two-state Markov chain",
                unit: "steps",
                truth: Truth::Exact(1.0 - B),
                replica: p_s_markov,
            },
            small: 5_000,
            large: 200_000,
        },
        Sized {
            case: Case {
                estimator: "q_s (Transitions)",
                law: "two-state Markov chain",
                unit: "steps",
                truth: Truth::Exact(A),
                replica: q_s_markov,
            },
            small: 5_000,
            large: 200_000,
        },
        Sized {
            case: Case {
                estimator: "<tau> (ReturnTimes)",
                law: "geometric return times, mean 5",
                unit: "returns",
                truth: Truth::Exact(TAU_MEAN),
                replica: mean_tau_geometric,
            },
            small: 1_000,
            large: 200_000,
        },
        Sized {
            case: Case {
                estimator: "<s> (Slope over replicas)",
                law: "random walk with drift 0.2, 50 steps",
                unit: "walks",
                truth: Truth::Exact(0.2),
                replica: slope_walk,
            },
            small: 30,
            large: 10_000,
        },
        Sized {
            case: Case {
                estimator: "mean slip height",
                law: "geometric heights, mean 3",
                unit: "events",
                truth: Truth::Exact(HEIGHT_MEAN),
                replica: mean_height_geometric,
            },
            small: 1_000,
            large: 200_000,
        },
        Sized {
            case: Case {
                estimator: "mean slip interval",
                law: "geometric intervals, mean 8",
                unit: "events",
                truth: Truth::Exact(INTERVAL_MEAN),
                replica: mean_interval_geometric,
            },
            small: 1_000,
            large: 200_000,
        },
        Sized {
            case: Case {
                estimator: "slip-height tail rate",
                law: "geometric heights, rate ln(3/2)",
                unit: "events",
                truth: Truth::Exact(geometric_rate(HEIGHT_MEAN)),
                replica: height_rate_geometric,
            },
            small: 1_000,
            large: 20_000,
        },
        Sized {
            case: Case {
                estimator: "slip-interval tail rate",
                law: "geometric intervals, rate ln(8/7)",
                unit: "events",
                truth: Truth::Exact(geometric_rate(INTERVAL_MEAN)),
                replica: interval_rate_geometric,
            },
            small: 1_000,
            large: 20_000,
        },
        Sized {
            case: Case {
                estimator: "tail exponent gamma",
                law: "Pareto 1/2 on [10, 1000], rounded",
                unit: "samples",
                truth: Truth::Exact(GAMMA),
                replica: gamma_pareto,
            },
            small: 200,
            large: 20_000,
        },
        Sized {
            case: Case {
                estimator: "alpha_c, drift zero",
                law: "5 chains, pi linear in alpha, tau = 4.5",
                unit: "steps per alpha",
                truth: Truth::Exact(0.5),
                replica: alpha_c_drift_synthetic,
            },
            small: 20_000,
            large: 200_000,
        },
        Sized {
            case: Case {
                estimator: "alpha_c, 1/<tau>",
                law: "4 alphas, geometric tau, 1/<tau> linear",
                unit: "returns per alpha",
                truth: Truth::Exact(1.0),
                replica: alpha_c_tau_synthetic,
            },
            small: 1_000,
            large: 20_000,
        },
        Sized {
            case: Case {
                estimator: "alpha_c, <s>",
                law: "4 alphas, walks with linear drift",
                unit: "walks per alpha",
                truth: Truth::Exact(0.5),
                replica: alpha_c_slope_synthetic,
            },
            small: 100,
            large: 5_000,
        },
        Sized {
            case: Case {
                estimator: "alpha_c, two-state prediction",
                law: "5 alphas, Bernoulli p_s and q_s linear",
                unit: "samples per alpha",
                truth: Truth::Exact(0.5),
                replica: two_state_synthetic,
            },
            small: 2_000,
            large: 20_000,
        },
    ]
}

/// The model cases (L = 5), against a long run of the same estimator: 64 times the
/// large size.
pub fn model_cases() -> Vec<Sized> {
    vec![
        Sized {
            case: Case {
                estimator: "pi_J (StickFraction)",
                law: "model L = 5, p = 0.05, alpha = 0.8",
                unit: "steps",
                truth: Truth::Reference(pi_model, 64 * 100_000),
                replica: pi_model,
            },
            small: 20_000,
            large: 100_000,
        },
        Sized {
            case: Case {
                estimator: "pi_J (StickCycles, regenerative)",
                law: "model L = 5, p = 0.05, alpha = 0.8",
                unit: "steps",
                truth: Truth::Reference(pi_cycles_model, 64 * 100_000),
                replica: pi_cycles_model,
            },
            small: 20_000,
            large: 100_000,
        },
        Sized {
            case: Case {
                estimator: "alpha_c (analysis::alpha_c)",
                law: "model L = 5, p = 0.05, target 1/size",
                unit: "1 / target error",
                truth: Truth::Reference(alpha_c_model, 5_000),
                replica: alpha_c_model,
            },
            small: 100,
            large: 500,
        },
        Sized {
            case: Case {
                estimator: "p_s (mean_field::p_s)",
                law: "model L = 5, alpha = 0.8",
                unit: "configurations",
                truth: Truth::Reference(p_s_model, 64 * 10_000),
                replica: p_s_model,
            },
            small: 200,
            large: 10_000,
        },
        Sized {
            case: Case {
                estimator: "q_s (mean_field::q_s_fresh)",
                law: "model L = 5, alpha = 0.8, p = 0.05",
                unit: "configurations",
                truth: Truth::Reference(q_s_model, 64 * 10_000),
                replica: q_s_model,
            },
            small: 500,
            large: 10_000,
        },
        Sized {
            case: Case {
                estimator: "<tau> (ReturnTimes)",
                law: "model L = 5, alpha = 0.7",
                unit: "time units",
                truth: Truth::Reference(mean_tau_model, 64 * 50_000),
                replica: mean_tau_model,
            },
            small: 20_000,
            large: 50_000,
        },
        Sized {
            case: Case {
                estimator: "mean slip height",
                law: "model L = 5, alpha = 0.7",
                unit: "time units",
                truth: Truth::Reference(mean_height_model, 64 * 50_000),
                replica: mean_height_model,
            },
            small: 20_000,
            large: 50_000,
        },
        Sized {
            case: Case {
                estimator: "mean slip interval",
                law: "model L = 5, alpha = 0.7",
                unit: "time units",
                truth: Truth::Reference(mean_interval_model, 64 * 50_000),
                replica: mean_interval_model,
            },
            small: 20_000,
            large: 50_000,
        },
        Sized {
            case: Case {
                estimator: "slip-height tail rate",
                law: "model L = 5, alpha = 0.7",
                unit: "time units",
                truth: Truth::Reference(height_rate_model, 64 * 50_000),
                replica: height_rate_model,
            },
            small: 20_000,
            large: 50_000,
        },
        Sized {
            case: Case {
                estimator: "<s> (measure_process)",
                law: "model L = 5, alpha = 0.95, t = 200",
                unit: "replicas",
                truth: Truth::Reference(slope_model, 64 * 100),
                replica: slope_model,
            },
            small: 20,
            large: 100,
        },
        Sized {
            case: Case {
                estimator: "alpha_c, drift zero",
                law: "model L = 5, p = 0.05, 5 alphas",
                unit: "steps per alpha",
                truth: Truth::Reference(alpha_c_drift_model, 64 * 20_000),
                replica: alpha_c_drift_model,
            },
            small: 5_000,
            large: 20_000,
        },
        Sized {
            case: Case {
                estimator: "tail exponent gamma",
                law: "model L = 5, alpha = 0.75, tau in [2, 200]",
                unit: "time units",
                truth: Truth::Reference(gamma_model, 64 * 50_000),
                replica: gamma_model,
            },
            small: 20_000,
            large: 50_000,
        },
        Sized {
            case: Case {
                estimator: "alpha_c, 1/<tau>",
                law: "model L = 5, 4 alphas 0.5 .. 0.65",
                unit: "time units per alpha",
                truth: Truth::Reference(alpha_c_tau_model, 64 * 50_000),
                replica: alpha_c_tau_model,
            },
            small: 20_000,
            large: 50_000,
        },
        Sized {
            case: Case {
                estimator: "alpha_c, <s>",
                law: "model L = 5, 4 alphas 0.85 .. 0.94, t = 200",
                unit: "replicas per alpha",
                truth: Truth::Reference(alpha_c_slope_model, 64 * 50),
                replica: alpha_c_slope_model,
            },
            small: 20,
            large: 50,
        },
        Sized {
            case: Case {
                estimator: "alpha_c, two-state prediction",
                law: "model L = 5, p = 0.05, 5 alphas 0.7 .. 0.9",
                unit: "configurations per alpha",
                truth: Truth::Reference(two_state_model, 64 * 2_000),
                replica: two_state_model,
            },
            small: 500,
            large: 2_000,
        },
    ]
}
