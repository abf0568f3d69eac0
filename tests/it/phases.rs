//! The paper's two phases (Claudin & Bouchaud 1998, figure 2) and the stick-slip rules
//! of docs/MODEL.md section 4, checked step by step by an observer.
//!
//! `R_c = 0.5`, `p = 0.01`, `b = 1`, `L = 30`, 2e5 stick steps from a fixed seed:
//! `alpha = 0.83` slides (the force keeps returning to zero) and `alpha = 0.85` jams
//! (the force grows like `s t` with `s` above 0.15 and never returns in the second half
//! of the run). Run with `--nocapture` to see the figures.

use arching::{
    Lattice, Observables, Observer, Params, Phase, Return, Side, SlipEvent, Step, StickSlipProcess,
};

/// Checks every step against docs/MODEL.md section 4 and records the returns to zero.
///
/// - a stick: `k += 1`, `t += 1`; a slip: `k -= 1`, `t` unchanged, and only at `k > 0`;
/// - a step at `k = 0` sticks without looking (`tested == false`), every other step is
///   tested; `previous` is the phase of the previous step when both were tested;
/// - `force = k dF`, `time = t dt`;
/// - a slip event is a run of consecutive slips; it ends when a configuration sticks
///   (reported before that stick) or when `k` reaches 0 (reported after that slip), with
///   its height, time, starting force and the way it ended;
/// - a return to zero is reported exactly when a slip brings `k` to 0, with
///   `tau = t - t_previous_return`.
#[derive(Debug)]
struct Checker {
    force_step: f64,
    time_step: f64,
    k: u64,
    t: u64,
    steps: u64,
    sticks: u64,
    slips: u64,
    /// The phase of the previous step if it was tested.
    last_tested: Option<Phase>,
    /// Slips in the current slip event, and `k` before it.
    run: u64,
    run_k_before: u64,
    /// Set by `on_slip_event_end`, consumed by the next hook.
    pending_event: Option<SlipEvent>,
    events: u64,
    returns: u64,
    last_return: u64,
    pending_return: bool,
}

impl Checker {
    fn new(params: &Params) -> Self {
        Self {
            force_step: params.force_step(),
            time_step: params.time_step(),
            k: 0,
            t: 0,
            steps: 0,
            sticks: 0,
            slips: 0,
            last_tested: None,
            run: 0,
            run_k_before: 0,
            pending_event: None,
            events: 0,
            returns: 0,
            last_return: 0,
            pending_return: false,
        }
    }

    fn common(&mut self, step: &Step) {
        assert!(
            !self.pending_return,
            "a return was reported but no step followed"
        );
        assert_eq!(step.tested, self.k > 0, "tested at k = {}", self.k);
        let expected_previous = if step.tested { self.last_tested } else { None };
        assert_eq!(
            step.previous, expected_previous,
            "previous at step {}",
            self.steps
        );
        assert_eq!(step.force, step.k as f64 * self.force_step);
        assert_eq!(step.time, step.t as f64 * self.time_step);
        self.last_tested = step.tested.then_some(step.phase);
        self.steps += 1;
    }
}

impl Observer for Checker {
    fn on_stick(&mut self, step: &Step) {
        self.common(step);
        assert_eq!(step.phase, Phase::Stick);
        assert_eq!(step.k, self.k + 1, "a stick adds one dF");
        assert_eq!(step.t, self.t + 1, "a stick takes one dt");
        assert!(!step.returned_to_zero && step.return_time.is_none());
        // A slip event in progress ends with this stick, and was reported just before.
        let event = self.pending_event.take();
        if self.run > 0 {
            let event = event.expect("a slip event ended by a stick was not reported");
            assert!(!event.reached_zero);
            assert_eq!(step.ended_slip_event, Some(event));
            self.run = 0;
        } else {
            assert!(event.is_none(), "a slip event was reported without slips");
            assert_eq!(step.ended_slip_event, None);
        }
        self.k = step.k;
        self.t = step.t;
        self.sticks += 1;
    }

    fn on_slip(&mut self, step: &Step) {
        self.common(step);
        assert!(
            self.pending_event.is_none(),
            "a slip event was reported before its end"
        );
        assert_eq!(step.phase, Phase::Slip);
        assert!(self.k > 0, "a slip at k = 0");
        assert_eq!(step.k, self.k - 1, "a slip removes one dF");
        assert_eq!(step.t, self.t, "slips are instantaneous");
        if self.run == 0 {
            self.run_k_before = self.k;
        }
        self.run += 1;
        self.k = step.k;
        self.slips += 1;
        assert_eq!(step.returned_to_zero, step.k == 0);
        assert_eq!(step.return_time.is_some(), step.k == 0);
        assert_eq!(step.ended_slip_event.is_some(), step.k == 0);
        if step.k == 0 {
            assert_eq!(step.return_time, Some(self.t - self.last_return));
            self.pending_return = true;
        }
    }

