//! `compound-sitl modes`: eigen-analysis of the point models over a speed sweep, every mode
//! named from its eigenvector, with damping, natural frequency and time to half/double; CSV,
//! JSON and the paper's Fig. 4 (root loci and damping/frequency against speed, longitudinal
//! and lateral-directional) as PNG and SVG.

use crate::cli::ModesArgs;
use crate::plot::{Panel, PanelKind, Series};
use crate::{aircraft_arg, progress, sweep_arg};
use anyhow::{Context, Result, bail};
use serde::Serialize;
use sim::drivetrain::RAD_S_PER_RPM;
use sim::linearize::{LinearizeOptions, ModelOrder};
use sim::modes::{self, Mode, ModeName};
use sim::nonlinear::NonlinearPlant;
use sim::trim::TrimCondition;
use std::path::{Path, PathBuf};

/// The modes at one airspeed, or why there are none.
#[derive(Debug, Clone, Serialize)]
pub struct SpeedModes {
    pub airspeed_m_s: f64,
    pub rotor_speed_rpm: f64,
    /// Modes of the coupled 9-state (or full-order) model.
    pub modes: Vec<Mode>,
    /// Modes of the decoupled longitudinal and lateral-directional subsystems (the paper's
    /// Fig. 4).
    pub decoupled_modes: Vec<Mode>,
    pub error: Option<String>,
}

/// Trims, linearises and analyses every condition (in parallel), with a progress bar.
pub fn sweep(
    plant: &NonlinearPlant,
    conditions: &[TrimCondition],
    order: ModelOrder,
) -> Vec<SpeedModes> {
    let opts = LinearizeOptions {
        order,
        ..Default::default()
    };
    let models = progress::point_models(plant, conditions, &opts, "modes");
    conditions
        .iter()
        .zip(models)
        .map(|(c, m)| {
            let omega = c.rotor_speed_rad_s.unwrap_or_else(|| {
                plant
                    .aircraft
                    .drivetrain
                    .reference_rad_s(c.airspeed_m_s.abs())
            });
            let result = m.map_err(|e| e.to_string()).and_then(|pm| {
                let coupled = modes::modes(&pm.model.a).map_err(|e| e.to_string())?;
                let decoupled = modes::decoupled_modes(&pm.model.a).map_err(|e| e.to_string())?;
                Ok((coupled, decoupled))
            });
            let (modes, decoupled_modes, error) = match result {
                Ok((c, d)) => (c, d, None),
                Err(e) => (Vec::new(), Vec::new(), Some(e)),
            };
            SpeedModes {
                airspeed_m_s: c.airspeed_m_s,
                rotor_speed_rpm: omega / RAD_S_PER_RPM,
                modes,
                decoupled_modes,
                error,
            }
        })
        .collect()
}

pub fn run(args: &ModesArgs) -> Result<()> {
    let plant = NonlinearPlant::new(aircraft_arg::load(&args.aircraft.aircraft)?);
    let speeds = sweep_arg::parse("sweep", &args.sweep, -30.0, 120.0)?;
    let omega = crate::rotor_speed_arg::parse(args.rotor_speed_rpm)?;
    let conditions: Vec<TrimCondition> = speeds
        .iter()
        .map(|&v| TrimCondition {
            rotor_speed_rad_s: omega,
            ..TrimCondition::level(v)
        })
        .collect();
    let order = if args.full {
        ModelOrder::Full
    } else {
        ModelOrder::RigidBody
    };
    let results = sweep(&plant, &conditions, order);
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let csv_path = dir.join("modes.csv");
        write_csv(&csv_path, &results)?;
        eprintln!("wrote {}", csv_path.display());
        for p in write_figures(dir, &plant.aircraft.name, &results)? {
            eprintln!("wrote {}", p.display());
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&results)?);
    } else {
        print_table(&results);
    }
    let failed = results.iter().filter(|r| r.error.is_some()).count();
    if failed > 0 {
        bail!("{failed} of {} speeds gave no modes", results.len());
    }
    Ok(())
}

fn name(n: ModeName) -> String {
    serde_json::to_value(n)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{n:?}"))
}

fn write_csv(path: &Path, results: &[SpeedModes]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
    w.write_record([
        "airspeed_m_s",
        "rotor_speed_rpm",
        "analysis",
        "mode",
        "eigenvalue_re_per_s",
        "eigenvalue_im_rad_s",
        "damping_ratio",
        "natural_frequency_rad_s",
        "time_to_half_s",
        "time_to_double_s",
        "period_s",
    ])?;
    let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    for r in results {
        let all = r
            .modes
            .iter()
            .map(|m| ("coupled", m))
            .chain(r.decoupled_modes.iter().map(|m| ("decoupled", m)));
        for (analysis, m) in all {
            w.write_record([
                r.airspeed_m_s.to_string(),
                r.rotor_speed_rpm.to_string(),
                analysis.to_string(),
                name(m.name),
                m.eigenvalue_re.to_string(),
                m.eigenvalue_im.to_string(),
                m.damping_ratio.to_string(),
                m.natural_frequency_rad_s.to_string(),
                opt(m.time_to_half_s),
                opt(m.time_to_double_s),
                opt(m.period_s),
            ])?;
        }
    }
    w.flush()?;
    Ok(())
}

