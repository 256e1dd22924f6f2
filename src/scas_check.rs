//! `compound-sitl scas check`: the SCAS's frozen-point closed loop every 1 m/s from −10 to
//! 68 m/s, on the LPV model (interpolated A, B, trim) and on fresh nonlinear trims and
//! linearisations: closed-loop eigenvalues (all stable, oscillatory modes ζ ≥ 0.35) and the
//! broken-loop gain and phase margins of every command channel (≥ 6 dB, ≥ 45°) with the
//! actuator lags ([`autopilot::closed_loop`]); and each re-allocated schedule of the gain file
//! on the LPV model with its actuator lost (`lpv without pd`, ...), from the schedule's lowest
//! airspeed up where it has one. Prints the worst cases and
//! where, writes `scas_check.csv` (every point, the `model` column naming the schedule) and
//! figures (the nominal schedule), and fails when a threshold does.

use crate::cli::ScasCheckArgs;
use crate::plot::{self, Panel, PanelKind, Series};
use crate::{aircraft_arg, lpv, progress};
use anyhow::{Context, Result, bail};
use autopilot::closed_loop::{self, ClosedLoop, FrozenPoint, Thresholds};
use autopilot::gains::{CHANNELS, GainSchedule};
use nalgebra::{SMatrix, SVector};
use sim::aircraft::Aircraft;
use sim::controls::Controls;
use sim::linearize::LinearizeOptions;
use sim::lpv::{EdgePolicy, INPUTS, LpvModel, STATES};
use sim::nonlinear::NonlinearPlant;
use sim::trim::TrimCondition;
use std::path::Path;

/// The speed range of the check (m/s).
const SPEED_RANGE_M_S: (f64, f64) = (-10.0, 68.0);
/// Margins drawn above this are clipped in the figures (dB, deg).
const PLOT_GAIN_MARGIN_CAP_DB: f64 = 40.0;
const PLOT_PHASE_MARGIN_CAP_DEG: f64 = 180.0;

/// One analysed point.
struct Point {
    /// The model and schedule: `lpv`, `nonlinear`, or `lpv without <actuator>` for a
    /// re-allocated schedule.
    source: String,
    airspeed_m_s: f64,
    rotor_speed_rad_s: f64,
    result: ClosedLoop,
}

fn speeds(step: f64) -> Vec<f64> {
    let (lo, hi) = SPEED_RANGE_M_S;
    let n = ((hi - lo) / step + 1e-9).floor() as usize;
    (0..=n).map(|i| lo + step * i as f64).collect()
}

/// The aircraft and the gains under check, with every actuator or re-allocated without the
/// `lost` one.
#[derive(Clone, Copy)]
struct Setup<'a> {
    aircraft: &'a Aircraft,
    gains: &'a GainSchedule,
    lost: Option<usize>,
}

/// A point model's analysis, or an error naming the point.
fn analyse(
    setup: Setup,
    source: &str,
    a: &SMatrix<f64, STATES, STATES>,
    b: &SMatrix<f64, STATES, INPUTS>,
    x0: &SVector<f64, STATES>,
    v: f64,
    omega: f64,
) -> Result<Point> {
    let point = FrozenPoint {
        a,
        b,
        x0,
        rotor_speed_rad_s: omega,
    };
    let result = closed_loop::analyse_point(point, setup.aircraft, setup.gains, setup.lost)
        .with_context(|| format!("{source} at {v} m/s: closed-loop eigenvalues not computable"))?;
    Ok(Point {
        source: source.to_string(),
        airspeed_m_s: v,
        rotor_speed_rad_s: omega,
        result,
    })
}

