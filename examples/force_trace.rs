//! The paper's figure 2: the force trace `F(t)` on both sides of the transition.
//!
//! Runs the stick-slip process at `R_c = 0.5`, `p = 0.01`, `b = 1`, `L = 30` for
//! `alpha = 0.83` (sliding: the force keeps coming back to zero) and `alpha = 0.85`
//! (jammed: the force grows like `s t`), and writes both traces into the output folder
//! (default `output/`) as `force_trace.csv` (`t,F_alpha_0.83,F_alpha_0.85`, up to 20,000
//! rows) and `force_trace.svg`. It prints the slope `s = F/t` and the number of returns of
//! the force to zero for each.
//!
//! ```text
//! cargo run --release --example force_trace                 # t up to 100,000
//! cargo run --release --example force_trace -- --quick      # t up to 20,000
//! cargo run --release --example force_trace -- --full --seed 7 --out output
//! ```
//!
//! `reproduce.rs` draws the same figure with the same code.

use common::{BoxResult, figures, parse_args};

fn main() -> std::process::ExitCode {
    common::exit_on_error(run())
}

fn run() -> BoxResult<()> {
    let ctx = parse_args("force_trace")?;
    for line in figures::force_traces(&ctx)? {
        println!("{line}");
    }
    println!(
        "wrote {} and {}",
        ctx.out.join("force_trace.csv").display(),
        ctx.out.join("force_trace.svg").display()
    );
    Ok(())
}
