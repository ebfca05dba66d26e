//! `sweep plot`: the figures. `sweep plot STAT --by PARAM -o FILE.svg` draws the series of
//! `sweep query` with error bars (a log axis for μ, μ = ∞ as a separate marker at the right);
//! `sweep plot CURVE --job ID [--job ID …] -o FILE.svg` draws the curve of one or several jobs
//! (`vdf` on a log scale against the Gaussian, `dev`, `tail`, `gr`, `corr.CxCx`, `profile`,
//! `cells`, `evolution`).
//!
//! The figure is drawn as SVG (plotters), written as is for `.svg` or rendered to `.png` by
//! resvg with the system's fonts; it is written to a temporary file and renamed, so a failed
//! plot leaves nothing half-written.

use std::path::Path;
use std::process::ExitCode;

use anyhow::{Context, Result};
use granular_store::JobId;
use plotters::prelude::*;

use crate::args::{PlotArgs, QueryArgs, QueryFormat};
use crate::db;
use crate::error::UsageError;
use crate::outcome;
use crate::query;
use crate::scene::Param;

const SIZE: (u32, u32) = (900, 620);

/// The label of a tick at `v` on a linear axis from `lo` to `hi`: every tick with the same
/// decimals, as many as the finest tick spacing that plotters takes (1, 2 or 5 times a power
/// of ten, for at most ten labels: from a tenth of the span on) needs, so that no two ticks
/// read alike (0.00992, 0.00994, …; 20.05, 20.10, …). Far from 1 (below 10^−3 or from 10^6
/// on) in scientific notation, with the digits that need.
fn tick_label(v: f64, lo: f64, hi: f64) -> String {
    let span = (hi - lo).abs();
    let top = lo.abs().max(hi.abs());
    if !(span > 0.0 && span.is_finite()) {
        return crate::table::fmt_sig(v, 3);
    }
    // A tick at zero comes out of the axis arithmetic as ~1e-16: drawn as 0.
    let v = if v.abs() < 1e-9 * span { 0.0 } else { v };
    let step_mag = (span / 10.0).log10().floor() as i32;
    if !(1e-3..1e6).contains(&top) {
        let digits = (top.log10().floor() as i32 - step_mag + 1).clamp(2, 12) as usize;
        return format!("{:.*e}", digits - 1, v);
    }
    let decimals = (-step_mag).clamp(0, 12) as usize;
    format!("{v:.decimals$}")
}

/// The colour of series `i`: the Okabe–Ito colours told apart with every common colour
/// blindness, without their yellow (unreadable on white), and grey; then others.
fn series_color(i: usize) -> RGBAColor {
    const COLORS: [(u8, u8, u8); 8] = [
        (0, 114, 178),
        (213, 94, 0),
        (0, 158, 115),
        (204, 121, 167),
        (230, 159, 0),
        (86, 180, 233),
        (0, 0, 0),
        (136, 136, 136),
    ];
    match COLORS.get(i) {
        Some(&(r, g, b)) => RGBColor(r, g, b).to_rgba(),
        // Past them, plotters' 99 distinct colours.
        None => Palette99::pick(i).to_rgba(),
    }
}

/// The label of a tick at `u = log10 μ` on a log axis spanning `span` decades: over a decade
/// or more, only the decades are labelled (the half-decade ticks in between would read as
/// values of the data: 0.32 beside a μ of 0.3), each as the plain number (0.01, 0.1, 1, 10)
/// or, beyond 10^±4, as a power of ten; over less, every tick, with two significant digits.
fn decade_label(u: f64, span: f64) -> String {
    let k = u.round();
    if span < 1.0 {
        return crate::table::fmt_sig(10f64.powf(u), 2);
    }
    if (u - k).abs() > 1e-6 {
        return String::new();
    }
    match k as i32 {
        k @ 0..=4 => format!("{}", 10u64.pow(k as u32)),
        k @ -4..=-1 => format!("{:.*}", (-k) as usize, 10f64.powi(k)),
        k => format!("1e{k}"),
    }
}

/// Refuses values whose range no axis can span (from −1e308 to 1e308 the span overflows,
/// and plotters would lay out ticks for ever), naming them; an empty range (no finite
/// value) is left to the caller. The axis pads the range, and a legend band may widen it up
/// to 2.5 times: the ends and the span must stay finite four times over.
fn spannable(what: &str, lo: f64, hi: f64) -> Result<()> {
    let roomy = [lo, hi, hi - lo].iter().all(|v| (4.0 * v).is_finite());
    if lo.is_finite() && hi.is_finite() && !roomy {
        anyhow::bail!(
            "plot: the values of {what} span more than an axis can ({} to {}); nothing drawn",
            crate::table::fmt_sig(lo, 3),
            crate::table::fmt_sig(hi, 3)
        );
    }
    Ok(())
}

/// The symbol of a statistic or parameter, for axis labels.
fn symbol(name: &str) -> String {
    let comp = |c: &str| {
        match c {
            "Cx" => "C_x",
            "Cy" => "C_y",
            "Cz" => "C_z",
            "Omx" => "Ω_x",
            "Omy" => "Ω_y",
            "Omz" => "Ω_z",
            other => other,
        }
        .to_string()
    };
    if let Some((head, c)) = name.split_once('.') {
        return match head {
            "kurtosis" => format!("κ({})", comp(c)),
            "alpha" => format!("α({})", comp(c)),
            "delta" => format!("δ({})", comp(c)),
            "pressure" => format!("P_{c}"),
            _ => name.to_string(),
        };
    }
    match name {
        "Cx" | "Cy" | "Cz" | "Omx" | "Omy" | "Omz" => return comp(name),
        "ux" => "u_x",
        "T" => "T",
        "lambda" => "Λ",
        "ratio" => "θ/(θ+T)",
        "theta" => "θ",
        "mu" => "μ",
        "beta0" => "β0",
        "phi" => "φ",
        "n" => "N",
        "shear" => "γ",
        "collision_frequency" => "collision frequency ν (per particle, γ = 1)",
        "viscosity" => "viscosity −P_xy/γ",
        "dissipation_rate" => "dissipation rate",
        other => other,
    }
    .to_string()
}

