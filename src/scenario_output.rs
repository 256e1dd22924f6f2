//! What a run writes: the time history as CSV (units in the column names), the summary JSON
//! and the paper's Fig. 6 figures (longitudinal and lateral-directional time histories, the
//! propeller pitches PL/PR).

use crate::plot::{self, Panel, PanelKind, Series};
use anyhow::{Context, Result};
use compound_sitl::flight::PlantKind;
use compound_sitl::scenario::Run;
use serde_json::json;
use sim::drivetrain::RAD_S_PER_RPM;
use std::path::{Path, PathBuf};

/// The CSV columns, in order.
const COLUMNS: [&str; 36] = [
    "time_s",
    "step",
    "north_m",
    "east_m",
    "height_m",
    "ground_speed_m_s",
    "forward_speed_m_s",
    "lateral_speed_m_s",
    "climb_rate_m_s",
    "airspeed_m_s",
    "roll_deg",
    "pitch_deg",
    "heading_deg",
    "p_deg_s",
    "q_deg_s",
    "r_deg_s",
    "ref_forward_speed_m_s",
    "ref_lateral_speed_m_s",
    "ref_climb_rate_m_s",
    "ref_heading_deg",
    "pitch_trim_deg",
    "a1_deg",
    "b1_deg",
    "pd_deg",
    "theta0_deg",
    "pa_deg",
    "delta_r_deg",
    "cmd_theta0_deg",
    "cmd_pa_deg",
    "pl_deg",
    "pr_deg",
    "rotor_speed_rpm",
    "power_fraction",
    "on_ground",
    "gear_height_m",
    "failures_detected",
];

/// The rows of the CSV (in the order of [`COLUMNS`]).
fn rows(run: &Run) -> Vec<[f64; 36]> {
    run.samples
        .iter()
        .map(|s| {
            let st = &s.state;
            let (phi, theta, psi) = st.euler_rad();
            let hf = st.heading_frame_velocity_m_s();
            let c = st.controls;
            let r = s.reference;
            let refv = |f: &dyn Fn(&autopilot::reference::Reference) -> f64| {
                r.as_ref().map_or(f64::NAN, f)
            };
            [
                s.time_s,
                s.step as f64 + 1.0,
                st.pos_ned_m.x,
                st.pos_ned_m.y,
                st.height_agl_m,
                st.ground_speed_m_s(),
                hf.x,
                hf.y,
                hf.z,
                st.airspeed_m_s(),
                phi.to_degrees(),
                theta.to_degrees(),
                psi.to_degrees(),
                st.omega_body_rad_s.x.to_degrees(),
                st.omega_body_rad_s.y.to_degrees(),
                st.omega_body_rad_s.z.to_degrees(),
                refv(&|r| r.forward_speed_m_s),
                refv(&|r| r.lateral_speed_m_s),
                refv(&|r| r.climb_rate_m_s),
                refv(&|r| r.heading_rad.to_degrees()),
                s.pitch_trim_rad.map_or(f64::NAN, f64::to_degrees),
                c.a1_rad.to_degrees(),
                c.b1_rad.to_degrees(),
                c.pd_rad.to_degrees(),
                c.theta0_rad.to_degrees(),
                c.pa_rad.to_degrees(),
                c.delta_r_rad.to_degrees(),
                s.commands.theta0_rad.to_degrees(),
                s.commands.pa_rad.to_degrees(),
                s.propeller_pitch_rad[0].to_degrees(),
                s.propeller_pitch_rad[1].to_degrees(),
                st.rotor_speed_rad_s() / RAD_S_PER_RPM,
                st.power_fraction,
                f64::from(u8::from(st.on_ground)),
                st.height_agl_m,
                s.failures_detected as f64,
            ]
        })
        .collect()
}

/// Writes `<name>.csv`, `<name>.summary.json` and the figures into `dir`; returns the paths.
pub fn write_outputs(run: &Run, dir: &Path, wall_time_s: f64) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let stem = format!("{}_{}", run.scenario.name, plant_name(run));
    let mut written = Vec::new();

    let csv_path = dir.join(format!("{stem}.csv"));
    let mut w = csv::Writer::from_path(&csv_path)
        .with_context(|| format!("creating {}", csv_path.display()))?;
    w.write_record(COLUMNS)?;
    let table = rows(run);
    for row in &table {
        // Shortest round-trip formatting: deterministic, byte-identical for identical runs.
        w.write_record(row.iter().map(|v| format!("{v}")))?;
    }
    w.flush()?;
    written.push(csv_path);

    let summary_path = dir.join(format!("{stem}.summary.json"));
    std::fs::write(
        &summary_path,
        serde_json::to_string_pretty(&summary(run, wall_time_s))?,
    )
    .with_context(|| format!("writing {}", summary_path.display()))?;
    written.push(summary_path);

    written.extend(figures(run, &table, dir, &stem)?);
    Ok(written)
}

/// The plant's name as the files and JSON spell it.
pub fn plant_name(run: &Run) -> &'static str {
    match run.plant {
        PlantKind::Nonlinear => "nonlinear",
        PlantKind::Lpv => "lpv",
    }
}

