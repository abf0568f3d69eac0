//! How much does a boundary convention move the critical point?
//!
//! docs/MODEL.md pins the conventions the paper leaves implicit; a few thousandths in
//! `alpha_c` can hang on one of them. This example measures `alpha_c` (drift zero of the
//! configuration chain, `L = 30`, `b = 1`, `R_c = 0.5`, `p = 0.01`) under the docs/MODEL.md
//! conventions and under variants at the bottom and top rows: wall grains there never
//! anchored, and one row fewer or more. Writes `conventions.csv` into the output folder.
//!
//! ```text
//! cargo run --release --example conventions [-- --quick | --full] [--out DIR] [--seed S]
//! ```

use common::{BoxResult, figures, parse_args};

fn main() -> std::process::ExitCode {
    common::exit_on_error(run())
}

fn run() -> BoxResult<()> {
    let ctx = parse_args("conventions")?;
    let results = figures::conventions(&ctx)?;
    let reference = results[0].1;
    println!("| convention | alpha_c | shift from docs/MODEL.md |");
    println!("|---|---|---|");
    for (name, ac) in &results {
        println!("| {name} | {ac:.4} | {:+.4} |", ac.value - reference.value);
    }
    Ok(())
}