fn check_output(path: &Path) -> Result<(), UsageError> {
    let bad = |why: String| UsageError::flag("output", format!("{}: {why}", path.display()));
    if !matches!(
        path.extension().and_then(|e| e.to_str()),
        Some("svg" | "png")
    ) {
        return Err(bad("expected a file name ending in .svg or .png".into()));
    }
    if path.is_dir() {
        return Err(bad("is a directory".into()));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            return Err(bad(format!("no directory {}", dir.display())));
        }
    }
    Ok(())
}

type Root<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// Draws with `draw` and writes the figure to `out` as SVG or PNG.
fn render(out: &Path, draw: impl FnOnce(Root<'_>) -> Result<()>) -> Result<()> {
    let mut svg = String::new();
    draw(SVGBackend::with_string(&mut svg, SIZE).into_drawing_area())?;
    let bytes = if out.extension().and_then(|e| e.to_str()) == Some("png") {
        let mut opt = resvg::usvg::Options::default();
        opt.fontdb_mut().load_system_fonts();
        let sans = opt
            .fontdb
            .faces()
            .find(|f| f.families.iter().any(|(n, _)| n.contains("Sans")))
            .map(|f| f.families[0].0.clone());
        match sans {
            Some(family) => {
                opt.fontdb_mut().set_sans_serif_family(family.clone());
                opt.font_family = family;
            }
            None if opt.fontdb.is_empty() => {
                eprintln!(
                    "warning: no system fonts found; the PNG has no text (write .svg instead)"
                );
            }
            None => {}
        }
        let tree = resvg::usvg::Tree::from_str(&svg, &opt).context("rendering the figure")?;
        let size = tree.size().to_int_size();
        let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height())
            .context("allocating the image")?;
        pixmap.fill(resvg::tiny_skia::Color::WHITE);
        resvg::render(
            &tree,
            resvg::tiny_skia::Transform::default(),
            &mut pixmap.as_mut(),
        );
        pixmap.encode_png().context("encoding the PNG")?
    } else {
        svg.into_bytes()
    };
    write_replacing(out, &bytes).with_context(|| format!("writing {}", out.display()))
}

