//! `compound-sitl validate`: the engine's built-in Lynx and Bo105 against published figures.
//!
//! The figures are the data file of [`published`] (`sim/validation/published.toml`, every number
//! with its source and place in it). For each aircraft and airspeed in the file the engine is
//! trimmed in level flight at sea level and linearised with the quasi-static rotor
//! (`sim::linearize`, the 9-state model: flap and inflow eliminated as fast states, which is what
//! a published 6-DOF derivative set is), and every quantity is computed in the published
//! convention:
//!
//! - a derivative is the state-matrix entry ∂(d row/dt)/∂col in body axes at the trim (x forward
//!   along the fuselage reference, z down), per unit mass or inertia with Ixz folded in, in SI;
//! - an eigenvalue is paired one to one with an eigenvalue of the engine's 8-state matrix (the
//!   heading ψ, which feeds nothing back, dropped, as the published 8-state models do; upper
//!   half plane only) by the assignment of least total distance on a logarithmic scale, so that
//!   a root several times too fast is still compared with its published counterpart;
//! - a trim attitude is the Euler angle of the trim.
//!
//! Errors are relative to |published| for derivatives and eigenvalues (|λ − λp| / |λp|) and
//! absolute for trims; each quantity carries its tolerance from the file and a note where the
//! engine is known to differ. [`compute`] returns the typed report; [`run`] prints it, writes the
//! CSV, the JSON and one figure per quantity group with `--out`, and fails (exit 1) when any
//! quantity is beyond its tolerance.

pub mod published;

use crate::cli::ValidateArgs;
use crate::plot::{self, Panel, PanelKind, Series};
use anyhow::{Context, Result, bail};
use nalgebra::{Complex, DMatrix};
use published::{Kind, Published, Quantity, Reading, Source, TrimQuantity};
use serde::Serialize;
use sim::aircraft::Aircraft;
use sim::linearize::{LinearModel, LinearizeOptions};
use sim::nonlinear::NonlinearPlant;
use sim::point_model::{PointModel, point_models};
use sim::trim::TrimCondition;
use std::path::Path;

/// One compared quantity.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Entry number in the data file.
    pub entry: usize,
    pub aircraft: String,
    pub airspeed_kt: f64,
    /// `derivative`, `eigenvalue` or `trim`.
    pub kind: &'static str,
    pub name: String,
    /// Unit of `ours` and `published`: SI for derivatives and eigenvalues, deg for trims.
    pub unit: &'static str,
    pub ours: f64,
    /// Imaginary part (eigenvalues; 0 otherwise).
    pub ours_im: f64,
    pub published: f64,
    pub published_im: f64,
    /// Relative error (a fraction) for derivatives and eigenvalues, absolute in `unit` for trims.
    pub error: f64,
    /// Whether `error` and `tolerance` are relative.
    pub relative: bool,
    pub tolerance: f64,
    pub pass: bool,
    /// Why the engine is known to differ, or why no value was computed.
    pub note: Option<String>,
    pub source: String,
    pub location: String,
    pub reading: Reading,
}

/// The trim and model of one flight condition.
#[derive(Debug, Clone, Serialize)]
pub struct ConditionResult {
    pub aircraft: String,
    pub airspeed_kt: f64,
    /// Why there is no point model, if there is none.
    pub error: Option<String>,
    pub pitch_deg: f64,
    pub roll_deg: f64,
    /// The engine's 8-state eigenvalues (ψ dropped), upper half plane, as [re, im] (1/s).
    pub eigenvalues: Vec<[f64; 2]>,
}

/// The whole comparison.
#[derive(Debug, Clone, Serialize)]
pub struct ValidationReport {
    pub conditions: Vec<ConditionResult>,
    pub rows: Vec<Row>,
    pub sources: Vec<Source>,
    pub passed: usize,
    pub failed: usize,
}

/// The engine's value of a derivative or trim quantity from its linear model and trim attitudes
/// (rad); `None` for an eigenvalue (matched per condition, see [`match_eigenvalues`]) or a state
/// the model lacks.
pub fn ours_value(q: &Quantity, model: &LinearModel, pitch_rad: f64, roll_rad: f64) -> Option<f64> {
    match q.kind {
        Kind::Derivative { row, col } => model.a_entry(row.state_name(), col.state_name()),
        Kind::Trim(TrimQuantity::PitchAttitude) => Some(pitch_rad),
        Kind::Trim(TrimQuantity::RollAttitude) => Some(roll_rad),
        Kind::Eigenvalue => None,
    }
}

