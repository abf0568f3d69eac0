//! Figure: integrated return-time histograms P(tau >= x) for alpha approaching alpha_c
//! from below, the fitted tail exponent (expected 1/2) and the exact random-walk law.
//!
//! ```text
//! cargo run --release --example return_times [-- --quick | --full] [--out DIR] [--seed S]
//! ```

use common::{BoxResult, figures, parse_args};

fn main() -> std::process::ExitCode {
    common::exit_on_error(run())
}

fn run() -> BoxResult<()> {
    let ctx = parse_args("return_times")?;
    let cp = figures::critical_point(&ctx)?;
    let g = figures::return_times(&ctx, &cp.sliding, cp.drift.alpha_c.value)?;
    println!(
        "alpha_c = {:.4}; tail exponent {g:.3} (expected 0.5)",
        cp.drift.alpha_c
    );
    Ok(())
}