/// Writes `bytes` to a new file beside `out` and renames it onto `out`, so that `out` is
/// either as it was or whole. The temporary file's name is new (created only if no file has
/// it: another file, or another plot writing beside it, is never touched), short whatever the
/// length of `out`'s, and it is removed if the write fails. A symbolic link `out` has its
/// target replaced, and an existing figure keeps its permissions.
fn write_replacing(out: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    // The file a chain of links ends at (which need not exist yet).
    let mut target = out.to_path_buf();
    for _ in 0..40 {
        if !target.is_symlink() {
            break;
        }
        let link = std::fs::read_link(&target)?;
        target = match target.parent() {
            Some(dir) if link.is_relative() => dir.join(link),
            _ => link,
        };
    }
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut k = 0u32;
    let (tmp, mut file) = loop {
        let tmp = dir.join(format!("sweep-plot-{}-{k}.partial", std::process::id()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => break (tmp, f),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && k < 1000 => k += 1,
            Err(e) => return Err(e),
        }
    };
    let written = file
        .write_all(bytes)
        .and_then(|()| match std::fs::metadata(&target) {
            Ok(old) => file.set_permissions(old.permissions()),
            Err(_) => Ok(()),
        })
        .and_then(|()| file.sync_all())
        .and_then(|()| std::fs::rename(&tmp, &target));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// `sweep plot`.
pub fn run(a: &PlotArgs) -> Result<ExitCode> {
    check_output(&a.output)?;
    match (!a.job.is_empty(), &a.by) {
        // A job is named by its id: a filter would choose nothing, and ignoring it would
        // draw what the user did not ask for.
        (true, None) if !a.filters.is_empty() || a.sweep.is_some() => Err(UsageError(
            "plot: --job names the jobs; --where and --sweep choose the jobs of --by".into(),
        )
        .into()),
        (true, None) => {
            let ids: Vec<JobId> = a.job.iter().map(|&j| JobId(j)).collect();
            plot_curve(a, &ids)
        }
        (false, Some(by)) => plot_series(a, by),
        (true, Some(_)) => Err(UsageError(
            "plot: give either --by (a statistic's series) or --job (a curve), not both".into(),
        )
        .into()),
        (false, None) => Err(UsageError(
            "plot: give --by PARAM for a statistic, or --job ID for a curve".into(),
        )
        .into()),
    }
}

/// x on the drawn axis: log10 for a log axis; μ = ∞ drawn `gap` beyond the largest finite x.
struct XAxis {
    log: bool,
    inf_at: f64,
}

impl XAxis {
    fn of(&self, p: &Param) -> Option<f64> {
        match p {
            Param::Num(x) if x.is_infinite() => Some(self.inf_at),
            Param::Num(x) if self.log => (*x > 0.0).then(|| x.log10()),
            Param::Num(x) => Some(*x),
            _ => None,
        }
    }
}

fn plot_series(a: &PlotArgs, by: &str) -> Result<ExitCode> {
    let c = query::collect(&QueryArgs {
        stat: a.what.clone(),
        by: by.to_string(),
        filters: a.filters.clone(),
        sweep: a.sweep.clone(),
        format: QueryFormat::Table,
        db: a.db.clone(),
    })?;
    if c.rows.is_empty() {
        let why = c
            .empty
            .unwrap_or_else(|| format!("no done job measured {}", a.what));
        return Err(UsageError(format!("plot: nothing to draw: {why}")).into());
    }
    // A word (or the engine's `auto`) has no place on an axis.
    if let Some(r) = c.rows.iter().find(|r| !matches!(r.x, Param::Num(_))) {
        return Err(UsageError(format!(
            "plot: --by {by}: the value {} is not a number; a plot needs a numeric parameter \
             (sweep query {} --by {by} prints any)",
            r.x.show(),
            a.what
        ))
        .into());
    }
    if let Some(what) = &c.left_out {
        eprintln!("note: {what}");
    }
    let finite: Vec<f64> = c
        .rows
        .iter()
        .filter_map(|r| match r.x {
            Param::Num(x) if x.is_finite() => Some(x),
            _ => None,
        })
        .collect();
    let log = by == "mu" && finite.iter().all(|&x| x > 0.0) && !finite.is_empty();
    let t = |x: f64| if log { x.log10() } else { x };
    let (lo, hi) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(t(x)), h.max(t(x)))
        });
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    // One value alone is drawn in the middle of an axis of some width (a decade on the log
    // axis), not of a span of rounding that no tick label can tell apart.
    // On the log axis, values within a decade of each other get a decade about their middle
    // (ticks finer than that read alike: 0.30, 0.30, …).
    let (lo, hi) = if log && hi - lo < 1.0 {
        let mid = 0.5 * (lo + hi);
        (mid - 0.5, mid + 0.5)
    } else if hi > lo {
        (lo, hi)
    } else {
        let w = (0.2 * hi.abs()).max(0.1);
        (lo - 0.5 * w, hi + 0.5 * w)
    };
    let span = hi - lo;
    let has_inf = c
        .rows
        .iter()
        .any(|r| matches!(r.x, Param::Num(x) if x.is_infinite()));
    let axis = XAxis {
        log,
        inf_at: hi + 0.25 * span,
    };
    let x_max = if has_inf {
        axis.inf_at + 0.1 * span
    } else {
        hi + 0.05 * span
    };
    let x_min = lo - 0.05 * span;
    let theory = theory_lines(&a.what, by, &c, (x_min, x_max), (lo, hi));
    let ys: Vec<(f64, f64)> = c
        .rows
        .iter()
        .map(|r| (r.mean - r.stderr.max(0.0), r.mean + r.stderr.max(0.0)))
        .chain(
            theory
                .iter()
                .flat_map(|(_, pts)| pts.iter().map(|p| (p.1, p.1))),
        )
        .filter(|(l, h)| l.is_finite() && h.is_finite())
        .collect();
    let (y0, y1) = ys
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &(a, b)| {
            (l.min(a), h.max(b))
        });
    spannable(&format!("{} of the series", a.what), y0, y1)?;
    let pad = ((y1 - y0) * 0.08).max(1e-12);
    let (y0, y1) = if y0.is_finite() {
        (y0 - pad, y1 + pad)
    } else {
        (0.0, 1.0)
    };
    // The legend sits in a band kept free above the data, ~20 px a series of the ~430 px of
    // the plotting area, so that it covers no point (up to 11 series; with more the band is
    // capped at 0.6 of the height and the legend's last entries may reach the data).
    // One series per combination of the other varying parameters.
    let mut series: Vec<(Vec<Param>, Vec<&query::Row>)> = Vec::new();
    for r in &c.rows {
        match series.iter_mut().find(|(k, _)| *k == r.key) {
            Some((_, v)) => v.push(r),
            None => series.push((r.key.clone(), vec![r])),
        }
    }
    let entries = series.len() + theory.len();
    let band = ((entries as f64 * 20.0 + 20.0) / 430.0).min(0.6);
    let y1 = y0 + (y1 - y0) / (1.0 - band);

    let unsteady_any = c
        .rows
        .iter()
        .filter(|r| axis.of(&r.x).is_some() && r.mean.is_finite())
        .any(|r| r.steady != r.replicas);
    render(&a.output, |root| {
        root.fill(&WHITE)?;
        // The fields every grid sets, and the others where they differ from the default.
        let required = crate::grid::required_fields();
        let defaults = crate::scene::default_params();
        let fixed: Vec<String> = c
            .fixed
            .iter()
            .filter(|(k, v)| required.contains(k) || defaults.get(k) != Some(v))
            .map(|(k, v)| format!("{}={}", symbol(k), v.show()))
            .collect();
        let caption = format!("{} against {}", symbol(&a.what), symbol(by));
        let note =
            unsteady_any.then_some("hollow markers: runs not steady (sweep export gives why)");
        let footer: Vec<String> = std::iter::once(format!("fixed: {}", fixed.join("  ")))
            .chain(note.map(String::from))
            .collect();
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", 24))
            .margin(16)
            .margin_bottom(16 + 18 * footer.len() as u32)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(x_min..x_max, y0..y1)?;
        let inf_at = axis.inf_at;
        let x_fmt = move |u: &f64| {
            if has_inf && *u > inf_at - 0.1 * span {
                String::new()
            } else if log {
                decade_label(*u, span)
            } else {
                tick_label(*u, x_min, x_max)
            }
        };
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(symbol(by))
            .y_desc(symbol(&a.what))
            .axis_desc_style(("sans-serif", 20))
            .label_style(("sans-serif", 14))
            .x_label_formatter(&x_fmt)
            .light_line_style(WHITE.mix(0.0));
        mesh.draw()?;
        if has_inf {
            // μ = ∞ (the constant-β model) sits apart, at the right; its label at the top of
            // that column, in the band above the data. A dotted line cuts it off from the
            // finite axis: on a log axis its place is no value of μ (the gridlines run on
            // beside it, and the tick under it, if any, is left without a label).
            let at = (inf_at - 0.05 * span, y1 - 0.02 * (y1 - y0));
            chart.draw_series(std::iter::once(Text::new(
                format!("{} = ∞", symbol(by)),
                at,
                ("sans-serif", 16),
            )))?;
            let cut = hi + 0.125 * span;
            chart.draw_series(DashedLineSeries::new(
                vec![(cut, y0), (cut, y1)],
                3,
                3,
                BLACK.mix(0.5).stroke_width(1),
            ))?;
        }
        // Theory dashed (dashes of 6 px, gaps of 4), in the plot and in the legend alike.
        let (dash, gap) = (6, 4);
        for (label, pts) in &theory {
            let style = BLACK.mix(0.7).stroke_width(1);
            chart
                .draw_series(DashedLineSeries::new(pts.clone(), dash, gap, style))?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    plotters::element::DashedPathElement::new(
                        vec![(x, y), (x + 20, y)],
                        dash,
                        gap,
                        style,
                    )
                });
        }
        let mut hollow: Vec<(f64, f64, bool, RGBAColor)> = Vec::new();
        for (i, (key, rows)) in series.iter().enumerate() {
            let color = series_color(i);
            let label = if c.keys.is_empty() {
                symbol(&a.what)
            } else {
                c.keys
                    .iter()
                    .zip(key)
                    .map(|(k, v)| format!("{}={}", symbol(k), v.show()))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            // (x, mean, stderr, at μ = ∞, steady in every replica)
            let pts: Vec<(f64, f64, f64, bool, bool)> = rows
                .iter()
                .filter_map(|r| {
                    axis.of(&r.x).map(|x| {
                        (
                            x,
                            r.mean,
                            r.stderr,
                            matches!(r.x, Param::Num(v) if v.is_infinite()),
                            r.steady == r.replicas,
                        )
                    })
                })
                .filter(|p| p.1.is_finite())
                .collect();
            // A series with nothing to draw (θ of smooth spheres: not measured) has no place
            // in the legend either.
            if pts.is_empty() {
                continue;
            }
            let line: Vec<(f64, f64)> = pts.iter().filter(|p| !p.3).map(|p| (p.0, p.1)).collect();
            chart
                .draw_series(LineSeries::new(line.clone(), color.stroke_width(2)))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            // Filled where the run was steady; hollow where it was not, drawn after every
            // series (below), so that no other marker hides one.
            chart.draw_series(
                pts.iter()
                    .filter(|p| !p.3 && p.4)
                    .map(|&(x, y, ..)| Circle::new((x, y), 4, color.filled())),
            )?;
            // A square of pixels, as the circles are: in data units its sides would follow
            // the axes' ranges, which for one finite μ beside ∞ are far from equal.
            chart.draw_series(pts.iter().filter(|p| p.3 && p.4).map(|&(x, y, ..)| {
                EmptyElement::at((x, y)) + Rectangle::new([(-4, -4), (4, 4)], color.filled())
            }))?;
            hollow.extend(
                pts.iter()
                    .filter(|p| !p.4)
                    .map(|&(x, y, _, at_inf, _)| (x, y, at_inf, color)),
            );
            chart.draw_series(
                pts.iter()
                    .filter(|p| p.2.is_finite())
                    .map(|&(x, y, e, _, _)| {
                        ErrorBar::new_vertical(x, y - e, y, y + e, color.stroke_width(1), 8)
                    }),
            )?;
        }
        // The runs not steady, a size larger, white inside, over everything else.
        for &(x, y, at_inf, color) in &hollow {
            let (fill, ring) = (WHITE.filled(), color.stroke_width(2));
            if at_inf {
                let r = [(-5, -5), (5, 5)];
                chart.draw_series(std::iter::once(
                    EmptyElement::at((x, y)) + Rectangle::new(r, fill) + Rectangle::new(r, ring),
                ))?;
            } else {
                chart.draw_series(std::iter::once(
                    EmptyElement::at((x, y))
                        + Circle::new((0, 0), 5, fill)
                        + Circle::new((0, 0), 5, ring),
                ))?;
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        for (k, line) in footer.iter().enumerate() {
            root.draw(&Text::new(
                line.as_str(),
                (16, SIZE.1 as i32 - 18 * (footer.len() - k) as i32),
                ("sans-serif", 13),
            ))?;
        }
        root.present()?;
        Ok(())
    })?;
    // (Every x is a number by now, so a point is drawn exactly when its mean is finite.)
    let undrawn = c.rows.iter().filter(|r| !r.mean.is_finite()).count();
    eprintln!(
        "wrote {}: {} series, {} points{}",
        a.output.display(),
        series.len(),
        c.rows.len() - undrawn,
        if undrawn > 0 {
            format!(
                " ({undrawn} more with no finite mean not drawn; sweep query {} --by {by} lists them)",
                a.what
            )
        } else {
            String::new()
        }
    );
    Ok(ExitCode::SUCCESS)
}