/// Eigenvalues of `model`'s A without the heading ψ (its column is zero: nothing depends on the
/// heading), upper half plane only.
pub fn body_eigenvalues(model: &LinearModel) -> Option<Vec<Complex<f64>>> {
    let keep: Vec<usize> = (0..model.state_names.len())
        .filter(|&i| model.state_names[i] != "psi_rad")
        .collect();
    let a = DMatrix::from_fn(keep.len(), keep.len(), |i, j| model.a[(keep[i], keep[j])]);
    upper_half(sim::linearize::eigenvalues(&a)?)
}

/// The eigenvalues with Im ≥ 0 (one of each complex pair).
fn upper_half(ev: Vec<Complex<f64>>) -> Option<Vec<Complex<f64>>> {
    Some(
        ev.into_iter()
            .filter(|e| e.im >= -1e-9 * e.norm().max(1.0))
            .map(|e| Complex::new(e.re, e.im.abs()))
            .collect(),
    )
}

/// The distance of two eigenvalues on a logarithmic scale, |ln λ − ln μ| (upper half plane,
/// magnitudes floored at 1e-6 1/s): a root three times too fast is nearer its counterpart than
/// an unrelated slow root is.
fn log_distance(a: Complex<f64>, b: Complex<f64>) -> f64 {
    let ln = |z: Complex<f64>| Complex::new(z.norm().max(1e-6).ln(), z.im.atan2(z.re));
    (ln(a) - ln(b)).norm()
}

/// For each published eigenvalue, the engine's eigenvalue paired with it: the one-to-one
/// assignment with the least total [`log_distance`] (exhaustive; a published list has at most
/// a few modes), `None` where the engine has fewer.
pub fn match_eigenvalues(
    published: &[Complex<f64>],
    ours: &[Complex<f64>],
) -> Vec<Option<Complex<f64>>> {
    fn search(
        i: usize,
        cost: &[Vec<f64>],
        used: &mut Vec<bool>,
        current: &mut Vec<Option<usize>>,
        total: f64,
        best: &mut (f64, Vec<Option<usize>>),
    ) {
        if total >= best.0 {
            return;
        }
        if i == cost.len() {
            *best = (total, current.clone());
            return;
        }
        let mut any = false;
        for j in 0..used.len() {
            if !used[j] {
                any = true;
                used[j] = true;
                current[i] = Some(j);
                search(i + 1, cost, used, current, total + cost[i][j], best);
                used[j] = false;
            }
        }
        if !any {
            current[i] = None;
            search(i + 1, cost, used, current, total, best);
        }
    }
    let cost: Vec<Vec<f64>> = published
        .iter()
        .map(|p| ours.iter().map(|o| log_distance(*p, *o)).collect())
        .collect();
    let mut best = (f64::INFINITY, vec![None; published.len()]);
    search(
        0,
        &cost,
        &mut vec![false; ours.len()],
        &mut vec![None; published.len()],
        0.0,
        &mut best,
    );
    best.1.into_iter().map(|j| j.map(|j| ours[j])).collect()
}

/// The row of quantity `q` given the engine's value (`ours`, `ours_im` in SI; NaN when there is
/// none, with `why`).
fn row(q: &Quantity, ours: f64, ours_im: f64, why: Option<String>) -> Row {
    let deg = 180.0 / std::f64::consts::PI;
    let (scale, unit) = match q.kind {
        Kind::Trim(_) => (deg, "deg"),
        k => (1.0, k.si_unit()),
    };
    let relative = q.relative();
    let error = if relative {
        let p = Complex::new(q.value_si, q.value_im_si);
        (Complex::new(ours, ours_im) - p).norm() / p.norm()
    } else {
        (ours - q.value_si).abs() * scale
    };
    let tolerance = if relative {
        q.tolerance_si
    } else {
        q.tolerance_si * scale
    };
    let pass = error.is_finite() && error <= tolerance;
    let note = match (why, &q.note) {
        (Some(w), Some(n)) => Some(format!("{w}; {n}")),
        (Some(w), None) => Some(w),
        (None, n) => n.clone(),
    };
    Row {
        entry: q.entry,
        aircraft: q.aircraft.clone(),
        airspeed_kt: q.airspeed_kt,
        kind: q.kind.label(),
        name: q.name.clone(),
        unit,
        ours: ours * scale,
        ours_im: ours_im * scale,
        published: q.value_si * scale,
        published_im: q.value_im_si * scale,
        error,
        relative,
        tolerance,
        pass,
        note,
        source: q.source.clone(),
        location: q.location.clone(),
        reading: q.reading,
    }
}