    fn on_slip_event_end(&mut self, event: &SlipEvent) {
        assert!(self.run > 0, "a slip event ended without slips");
        assert!(self.pending_event.is_none());
        assert_eq!(event.height, self.run, "slip event height");
        assert_eq!(
            event.k_before, self.run_k_before,
            "slip event's starting force"
        );
        assert_eq!(event.t, self.t, "slip event time");
        assert_eq!(event.reached_zero, self.k == 0);
        assert_eq!(event.k_before - event.height, self.k);
        self.events += 1;
        if event.reached_zero {
            // Ended by this very slip: nothing more to wait for.
            self.run = 0;
        } else {
            self.pending_event = Some(*event);
        }
    }

    fn on_return_to_zero(&mut self, ret: &Return) {
        assert!(
            self.pending_return,
            "a return to zero without a slip to zero"
        );
        assert_eq!(self.k, 0);
        assert_eq!(ret.t, self.t);
        assert_eq!(ret.tau, self.t - self.last_return);
        self.last_return = self.t;
        self.returns += 1;
        self.pending_return = false;
    }
}

fn paper_params(alpha: f64) -> Params {
    Params::builder()
        .with_half_width(30)
        .with_aspect_ratio(1.0)
        .with_threshold(0.5)
        .with_noise(0.01)
        .with_alpha(alpha)
        .build()
        .unwrap()
}

/// 2e5 stick steps of the paper's run at `alpha`, seed 1998.
fn paper_run(alpha: f64) -> (StickSlipProcess, Observables, Checker) {
    let params = paper_params(alpha);
    let mut process = StickSlipProcess::new(params, 1998).unwrap();
    let mut obs = (Observables::new(), Checker::new(&params));
    process.run_until_time(200_000, &mut obs).unwrap();
    let (obs, checker) = obs;
    println!(
        "alpha = {alpha}: F = {} at t = {}, s = F/t = {:.4}, {} returns to zero \
         (last at t = {}), <tau> = {:.1}, {} slip events, mean height {:.2}, \
         p_s = {:.4}, q_s = {:.4}, pi_J = {:.4}",
        process.force(),
        process.t(),
        obs.slope.slope(),
        obs.returns.count(),
        checker.last_return,
        obs.returns.mean(),
        obs.slips.events(),
        obs.slips.mean_height().value,
        obs.transitions.p_s(),
        obs.transitions.q_s(),
        obs.stick_fraction.estimate(),
    );
    assert_eq!(process.t(), 200_000);
    assert_eq!(checker.sticks, 200_000);
    assert_eq!(checker.returns, obs.returns.count());
    assert_eq!(checker.events, obs.slips.events());
    assert_eq!(checker.k, process.k());
    (process, obs, checker)
}

/// docs/MODEL.md section 6: `alpha = 0.83` slides: the force comes back to zero thousands of times.
#[test]
fn alpha_083_slides() {
    let (process, obs, checker) = paper_run(0.83);
    assert!(
        obs.returns.count() >= 1000,
        "only {} returns to zero",
        obs.returns.count()
    );
    // Sliding: the returns go on until the end of the run, and the force stays small
    // compared with the jammed side's s t.
    assert!(
        checker.last_return > 150_000,
        "last return at t = {}",
        checker.last_return
    );
    assert!(obs.slope.slope() < 0.05, "s = {}", obs.slope.slope());
    assert!(process.k() < 10_000);
}

/// docs/MODEL.md section 6: `alpha = 0.85` jams: `s = F/t` above 0.15 and no return to zero in the
/// second half of the run.
#[test]
fn alpha_085_jams() {
    let (process, obs, checker) = paper_run(0.85);
    let s = obs.slope.slope();
    assert_eq!(s, process.force() / process.time());
    assert!(s > 0.15, "s = {s}");
    assert!(
        checker.last_return < 100_000,
        "a return to zero at t = {} in the second half",
        checker.last_return
    );
}

/// A step at `k = 0` sticks without looking at the configuration, even when every
/// configuration transmits (`alpha = 0`, slip rule off); the next, tested, step slips.
#[test]
fn first_step_at_zero_force_sticks() {
    for seed in 0..20 {
        let params = Params::builder()
            .with_half_width(5)
            .with_threshold(2.0)
            .with_alpha(0.0)
            .build()
            .unwrap();
        let mut process = StickSlipProcess::new(params, seed).unwrap();
        assert_eq!((process.k(), process.t()), (0, 0));
        let first = process.step().unwrap();
        assert_eq!(first.phase, Phase::Stick);
        assert!(!first.tested);
        assert_eq!((first.k, first.t, first.previous), (1, 1, None));
        let second = process.step().unwrap();
        assert_eq!(second.phase, Phase::Slip);
        assert!(second.tested && second.returned_to_zero);
        assert_eq!((second.k, second.t, second.return_time), (0, 1, Some(1)));
        // Back at zero force: sticks again.
        assert_eq!(process.step().unwrap().phase, Phase::Stick);
    }
    // Also in the paper's setting, where a fresh configuration is likely to slip.
    for seed in 0..20 {
        let mut process = StickSlipProcess::new(paper_params(0.3), seed).unwrap();
        let first = process.step().unwrap();
        assert_eq!(
            (first.phase, first.tested, first.k, first.t),
            (Phase::Stick, false, 1, 1)
        );
    }
}