/// The lines of theory drawn with a statistic's series (dashed, in the legend): Eq. 15 with
/// `ratio` against `beta0` (the constant-β model, so only where a series is at `μ = ∞`; over
/// the β of the data within [−1, 1], at the grid's moment of inertia: none when it varies),
/// `Λ = 1/3` of uncorrelated directions with `lambda`, and the Gaussian's `κ = 3`, `α = 2`, `δ = 1/2` with the
/// kurtoses and the tail fits (Eqs. 19–21). Each as (label, points) on the drawn axes:
/// `x_range` the whole axis, `data` the finite x of the data (as drawn).
fn theory_lines(
    what: &str,
    by: &str,
    c: &query::Collected,
    x_range: (f64, f64),
    data: (f64, f64),
) -> Vec<(String, Vec<(f64, f64)>)> {
    use granular_engine::observables::theory;
    let mut lines = Vec::new();
    // Eq. 15 is of the constant-β model: drawn only where a series is at μ = ∞.
    let constant_beta = match c.keys.iter().position(|k| k == "mu") {
        Some(k) => c.rows.iter().any(|r| r.key[k] == Param::Num(f64::INFINITY)),
        None => c
            .fixed
            .iter()
            .any(|(k, v)| k == "mu" && *v == Param::Num(f64::INFINITY)),
    };
    if what == "ratio" && by == "beta0" && constant_beta {
        let inertia = c
            .fixed
            .iter()
            .find(|(k, _)| k == "inertia")
            .map(|(_, v)| v.clone())
            .or_else(|| crate::scene::default_params().get("inertia").cloned())
            .filter(|_| !c.keys.iter().any(|k| k == "inertia"));
        // Over the β of the data; for one β alone, over the axis.
        let (b0, b1) = if data.1 > data.0 {
            (data.0.max(-1.0), data.1.min(1.0))
        } else {
            (x_range.0.max(-1.0), x_range.1.min(1.0))
        };
        if let (Some(Param::Num(inertia)), true) = (inertia, b0 < b1) {
            let pts = (0..=100)
                .map(|k| {
                    let b = b0 + (b1 - b0) * f64::from(k) / 100.0;
                    (b, theory::temperature_ratio_eq15(b, inertia))
                })
                .collect();
            lines.push(("Eq. 15 (constant β, μ = ∞)".to_string(), pts));
        }
    }
    let (alpha, delta) = theory::GAUSSIAN_TAIL;
    let level = match what.split_once('.').map_or(what, |(head, _)| head) {
        "lambda" => Some((theory::LAMBDA_UNCORRELATED, "Λ = 1/3 (uncorrelated)")),
        "kurtosis" => Some((theory::GAUSSIAN_KURTOSIS, "κ = 3 (Gaussian)")),
        "alpha" => Some((alpha, "α = 2 (Gaussian)")),
        "delta" => Some((delta, "δ = 1/2 (Gaussian)")),
        _ => None,
    };
    if let Some((y, label)) = level {
        lines.push((label.to_string(), vec![(x_range.0, y), (x_range.1, y)]));
    }
    lines
}

/// A point of a curve: x, y (as drawn) and the error of y.
type Point = (f64, f64, f64);

