//! Figures written by the program: a grid of x–y panels saved as PNG and SVG.
//!
//! Generic on purpose: the trim sweep (the paper's Fig. 3), modes against speed and the root
//! locus (Fig. 4) and time histories are all lists of labelled x–y series drawn as lines or
//! points. Non-finite values are skipped and break a line into separate pieces, so a series
//! can carry gaps (for example trim points that did not converge). A root locus is a
//! [`PanelKind::Points`] panel with x = Re λ (1/s) and y = Im λ (rad/s), one series per mode.
//!
//! Text is drawn with DejaVu Sans, bundled in `src/assets/` with its licence
//! (`DejaVuSans-LICENSE.txt`, Bitstream Vera / Arev terms) and registered with the plotting
//! library once per process.

use anyhow::{Context, Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// DejaVu Sans, the font of every figure.
static DEJAVU_SANS: &[u8] = include_bytes!("assets/DejaVuSans.ttf");

/// The family name the figures ask for.
const FONT: &str = "sans-serif";

/// Figure width (px); the height follows from the number of panel rows.
const WIDTH_PX: u32 = 1600;
/// Height of one row of panels (px).
const ROW_HEIGHT_PX: u32 = 640;
/// Height of the figure title band (px).
const TITLE_HEIGHT_PX: u32 = 72;
/// Fraction of the data span added on each side of an axis.
const RANGE_MARGIN: f64 = 0.05;

/// Distinguishable line colours, cycled per panel.
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// One labelled curve or point set.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

/// How a panel draws its series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PanelKind {
    /// Connected lines, broken at non-finite values.
    Lines,
    /// A marker per point (scatter; a root locus with x = Re λ, y = Im λ).
    Points,
}

/// One set of axes.
#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    /// Axis label with its unit, e.g. "airspeed (m/s)".
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub kind: PanelKind,
}

/// Writes `<stem>.png` and `<stem>.svg`: `title` over a grid of `panels`, `columns` wide
/// (filled row by row). Returns the paths written.
pub fn write_figure(
    path_stem: &Path,
    title: &str,
    panels: &[Panel],
    columns: usize,
) -> Result<Vec<PathBuf>> {
    if panels.is_empty() {
        bail!("figure \"{title}\" has no panels");
    }
    if columns == 0 {
        bail!("figure \"{title}\" needs at least one column of panels");
    }
    for p in panels {
        if p.series.is_empty() {
            bail!("panel \"{}\" of figure \"{title}\" has no series", p.title);
        }
        for s in &p.series {
            if s.x.len() != s.y.len() {
                bail!(
                    "series \"{}\" of panel \"{}\" has {} x values but {} y values",
                    s.label,
                    p.title,
                    s.x.len(),
                    s.y.len()
                );
            }
        }
    }
    ensure_font()?;
    if let Some(dir) = path_stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create directory {}", dir.display()))?;
    }
    let columns = columns.min(panels.len());
    let rows = panels.len().div_ceil(columns);
    let rows_px = u32::try_from(rows)
        .ok()
        .and_then(|r| r.checked_mul(ROW_HEIGHT_PX))
        .context("too many panels")?;
    let size = (WIDTH_PX, TITLE_HEIGHT_PX + rows_px);

    let png = with_suffix(path_stem, "png");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw_figure(&root, title, panels, rows, columns)?;
        root.present().map_err(|e| drawing_error(&png, e))?;
    }
    let svg = with_suffix(path_stem, "svg");
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw_figure(&root, title, panels, rows, columns)?;
        root.present().map_err(|e| drawing_error(&svg, e))?;
    }
    Ok(vec![png, svg])
}

fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn drawing_error(path: &Path, e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("cannot write figure {}: {e}", path.display())
}

fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok =
        *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, DEJAVU_SANS).is_ok());
    if ok {
        Ok(())
    } else {
        bail!("the bundled DejaVu Sans font could not be loaded")
    }
}

/// The finite (min, max) of `values` widened by the margin; a unit range around a lone value,
/// and (0, 1) when nothing is finite.
fn axis_range<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let half = (0.1 * lo.abs()).max(1.0);
        return (lo - half, hi + half);
    }
    (lo - RANGE_MARGIN * span, hi + RANGE_MARGIN * span)
}