const LONGITUDINAL: [ModeName; 4] = [
    ModeName::Phugoid,
    ModeName::ShortPeriod,
    ModeName::PitchSubsidence,
    ModeName::HeaveSubsidence,
];
const LATERAL: [ModeName; 4] = [
    ModeName::DutchRoll,
    ModeName::RollSubsidence,
    ModeName::Spiral,
    ModeName::YawSubsidence,
];

/// A figure: file stem, title, the modes it shows, and which analysis they come from.
type FigureGroup<'a> = (
    &'a str,
    &'a str,
    Vec<ModeName>,
    &'a dyn Fn(&SpeedModes) -> Vec<Mode>,
);

/// The paper's Fig. 4 (decoupled longitudinal and lateral-directional modes) and the coupled
/// model's modes: each figure a root locus and the real part, natural frequency and damping
/// ratio against speed.
fn write_figures(dir: &Path, aircraft: &str, results: &[SpeedModes]) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let decoupled = |r: &SpeedModes| r.decoupled_modes.clone();
    let coupled = |r: &SpeedModes| r.modes.clone();
    let all_names: Vec<ModeName> = LONGITUDINAL.iter().chain(&LATERAL).copied().collect();
    let groups: [FigureGroup; 3] = [
        (
            "modes_longitudinal",
            "longitudinal modes (decoupled subsystem)",
            LONGITUDINAL.to_vec(),
            &decoupled,
        ),
        (
            "modes_lateral",
            "lateral-directional modes (decoupled subsystem)",
            LATERAL.to_vec(),
            &decoupled,
        ),
        (
            "modes_coupled",
            "modes of the coupled model",
            all_names,
            &coupled,
        ),
    ];
    for (group, title, names, pick) in groups {
        let series = |f: &dyn Fn(f64, &Mode) -> (f64, f64)| -> Vec<Series> {
            names
                .iter()
                .map(|&n| {
                    let (x, y): (Vec<f64>, Vec<f64>) = results
                        .iter()
                        .flat_map(|r| {
                            pick(r)
                                .into_iter()
                                .filter(move |m| m.name == n)
                                .map(move |m| f(r.airspeed_m_s, &m))
                        })
                        .unzip();
                    Series {
                        label: name(n).replace('_', " "),
                        x,
                        y,
                    }
                })
                .collect()
        };
        let panel = |t: &str, x: &str, y: &str, s: Vec<Series>| Panel {
            title: t.into(),
            x_label: x.into(),
            y_label: y.into(),
            series: s,
            kind: PanelKind::Points,
        };
        let panels = [
            panel(
                "root locus over speed",
                "real part (1/s)",
                "imaginary part (rad/s)",
                series(&|_, m| (m.eigenvalue_re, m.eigenvalue_im)),
            ),
            panel(
                "real part against speed (> 0: unstable)",
                "airspeed (m/s)",
                "real part (1/s)",
                series(&|v, m| (v, m.eigenvalue_re)),
            ),
            panel(
                "natural frequency",
                "airspeed (m/s)",
                "natural frequency (rad/s)",
                series(&|v, m| (v, m.natural_frequency_rad_s)),
            ),
            panel(
                "damping ratio",
                "airspeed (m/s)",
                "damping ratio",
                series(&|v, m| (v, m.damping_ratio)),
            ),
        ];
        written.extend(crate::plot::write_figure(
            &dir.join(group),
            &format!("{aircraft} — {title}"),
            &panels,
            2,
        )?);
    }
    Ok(written)
}

fn print_table(results: &[SpeedModes]) {
    println!(
        "{:>6} {:>5}  {:<30} {:>10} {:>10} {:>8} {:>8} {:>10}",
        "V m/s", "rpm", "mode", "Re 1/s", "Im rad/s", "zeta", "wn rad/s", "t½|t2 s"
    );
    for r in results {
        if let Some(e) = &r.error {
            println!(
                "{:>6.1} {:>5.0}  no modes: {e}",
                r.airspeed_m_s, r.rotor_speed_rpm
            );
            continue;
        }
        let all = r
            .modes
            .iter()
            .map(|m| ("", m))
            .chain(r.decoupled_modes.iter().map(|m| (" (decoupled)", m)));
        for (tag, m) in all {
            let t = match (m.time_to_half_s, m.time_to_double_s) {
                (Some(h), _) => format!("½ {h:.2}"),
                (_, Some(d)) => format!("2× {d:.2}"),
                _ => "-".into(),
            };
            println!(
                "{:>6.1} {:>5.0}  {:<30} {:>10.4} {:>10.4} {:>8.3} {:>8.3} {:>10}",
                r.airspeed_m_s,
                r.rotor_speed_rpm,
                format!("{}{tag}", name(m.name)),
                m.eigenvalue_re,
                m.eigenvalue_im,
                m.damping_ratio,
                m.natural_frequency_rad_s,
                t
            );
        }
    }
}
