//! The paper's figure 2: the force trace `F(t)` on both sides of the transition.
//!
//! Runs the stick-slip process at `R_c = 0.5`, `p = 0.01`, `b = 1`, `L = 30` for
//! `alpha = 0.83` (sliding: the force keeps coming back to zero) and `alpha = 0.85`
//! (jammed: the force grows like `s t`), and writes both traces as CSV, one row per
//! recorded stick step: `t,F_alpha_0.83,F_alpha_0.85`.
//!
//! ```text
//! cargo run --release --example force_trace                 # 200,000 time steps
//! cargo run --release --example force_trace -- --time 50000 --every 10 --seed 7 --out output
//! ```
//!
//! It prints, for each alpha, the final force, the slope `s = F/t`, and the number of
//! returns of the force to zero, and writes `force_trace.csv` into the output folder
//! (default `output/`).

use std::error::Error as StdError;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use arching::{Observables, Params, StickSlipProcess};

struct Args {
    time: u64,
    every: u64,
    seed: u64,
    out: PathBuf,
}

fn parse_args() -> Result<Args, Box<dyn StdError>> {
    let mut args = Args {
        time: 200_000,
        every: 1,
        seed: 1998,
        out: PathBuf::from("output"),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--time" => args.time = value()?.parse()?,
            "--every" => args.every = value()?.parse()?,
            "--seed" => args.seed = value()?.parse()?,
            "--out" => args.out = PathBuf::from(value()?),
            "--help" | "-h" => {
                println!("force_trace [--time T] [--every N] [--seed S] [--out DIR]");
                std::process::exit(0);
            }
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    Ok(args)
}

fn main() -> Result<(), Box<dyn StdError>> {
    let args = parse_args()?;
    let alphas = [0.83, 0.85];
    let mut traces = Vec::new();
    for (idx, &alpha) in alphas.iter().enumerate() {
        let params = Params::builder()
            .with_half_width(30)
            .with_aspect_ratio(1.0)
            .with_threshold(0.5)
            .with_noise(0.01)
            .with_alpha(alpha)
            .build()?;
        let mut process = StickSlipProcess::new(params, args.seed + idx as u64)?;
        let mut obs = Observables::new().with_trace(args.every)?;
        process.run_until_time(args.time, &mut obs)?;
        println!(
            "alpha = {alpha}: F(t = {}) = {}, s = F/t = {:.4}, {} returns to zero, <tau> = {:.1}",
            process.t(),
            process.force(),
            obs.slope.slope(),
            obs.returns.count(),
            obs.returns.mean(),
        );
        traces.push(obs.trace.take().expect("trace was requested"));
    }
    fs::create_dir_all(&args.out)?;
    let path = args.out.join("force_trace.csv");
    let mut w = BufWriter::new(fs::File::create(&path)?);
    writeln!(w, "t,F_alpha_0.83,F_alpha_0.85")?;
    // Both traces sample the same times t = every, 2 every, ...
    for (a, b) in traces[0].samples().iter().zip(traces[1].samples()) {
        debug_assert_eq!(a.0, b.0);
        writeln!(w, "{},{},{}", a.0, a.1, b.1)?;
    }
    w.flush()?;
    println!("wrote {}", path.display());
    Ok(())
}