/// One job's curve, with what its figure needs.
struct JobCurve {
    job: JobId,
    curve: outcome::StoredCurve,
    scene: Option<granular_engine::Scene>,
    /// Why its run was not steady, if it was not.
    unsteady: Option<String>,
    /// Its tail fits (Eq. 21) by component: α, δ and the fit's upper end.
    fits: std::collections::BTreeMap<String, (f64, f64, f64)>,
}

/// Reads curve `what` of `job`, or says which curves the job has.
fn load_curve(
    store: &granular_store::Store,
    what: &str,
    job: JobId,
    db: &Path,
) -> Result<JobCurve> {
    let Some(row) = store.job(job)? else {
        return Err(UsageError(format!(
            "--job: no job {} in {} (ids as in `sweep export`)",
            job.0,
            db.display()
        ))
        .into());
    };
    if let Some(note) = crate::outcome::version_note([&row]) {
        eprintln!("note: {note}");
    }
    // The `run` record sits among the curves in the store, but is no curve; it says whether
    // the run was steady.
    let (runs, curves): (Vec<_>, Vec<_>) = store
        .curves(job)?
        .into_iter()
        .partition(|c| c.name == crate::outcome::RUN_CURVE);
    let unsteady = runs
        .first()
        .and_then(|r| crate::outcome::steady_reason(&r.payload));
    let names: Vec<String> = curves.iter().map(|c| c.name.clone()).collect();
    let stored = curves.into_iter().find(|c| c.name == what).ok_or_else(|| {
        UsageError(format!(
            "plot: job {} has no curve \"{}\" (it has: {}); measure it with observables such as vdf, gr, corr.CxCx, profile",
            job.0,
            what,
            if names.is_empty() { "none".to_string() } else { names.join(", ") }
        ))
    })?;
    let curve = outcome::StoredCurve::decode(store, job, &stored)?;
    let scalars = store.job_scalars(job)?;
    let scalar = |name: String| {
        scalars
            .iter()
            .find(|s| s.name == name)
            .map(|s| s.mean)
            .filter(|v| v.is_finite())
    };
    let fits = curve
        .y
        .keys()
        .filter_map(|col| {
            let fit = (
                scalar(format!("alpha.{col}"))?,
                scalar(format!("delta.{col}"))?,
                scalar(format!("tail_xmax.{col}"))?,
            );
            Some((col.clone(), fit))
        })
        .collect();
    Ok(JobCurve {
        job,
        curve,
        scene: crate::scene::parse_stored(&row.scene).ok(),
        unsteady,
        fits,
    })
}

/// The scene parameters of each job (none for a scene that does not parse).
fn job_params(jobs: &[JobCurve]) -> Vec<std::collections::BTreeMap<String, Param>> {
    jobs.iter()
        .map(|j| {
            j.scene
                .as_ref()
                .map(crate::scene::params)
                .unwrap_or_default()
        })
        .collect()
}

