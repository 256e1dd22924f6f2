//! What `lpv check` shows of its [`CheckReport`]: the printed summary, `lpv_check.csv` and
//! `lpv_doublets.csv`, the trim and eigenvalue figure and the doublets' figures.

use crate::lpv_check::{CheckReport, TRIM_NAMES, Tolerances};
use crate::plot::{self, Panel, PanelKind, Series};
use anyhow::{Context, Result};
use nalgebra::Complex;
use std::fmt::Write as _;
use std::path::Path;

/// The printed summary: grid fit, sweep, every doublet and the worst judged one.
pub fn text(report: &CheckReport, tol: &Tolerances) -> String {
    let mut out = String::new();
    write_text(&mut out, report, tol).expect("writing to a String does not fail");
    out
}

fn write_text(out: &mut String, report: &CheckReport, tol: &Tolerances) -> std::fmt::Result {
    let (grid, sweep, doublets) = (&report.grid, &report.sweep, &report.doublets);
    writeln!(
        out,
        "grid nodes: [A B] of the LPV plant vs tabulated, row-relative: {:.2e} (ρ frozen, worst at \
         {} m/s); {:.2e} with ρ following the state (trim-table consistency, worst at {} m/s)",
        grid.frozen.value, grid.frozen.airspeed_m_s, grid.free.value, grid.free.airspeed_m_s
    )?;
    for (v, e) in &sweep.untrimmed {
        writeln!(out, "V = {v} m/s: no nonlinear trim: {e}")?;
    }
    let (trim, trim_name) = sweep.worst_trim();
    let worst_eigen = sweep.worst_eigen();
    let (eigen, eigen_lambda, eigen_at) = worst_eigen
        .map_or((0.0, Complex::new(0.0, 0.0), 0.0), |r| {
            (r.eigen_error, r.eigen_worst, r.airspeed_m_s)
        });
    let change = worst_eigen
        .and_then(|r| r.eigen_change)
        .map_or(String::new(), |c| {
            format!(
                "; the point models at {} and {} m/s differ by {:.1} % by the same measure",
                c.below_m_s,
                c.above_m_s,
                100.0 * c.fraction
            )
        });
    let judged = sweep.worst_judged_eigen(tol.eigen);
    writeln!(
        out,
        "off grid ({} speeds): worst trim error {:.3}° ({} at {} m/s); worst eigenvalue error \
         {:.1} % (λ = {:.3} at {} m/s{change}); judged against the larger of {:.0} % and the \
         point models' own change, the closest to its limit is {:.1} % against {:.1} % at {} m/s",
        sweep.rows.len(),
        trim.value,
        trim_name,
        trim.airspeed_m_s,
        100.0 * eigen,
        eigen_lambda,
        eigen_at,
        100.0 * tol.eigen,
        100.0 * judged.error,
        100.0 * judged.limit,
        judged.airspeed_m_s
    )?;
    for (set, amplitude, is_judged) in [
        (&doublets.judged, doublets.amplitude_deg, true),
        (
            &doublets.reported,
            doublets.reported_amplitude_deg.unwrap_or(0.0),
            false,
        ),
    ] {
        if set.is_empty() {
            continue;
        }
        writeln!(
            out,
            "doublets ({amplitude}°, {} s window{}): on-axis error / peak, LPV and (frozen at \
             the trim's ρ, a linear model) for scale",
            crate::lpv_doublets::WINDOW_S,
            if is_judged {
                ""
            } else {
                ", reported, not judged"
            }
        )?;
        for d in set.iter() {
            let (error, remark) = d.error_text();
            writeln!(
                out,
                "  V = {:>5.1} m/s  {:<8} → {}  peak {:>9.4}  error {error:>8} (frozen {:>6.1} \
                 %){remark}",
                d.airspeed_m_s,
                d.control,
                d.response,
                d.peak,
                100.0 * d.frozen_error,
            )?;
        }
    }
    let worst = doublets.worst_judged();
    writeln!(
        out,
        "worst judged doublet error {:.1} % ({} → {} at {} m/s, {}°)",
        100.0 * worst.map_or(0.0, |d| d.error),
        worst.map_or("", |d| d.control),
        worst.map_or("", |d| d.response),
        worst.map_or(0.0, |d| d.airspeed_m_s),
        doublets.amplitude_deg
    )
}

/// Writes `lpv_doublets.csv` with the doublets' figures, then `lpv_check.csv` with the trim
/// and eigenvalue figure, into `dir`, saying so on standard error.
pub fn write(report: &CheckReport, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_doublets(report, dir)?;
    write_sweep(report, dir)
}

