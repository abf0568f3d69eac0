//! Figure: alpha_c(p) and alpha_c(R_c) for b = 1 and b = 3 (drift zero of the configuration chain).
//!
//! ```text
//! cargo run --release --example phase_diagram [-- --quick | --full] [--out DIR] [--seed S]
//! ```
//!
//! Writes CSV and SVG into the output folder (default `output/`).

use common::{BoxResult, figures, parse_args};

fn main() -> std::process::ExitCode {
    common::exit_on_error(run())
}

fn run() -> BoxResult<()> {
    let ctx = parse_args("phase_diagram")?;
    let lines = figures::phase_diagram(&ctx)?;
    for line in lines {
        println!("{line}");
    }
    Ok(())
}