/// Decimals for tick labels of an axis over `range` (about ten ticks); `None`: scientific.
fn tick_decimals((lo, hi): (f64, f64)) -> Option<usize> {
    let span = hi - lo;
    let largest = lo.abs().max(hi.abs());
    if !(span > 1e-6 && largest < 1e7) {
        return None;
    }
    let step_exponent = (span / 10.0).log10().floor();
    Some((-step_exponent).clamp(0.0, 6.0) as usize)
}

fn format_tick(v: f64, decimals: Option<usize>) -> String {
    let text = match decimals {
        Some(d) => format!("{v:.d$}"),
        None => format!("{v:.2e}"),
    };
    // A tick that rounds to zero from below reads "0", not "-0.0".
    match text.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => text,
    }
}

/// Runs of consecutive finite points.
fn finite_runs(s: &Series) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run = Vec::new();
    for (&x, &y) in s.x.iter().zip(&s.y) {
        if x.is_finite() && y.is_finite() {
            run.push((x, y));
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    rows: usize,
    columns: usize,
) -> Result<()> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {e}");
    root.fill(&WHITE).map_err(err)?;
    let body = root
        .margin(12, 0, 0, 0)
        .titled(title, (FONT, 34))
        .map_err(err)?;
    for (area, panel) in body.split_evenly((rows, columns)).iter().zip(panels) {
        draw_panel(area, panel)?;
    }
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> Result<()> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| {
        anyhow!("drawing panel \"{}\" failed: {e}", panel.title)
    };
    let x_range = axis_range(panel.series.iter().flat_map(|s| &s.x));
    let y_range = axis_range(panel.series.iter().flat_map(|s| &s.y));
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 24))
        .margin(14)
        .x_label_area_size(60)
        .y_label_area_size(85)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
        .map_err(err)?;
    let x_decimals = tick_decimals(x_range);
    let y_decimals = tick_decimals(y_range);
    let x_format = |v: &f64| format_tick(*v, x_decimals);
    let y_format = |v: &f64| format_tick(*v, y_decimals);
    chart
        .configure_mesh()
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 19))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    for (k, series) in panel.series.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let runs = finite_runs(series);
        // The first run (possibly empty) carries the legend entry.
        let mut runs = runs.into_iter();
        let first = runs.next().unwrap_or_default();
        match panel.kind {
            PanelKind::Lines => {
                let style = colour.stroke_width(2);
                chart
                    .draw_series(LineSeries::new(first, style))
                    .map_err(err)?
                    .label(series.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
                for run in runs {
                    chart
                        .draw_series(LineSeries::new(run, style))
                        .map_err(err)?;
                }
            }
            PanelKind::Points => {
                let style = colour.filled();
                let marker = move |(x, y): (f64, f64)| Circle::new((x, y), 3, style);
                chart
                    .draw_series(first.into_iter().map(marker))
                    .map_err(err)?
                    .label(series.label.as_str())
                    .legend(move |(x, y)| Circle::new((x + 12, y), 4, style));
                for run in runs {
                    chart
                        .draw_series(run.into_iter().map(marker))
                        .map_err(err)?;
                }
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 16))
        .draw()
        .map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_stem(name: &str) -> PathBuf {
        // One directory per test: tests run in parallel and each removes its own.
        std::env::temp_dir()
            .join(format!(
                "compound-sitl-plot-test-{}-{name}",
                std::process::id()
            ))
            .join("figure")
    }

    fn two_panels() -> Vec<Panel> {
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let mut gappy: Vec<f64> = t.iter().map(|t| (0.7 * t).cos()).collect();
        gappy[50] = f64::NAN;
        gappy[51] = f64::INFINITY;
        vec![
            Panel {
                title: "Pitch attitude".to_string(),
                x_label: "time (s)".to_string(),
                y_label: "theta (deg)".to_string(),
                series: vec![
                    Series {
                        label: "sine".to_string(),
                        x: t.clone(),
                        y: t.iter().map(|t| t.sin()).collect(),
                    },
                    Series {
                        label: "cosine with gap".to_string(),
                        x: t.clone(),
                        y: gappy,
                    },
                ],
                kind: PanelKind::Lines,
            },
            Panel {
                title: "Root locus".to_string(),
                x_label: "Re λ (1/s)".to_string(),
                y_label: "Im λ (rad/s)".to_string(),
                series: vec![
                    Series {
                        label: "phugoid".to_string(),
                        x: vec![0.05, 0.02],
                        y: vec![0.3, 0.35],
                    },
                    Series {
                        label: "short period".to_string(),
                        x: vec![-1.0],
                        y: vec![1.7],
                    },
                    Series {
                        label: "heave".to_string(),
                        x: vec![-0.3, f64::NAN],
                        y: vec![0.0, 0.0],
                    },
                ],
                kind: PanelKind::Points,
            },
        ]
    }

    #[test]
    fn two_panel_figure_writes_png_and_svg() {
        let stem = temp_stem("two_panels");
        let written = write_figure(&stem, "Test figure", &two_panels(), 2).unwrap();
        assert_eq!(written.len(), 2);
        let png = std::fs::read(&written[0]).unwrap();
        assert!(png.starts_with(&[0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A]));
        let svg = std::fs::read_to_string(&written[1]).unwrap();
        for text in [
            "Test figure",
            "Pitch attitude",
            "Root locus",
            "time (s)",
            "theta (deg)",
            "Re λ (1/s)",
            "Im λ (rad/s)",
            "cosine with gap",
            "short period",
        ] {
            assert!(svg.contains(text), "SVG lacks \"{text}\"");
        }
        let _ = std::fs::remove_dir_all(stem.parent().unwrap());
    }

    #[test]
    fn all_nan_series_and_single_points_do_not_panic() {
        let stem = temp_stem("nan_only");
        let panels = [Panel {
            title: "Nothing finite".to_string(),
            x_label: "x (m)".to_string(),
            y_label: "y (m)".to_string(),
            series: vec![
                Series {
                    label: "nan".to_string(),
                    x: vec![f64::NAN; 3],
                    y: vec![1.0, f64::NAN, 2.0],
                },
                Series {
                    label: "lone".to_string(),
                    x: vec![5.0],
                    y: vec![5.0],
                },
            ],
            kind: PanelKind::Lines,
        }];
        let written = write_figure(&stem, "NaN", &panels, 3).unwrap();
        assert!(written.iter().all(|p| p.exists()));
        let _ = std::fs::remove_dir_all(stem.parent().unwrap());
    }

    #[test]
    fn empty_inputs_are_clear_errors() {
        let stem = temp_stem("empty");
        let e = write_figure(&stem, "Empty", &[], 2).unwrap_err();
        assert!(e.to_string().contains("no panels"), "{e}");
        let mut panels = two_panels();
        panels[1].series.clear();
        let e = write_figure(&stem, "Empty", &panels, 2).unwrap_err();
        assert!(e.to_string().contains("\"Root locus\"") && e.to_string().contains("no series"));
        let mut panels = two_panels();
        panels[0].series[0].y.pop();
        let e = write_figure(&stem, "Short", &panels, 2).unwrap_err();
        assert!(e.to_string().contains("199 y values"), "{e}");
        assert!(write_figure(&stem, "Zero", &two_panels(), 0).is_err());
    }

    #[test]
    fn axis_ranges_have_margins_and_survive_degenerate_data() {
        let (lo, hi) = axis_range([0.0, 10.0, f64::NAN].iter());
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
        assert_eq!(axis_range([f64::NAN].iter()), (0.0, 1.0));
        let (lo, hi) = axis_range([3.0, 3.0].iter());
        assert!(lo < 3.0 && hi > 3.0);
    }

    #[test]
    fn tick_labels_carry_only_the_useful_decimals() {
        assert_eq!(format_tick(2500.0, tick_decimals((0.0, 2500.0))), "2500");
        assert_eq!(format_tick(0.05, tick_decimals((-0.1, 0.4))), "0.05");
        assert_eq!(format_tick(1.5, tick_decimals((0.0, 10.0))), "2");
        assert_eq!(format_tick(3e-9, tick_decimals((0.0, 1e-8))), "3.00e-9");
        assert_eq!(format_tick(-1e-17, tick_decimals((-1.0, 1.0))), "0.0");
        assert_eq!(format_tick(-0.2, tick_decimals((-1.0, 1.0))), "-0.2");
    }
}