/// Trims and linearises every aircraft and airspeed of `data` and compares every quantity.
pub fn compute(data: &Published, threads: usize) -> Result<ValidationReport> {
    let mut aircraft: Vec<&str> = Vec::new();
    for q in &data.quantities {
        if !aircraft.contains(&q.aircraft.as_str()) {
            aircraft.push(&q.aircraft);
        }
    }
    let mut conditions = Vec::new();
    let mut rows: Vec<Row> = Vec::new();
    for name in aircraft {
        let ac = Aircraft::builtin(name).with_context(|| format!("built-in aircraft `{name}`"))?;
        let plant = NonlinearPlant::new(ac);
        let mut speeds: Vec<f64> = Vec::new();
        for q in data.quantities.iter().filter(|q| q.aircraft == name) {
            if !speeds.contains(&q.airspeed_kt) {
                speeds.push(q.airspeed_kt);
            }
        }
        let conds: Vec<TrimCondition> = speeds
            .iter()
            .map(|&kt| TrimCondition::level(kt * published::M_S_PER_KT))
            .collect();
        let models = point_models(
            &plant,
            &conds,
            &LinearizeOptions::default(),
            threads,
            &|| {},
        );
        for (&kt, result) in speeds.iter().zip(&models) {
            let here: Vec<&Quantity> = data
                .quantities
                .iter()
                .filter(|q| q.aircraft == name && q.airspeed_kt == kt)
                .collect();
            let pm: Result<&PointModel, String> = result.as_ref().map_err(|e| e.to_string());
            let ours_ev = match &pm {
                Ok(pm) => body_eigenvalues(&pm.model).ok_or_else(|| {
                    "the eigenvalue iteration of the engine's model did not converge".to_string()
                }),
                Err(e) => Err(e.clone()),
            };
            conditions.push(ConditionResult {
                aircraft: name.to_string(),
                airspeed_kt: kt,
                error: pm.as_ref().err().cloned(),
                pitch_deg: pm
                    .as_ref()
                    .map_or(f64::NAN, |p| p.trim.pitch_rad.to_degrees()),
                roll_deg: pm
                    .as_ref()
                    .map_or(f64::NAN, |p| p.trim.roll_rad.to_degrees()),
                eigenvalues: ours_ev
                    .as_ref()
                    .map(|v| v.iter().map(|e| [e.re, e.im]).collect())
                    .unwrap_or_default(),
            });
            // Eigenvalues are matched one to one within each source's list (two sources of
            // the same condition each get the engine's full set).
            let mut matched: Vec<(usize, Option<Complex<f64>>)> = Vec::new();
            let srcs = distinct(
                here.iter()
                    .filter(|q| q.kind == Kind::Eigenvalue)
                    .map(|q| q.source.as_str()),
            );
            for src in srcs {
                let eig_q: Vec<&&Quantity> = here
                    .iter()
                    .filter(|q| q.kind == Kind::Eigenvalue && q.source == src)
                    .collect();
                let eig_p: Vec<Complex<f64>> = eig_q
                    .iter()
                    .map(|q| Complex::new(q.value_si, q.value_im_si))
                    .collect();
                let m = match &ours_ev {
                    Ok(ev) => match_eigenvalues(&eig_p, ev),
                    Err(_) => vec![None; eig_p.len()],
                };
                matched.extend(eig_q.iter().map(|q| q.entry).zip(m));
            }
            for q in &here {
                let r = match (&pm, q.kind) {
                    (Err(e), _) => row(q, f64::NAN, 0.0, Some(format!("no point model: {e}"))),
                    (Ok(_), Kind::Eigenvalue) => {
                        let m = matched
                            .iter()
                            .find(|(e, _)| *e == q.entry)
                            .and_then(|(_, m)| *m);
                        match (m, &ours_ev) {
                            (Some(e), _) => row(q, e.re, e.im, None),
                            (None, Err(why)) => row(q, f64::NAN, 0.0, Some(why.clone())),
                            (None, Ok(_)) => row(
                                q,
                                f64::NAN,
                                0.0,
                                Some("the engine has fewer eigenvalues than published".into()),
                            ),
                        }
                    }
                    (Ok(pm), _) => {
                        match ours_value(q, &pm.model, pm.trim.pitch_rad, pm.trim.roll_rad) {
                            Some(v) => row(q, v, 0.0, None),
                            None => row(
                                q,
                                f64::NAN,
                                0.0,
                                Some("the engine's model has no such state".into()),
                            ),
                        }
                    }
                };
                rows.push(r);
            }
        }
    }
    rows.sort_by_key(|r| r.entry);
    let passed = rows.iter().filter(|r| r.pass).count();
    Ok(ValidationReport {
        conditions,
        failed: rows.len() - passed,
        passed,
        rows,
        sources: data.sources.clone(),
    })
}

fn fmt_value(v: f64, im: f64, kind: &str) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    if kind == "eigenvalue" && im != 0.0 {
        format!("{v:.4} ± {im:.4}i")
    } else {
        format!("{v:.4}")
    }
}

