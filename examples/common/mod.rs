//! Shared helpers of the figure examples: command line, output folder, CSV, SVG plots,
//! progress bars, and the figure functions themselves (in `figures`), so that each
//! example and `reproduce.rs` run the very same code. A library of the workspace
//! (`examples/common/Cargo.toml`, which also declares the examples): compiled once.

pub mod figures;

use std::error::Error as StdError;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};
use plotters::prelude::*;

/// Errors of the examples: the crate's typed errors, I/O and plotting, boxed.
pub type BoxResult<T> = Result<T, Box<dyn StdError + Send + Sync>>;

/// How much statistics to collect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// About a minute for everything (`--quick`).
    Quick,
    /// About ten minutes for everything on two cores (the default).
    Default,
    /// Publication quality (`--full`): hours.
    Full,
}

impl Mode {
    /// Picks the value for this mode.
    pub fn pick<T>(self, quick: T, default: T, full: T) -> T {
        match self {
            Mode::Quick => quick,
            Mode::Default => default,
            Mode::Full => full,
        }
    }

    /// The mode's name.
    pub fn name(self) -> &'static str {
        self.pick("--quick", "default", "--full")
    }
}

/// The command line every figure example accepts.
#[derive(Debug, Clone)]
pub struct Ctx {
    /// The statistics mode.
    pub mode: Mode,
    /// The output folder.
    pub out: PathBuf,
    /// The base seed.
    pub seed: u64,
}

/// Parses `[--quick | --full] [--out DIR] [--seed S]` (lexopt).
pub fn parse_args(name: &str) -> BoxResult<Ctx> {
    use lexopt::prelude::*;
    let mut ctx = Ctx {
        mode: Mode::Default,
        out: PathBuf::from("output"),
        seed: 1998,
    };
    let mut parser = lexopt::Parser::from_env();
    while let Some(arg) = parser.next()? {
        match arg {
            Long("quick") => ctx.mode = Mode::Quick,
            Long("full") => ctx.mode = Mode::Full,
            Long("out") => ctx.out = PathBuf::from(parser.value()?),
            Long("seed") => ctx.seed = parser.value()?.parse()?,
            Short('h') | Long("help") => {
                println!("{name} [--quick | --full] [--out DIR] [--seed S]");
                std::process::exit(0);
            }
            _ => return Err(arg.unexpected().into()),
        }
    }
    fs::create_dir_all(&ctx.out)?;
    Ok(ctx)
}

/// The exit of every example: success, or the error printed with `Display` (the
/// crate's errors name the parameter, its value and the allowed range) and exit
/// code 1.
pub fn exit_on_error(result: BoxResult<()>) -> std::process::ExitCode {
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// A spinner with a message, ticking on its own, for a long stage.
pub fn spinner(msg: &str) -> ProgressBar {
    let pb = ProgressBar::new_spinner();
    pb.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}")
            .expect("a valid template"),
    );
    pb.set_message(msg.to_string());
    pb.enable_steady_tick(Duration::from_millis(200));
    pb
}

/// A bar over `n` items.
pub fn bar(n: u64, msg: &str) -> ProgressBar {
    let pb = ProgressBar::new(n);
    pb.set_style(
        ProgressStyle::with_template("[{elapsed_precise}] {bar:30} {pos}/{len} {msg}")
            .expect("a valid template"),
    );
    pb.set_message(msg.to_string());
    pb.enable_steady_tick(Duration::from_millis(500));
    pb
}

/// Writes a CSV file with a header line and rows of numbers.
pub fn write_csv(path: &Path, header: &str, rows: &[Vec<f64>]) -> BoxResult<()> {
    let mut w = BufWriter::new(fs::File::create(path)?);
    writeln!(w, "{header}")?;
    for row in rows {
        let line: Vec<String> = row.iter().map(|v| format!("{v}")).collect();
        writeln!(w, "{}", line.join(","))?;
    }
    Ok(())
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Points with vertical error bars.
    Points,
    /// A line.
    Line,
    /// A dashed-looking thin line (drawn thinner).
    Thin,
}

/// One series of `(x, y, y_error)` (error 0 or NaN: none).
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// The data.
    pub points: Vec<(f64, f64, f64)>,
    /// Drawing style.
    pub style: Style,
}

impl Series {
    /// A series.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64, f64)>, style: Style) -> Self {
        Self {
            name: name.into(),
            points,
            style,
        }
    }
}

/// Axis scale. Log axes are drawn as `log10` of the data (the label says so).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Linear.
    Lin,
    /// Decimal logarithm.
    Log,
}

fn tr(v: f64, s: Scale) -> f64 {
    match s {
        Scale::Lin => v,
        Scale::Log => {
            if v > 0.0 {
                v.log10()
            } else {
                f64::NAN
            }
        }
    }
}

