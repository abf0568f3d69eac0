//! Figure: the mean-field two-state picture: p_s(alpha), q_s(p) at alpha_c(p = 0.1)
//! with the checks q_s(0) = 0, q_s(1) = p_s, q_s(0.1) = 1 - p_s; the two-state
//! prediction of alpha_c against the measured one; the autocorrelation of the
//! stick/slip sequence.
//!
//! ```text
//! cargo run --release --example mean_field [-- --quick | --full] [--out DIR] [--seed S]
//! ```

use common::{BoxResult, figures, parse_args};

fn main() -> std::process::ExitCode {
    common::exit_on_error(run())
}

fn run() -> BoxResult<()> {
    let ctx = parse_args("mean_field")?;
    // The measured alpha_c at p = 0.01 for the comparison.
    let cp = figures::critical_point(&ctx)?;
    for line in figures::mean_field(&ctx, cp.drift.alpha_c.value)? {
        println!("{line}");
    }
    Ok(())
}