fn lpv_points(model: &LpvModel, setup: Setup) -> Result<Vec<Point>> {
    let source = match setup.lost {
        Some(i) => format!("lpv without {}", Controls::NAMES[i]),
        None => "lpv".to_string(),
    };
    // A re-allocated schedule from its lowest airspeed up, where it flies.
    let floor = setup
        .lost
        .and_then(|i| setup.gains.reallocation_min_airspeed_m_s(i));
    let mut vs = speeds(1.0);
    vs.retain(|&v| floor.is_none_or(|f| v >= f));
    sim::parallel::chunked(&vs, sim::parallel::available_threads(), |chunk| {
        chunk
            .iter()
            .map(|&v| {
                let omega = setup.aircraft.drivetrain.reference_rad_s(v.abs());
                let i = model.interpolate(v, omega, EdgePolicy::Clamp)?;
                analyse(setup, &source, &i.a, &i.b, &i.x0, v, omega)
            })
            .collect()
    })
    .into_iter()
    .collect()
}

fn nonlinear_points(aircraft: &Aircraft, gains: &GainSchedule, step: f64) -> Result<Vec<Point>> {
    let plant = NonlinearPlant::new(aircraft.clone());
    let conditions: Vec<TrimCondition> =
        speeds(step).into_iter().map(TrimCondition::level).collect();
    let models = progress::point_models(
        &plant,
        &conditions,
        &LinearizeOptions::default(),
        "scas check (nonlinear point models)",
    );
    let mut out = Vec::new();
    for (c, r) in conditions.iter().zip(models) {
        let v = c.airspeed_m_s;
        let pm = r.with_context(|| format!("no nonlinear point model at {v} m/s"))?;
        let omega = pm
            .trim
            .environment
            .rotor_speed_reference_rad_s
            .unwrap_or_else(|| aircraft.drivetrain.reference_rad_s(v.abs()));
        let a = SMatrix::<f64, STATES, STATES>::from_fn(|i, j| pm.model.a[(i, j)]);
        let b = SMatrix::<f64, STATES, INPUTS>::from_fn(|i, j| pm.model.b[(i, j)]);
        let x0 = SVector::<f64, STATES>::from_column_slice(&pm.model.x0);
        let setup = Setup {
            aircraft,
            gains,
            lost: None,
        };
        out.push(analyse(setup, "nonlinear", &a, &b, &x0, v, omega)?);
    }
    Ok(out)
}

/// The worst of each figure over a set of points, in words.
fn summary(points: &[Point], source: &str) -> String {
    let pts: Vec<&Point> = points.iter().filter(|p| p.source == source).collect();
    if pts.is_empty() {
        return format!("{source}: no points");
    }
    let by = |f: &dyn Fn(&Point) -> f64| {
        pts.iter()
            .copied()
            .min_by(|a, b| f(a).total_cmp(&f(b)))
            .expect("at least one point")
    };
    let abscissa = by(&|p| -p.result.spectral_abscissa);
    let damping = by(&|p| p.result.min_damping);
    let gm = by(&|p| p.result.worst_gain_margin().0);
    let pm = by(&|p| p.result.worst_phase_margin().0);
    format!(
        "{source} ({} speeds): slowest pole Re λ = {:.4} 1/s at {} m/s; least damping ζ = {:.3} \
         (λ = {:.3}{:+.3}i) at {} m/s; smallest gain margin {:.2} dB ({} loop) at {} m/s; \
         smallest phase margin {:.1}° ({} loop) at {} m/s",
        pts.len(),
        abscissa.result.spectral_abscissa,
        abscissa.airspeed_m_s,
        damping.result.min_damping,
        damping.result.least_damped.re,
        damping.result.least_damped.im,
        damping.airspeed_m_s,
        gm.result.worst_gain_margin().0,
        gm.result.worst_gain_margin().1,
        gm.airspeed_m_s,
        pm.result.worst_phase_margin().0,
        pm.result.worst_phase_margin().1,
        pm.airspeed_m_s,
    )
}