fn fmt_error(r: &Row) -> (String, String) {
    if r.relative {
        (
            if r.error.is_finite() {
                format!("{:.0} %", 100.0 * r.error)
            } else {
                "—".into()
            },
            format!("{:.0} %", 100.0 * r.tolerance),
        )
    } else {
        (
            if r.error.is_finite() {
                format!("{:.2} {}", r.error, r.unit)
            } else {
                "—".into()
            },
            format!("{:.2} {}", r.tolerance, r.unit),
        )
    }
}

/// The table, one line per quantity.
pub fn table(report: &ValidationReport) -> String {
    let mut s = format!(
        "{:<7} {:>6} {:<10} {:<16} {:<10} {:>20} {:>20} {:>9} {:>9} {:<5} note\n",
        "craft", "V kt", "kind", "quantity", "unit", "ours", "published", "error", "tol", "pass"
    );
    for r in &report.rows {
        let (e, t) = fmt_error(r);
        s.push_str(&format!(
            "{:<7} {:>6.1} {:<10} {:<16} {:<10} {:>20} {:>20} {:>9} {:>9} {:<5} {}\n",
            r.aircraft,
            r.airspeed_kt,
            r.kind,
            r.name,
            r.unit,
            fmt_value(r.ours, r.ours_im, r.kind),
            fmt_value(r.published, r.published_im, r.kind),
            e,
            t,
            if r.pass { "pass" } else { "FAIL" },
            r.note.as_deref().unwrap_or("")
        ));
    }
    s.push_str(&format!(
        "{} of {} quantities within tolerance\nsources:\n",
        report.passed,
        report.rows.len()
    ));
    for src in &report.sources {
        s.push_str(&format!("  [{}] {}\n", src.id, src.citation));
        if let Some(r) = &src.retrieved_from {
            s.push_str(&format!("      retrieved from {r}\n"));
        }
        if let Some(c) = &src.caveats {
            s.push_str(&format!("      caveats: {c}\n"));
        }
    }
    s
}

/// The report as CSV, one row per quantity.
pub fn to_csv(report: &ValidationReport) -> Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "entry",
        "aircraft",
        "airspeed_kt",
        "kind",
        "quantity",
        "unit",
        "ours",
        "ours_im",
        "published",
        "published_im",
        "error",
        "error_kind",
        "tolerance",
        "pass",
        "note",
        "source",
        "location",
    ])?;
    for r in &report.rows {
        w.write_record([
            r.entry.to_string(),
            r.aircraft.clone(),
            r.airspeed_kt.to_string(),
            r.kind.to_string(),
            r.name.clone(),
            r.unit.to_string(),
            r.ours.to_string(),
            r.ours_im.to_string(),
            r.published.to_string(),
            r.published_im.to_string(),
            r.error.to_string(),
            if r.relative { "relative" } else { "absolute" }.to_string(),
            r.tolerance.to_string(),
            r.pass.to_string(),
            r.note.clone().unwrap_or_default(),
            r.source.clone(),
            r.location.clone(),
        ])?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| anyhow::anyhow!("writing the CSV: {}", e.error()))?;
    Ok(String::from_utf8(bytes)?)
}

/// The distinct strings of `items`, in the order they first appear.
fn distinct<'a>(items: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for item in items {
        if !out.contains(&item) {
            out.push(item);
        }
    }
    out
}