/// For several jobs: what they share (the figure's title) and, for each, what sets it
/// apart (its legend), as `name=value` in the order of the paper's symbols.
fn shared_and_own(jobs: &[JobCurve]) -> (String, Vec<String>) {
    let maps = job_params(jobs);
    let first = ["e", "beta0", "mu", "phi", "shear", "n", "inertia", "seed"];
    let mut keys: Vec<String> = first.iter().map(|k| k.to_string()).collect();
    for m in &maps {
        for k in m.keys() {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
    }
    let show = |k: &str, v: &Param| format!("{}={}", symbol(k), v.show());
    let same = |k: &String| maps.iter().all(|m| m.get(k) == maps[0].get(k));
    let shared: Vec<String> = keys
        .iter()
        .filter(|k| first.contains(&k.as_str()) && same(k))
        .filter_map(|k| maps[0].get(k).map(|v| show(k, v)))
        .collect();
    let own = jobs
        .iter()
        .zip(&maps)
        .map(|(j, m)| {
            let mut parts: Vec<String> = keys
                .iter()
                .filter(|k| !same(k))
                .filter_map(|k| m.get(k).map(|v| show(k, v)))
                .collect();
            parts.push(format!("(job {})", j.job.0));
            parts.join(" ")
        })
        .collect();
    (shared.join(" "), own)
}

fn plot_curve(a: &PlotArgs, ids: &[JobId]) -> Result<ExitCode> {
    let store = db::open_existing(&a.db.db)?;
    let mut jobs = Vec::new();
    for &id in ids {
        if jobs.iter().any(|j: &JobCurve| j.job == id) {
            return Err(UsageError(format!("--job: job {} given twice", id.0)).into());
        }
        jobs.push(load_curve(&store, &a.what, id, &a.db.db)?);
    }
    let many = jobs.len() > 1;
    let log_y = a.what == "vdf";
    // The figure's title: the job's scene, or what several share; each job's legend entry
    // names what sets it apart.
    let (title_params, own) = if many {
        shared_and_own(&jobs)
    } else {
        let label = jobs[0]
            .scene
            .as_ref()
            .map(crate::scene::label)
            .unwrap_or_default();
        (label, vec![String::new()])
    };
    let job_list = jobs
        .iter()
        .map(|j| j.job.0.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let of_jobs = if many {
        format!("jobs {job_list}")
    } else {
        format!("job {job_list}")
    };
    // The columns of every job, in the order of the first to have each.
    let mut columns: Vec<String> = Vec::new();
    for j in &jobs {
        for c in j.curve.y.keys() {
            if !columns.contains(c) {
                columns.push(c.clone());
            }
        }
    }
    let per_column = a.what == "profile" || a.what == "cells" || a.what == "evolution";
    // One panel a column for profiles, cells, the evolution and several jobs; the
    // distributions of one job's velocities and spins side by side, each on its own axes.
    let groups: Vec<Vec<String>> = if per_column || many {
        columns.iter().map(|c| vec![c.clone()]).collect()
    } else {
        let (spins, velocities): (Vec<String>, Vec<String>) =
            columns.iter().cloned().partition(|c| c.starts_with("Om"));
        [velocities, spins]
            .into_iter()
            .filter(|g| !g.is_empty())
            .collect()
    };
    let mut notes: Vec<String> = jobs
        .iter()
        .filter_map(|j| {
            j.unsteady.as_ref().map(|why| {
                if many {
                    format!("job {} not steady: {why}", j.job.0)
                } else {
                    format!("not steady: {why}")
                }
            })
        })
        .collect();
    // At most four lines of them under the figure.
    if notes.len() > 4 {
        let more = notes.len() - 3;
        notes.truncate(3);
        notes.push(format!(
            "and {more} more jobs not steady (sweep export gives why)"
        ));
    }
    render(&a.output, |root| {
        root.fill(&WHITE)?;
        // A run that was not steady says so under the figure, with the reason.
        let root = &if notes.is_empty() {
            root.clone()
        } else {
            let (top, foot) = root.split_vertically(SIZE.1 - 18 * notes.len() as u32 - 4);
            for (k, note) in notes.iter().enumerate() {
                foot.draw(&Text::new(
                    note.as_str(),
                    (12, 2 + 18 * k as i32),
                    ("sans-serif", 13).into_font().color(&RED),
                ))?;
            }
            top
        };
        let root = &if title_params.is_empty() {
            root.clone()
        } else {
            root.titled(&title_params, ("sans-serif", 16))?
        };
        let panels = groups.len().max(1);
        let areas = match panels {
            1 => vec![root.clone()],
            2 if !per_column && !many => root.split_evenly((1, 2)),
            _ => root.split_evenly((panels.div_ceil(2), 2)),
        };
        for (p, area) in areas.iter().enumerate().take(panels) {
            let cols: Vec<String> = groups.get(p).cloned().unwrap_or_default();
            let ty = |v: f64| {
                if log_y {
                    (v > 0.0).then(|| v.log10())
                } else {
                    Some(v)
                }
            };
            // The series of the panel: (job index, column, points (x, y, error)).
            let mut series: Vec<(usize, &String, Vec<Point>)> = Vec::new();
            for (ji, j) in jobs.iter().enumerate() {
                for col in &cols {
                    let Some(y) = j.curve.y.get(col) else {
                        continue;
                    };
                    let e = j.curve.err.get(col);
                    let pts = j
                        .curve
                        .x
                        .iter()
                        .zip(y)
                        .enumerate()
                        .filter_map(|(k, (x, y))| {
                            let (x, y) = ((*x)?, (*y)?);
                            let err = e
                                .and_then(|e| e.get(k).copied().flatten())
                                .unwrap_or(f64::NAN);
                            ty(y).map(|yy| (x, yy, err))
                        })
                        .filter(|p| p.0.is_finite() && p.1.is_finite())
                        .collect();
                    series.push((ji, col, pts));
                }
            }
            let all: Vec<&(f64, f64, f64)> = series.iter().flat_map(|s| &s.2).collect();
            if all.is_empty() {
                continue;
            }
            // The distributions over the cells end where they fall below a thousandth of
            // their peak: their bins run on to 5 times the mean, mostly empty.
            let peak = all.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            let shown = |p: &&&(f64, f64, f64)| a.what != "cells" || p.1 >= 1e-3 * peak;
            let (x0, x1) = all
                .iter()
                .filter(shown)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                    (l.min(p.0), h.max(p.0))
                });
            let reach = |p: &(f64, f64, f64)| if log_y || !p.2.is_finite() { 0.0 } else { p.2 };
            // D(x) is measured well at low velocities, the double well of Eq. 18; beyond
            // |x| = 3 its few counts would set the axis (points there may leave it).
            let scaled = |p: &&&(f64, f64, f64)| a.what != "dev" || p.0.abs() <= 3.0;
            let (y0, y1) = all
                .iter()
                .filter(scaled)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                    (l.min(p.1 - reach(p)), h.max(p.1 + reach(p)))
                });
            // A profile that should be flat (φ, T, θ) against each job's mean, on an axis of
            // at least ±10% of them, so that its noise does not fill the panel as structure
            // would.
            let flat = a.what == "profile" && cols.len() == 1 && cols[0] != "ux";
            let means: Vec<(usize, f64)> = series
                .iter()
                .filter(|_| flat)
                .map(|(ji, _, ps)| (*ji, ps.iter().map(|p| p.1).sum::<f64>() / ps.len() as f64))
                .filter(|(_, m)| m.is_finite() && *m > 0.0)
                .collect();
            let (y0, y1) = means
                .iter()
                .fold((y0, y1), |(l, h), &(_, m)| (l.min(0.9 * m), h.max(1.1 * m)));
            let name = format!("curve {} of {of_jobs}", a.what);
            spannable(&name, x0, x1)?;
            spannable(&name, y0, y1)?;
            let (ypad, xpad) = (((y1 - y0) * 0.08).max(1e-9), ((x1 - x0) * 0.02).max(1e-9));
            // The drawn axes. A legend (several series, or several jobs) sits in a band kept
            // free above the data, ~18 px an entry of the panel's plotting height, so that it
            // covers no point (at most half the panel).
            let legend = many || series.len() > 1;
            let entries = series.len() + usize::from(log_y);
            let plot_h = (f64::from(area.dim_in_pixel().1) - 94.0).max(40.0);
            let band = if legend {
                ((entries as f64 * 18.0 + 14.0) / plot_h).min(0.5)
            } else {
                0.0
            };
            let (ylo, top) = (y0 - ypad, y1 + ypad);
            let yhi = ylo + (top - ylo) / (1.0 - band);
            let (xlo, xhi) = (x0 - xpad, x1 + xpad);
            // Points beyond the axes (of D(x), the cells' empty bins) are left out, not
            // drawn at their edges.
            for s in &mut series {
                s.2.retain(|p| (ylo..=yhi).contains(&p.1) && (x0..=x1).contains(&p.0));
            }
            let title = if panels == 1 && !many {
                format!("{} of {of_jobs}", a.what)
            } else if cols.len() == 1 {
                format!("{} of {of_jobs}: {}", a.what, symbol(&cols[0]))
            } else if cols[0].starts_with("Om") {
                format!("{} of {of_jobs}: spins", a.what)
            } else {
                format!("{} of {of_jobs}: velocities", a.what)
            };
            let mut chart = ChartBuilder::on(area)
                .caption(title, ("sans-serif", if panels == 1 { 22 } else { 16 }))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(64)
                .build_cartesian_2d(xlo..xhi, ylo..yhi)?;
            // The quantity: one column names itself; the components of a distribution share
            // the axis of the distribution's function.
            let y_name = match a.what.as_str() {
                "vdf" => "P(x)".to_string(),
                "dev" => "D(x) = P(x)/φ(x) − 1".to_string(),
                "tail" => "ln(−ln(P(x)/P(0)))".to_string(),
                // The distributions over the cells of a cell's T, φ and θ to the mean's.
                "cells" if cols.len() == 1 => format!("P({0}_k/{0})", symbol(&cols[0])),
                _ if cols.len() == 1 => symbol(&cols[0]),
                _ => a.what.clone(),
            };
            let x_name = match jobs[0].curve.x_name.as_str() {
                "x" => "x = ζ/σ".to_string(),
                "ln_x" => "ln x".to_string(),
                "collisions_per_particle" => "collisions per particle".to_string(),
                other => symbol(other),
            };
            // No labels in the legend's band, which holds no data.
            let y_fmt = move |v: &f64| {
                if *v > top + 1e-9 * (top - ylo) {
                    String::new()
                } else if log_y {
                    decade_label(*v, top - ylo)
                } else {
                    tick_label(*v, ylo, top)
                }
            };
            let x_fmt = move |v: &f64| tick_label(*v, xlo, xhi);
            chart
                .configure_mesh()
                .x_desc(x_name.as_str())
                .y_desc(y_name.as_str())
                .x_label_formatter(&x_fmt)
                .y_label_formatter(&y_fmt)
                .draw()?;
            // Several jobs: a colour each; one job: a colour a column.
            let color_of = |ji: usize, ci: usize| series_color(if many { ji } else { ci });
            for &(ji, m) in &means {
                chart.draw_series(DashedLineSeries::new(
                    vec![(xlo, m), (xhi, m)],
                    6,
                    4,
                    color_of(ji, 0).mix(0.8).stroke_width(1),
                ))?;
            }
            if a.what == "profile" && cols == ["ux"] {
                // The imposed shear profile u_x = γ(y − L/2) of each scene.
                let mut imposed: Vec<(f64, f64)> = Vec::new();
                for s in jobs.iter().filter_map(|j| j.scene.as_ref()) {
                    let gl = (s.shear, s.box_length());
                    if !imposed.contains(&gl) {
                        imposed.push(gl);
                    }
                }
                for (gamma, l) in imposed {
                    chart.draw_series(DashedLineSeries::new(
                        vec![
                            (xlo, gamma * (xlo - 0.5 * l)),
                            (xhi, gamma * (xhi - 0.5 * l)),
                        ],
                        6,
                        4,
                        BLACK.mix(0.7).stroke_width(1),
                    ))?;
                }
            }
            if log_y {
                // The unit Gaussian φ(x) of Eq. 18.
                let gauss: Vec<(f64, f64)> = (0..=400)
                    .map(|k| x0 + (x1 - x0) * k as f64 / 400.0)
                    .map(|x| {
                        (
                            x,
                            (-0.5 * x * x - 0.5 * (2.0 * std::f64::consts::PI).ln())
                                / std::f64::consts::LN_10,
                        )
                    })
                    .filter(|p| p.1 >= ylo)
                    .collect();
                chart
                    .draw_series(LineSeries::new(gauss, BLACK.stroke_width(1)))?
                    .label("Gaussian")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
            }
            for (ci, (ji, col, ps)) in series.iter().enumerate() {
                let color = color_of(*ji, ci);
                let label = if many { own[*ji].clone() } else { symbol(col) };
                // A time series (thousands of points) is a line; the other curves are points.
                let dots = a.what != "evolution";
                if !dots {
                    chart.draw_series(LineSeries::new(
                        ps.iter().map(|&(x, y, _)| (x, y)),
                        color.stroke_width(1),
                    ))?;
                }
                chart
                    .draw_series(
                        ps.iter()
                            .filter(|_| dots)
                            .map(|&(x, y, _)| Circle::new((x, y), 2, color.filled())),
                    )?
                    .label(label)
                    .legend(move |(x, y)| {
                        let glyph: DynElement<'static, SVGBackend<'_>, (i32, i32)> = if dots {
                            Circle::new((x + 10, y), 3, color.filled()).into_dyn()
                        } else {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                                .into_dyn()
                        };
                        glyph
                    });
                // On the log axis the bar runs from log(P − σ) to log(P + σ); one whose
                // lower end is at or below zero reaches the bottom of the axis.
                let bar = |&(x, y, e): &(f64, f64, f64)| {
                    if log_y {
                        let p = 10f64.powf(y);
                        let lo = if p - e > 0.0 {
                            (p - e).log10().max(ylo)
                        } else {
                            ylo
                        };
                        (x, lo, y, (p + e).log10())
                    } else {
                        (x, y - e, y, y + e)
                    }
                };
                chart.draw_series(ps.iter().filter(|p| p.2.is_finite()).map(bar).map(
                    |(x, lo, y, hi)| ErrorBar::new_vertical(x, lo, y, hi, color.stroke_width(1), 4),
                ))?;
                // The fitted line ln δ + α ln x over the bins of the fit, from ln x = 1 to the
                // fit's upper end, in black over the points, with short ticks across it at
                // the ends of the fitted range.
                let fit = jobs[*ji].fits.get(*col).copied();
                if let (true, Some((alpha, delta, xmax))) = (a.what == "tail", fit) {
                    let line = |u: f64| delta.ln() + alpha * u;
                    let (u0, u1) = (1.0, xmax.ln());
                    chart.draw_series(LineSeries::new(
                        [u0, u1].map(|u| (u, line(u))),
                        BLACK.stroke_width(1),
                    ))?;
                    let tick = 0.02 * (yhi - ylo);
                    for u in [u0, u1] {
                        chart.draw_series(LineSeries::new(
                            [(u, line(u) - tick), (u, line(u) + tick)],
                            BLACK.stroke_width(1),
                        ))?;
                    }
                }
            }
            if legend {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperRight)
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .draw()?;
            }
        }
        root.present()?;
        Ok(())
    })?;
    eprintln!("wrote {}: {} of {of_jobs}", a.output.display(), a.what);
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn collected(keys: &[&str], fixed: &[(&str, f64)]) -> query::Collected {
        query::Collected {
            by: "beta0".into(),
            keys: keys.iter().map(|k| k.to_string()).collect(),
            fixed: fixed
                .iter()
                .map(|(k, v)| (k.to_string(), Param::Num(*v)))
                .collect(),
            rows: Vec::new(),
            empty: None,
            left_out: None,
        }
    }

    #[test]
    fn a_range_beyond_what_a_float_spans_is_refused() {
        assert!(spannable("x", -1e308, 1e308).is_err());
        // Finite, but not once padded.
        assert!(spannable("x", 0.0, 1.5e308).is_err());
        assert!(spannable("x", 0.0, 1e307).is_ok());
        assert!(spannable("x", f64::INFINITY, f64::NEG_INFINITY).is_ok());
    }

    #[test]
    fn ticks_of_an_axis_read_apart_with_the_same_decimals() {
        let labels = |lo: f64, hi: f64, step: f64| -> Vec<String> {
            let n = ((hi - lo) / step).round() as usize;
            (0..=n)
                .map(|k| tick_label(lo + step * k as f64, lo, hi))
                .collect()
        };
        // The cases that read alike with three significant digits.
        assert_eq!(
            labels(0.00992, 0.01008, 0.00002)[..5],
            ["0.00992", "0.00994", "0.00996", "0.00998", "0.01000"]
        );
        assert_eq!(
            labels(20.0, 20.2, 0.05),
            ["20.00", "20.05", "20.10", "20.15", "20.20"]
        );
        assert_eq!(
            labels(0.0, 0.5, 0.05)[..4],
            ["0.00", "0.05", "0.10", "0.15"]
        );
        for (lo, hi, step) in [
            (0.00992, 0.01008, 0.00002),
            (-3.0, 250.0, 25.0),
            (1e-5, 3e-5, 2e-6),
        ] {
            let l = labels(lo, hi, step);
            let mut unique = l.clone();
            unique.dedup();
            assert_eq!(unique.len(), l.len(), "{l:?}");
        }
        assert_eq!(tick_label(1e-17, -1.0, 1.0), "0.0");
        assert_eq!(tick_label(2e6, 1e6, 3e6), "2.0e6");
    }

    /// Over a decade or more only the decades are labelled, as plain numbers; within one,
    /// every tick.
    #[test]
    fn a_log_axis_is_labelled_at_its_decades() {
        let labels: Vec<String> = (-4..=2).map(|k| decade_label(f64::from(k), 3.0)).collect();
        assert_eq!(labels, ["0.0001", "0.001", "0.01", "0.1", "1", "10", "100"]);
        assert_eq!(decade_label(-0.5, 3.0), "");
        assert_eq!(decade_label(0.5 + 1e-12, 1.0), "");
        assert_eq!(decade_label(-6.0, 8.0), "1e-6");
        assert_eq!(decade_label(0.5, 0.8), "3.2");
        // A value from the axis arithmetic a rounding away from a decade.
        assert_eq!(decade_label(-1.0 + 1e-13, 2.0), "0.1");
    }

    /// A row of series `key` (one parameter).
    fn row(key: Param) -> query::Row {
        query::Row {
            key: vec![key],
            x: Param::Num(0.0),
            mean: 0.2,
            stderr: 0.01,
            scatter: f64::NAN,
            replicas: 1,
            steady: 1,
            cpp: 100.0,
            wall_s: 1.0,
        }
    }

    #[test]
    fn eq15_is_drawn_over_the_data_at_the_grid_inertia() {
        // Without an inertia in the grid, the default solid sphere (𝓘 = 2/5).
        let inf = f64::INFINITY;
        let lines = theory_lines(
            "ratio",
            "beta0",
            &collected(&["e"], &[("mu", inf)]),
            (-1.2, 1.2),
            (-0.5, 1.0),
        );
        let [(label, pts)] = lines.as_slice() else {
            panic!("{lines:?}")
        };
        assert!(label.contains("Eq. 15"));
        // From the data's least β on, to β = 1 (equipartition: 1/2).
        assert_eq!(pts.first().unwrap().0, -0.5);
        let (b, r) = *pts.last().unwrap();
        assert_eq!(b, 1.0);
        assert!((r - 0.5).abs() < 1e-12);
        // At a fixed 𝓘 of the grid, its own curve: β = 0 with 𝓘 = 0.1 is η₂ = 1/22 over
        // 1 − 9/22, 1/13.
        let lines = theory_lines(
            "ratio",
            "beta0",
            &collected(&[], &[("inertia", 0.1), ("mu", inf)]),
            (-1.1, 1.1),
            (-1.0, 1.0),
        );
        let mid = lines[0].1[50];
        assert_eq!(mid.0, 0.0);
        assert!((mid.1 - 1.0 / 13.0).abs() < 1e-12, "{mid:?}");
        // Of the constant-β model: not at a finite μ, and with μ among the series only when
        // one of them is at ∞.
        let at = |mus: &[f64]| {
            let mut c = collected(&["mu"], &[]);
            c.rows = mus.iter().map(|&mu| row(Param::Num(mu))).collect();
            theory_lines("ratio", "beta0", &c, (-1.1, 1.1), (-1.0, 1.0)).len()
        };
        assert_eq!(at(&[0.1, 1.0]), 0);
        assert_eq!(at(&[0.1, inf]), 1);
        let finite = collected(&[], &[("mu", 0.1)]);
        assert!(theory_lines("ratio", "beta0", &finite, (-1.1, 1.1), (-1.0, 1.0)).is_empty());
        // An inertia that varies across the series: no single curve.
        assert!(theory_lines(
            "ratio",
            "beta0",
            &collected(&["inertia"], &[("mu", inf)]),
            (0.0, 1.0),
            (0.0, 1.0)
        )
        .is_empty());
        // Nor against another parameter, nor for another statistic.
        assert!(
            theory_lines("ratio", "mu", &collected(&[], &[]), (0.0, 1.0), (0.0, 1.0)).is_empty()
        );
        assert!(
            theory_lines("T", "beta0", &collected(&[], &[]), (0.0, 1.0), (0.0, 1.0)).is_empty()
        );
    }

    #[test]
    fn levels_of_the_uncorrelated_and_gaussian_gas_cross_the_axis() {
        for (what, y) in [
            ("lambda", 1.0 / 3.0),
            ("kurtosis.Cx", 3.0),
            ("kurtosis.Omz", 3.0),
            ("alpha.Cy", 2.0),
            ("delta.Omx", 0.5),
        ] {
            let lines = theory_lines(what, "mu", &collected(&[], &[]), (-2.1, 1.4), (-2.0, 1.0));
            assert_eq!(lines.len(), 1, "{what}");
            assert_eq!(lines[0].1, vec![(-2.1, y), (1.4, y)], "{what}");
        }
    }
}