fn write_doublets(report: &CheckReport, dir: &Path) -> Result<()> {
    let doublets = &report.doublets;
    let path = dir.join("lpv_doublets.csv");
    let mut w =
        csv::Writer::from_path(&path).with_context(|| format!("writing {}", path.display()))?;
    w.write_record([
        "amplitude_deg",
        "airspeed_m_s",
        "control",
        "response",
        "peak_si",
        "error_fraction",
        "frozen_linear_error_fraction",
        "judged",
    ])?;
    for (set, amplitude, judged) in [
        (&doublets.judged, doublets.amplitude_deg, true),
        (
            &doublets.reported,
            doublets.reported_amplitude_deg.unwrap_or(0.0),
            false,
        ),
    ] {
        for d in set.iter() {
            w.write_record([
                amplitude.to_string(),
                d.airspeed_m_s.to_string(),
                d.control.to_string(),
                d.response.to_string(),
                d.peak.to_string(),
                d.error.to_string(),
                d.frozen_error.to_string(),
                (judged && d.judged).to_string(),
            ])?;
        }
    }
    w.flush()?;
    let figures = crate::lpv_doublets::write_figures(
        dir,
        &report.aircraft_name,
        &doublets.judged,
        doublets.amplitude_deg,
    )?;
    eprintln!("wrote {} and {} figures", path.display(), figures.len());
    Ok(())
}

fn write_sweep(report: &CheckReport, dir: &Path) -> Result<()> {
    let rows = &report.sweep.rows;
    let path = dir.join("lpv_check.csv");
    let mut w =
        csv::Writer::from_path(&path).with_context(|| format!("writing {}", path.display()))?;
    let mut header = vec!["airspeed_m_s".to_string(), "rotor_speed_rad_s".to_string()];
    for n in TRIM_NAMES {
        header.push(format!("{n}_lpv_deg"));
        header.push(format!("{n}_nonlinear_deg"));
    }
    header.push("eigenvalue_error".into());
    header.push("eigenvalue_change_across_neighbours".into());
    w.write_record(&header)?;
    for r in rows {
        let mut rec = vec![r.airspeed_m_s.to_string(), r.rotor_speed_rad_s.to_string()];
        for k in 0..TRIM_NAMES.len() {
            rec.push(r.lpv[k].to_degrees().to_string());
            rec.push(r.nonlinear[k].to_degrees().to_string());
        }
        rec.push(r.eigen_error.to_string());
        rec.push(
            r.eigen_change
                .map_or(String::new(), |c| c.fraction.to_string()),
        );
        w.write_record(&rec)?;
    }
    w.flush()?;
    let speeds: Vec<f64> = rows.iter().map(|r| r.airspeed_m_s).collect();
    let mut panels: Vec<Panel> = [1usize, 5, 3, 2, 4, 6]
        .iter()
        .map(|&k| Panel {
            title: format!("{} trim", TRIM_NAMES[k]),
            x_label: "airspeed (m/s)".into(),
            y_label: format!("{} (deg)", TRIM_NAMES[k]),
            series: vec![
                Series {
                    label: "LPV (interpolated)".into(),
                    x: speeds.clone(),
                    y: rows.iter().map(|r| r.lpv[k].to_degrees()).collect(),
                },
                Series {
                    label: "nonlinear trim".into(),
                    x: speeds.clone(),
                    y: rows.iter().map(|r| r.nonlinear[k].to_degrees()).collect(),
                },
            ],
            kind: PanelKind::Lines,
        })
        .collect();
    panels.push(Panel {
        title: "Worst eigenvalue error".into(),
        x_label: "airspeed (m/s)".into(),
        y_label: "|Δλ| / max(|λ|, 0.1 1/s) (%)".into(),
        series: vec![
            Series {
                label: "LPV vs fresh point model".into(),
                x: speeds.clone(),
                y: rows.iter().map(|r| 100.0 * r.eigen_error).collect(),
            },
            Series {
                label: "point models either side, one against the other".into(),
                x: rows
                    .iter()
                    .filter(|r| r.eigen_change.is_some())
                    .map(|r| r.airspeed_m_s)
                    .collect(),
                y: rows
                    .iter()
                    .filter_map(|r| r.eigen_change)
                    .map(|c| 100.0 * c.fraction)
                    .collect(),
            },
        ],
        kind: PanelKind::Lines,
    });
    let figures = plot::write_figure(
        &dir.join("lpv_check"),
        &format!(
            "LPV model against the nonlinear plant: {}",
            report.aircraft_name
        ),
        &panels,
        2,
    )?;
    eprintln!("wrote {} and {} figures", path.display(), figures.len());
    Ok(())
}