/// One figure per aircraft and quantity group: derivatives (ours / published per derivative,
/// with the tolerance band), eigenvalues (complex plane) and trim attitudes over airspeed.
fn write_figures(report: &ValidationReport, dir: &Path) -> Result<Vec<std::path::PathBuf>> {
    let mut written = Vec::new();
    for ac in distinct(report.rows.iter().map(|r| r.aircraft.as_str())) {
        let of = |kind: &str| -> Vec<&Row> {
            report
                .rows
                .iter()
                .filter(|r| r.aircraft == ac && r.kind == kind)
                .collect()
        };
        let der = of("derivative");
        let mut groups: Vec<(f64, &str)> = Vec::new();
        for r in &der {
            if !groups.contains(&(r.airspeed_kt, r.source.as_str())) {
                groups.push((r.airspeed_kt, &r.source));
            }
        }
        let mut panels = Vec::new();
        for &(kt, src) in &groups {
            let rs: Vec<&&Row> = der
                .iter()
                .filter(|r| r.airspeed_kt == kt && r.source == src)
                .collect();
            let x: Vec<f64> = (1..=rs.len()).map(|i| i as f64).collect();
            let names: Vec<String> = rs
                .iter()
                .enumerate()
                .map(|(i, r)| format!("{} {}", i + 1, r.name))
                .collect();
            let band = |k: f64| -> Vec<f64> { rs.iter().map(|r| 1.0 + k * r.tolerance).collect() };
            panels.push(Panel {
                title: format!("{ac} at {kt:.0} kt: ours / published [{src}]"),
                x_label: format!("derivative ({})", names.join(", ")),
                y_label: "ours / published".into(),
                series: vec![
                    Series {
                        label: "ours / published".into(),
                        x: x.clone(),
                        y: rs.iter().map(|r| r.ours / r.published).collect(),
                    },
                    Series {
                        label: "tolerance, upper".into(),
                        x: x.clone(),
                        y: band(1.0),
                    },
                    Series {
                        label: "tolerance, lower".into(),
                        x,
                        y: band(-1.0),
                    },
                ],
                kind: PanelKind::Points,
            });
        }
        written.extend(figure(
            dir,
            &format!("validate_{ac}_derivatives"),
            &format!("{ac}: stability derivatives against the published record"),
            &panels,
            1,
        )?);

        let eig = of("eigenvalue");
        let mut panels = Vec::new();
        for c in report.conditions.iter().filter(|c| c.aircraft == ac) {
            let rs: Vec<&&Row> = eig
                .iter()
                .filter(|r| r.airspeed_kt == c.airspeed_kt)
                .collect();
            if rs.is_empty() {
                continue;
            }
            let both = |re: Vec<f64>, im: Vec<f64>| -> (Vec<f64>, Vec<f64>) {
                let x = re.iter().chain(&re).copied().collect();
                let y = im
                    .iter()
                    .chain(im.iter().map(|v| -v).collect::<Vec<_>>().iter())
                    .copied()
                    .collect();
                (x, y)
            };
            let (ox, oy) = both(
                c.eigenvalues.iter().map(|e| e[0]).collect(),
                c.eigenvalues.iter().map(|e| e[1]).collect(),
            );
            let mut series = vec![Series {
                label: "ours".into(),
                x: ox,
                y: oy,
            }];
            for src in distinct(rs.iter().map(|r| r.source.as_str())) {
                let of_src: Vec<&&&Row> = rs.iter().filter(|r| r.source == src).collect();
                let (px, py) = both(
                    of_src.iter().map(|r| r.published).collect(),
                    of_src.iter().map(|r| r.published_im).collect(),
                );
                series.push(Series {
                    label: format!("published [{src}]"),
                    x: px,
                    y: py,
                });
            }
            panels.push(Panel {
                title: format!("{ac} at {:.0} kt", c.airspeed_kt),
                x_label: "Re λ (1/s)".into(),
                y_label: "Im λ (rad/s)".into(),
                series,
                kind: PanelKind::Points,
            });
        }
        written.extend(figure(
            dir,
            &format!("validate_{ac}_eigenvalues"),
            &format!("{ac}: eigenvalues against the published record"),
            &panels,
            1,
        )?);

        let trim = of("trim");
        let names = distinct(trim.iter().map(|r| r.name.as_str()));
        let panels: Vec<Panel> = names
            .iter()
            .map(|n| {
                let rs: Vec<&&Row> = trim.iter().filter(|r| r.name == *n).collect();
                let mut ours: Vec<(f64, f64)> = Vec::new();
                for r in &rs {
                    if !ours.iter().any(|(x, _)| *x == r.airspeed_kt) {
                        ours.push((r.airspeed_kt, r.ours));
                    }
                }
                let mut series = vec![Series {
                    label: "ours".into(),
                    x: ours.iter().map(|p| p.0).collect(),
                    y: ours.iter().map(|p| p.1).collect(),
                }];
                for src in distinct(rs.iter().map(|r| r.source.as_str())) {
                    let of_src: Vec<&&&Row> = rs.iter().filter(|r| r.source == src).collect();
                    series.push(Series {
                        label: format!("published [{src}]"),
                        x: of_src.iter().map(|r| r.airspeed_kt).collect(),
                        y: of_src.iter().map(|r| r.published).collect(),
                    });
                }
                Panel {
                    title: n.replace('_', " "),
                    x_label: "airspeed (kt)".into(),
                    y_label: format!("{} (deg)", n.replace('_', " ")),
                    series,
                    kind: PanelKind::Points,
                }
            })
            .collect();
        written.extend(figure(
            dir,
            &format!("validate_{ac}_trim"),
            &format!("{ac}: trim against the published record"),
            &panels,
            2,
        )?);
    }
    Ok(written)
}

