//! `compound-sitl bench`: performance figures, printed as a table or JSON.
//!
//! `lpv_real_time_factor` (with the analysis figures): the same for the LPV plant on the
//! default grid, from its trim at the hover node, at the plant's own step in the air
//! (`lpv_step_s`, the step every flight uses there; near the ground it takes the nonlinear
//! plant's); `lpv_over_nonlinear` is the ratio of the two factors (target ≥ 100). The
//! `_top_speed` figures are the same from the fastest node, where an inflow harmonic decays at
//! ≈ 400 1/s (integrated exactly, so the step stays 10 ms). Every real-time factor is the
//! median of five runs, printed with their range (`_range`): single runs vary by ±10 %.
//!
//! `grid16_trim_linearize_s` (with the analysis figures): the trim + linearisation of sixteen
//! of the default grid's points (both rotor speeds at eight airspeeds spread over it) on all
//! cores, the short figure for CI (target under 1 s); `trim_evaluations_per_point`: derivative
//! evaluations of one level trim (its periodic solution included), the mean over 0, 30 and
//! 68 m/s, the cost the trim's Newton iterations and periodic solutions are judged by.
//!
//! `--peer-rtf F` adds `nonlinear_over_peer` and `lpv_over_peer`: the real-time factors over
//! that of a peer flight model the user measured beside this run (the binary runs no peer).
//!
//! `envelope_<plant>_wall_s` (with the analysis figures): wall time of the built-in `envelope`
//! scenario flown headless on each plant (target: under 1 s on the nonlinear plant).
//!
//! `step_accuracy_*` (with the analysis figures): the nonlinear plant's own steps against a
//! 0.5 ms reference ([`crate::step_accuracy`]: the envelope's RMS differences and 1° doublets,
//! with `step_accuracy_within_thresholds`); `--step-study S,...` adds the same for other air
//! steps (`step_study`), the study a change of step is accepted by.
//!
//! `nonlinear_real_time_factor`: simulated seconds per wall-clock second of the nonlinear plant
//! on one core at its own step in the air (or `--dt`), every blade flapping, from a hovering start with the controls
//! held (the aircraft drifts, which does not change the cost of a step).
//!
//! With `--plot DIR` every step is also timed on its own (two clock reads per step, small next
//! to a step) and `DIR/bench_step_time.png` / `.svg` show the wall time of each step against
//! simulated time and its histogram, which makes start-up costs and scheduling jitter visible.

use crate::aircraft_arg;
use crate::cli::BenchArgs;
use crate::plot::{self, Panel, PanelKind, Series};
use anyhow::{Result, bail};
use serde_json::{Value, json};
use sim::controls::Controls;
use sim::grid::Grid;
use sim::integrator::{Propagator, Rk4};
use sim::linearize::{LinearizeOptions, ModelOrder};
use sim::nonlinear::{NonlinearPlant, Steps};
use sim::plant::{Environment, Plant};
use sim::point_model;
use sim::rigid_body::RigidBodyState;
use sim::trim::TrimCondition;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The LPV plant is timed over this many times `--seconds` of simulated time, so that its run
/// lasts about as long in wall time as the nonlinear plant's (it is thousands of times faster
/// than real time).
const LPV_SECONDS_FACTOR: f64 = 100.0;
/// Every real-time factor is the median of this many runs, and printed with their range: one
/// run of either plant varies by ±10 % on a shared machine.
const REPEATS: usize = 5;

/// Airspeeds of the 16-point grid figure (at each of the grid's two rotor speeds).
const GRID16_AIRSPEEDS: usize = 8;
/// Airspeeds (m/s) at which the cost of a trim is counted.
const TRIM_COST_SPEEDS_M_S: [f64; 3] = [0.0, 30.0, 68.0];

