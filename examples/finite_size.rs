//! Figure: the finite-size dependence alpha_c(L) for L in {10, 20, 30, 60, 120}
//! (b = 1, R_c = 0.5, p = 0.01), by the drift zero of the configuration chain.
//!
//! ```text
//! cargo run --release --example finite_size [-- --quick | --full] [--out DIR] [--seed S]
//! ```
//!
//! Writes `finite_size.csv` and `finite_size.svg` into the output folder.

use common::{BoxResult, figures, parse_args};

fn main() -> std::process::ExitCode {
    common::exit_on_error(run())
}

fn run() -> BoxResult<()> {
    let ctx = parse_args("finite_size")?;
    for (l, a) in figures::finite_size(&ctx)? {
        println!("L = {l}: alpha_c = {a:.4}");
    }
    Ok(())
}