pub fn run(args: &ValidateArgs) -> Result<()> {
    let data = match &args.data {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            Published::from_toml_str(&text).with_context(|| format!("{}", path.display()))?
        }
        None => Published::builtin().context("the built-in published data")?,
    };
    let report = compute(&data, sim::parallel::available_threads())?;
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let csv_path = dir.join("validation.csv");
        std::fs::write(&csv_path, to_csv(&report)?)
            .with_context(|| format!("writing {}", csv_path.display()))?;
        let json_path = dir.join("validation.json");
        std::fs::write(&json_path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("writing {}", json_path.display()))?;
        let figures = write_figures(&report, dir)?;
        eprintln!(
            "wrote validation.csv, validation.json and {} figure files to {}",
            figures.len(),
            dir.display()
        );
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", table(&report));
    }
    if report.failed > 0 {
        bail!(
            "{} of {} quantities beyond their tolerance",
            report.failed,
            report.rows.len()
        );
    }
    Ok(())
}

/// The figure of `panels` as `dir/name.png` and `.svg`, or none when there are no panels.
fn figure(
    dir: &std::path::Path,
    name: &str,
    title: &str,
    panels: &[plot::Panel],
    columns: usize,
) -> Result<Vec<std::path::PathBuf>> {
    if panels.is_empty() {
        return Ok(Vec::new());
    }
    plot::write_figure(&dir.join(name), title, panels, columns)
}

#[cfg(test)]
mod tests {
    use super::published::{DataError, M_PER_FT, Published};
    use super::*;
    use sim::controls::Controls;
    use sim::linearize::{ModelOrder, RIGID_BODY_STATE_NAMES};

    fn builtin() -> Published {
        Published::builtin().expect("the built-in data file loads")
    }

    #[test]
    fn builtin_data_loads_and_every_entry_has_a_source() {
        let data = builtin();
        assert!(!data.quantities.is_empty());
        for q in &data.quantities {
            let src = data
                .sources
                .iter()
                .find(|s| s.id == q.source)
                .unwrap_or_else(|| panic!("entry {} has no source", q.entry));
            assert!(!src.citation.trim().is_empty(), "source {} uncited", src.id);
            assert!(
                !q.location.trim().is_empty(),
                "entry {} has no location",
                q.entry
            );
        }
    }

    /// Every number taken from a published matrix is that matrix's entry (derivatives), its
    /// Euler kinematics (trim attitudes) or its eigenvalue: a typo in the file fails here.
    #[test]
    fn entries_agree_with_their_published_matrix() {
        let data = builtin();
        let mut checked = 0;
        for m in &data.models {
            let eig = m
                .eigenvalues()
                .expect("eigenvalues of the published matrix");
            for q in data.quantities.iter().filter(|q| {
                q.source == m.source && q.aircraft == m.aircraft && q.airspeed_kt == m.airspeed_kt
            }) {
                let expect = match q.kind {
                    Kind::Derivative { row, col } => {
                        let e = m
                            .entry(&row.letter().to_string(), &col.letter().to_string())
                            .expect("the matrix has the derivative's states");
                        Complex::new(e, 0.0)
                    }
                    Kind::Trim(t) => {
                        // θ̇ = cos φ q − sin φ r and φ̇ = p + tan θ (sin φ q + cos φ r).
                        let cphi = m.entry("theta", "q").unwrap();
                        let sphi = -m.entry("theta", "r").unwrap();
                        let phi = sphi.atan2(cphi);
                        let theta = (m.entry("phi", "r").unwrap() / phi.cos()).atan();
                        Complex::new(
                            match t {
                                TrimQuantity::PitchAttitude => theta,
                                TrimQuantity::RollAttitude => phi,
                            },
                            0.0,
                        )
                    }
                    Kind::Eigenvalue => {
                        let p = Complex::new(q.value_si, q.value_im_si);
                        *eig.iter()
                            .min_by(|a, b| (*a - p).norm().total_cmp(&(*b - p).norm()))
                            .unwrap()
                    }
                };
                let got = Complex::new(q.value_si, q.value_im_si);
                let tol = match q.kind {
                    Kind::Trim(_) => 0.001_f64.to_radians(),
                    _ => 1e-4 * expect.norm().max(1e-3),
                };
                assert!(
                    (got - expect).norm() <= tol,
                    "entry {} ({}) = {got} but the published matrix gives {expect}",
                    q.entry,
                    q.name
                );
                checked += 1;
            }
        }
        assert!(
            checked >= 20,
            "only {checked} entries checked against a matrix"
        );
    }

    fn synthetic_model(a: DMatrix<f64>) -> LinearModel {
        LinearModel {
            a,
            b: DMatrix::zeros(9, 6),
            state_names: RIGID_BODY_STATE_NAMES
                .iter()
                .map(|s| s.to_string())
                .collect(),
            input_names: Controls::NAMES.iter().map(|s| format!("{s}_rad")).collect(),
            x0: vec![0.0; 9],
            u0: Controls::default(),
            order: ModelOrder::RigidBody,
        }
    }

