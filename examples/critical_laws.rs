//! Figure: <tau> against alpha_c - alpha and <s> against alpha - alpha_c on log-log
//! axes, with fitted exponents (expected 1 and 1), and the paper's two linear-fit
//! estimators of alpha_c next to the drift zero.
//!
//! ```text
//! cargo run --release --example critical_laws [-- --quick | --full] [--out DIR] [--seed S]
//! ```

use common::{BoxResult, figures, parse_args};

fn main() -> std::process::ExitCode {
    common::exit_on_error(run())
}

fn run() -> BoxResult<()> {
    let ctx = parse_args("critical_laws")?;
    let cp = figures::critical_point(&ctx)?;
    let ac = cp.drift.alpha_c;
    let (x_tau, x_s) = figures::critical_laws(&ctx, &cp.sliding, &cp.jammed, ac.value)?;
    println!(
        "alpha_c: drift zero {ac:.4}, 1/<tau> {:.4}, <s> {:.4}",
        cp.tau.alpha_c, cp.slope.alpha_c
    );
    println!("<tau> exponent {x_tau:.3} (expected 1), <s> exponent {x_s:.3} (expected 1)");
    Ok(())
}