fn write_csv(path: &Path, points: &[Point]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
    let mut header: Vec<String> = [
        "model",
        "airspeed_m_s",
        "rotor_speed_rad_s",
        "spectral_abscissa_per_s",
        "min_damping",
        "least_damped_re_per_s",
        "least_damped_im_rad_s",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for c in CHANNELS {
        header.push(format!("{c}_gain_margin_db"));
        header.push(format!("{c}_gain_margin_freq_rad_s"));
        header.push(format!("{c}_phase_margin_deg"));
        header.push(format!("{c}_phase_margin_freq_rad_s"));
    }
    w.write_record(&header)?;
    for p in points {
        let r = &p.result;
        let mut rec = vec![
            p.source.clone(),
            p.airspeed_m_s.to_string(),
            p.rotor_speed_rad_s.to_string(),
            r.spectral_abscissa.to_string(),
            r.min_damping.to_string(),
            r.least_damped.re.to_string(),
            r.least_damped.im.to_string(),
        ];
        for m in &r.margins {
            rec.push(m.gain_margin_db.to_string());
            rec.push(m.gain_crossover_rad_s.to_string());
            rec.push(m.phase_margin_deg.to_string());
            rec.push(m.phase_crossover_rad_s.to_string());
        }
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}

fn write_figures(dir: &Path, points: &[Point], t: &Thresholds) -> Result<Vec<std::path::PathBuf>> {
    let sources: Vec<&'static str> = ["lpv", "nonlinear"]
        .into_iter()
        .filter(|s| points.iter().any(|p| p.source == *s))
        .collect();
    let of = |s: &'static str| points.iter().filter(move |p| p.source == s);
    // Closed-loop poles over speed: real part and frequency of every pole against airspeed.
    let mut panels = Vec::new();
    for &s in &sources {
        let (mut x, mut re, mut im) = (Vec::new(), Vec::new(), Vec::new());
        for p in of(s) {
            for l in &p.result.eigenvalues {
                x.push(p.airspeed_m_s);
                re.push(l.re);
                im.push(l.im.abs());
            }
        }
        panels.push(Panel {
            title: format!("Closed-loop poles, {s} model: real part"),
            x_label: "airspeed (m/s)".into(),
            y_label: "Re λ (1/s)".into(),
            series: vec![Series {
                label: "poles".into(),
                x: x.clone(),
                y: re,
            }],
            kind: PanelKind::Points,
        });
        panels.push(Panel {
            title: format!("Closed-loop poles, {s} model: frequency"),
            x_label: "airspeed (m/s)".into(),
            y_label: "|Im λ| (rad/s)".into(),
            series: vec![Series {
                label: "poles".into(),
                x,
                y: im,
            }],
            kind: PanelKind::Points,
        });
    }
    let speed_series = |label: String, s: &'static str, f: &dyn Fn(&Point) -> f64| Series {
        label,
        x: of(s).map(|p| p.airspeed_m_s).collect(),
        y: of(s).map(f).collect(),
    };
    let threshold = |value: f64| Series {
        label: "threshold".into(),
        x: vec![SPEED_RANGE_M_S.0, SPEED_RANGE_M_S.1],
        y: vec![value, value],
    };
    let mut damping: Vec<Series> = sources
        .iter()
        .map(|&s| speed_series(format!("{s} model"), s, &|p| p.result.min_damping))
        .collect();
    damping.push(threshold(t.min_damping));
    panels.push(Panel {
        title: "Least damping ratio of the oscillatory modes".into(),
        x_label: "airspeed (m/s)".into(),
        y_label: "ζ min".into(),
        series: damping,
        kind: PanelKind::Lines,
    });
    let mut abscissa: Vec<Series> = sources
        .iter()
        .map(|&s| speed_series(format!("{s} model"), s, &|p| p.result.spectral_abscissa))
        .collect();
    abscissa.push(threshold(0.0));
    panels.push(Panel {
        title: "Slowest closed-loop pole".into(),
        x_label: "airspeed (m/s)".into(),
        y_label: "max Re λ (1/s)".into(),
        series: abscissa,
        kind: PanelKind::Lines,
    });
    for &s in &sources {
        let mut gm: Vec<Series> = CHANNELS
            .iter()
            .enumerate()
            .map(|(j, c)| {
                speed_series(c.to_string(), s, &|p| {
                    p.result.margins[j]
                        .gain_margin_db
                        .min(PLOT_GAIN_MARGIN_CAP_DB)
                })
            })
            .collect();
        gm.push(threshold(t.min_gain_margin_db));
        panels.push(Panel {
            title: format!(
                "Gain margin per loop, {s} model (capped at {PLOT_GAIN_MARGIN_CAP_DB} dB)"
            ),
            x_label: "airspeed (m/s)".into(),
            y_label: "gain margin (dB)".into(),
            series: gm,
            kind: PanelKind::Lines,
        });
        let mut pm: Vec<Series> = CHANNELS
            .iter()
            .enumerate()
            .map(|(j, c)| {
                speed_series(c.to_string(), s, &|p| {
                    p.result.margins[j]
                        .phase_margin_deg
                        .min(PLOT_PHASE_MARGIN_CAP_DEG)
                })
            })
            .collect();
        pm.push(threshold(t.min_phase_margin_deg));
        panels.push(Panel {
            title: format!("Phase margin per loop, {s} model"),
            x_label: "airspeed (m/s)".into(),
            y_label: "phase margin (deg)".into(),
            series: pm,
            kind: PanelKind::Lines,
        });
    }
    plot::write_figure(
        &dir.join("scas_check"),
        "SCAS closed loop over the speed envelope (frozen points)",
        &panels,
        2,
    )
}

pub fn run(args: &ScasCheckArgs) -> Result<()> {
    if !(args.nonlinear_step.is_finite() && args.nonlinear_step >= 0.0) {
        bail!(
            "--nonlinear-step {} must be 0 (skip) or a positive step in m/s",
            args.nonlinear_step
        );
    }
    let aircraft = aircraft_arg::load(&args.aircraft.aircraft)?;
    let gains = crate::plant_arg::gains(&args.aircraft.aircraft, args.gains.as_deref())?;
    if gains.provenance().aircraft_name != aircraft.name {
        bail!(
            "the gains were designed for aircraft `{}`, not for `{}`",
            gains.provenance().aircraft_name,
            aircraft.name
        );
    }
    let model = lpv::plant_for(&args.aircraft.aircraft, args.lpv.as_deref())?.model;
    let setup = |lost| Setup {
        aircraft: &aircraft,
        gains: &gains,
        lost,
    };
    let mut points = lpv_points(&model, setup(None))?;
    if args.nonlinear_step > 0.0 {
        points.extend(nonlinear_points(&aircraft, &gains, args.nonlinear_step)?);
    }
    // Each re-allocated schedule on the LPV model with its actuator lost.
    let mut sources = vec!["lpv".to_string()];
    if args.nonlinear_step > 0.0 {
        sources.push("nonlinear".to_string());
    }
    for lost in (0..INPUTS).filter(|&i| gains.has_reallocation(i)) {
        let realloc = lpv_points(&model, setup(Some(lost)))?;
        sources.push(realloc[0].source.clone());
        points.extend(realloc);
    }
    let thresholds = Thresholds::default();
    for source in &sources {
        println!("{}", summary(&points, source));
    }
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        write_csv(&dir.join("scas_check.csv"), &points)?;
        let figures = write_figures(dir, &points, &thresholds)?;
        eprintln!(
            "wrote {} and {}",
            dir.join("scas_check.csv").display(),
            figures
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let failures: Vec<String> = points
        .iter()
        .flat_map(|p| {
            p.result
                .failures(&thresholds)
                .into_iter()
                .map(move |f| format!("{} at {} m/s: {f}", p.source, p.airspeed_m_s))
        })
        .collect();
    if !failures.is_empty() {
        for f in &failures {
            eprintln!("FAIL {f}");
        }
        bail!(
            "{} threshold failures (ζ ≥ {}, gain margin ≥ {} dB, phase margin ≥ {}°, all stable)",
            failures.len(),
            thresholds.min_damping,
            thresholds.min_gain_margin_db,
            thresholds.min_phase_margin_deg
        );
    }
    println!("all thresholds met");
    Ok(())
}
