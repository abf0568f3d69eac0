//! Figure: the load field of one sliding and one jammed configuration (log colour scale), showing the arches.
//!
//! ```text
//! cargo run --release --example arches [-- --quick | --full] [--out DIR] [--seed S]
//! ```
//!
//! Writes CSV and SVG into the output folder (default `output/`).

use common::{BoxResult, figures, parse_args};

fn main() -> std::process::ExitCode {
    common::exit_on_error(run())
}

fn run() -> BoxResult<()> {
    let ctx = parse_args("arches")?;
    let lines = figures::arches(&ctx)?;
    for line in lines {
        println!("{line}");
    }
    Ok(())
}