/// The summary of a run as JSON (also one line of a batch).
pub fn summary(run: &Run, wall_time_s: f64) -> serde_json::Value {
    json!({
        "scenario": run.scenario.name,
        "plant": plant_name(run),
        "seed": run.seed,
        "passed": run.verdict.passed,
        "aborted": run.aborted,
        "checks": run.verdict.checks,
        "figures": run.verdict.figures,
        "failures": run.failures.iter().map(|d| json!({
            "time_s": d.time_s,
            "what": d.description,
        })).collect::<Vec<_>>(),
        "wall_time_s": wall_time_s,
    })
}

/// A heading history made continuous: each sample moved by whole turns to within 180° of the
/// previous finite one (non-finite samples are kept as gaps).
fn unwrap_deg(values: &[f64]) -> Vec<f64> {
    let mut last: Option<f64> = None;
    values
        .iter()
        .map(|&v| {
            if !v.is_finite() {
                return v;
            }
            let u = match last {
                Some(p) => v + 360.0 * ((p - v) / 360.0).round(),
                None => v,
            };
            last = Some(u);
            u
        })
        .collect()
}

fn figures(run: &Run, table: &[[f64; 36]], dir: &Path, stem: &str) -> Result<Vec<PathBuf>> {
    let col = |name: &str| {
        let i = COLUMNS
            .iter()
            .position(|c| *c == name)
            .expect("known column");
        table.iter().map(|r| r[i]).collect::<Vec<f64>>()
    };
    let t = col("time_s");
    let series = |label: &str, name: &str| Series {
        label: label.to_string(),
        x: t.clone(),
        y: col(name),
    };
    let panel = |title: &str, y_label: &str, s: Vec<Series>| Panel {
        title: title.to_string(),
        x_label: "time (s)".to_string(),
        y_label: y_label.to_string(),
        series: s,
        kind: PanelKind::Lines,
    };
    let title = format!("{} on the {} plant", run.scenario.name, plant_name(run));
    let mut out = plot::write_figure(
        &dir.join(format!("{stem}_longitudinal")),
        &format!("{title}: longitudinal"),
        &[
            panel(
                "forward speed",
                "speed (m/s)",
                vec![
                    series("u (ground)", "forward_speed_m_s"),
                    series("reference", "ref_forward_speed_m_s"),
                ],
            ),
            panel("height", "gear height (m)", vec![series("h", "height_m")]),
            panel(
                "climb rate",
                "climb rate (m/s)",
                vec![
                    series("climb", "climb_rate_m_s"),
                    series("reference", "ref_climb_rate_m_s"),
                ],
            ),
            panel(
                "pitch attitude",
                "θ (deg)",
                vec![
                    series("θ", "pitch_deg"),
                    series("θ trim(V)", "pitch_trim_deg"),
                ],
            ),
            panel(
                "longitudinal cyclic",
                "B1 (deg)",
                vec![series("B1", "b1_deg")],
            ),
            panel(
                "collective, mean propeller pitch",
                "angle (deg)",
                vec![series("θ0", "theta0_deg"), series("Pa", "pa_deg")],
            ),
        ],
        2,
    )?;
    out.extend(plot::write_figure(
        &dir.join(format!("{stem}_lateral")),
        &format!("{title}: lateral-directional"),
        &[
            panel("roll attitude", "φ (deg)", vec![series("φ", "roll_deg")]),
            panel(
                "heading (unwrapped)",
                "ψ (deg)",
                vec![
                    Series {
                        label: "ψ".into(),
                        x: t.clone(),
                        y: unwrap_deg(&col("heading_deg")),
                    },
                    Series {
                        label: "reference".into(),
                        x: t.clone(),
                        y: unwrap_deg(&col("ref_heading_deg")),
                    },
                ],
            ),
            panel(
                "lateral speed",
                "v (m/s)",
                vec![
                    series("v (ground)", "lateral_speed_m_s"),
                    series("reference", "ref_lateral_speed_m_s"),
                ],
            ),
            panel("lateral cyclic", "A1 (deg)", vec![series("A1", "a1_deg")]),
            panel(
                "yaw controls",
                "angle (deg)",
                vec![series("Pd", "pd_deg"), series("δr", "delta_r_deg")],
            ),
            panel(
                "body rates",
                "rate (deg/s)",
                vec![series("p", "p_deg_s"), series("r", "r_deg_s")],
            ),
        ],
        2,
    )?);
    out.extend(plot::write_figure(
        &dir.join(format!("{stem}_propellers")),
        &format!("{title}: propeller pitch"),
        &[panel(
            "blade pitch at 0.75 R",
            "pitch (deg)",
            vec![series("PL", "pl_deg"), series("PR", "pr_deg")],
        )],
        1,
    )?);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::unwrap_deg;

    #[test]
    fn headings_unwrap_across_the_turn_and_keep_gaps() {
        let u = unwrap_deg(&[170.0, 179.0, -179.0, -170.0, f64::NAN, 175.0, -175.0]);
        let expected = [170.0, 179.0, 181.0, 190.0, f64::NAN, 175.0, 185.0];
        for (a, b) in u.iter().zip(expected) {
            assert!(a == &b || (a.is_nan() && b.is_nan()), "{u:?}");
        }
    }
}