/// A plot description.
#[derive(Debug, Clone)]
pub struct Plot<'a> {
    /// Title.
    pub title: &'a str,
    /// x label (without the log10 note).
    pub x: &'a str,
    /// y label.
    pub y: &'a str,
    /// x scale.
    pub x_scale: Scale,
    /// y scale.
    pub y_scale: Scale,
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(0, 0, 0),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// Draws the series into an SVG file.
pub fn plot_svg(path: &Path, plot: &Plot<'_>, series: &[Series]) -> BoxResult<()> {
    let mut pts: Vec<Vec<(f64, f64, f64, f64)>> = Vec::new();
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, -f64::INFINITY, f64::INFINITY, -f64::INFINITY);
    for s in series {
        let v: Vec<(f64, f64, f64, f64)> = s
            .points
            .iter()
            .filter_map(|&(x, y, e)| {
                let e = if e.is_finite() { e } else { 0.0 };
                let (tx, ty) = (tr(x, plot.x_scale), tr(y, plot.y_scale));
                let lo = tr(y - e, plot.y_scale);
                let lo = if lo.is_finite() { lo } else { ty };
                let hi = tr(y + e, plot.y_scale);
                (tx.is_finite() && ty.is_finite()).then_some((tx, ty, lo, hi))
            })
            .collect();
        for &(x, _, lo, hi) in &v {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(lo);
            y1 = y1.max(hi);
        }
        pts.push(v);
    }
    if !(x0.is_finite() && y0.is_finite()) {
        return Err(format!("nothing to plot in {}", path.display()).into());
    }
    let pad = |a: f64, b: f64| {
        let d = if b > a { 0.05 * (b - a) } else { 0.5 };
        (a - d, b + d)
    };
    let ((x0, x1), (y0, y1)) = (pad(x0, x1), pad(y0, y1));
    // Head room for the legend, so that it never covers a point: about 4% of the
    // plot's height per line of the legend, above the data.
    let y1 = y1 + (y1 - y0) * (0.05 + 0.045 * series.len() as f64);
    let label = |l: &str, s: Scale| match s {
        Scale::Lin => l.to_string(),
        Scale::Log => format!("log10 {l}"),
    };
    let root = SVGBackend::new(path, (800, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(plot.title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(label(plot.x, plot.x_scale))
        .y_desc(label(plot.y, plot.y_scale))
        .draw()?;
    for (k, (s, v)) in series.iter().zip(&pts).enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        match s.style {
            Style::Points => {
                chart.draw_series(v.iter().map(|&(x, _, lo, hi)| {
                    ErrorBar::new_vertical(x, lo, 0.5 * (lo + hi), hi, color.stroke_width(1), 6)
                }))?;
                chart
                    .draw_series(
                        v.iter()
                            .map(|&(x, y, _, _)| Circle::new((x, y), 4, color.filled())),
                    )?
                    .label(s.name.clone())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
            }
            Style::Line | Style::Thin => {
                let w = if s.style == Style::Line { 2 } else { 1 };
                chart
                    .draw_series(LineSeries::new(
                        v.iter().map(|&(x, y, _, _)| (x, y)),
                        color.stroke_width(w),
                    ))?
                    .label(s.name.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(w))
                    });
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// A heat map of `values[row][col]` (NaN: drawn white), colour on a linear scale of the
/// given values between their min and max (pass logarithms for a log scale).
pub fn heatmap_svg(path: &Path, title: &str, values: &[Vec<f64>], legend: &str) -> BoxResult<()> {
    let rows = values.len();
    let cols = values.first().map_or(0, Vec::len);
    let finite = values.iter().flatten().copied().filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, -f64::INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let root = SVGBackend::new(path, (700, 720)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{title}  ({legend}: {lo:.1} .. {hi:.1})"),
            ("sans-serif", 16),
        )
        .margin(15)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(0..cols, 0..rows)?;
    chart
        .configure_mesh()
        .x_desc("column i + L")
        .y_desc("row n")
        .disable_mesh()
        .draw()?;
    let span = if hi > lo { hi - lo } else { 1.0 };
    chart.draw_series(values.iter().enumerate().flat_map(|(n, row)| {
        row.iter().enumerate().map(move |(j, &v)| {
            let color = if v.is_finite() {
                let t = (v - lo) / span;
                // dark blue -> yellow
                RGBColor(
                    (255.0 * t) as u8,
                    (40.0 + 200.0 * t) as u8,
                    (120.0 * (1.0 - t)) as u8,
                )
            } else {
                WHITE
            };
            Rectangle::new([(j, n), (j + 1, n + 1)], color.filled())
        })
    }))?;
    root.present()?;
    Ok(())
}