    fn one_quantity(name: &str, value: f64, unit: &str, kind: &str) -> String {
        format!(
            "[[source]]\nid = \"T\"\ncitation = \"test\"\n\
             [[quantity]]\naircraft = \"lynx\"\nairspeed_kt = 0.0\nkind = \"{kind}\"\n\
             name = \"{name}\"\nvalue = {value}\nunit = \"{unit}\"\nsource = \"T\"\n\
             location = \"here\"\nreading = \"tabulated\"\ntolerance = 0.25\n"
        )
    }

    /// The derivative of a published symbol is the A entry of its equation's row and its
    /// variable's column (Lv = ∂ṗ/∂v, Xq = ∂u̇/∂q), and feet convert to metres the right way
    /// round: a moment per ft/s is 1/0.3048 times the moment per m/s, a force per rad/s in ft/s
    /// is 0.3048 times that in m/s.
    #[test]
    fn derivative_extraction_and_units_on_a_synthetic_matrix() {
        let mut a = DMatrix::zeros(9, 9);
        for i in 0..9 {
            for j in 0..9 {
                a[(i, j)] = 10.0 * i as f64 + j as f64 + 0.5;
            }
        }
        let model = synthetic_model(a.clone());
        // (symbol, row, column) in the model's order u v w p q r φ θ ψ.
        for (sym, i, j) in [
            ("Lv", 3, 1),
            ("Xq", 0, 4),
            ("Zw", 2, 2),
            ("Nr", 5, 5),
            ("Mu", 4, 0),
        ] {
            let data = Published::from_toml_str(&one_quantity(sym, 1.0, "1/s", "derivative"))
                .or_else(|_| {
                    let unit = if sym.starts_with(['X', 'Y', 'Z']) {
                        "m/(s rad)"
                    } else {
                        "rad/(s m)"
                    };
                    Published::from_toml_str(&one_quantity(sym, 1.0, unit, "derivative"))
                })
                .unwrap();
            let got = ours_value(&data.quantities[0], &model, 0.0, 0.0).unwrap();
            assert_eq!(got, a[(i, j)], "{sym}");
        }
        let lv =
            Published::from_toml_str(&one_quantity("Lv", 0.1, "rad/(s ft)", "derivative")).unwrap();
        assert!((lv.quantities[0].value_si - 0.1 / M_PER_FT).abs() < 1e-12);
        let xq =
            Published::from_toml_str(&one_quantity("Xq", 2.0, "ft/(s rad)", "derivative")).unwrap();
        assert!((xq.quantities[0].value_si - 2.0 * M_PER_FT).abs() < 1e-12);
        // A published matrix in ft/s: a_si[i][j] = a[i][j] · s_i / s_j.
        let text = one_quantity("Lp", -10.0, "1/s", "derivative")
            + "[[published_model]]\nid = \"m\"\nsource = \"T\"\naircraft = \"lynx\"\n\
               airspeed_kt = 0.0\nstates = [\"p\", \"v\"]\nunits = [\"rad/s\", \"ft/s\"]\n\
               a = [[-10.0, 0.1], [-2.0, -0.05]]\n";
        let m = &Published::from_toml_str(&text).unwrap().models[0];
        assert!((m.entry("p", "v").unwrap() - 0.1 / M_PER_FT).abs() < 1e-12);
        assert!((m.entry("v", "p").unwrap() + 2.0 * M_PER_FT).abs() < 1e-12);
        assert_eq!(m.entry("p", "p"), Some(-10.0));
        assert_eq!(m.entry("v", "v"), Some(-0.05));
    }