/// Number of histogram bins of the step-time figure.
const HISTOGRAM_BINS: usize = 60;
/// The histogram spans the fastest step to this quantile; slower steps are counted in its
/// title.
const HISTOGRAM_TOP_QUANTILE: f64 = 0.995;

pub fn run(args: &BenchArgs) -> Result<()> {
    let dt = args.dt.unwrap_or(Steps::OWN.air_s);
    if !(dt.is_finite() && (1e-4..=0.01).contains(&dt)) {
        bail!("--dt = {dt} is out of range: allowed 0.0001 to 0.01");
    }
    if let Some(&s) = args
        .step_study
        .iter()
        .find(|s| !(s.is_finite() && (1e-4..=0.01).contains(*s)))
    {
        bail!("--step-study step {s} is out of range: allowed 0.0001 to 0.01");
    }
    if !(args.seconds.is_finite() && (0.1..=3600.0).contains(&args.seconds)) {
        bail!(
            "--seconds = {} is out of range: allowed 0.1 to 3600",
            args.seconds
        );
    }
    if let Some(peer) = args.peer_rtf
        && !(peer.is_finite() && (1e-3..=1e9).contains(&peer))
    {
        bail!("--peer-rtf = {peer} is out of range: allowed 0.001 to 1e9");
    }
    let plant = NonlinearPlant::new(aircraft_arg::load(&args.aircraft.aircraft)?);
    let env = Environment::free_air();
    let controls = Controls {
        theta0_rad: 17f64.to_radians(),
        pa_rad: 5f64.to_radians(),
        pd_rad: 5f64.to_radians(),
        ..Default::default()
    };
    let mut rk = Rk4::new(plant.state_len());
    let steps = (args.seconds / dt).round() as usize;
    let mut step_wall_s = Vec::with_capacity(if args.plot.is_some() { steps } else { 0 });
    // The first run times every step when a figure is asked for.
    let mut x = Vec::new();
    let runs = repeat(|run| {
        x = plant.initial_state(&RigidBodyState::default(), &controls, &env);
        let start = Instant::now();
        if run == 0 && args.plot.is_some() {
            for _ in 0..steps {
                let t0 = Instant::now();
                rk.step(&plant, &mut x, &controls, &env, dt);
                step_wall_s.push(t0.elapsed().as_secs_f64());
            }
        } else {
            for _ in 0..steps {
                rk.step(&plant, &mut x, &controls, &env, dt);
            }
        }
        steps as f64 * dt / start.elapsed().as_secs_f64()
    });
    let figures = match &args.plot {
        Some(dir) => step_time_figure(dir, &plant.aircraft.name, dt, &step_wall_s)?,
        None => Vec::new(),
    };
    let rtf = runs.median;
    let blades: usize = plant.aircraft.rotors.iter().map(|r| r.blades).sum();
    let mut out = json!({
        "aircraft": plant.aircraft.name,
        "step_s": dt,
        "blades_flapping": blades,
        "states": plant.state_len(),
        "nonlinear_real_time_factor": rtf,
        "nonlinear_real_time_factor_range": runs.range,
        "nonlinear_step_us": 1e6 * dt / rtf,
        "final_state_finite": x.iter().all(|v| v.is_finite()),
    });
    if !figures.is_empty() {
        out["figures"] = json!(figures);
    }
    if !args.skip_analysis {
        let threads = sim::parallel::available_threads();
        let grid = Grid::default_for(&plant.aircraft.drivetrain);
        let conditions: Vec<TrimCondition> = grid
            .points()
            .iter()
            .map(|&(v, w)| TrimCondition::level_at(v, w))
            .collect();
        let t0 = Instant::now();
        let models = point_model::point_models(
            &plant,
            &conditions,
            &LinearizeOptions::default(),
            threads,
            &|| {},
        );
        out["grid_points"] = json!(conditions.len());
        out["grid_points_failed"] = json!(models.iter().filter(|m| m.is_err()).count());
        out["grid_trim_linearize_s"] = json!(t0.elapsed().as_secs_f64());
        let grid16 = grid16(&conditions);
        let t0 = Instant::now();
        let models16 = point_model::point_models(
            &plant,
            &grid16,
            &LinearizeOptions::default(),
            threads,
            &|| {},
        );
        out["grid16_trim_linearize_s"] = json!(t0.elapsed().as_secs_f64());
        out["grid16_points_failed"] = json!(models16.iter().filter(|m| m.is_err()).count());
        out["trim_evaluations_per_point"] = json!(trim_evaluations(&plant)?);
        let speeds: Vec<TrimCondition> = (0..79)
            .map(|i| TrimCondition::level(-10.0 + i as f64))
            .collect();
        let t0 = Instant::now();
        let sweep = crate::modes::sweep(&plant, &speeds, ModelOrder::RigidBody).speeds;
        out["modal_sweep_speeds"] = json!(speeds.len());
        out["modal_sweep_failed"] = json!(sweep.iter().filter(|m| m.error.is_some()).count());
        out["modal_sweep_s"] = json!(t0.elapsed().as_secs_f64());
        out["threads"] = json!(threads);
        let t0 = Instant::now();
        // Built afresh (not from the cache): its time is a figure of the bench.
        let lpv = crate::lpv::build_model(&args.aircraft.aircraft, None)?;
        out["lpv_build_s"] = json!(t0.elapsed().as_secs_f64());
        // From the hover node (the first at 0 m/s) and from the fastest one, where the inflow's
        // stiff decay takes the exponential step.
        let nodes = &lpv.model.nodes;
        let hover = nodes
            .iter()
            .position(|n| n.airspeed_m_s >= 0.0)
            .unwrap_or(0);
        for (suffix, node) in [("", hover), ("_top_speed", nodes.len() - 1)] {
            let mut lpv_step_s = 0.0;
            let lpv_runs = repeat(|_| {
                let (f, h) =
                    crate::lpv::real_time_factor(&lpv, node, LPV_SECONDS_FACTOR * args.seconds);
                lpv_step_s = h;
                f
            });
            out[format!("lpv_step_s{suffix}")] = json!(lpv_step_s);
            out[format!("lpv_real_time_factor{suffix}")] = json!(lpv_runs.median);
            out[format!("lpv_real_time_factor{suffix}_range")] = json!(lpv_runs.range);
            out[format!("lpv_over_nonlinear{suffix}")] = json!(lpv_runs.median / rtf);
        }
        // The envelope scenario on each plant (the LPV model built above is reused).
        let envelope = compound_sitl::scenario::load("envelope")?;
        let gains = crate::plant_arg::gains(&args.aircraft.aircraft, None)?;
        for (name, model) in [("nonlinear", None), ("lpv", Some(lpv.model.clone()))] {
            let setup = compound_sitl::scenario::RunSetup {
                aircraft: plant.aircraft.clone(),
                gains: gains.clone(),
                lpv: model,
                nonlinear_steps: Steps::OWN,
                seed: envelope.seed,
            };
            let t0 = Instant::now();
            let run = compound_sitl::scenario::run(&envelope, setup)?;
            out[format!("envelope_{name}_wall_s")] = json!(t0.elapsed().as_secs_f64());
            out[format!("envelope_{name}_passed")] = json!(run.verdict.passed);
            out[format!("envelope_{name}_simulated_s")] = json!(run.verdict.figures.flight_time_s);
        }
        // The plant's own steps, and those of the study, against the reference step.
        let candidates: Vec<Steps> = std::iter::once(Steps::OWN)
            .chain(args.step_study.iter().map(|&air_s| Steps {
                air_s,
                ..Steps::OWN
            }))
            .collect();
        let t0 = Instant::now();
        let accuracy = crate::step_accuracy::compare(&plant.aircraft, &gains, &candidates)?;
        out["step_accuracy_s"] = json!(t0.elapsed().as_secs_f64());
        for (k, v) in accuracy[0].to_json() {
            out[format!("step_accuracy_{k}")] = v;
        }
        if accuracy.len() > 1 {
            out["step_study"] = accuracy[1..]
                .iter()
                .map(|a| Value::Object(a.to_json()))
                .collect();
        }
    }
    if let Some(peer) = args.peer_rtf {
        out["peer_real_time_factor"] = json!(peer);
        out["nonlinear_over_peer"] = json!(rtf / peer);
        if let Some(lpv) = out.get("lpv_real_time_factor").and_then(|v| v.as_f64()) {
            out["lpv_over_peer"] = json!(lpv / peer);
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        for (k, v) in out.as_object().into_iter().flatten() {
            println!("{k:<28} {v}");
        }
    }
    Ok(())
}

/// Sixteen of the grid's conditions for the short trim + linearisation figure: both rotor
/// speeds at eight airspeeds spread evenly over the grid (its first and last included).
fn grid16(conditions: &[TrimCondition]) -> Vec<TrimCondition> {
    let mut speeds: Vec<f64> = conditions.iter().map(|c| c.airspeed_m_s).collect();
    speeds.dedup();
    let (n, m) = (speeds.len(), GRID16_AIRSPEEDS.min(speeds.len()));
    let picked: Vec<f64> = (0..m)
        .map(|i| speeds[i * (n - 1) / (m - 1).max(1)])
        .collect();
    conditions
        .iter()
        .filter(|c| picked.contains(&c.airspeed_m_s))
        .cloned()
        .collect()
}

/// Mean derivative evaluations of one level trim (with its periodic solution), over
/// [`TRIM_COST_SPEEDS_M_S`], counted on this thread.
fn trim_evaluations(plant: &NonlinearPlant) -> Result<f64> {
    let before = sim::nonlinear::evaluations();
    for v in TRIM_COST_SPEEDS_M_S {
        sim::trim::trim(plant, &TrimCondition::level(v), None)?;
    }
    let n = sim::nonlinear::evaluations() - before;
    Ok(n as f64 / TRIM_COST_SPEEDS_M_S.len() as f64)
}

/// The median and the range of [`REPEATS`] measurements.
struct Runs {
    median: f64,
    range: [f64; 2],
}

/// Measures `REPEATS` times (`measure` gets the run's index).
fn repeat(mut measure: impl FnMut(usize) -> f64) -> Runs {
    let mut v: Vec<f64> = (0..REPEATS).map(&mut measure).collect();
    v.sort_by(f64::total_cmp);
    Runs {
        median: v[REPEATS / 2],
        range: [v[0], v[REPEATS - 1]],
    }
}

/// Counts of `values` in `bins` equal bins over [lo, hi]; values outside are not counted.
/// Returns the bin edges (`bins + 1`) and the counts.
fn histogram(values: &[f64], lo: f64, hi: f64, bins: usize) -> (Vec<f64>, Vec<usize>) {
    let width = (hi - lo) / bins as f64;
    let edges = (0..=bins).map(|i| lo + width * i as f64).collect();
    let mut counts = vec![0; bins];
    for &v in values {
        if v >= lo && v <= hi && width > 0.0 {
            let i = (((v - lo) / width) as usize).min(bins - 1);
            counts[i] += 1;
        }
    }
    (edges, counts)
}

/// The step-time figure: wall time of each step against simulated time, and its histogram.
fn step_time_figure(
    dir: &Path,
    aircraft: &str,
    dt_s: f64,
    step_wall_s: &[f64],
) -> Result<Vec<PathBuf>> {
    if step_wall_s.is_empty() {
        bail!("no steps were timed");
    }
    let step_us: Vec<f64> = step_wall_s.iter().map(|s| s * 1e6).collect();
    let mut sorted = step_us.clone();
    sorted.sort_by(f64::total_cmp);
    let lo = sorted[0];
    let top_index = ((sorted.len() - 1) as f64 * HISTOGRAM_TOP_QUANTILE).round() as usize;
    let mut hi = sorted[top_index.min(sorted.len() - 1)];
    if hi <= lo {
        hi = lo + 1.0;
    }
    let above = sorted.iter().filter(|&&v| v > hi).count();
    let (edges, counts) = histogram(&step_us, lo, hi, HISTOGRAM_BINS);
    // Outline of the bars: up and down at every edge.
    let (mut hx, mut hy) = (vec![edges[0]], vec![0.0]);
    for (i, &c) in counts.iter().enumerate() {
        hx.extend([edges[i], edges[i + 1]]);
        hy.extend([c as f64, c as f64]);
    }
    hx.push(edges[HISTOGRAM_BINS]);
    hy.push(0.0);
    let median = sorted[sorted.len() / 2];
    let panels = [
        Panel {
            title: "Wall time of each step".to_string(),
            x_label: "simulated time (s)".to_string(),
            y_label: "wall time per step (µs)".to_string(),
            series: vec![Series {
                label: format!("RK4 step, dt = {} ms", dt_s * 1e3),
                x: (0..step_us.len()).map(|i| (i + 1) as f64 * dt_s).collect(),
                y: step_us,
            }],
            kind: PanelKind::Points,
        },
        Panel {
            title: format!("Histogram ({above} slower steps above {hi:.1} µs not shown)"),
            x_label: "wall time per step (µs)".to_string(),
            y_label: "steps per bin".to_string(),
            series: vec![Series {
                label: format!("median {median:.1} µs"),
                x: hx,
                y: hy,
            }],
            kind: PanelKind::Lines,
        },
    ];
    plot::write_figure(
        &dir.join("bench_step_time"),
        &format!("Nonlinear plant step time: {aircraft}"),
        &panels,
        2,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid16_takes_both_rotor_speeds_at_eight_spread_airspeeds() {
        let grid = Grid {
            airspeed_m_s: sim::grid::DEFAULT_AIRSPEEDS_M_S.to_vec(),
            rotor_speed_rad_s: vec![28.0, 33.0],
        };
        let all: Vec<TrimCondition> = grid
            .points()
            .iter()
            .map(|&(v, w)| TrimCondition::level_at(v, w))
            .collect();
        let picked = grid16(&all);
        assert_eq!(picked.len(), 16);
        let speeds: Vec<f64> = picked.iter().step_by(2).map(|c| c.airspeed_m_s).collect();
        assert_eq!(speeds, [-10.0, 5.0, 14.0, 20.0, 26.0, 32.0, 40.0, 68.0]);
        assert!(
            picked
                .chunks(2)
                .all(|p| p[0].rotor_speed_rad_s == Some(28.0)
                    && p[1].rotor_speed_rad_s == Some(33.0))
        );
        // A grid of fewer airspeeds is taken whole.
        assert_eq!(grid16(&all[..6]).len(), 6);
    }

    #[test]
    fn histogram_counts_into_equal_bins() {
        let (edges, counts) = histogram(&[0.0, 0.1, 0.5, 0.99, 1.0, 1.5, -0.1], 0.0, 1.0, 4);
        assert_eq!(edges, vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(counts, vec![2, 0, 1, 2]);
    }

    #[test]
    fn step_time_figure_is_written() {
        let dir =
            std::env::temp_dir().join(format!("compound-sitl-bench-test-{}", std::process::id()));
        let times: Vec<f64> = (0..500)
            .map(|i| 20e-6 + 1e-6 * ((i * 37 % 11) as f64))
            .collect();
        let written = step_time_figure(&dir, "test", 0.002, &times).unwrap();
        assert_eq!(written.len(), 2);
        assert!(written.iter().all(|p| p.exists()));
        assert!(step_time_figure(&dir, "test", 0.002, &[]).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