/// The numbers of a lattice: `q` and wall numbers per row, `None` in a row not drawn
/// (yet).
fn snapshot<D>(lattice: &Lattice<D>) -> Vec<Option<f64>> {
    let l = lattice.half_width() as isize;
    let mut out = Vec::with_capacity(lattice.random_numbers());
    for n in 0..lattice.rows() {
        out.extend((-l..=l).map(|i| lattice.q(i, n)));
        out.push(lattice.wall_number(Side::Left, n));
        out.push(lattice.wall_number(Side::Right, n));
    }
    out
}

/// docs/MODEL.md section 4: a slip redraws all `N` numbers; a stick redraws each with probability
/// `p`. Checked on the lattice before and after each step: after a slip no number is
/// left as it was (a number of a row not drawn yet counts as redrawn: it will be drawn
/// fresh); after the sticks, the numbers that changed, among those that could be
/// compared, are Binomial(compared, p).
#[test]
fn slips_redraw_everything_and_sticks_a_fraction_p() {
    let p = 0.05;
    let params = Params::builder()
        .with_half_width(10)
        .with_threshold(0.5)
        .with_alpha(0.6)
        .with_noise(p)
        .build()
        .unwrap();
    let mut process = StickSlipProcess::new(params, 4).unwrap();
    let (mut slips, mut sticks) = (0u64, 0u64);
    let (mut compared, mut changed) = (0u64, 0u64);
    for _ in 0..20_000 {
        let before = snapshot(process.lattice());
        let step = process.step().unwrap();
        let after = snapshot(process.lattice());
        match step.phase {
            Phase::Slip => {
                slips += 1;
                for (j, (b, a)) in before.iter().zip(&after).enumerate() {
                    assert!(
                        b.is_none() || a != b,
                        "number {j} survived a slip unchanged: {b:?}"
                    );
                }
            }
            Phase::Stick => {
                sticks += 1;
                for (b, a) in before.iter().zip(&after) {
                    if let (Some(b), Some(a)) = (b, a) {
                        compared += 1;
                        changed += u64::from(a != b);
                    }
                }
            }
        }
    }
    // Binomial(compared, p): sigma = sqrt(compared p (1 - p)).
    let sigma = (compared as f64 * p * (1.0 - p)).sqrt();
    let z = (changed as f64 - compared as f64 * p) / sigma;
    println!(
        "{slips} slips, {sticks} sticks; after sticks {changed} of {compared} numbers changed \
         ({:.5}, p = {p}, z = {z:.2})",
        changed as f64 / compared as f64
    );
    assert!(
        slips > 1000 && sticks > 1000,
        "{slips} slips, {sticks} sticks"
    );
    assert!(z.abs() < 4.0, "z = {z}");
}

/// docs/MODEL.md section 4 step by step, over many slip events, several parameter sets and
/// non-unit force and time steps.
#[test]
fn force_and_time_follow_the_rules() {
    for (l, alpha, p, force_step, time_step, seed) in [
        (10, 0.5, 0.01, 1.0, 1.0, 1),
        (10, 0.7, 0.1, 0.25, 0.1, 2),
        (5, 0.9, 0.5, 3.0, 2.5, 3),
        (30, 0.838, 0.01, 1.0, 1.0, 4),
        (3, 0.0, 1.0, 1.0, 1.0, 5),
    ] {
        let params = Params::builder()
            .with_half_width(l)
            .with_alpha(alpha)
            .with_noise(p)
            .with_force_step(force_step)
            .with_time_step(time_step)
            .build()
            .unwrap();
        let mut process = StickSlipProcess::new(params, seed).unwrap();
        let mut obs = (Checker::new(&params), Observables::new());
        process.run_steps(30_000, &mut obs).unwrap();
        let (checker, obs) = obs;
        assert_eq!(checker.steps, 30_000);
        assert_eq!(checker.sticks + checker.slips, 30_000);
        assert_eq!(process.t(), checker.sticks);
        assert_eq!(process.k(), checker.sticks - checker.slips);
        assert_eq!(process.force(), process.k() as f64 * force_step);
        assert_eq!(process.time(), process.t() as f64 * time_step);
        assert_eq!(checker.returns, obs.returns.count());
        println!(
            "L = {l}, alpha = {alpha}, p = {p}: {} sticks, {} slips, {} slip events, {} returns",
            checker.sticks, checker.slips, checker.events, checker.returns
        );
        assert!(checker.events > 0, "no slip event to check");
    }
}
