//! Figure: the distributions of slip heights and of intervals between slips, with exponential tail rates.
//!
//! ```text
//! cargo run --release --example slip_statistics [-- --quick | --full] [--out DIR] [--seed S]
//! ```
//!
//! Writes CSV and SVG into the output folder (default `output/`).

use common::{BoxResult, figures, parse_args};

fn main() -> std::process::ExitCode {
    common::exit_on_error(run())
}

fn run() -> BoxResult<()> {
    let ctx = parse_args("slip_statistics")?;
    let lines = figures::slip_statistics(&ctx)?;
    for line in lines {
        println!("{line}");
    }
    Ok(())
}