    /// Eigenvalues drop the heading and match one to one: a block-diagonal A with known
    /// eigenvalues gives them back, paired with published values near each.
    #[test]
    fn eigenvalues_of_a_synthetic_matrix_match_their_published_values() {
        use sim::point_state::PointState as S;
        let mut a = DMatrix::zeros(9, 9);
        a[(S::P, S::P)] = -10.0; // roll subsidence
        a[(S::W, S::W)] = -0.3; // heave subsidence
        // u–θ: an oscillation −0.1 ± 0.5i.
        a[(S::U, S::U)] = -0.1;
        a[(S::U, S::PITCH)] = -0.5;
        a[(S::PITCH, S::U)] = 0.5;
        a[(S::PITCH, S::PITCH)] = -0.1;
        a[(S::YAW, S::R)] = 1.0; // ψ̇ = r: ψ's column stays zero
        let ev = body_eigenvalues(&synthetic_model(a)).unwrap();
        assert_eq!(ev.len(), 7, "8 states, one complex pair: {ev:?}");
        let published = [
            Complex::new(-0.28, 0.0),
            Complex::new(-11.0, 0.0),
            Complex::new(-0.12, 0.45),
        ];
        let m = match_eigenvalues(&published, &ev);
        let close = |x: Option<Complex<f64>>, re: f64, im: f64| {
            let x = x.unwrap();
            (x.re - re).abs() < 1e-9 && (x.im - im).abs() < 1e-9
        };
        assert!(close(m[0], -0.3, 0.0), "{m:?}");
        assert!(close(m[1], -10.0, 0.0), "{m:?}");
        assert!(close(m[2], -0.1, 0.5), "{m:?}");
        // A roll subsidence three times too fast still pairs with its published counterpart,
        // not with an unrelated slow (spiral) root that nearest-in-the-plane would pick.
        let published = [
            Complex::new(-10.5, 0.0),
            Complex::new(-3.2, 0.0),
            Complex::new(-0.4, 0.0),
        ];
        let ours = [
            Complex::new(-0.022, 0.0),
            Complex::new(-33.9, 0.0),
            Complex::new(-3.26, 0.0),
            Complex::new(-0.45, 0.0),
        ];
        let m = match_eigenvalues(&published, &ours);
        assert_eq!(
            m,
            vec![Some(ours[1]), Some(ours[2]), Some(ours[3])],
            "{m:?}"
        );
    }

    /// Errors, tolerances and pass/fail: relative for derivatives, absolute degrees for trims.
    #[test]
    fn rows_judge_against_the_stated_tolerance() {
        let d = Published::from_toml_str(&one_quantity("Lp", -10.0, "1/s", "derivative")).unwrap();
        let q = &d.quantities[0];
        let r = row(q, -12.4, 0.0, None);
        assert!((r.error - 0.24).abs() < 1e-12 && r.pass);
        let r = row(q, -12.6, 0.0, None);
        assert!(!r.pass);
        let r = row(q, f64::NAN, 0.0, Some("no model".into()));
        assert!(!r.pass && r.note.as_deref() == Some("no model"));
        let t = Published::from_toml_str(
            &one_quantity("pitch_attitude", 3.0, "deg", "trim").replace("0.25", "1.0"),
        )
        .unwrap();
        let q = &t.quantities[0];
        let r = row(q, 3.9_f64.to_radians(), 0.0, None);
        assert!(
            (r.error - 0.9).abs() < 1e-9 && r.pass && r.unit == "deg",
            "{r:?}"
        );
        assert!(!row(q, 4.1_f64.to_radians(), 0.0, None).pass);
    }

    #[test]
    fn bad_entries_are_refused_naming_the_field() {
        let field = |text: &str| match Published::from_toml_str(text) {
            Err(DataError::Invalid { field, .. }) => field,
            other => panic!("expected an invalid field, got {other:?}"),
        };
        // A moment per velocity given as 1/s.
        assert_eq!(
            field(&one_quantity("Lv", 0.1, "1/s", "derivative")),
            "quantity[1].unit"
        );
        assert_eq!(
            field(&one_quantity("Qp", 0.1, "1/s", "derivative")),
            "quantity[1].name"
        );
        assert_eq!(
            field(
                &one_quantity("Lp", -1.0, "1/s", "derivative")
                    .replace("\"T\"\nlocation", "\"U\"\nlocation")
            ),
            "quantity[1].source"
        );
        assert_eq!(
            field(
                &one_quantity("Lp", -1.0, "1/s", "derivative")
                    .replace("tolerance = 0.25", "tolerance = 2.5")
            ),
            "quantity[1].tolerance"
        );
        assert_eq!(
            field(&one_quantity("Lp", -1.0, "1/s", "derivative").replace("\"lynx\"", "\"puma\"")),
            "quantity[1].aircraft"
        );
        assert_eq!(
            field(&one_quantity("Lp", -1.0, "1/s", "derivative").replace("tabulated", "chart")),
            "quantity[1].reading_precision"
        );
        assert_eq!(
            field(
                &one_quantity("Lp", -1.0, "1/s", "derivative")
                    .replace("citation = \"test\"", "citation = \" \"")
            ),
            "source[1].citation"
        );
        // A derivative that is not its own published matrix's entry.
        let typo = super::published::BUILTIN.replacen("value = -10.9759", "value = -10.97", 1);
        let f = field(&typo);
        assert!(f.starts_with("quantity[") && f.ends_with("].value"), "{f}");
        assert!(matches!(
            Published::from_toml_str("[[source]]\nid = 1\n"),
            Err(DataError::Parse(_))
        ));
    }
}
