//! `compound-sitl scenario FILE|NAME`: resolves the aircraft, gains and plant of a scenario,
//! flies it, prints the verdict, writes the outputs and fails (exit 1) when it fails.

use crate::cli::{PlantArgs, ScenarioArgs};
use crate::{plant_arg, scenario_output};
use anyhow::{Result, bail};
use compound_sitl::flight::PlantKind;
use compound_sitl::scenario::{self, Run, RunSetup, Scenario};
use std::time::Instant;

/// The aircraft name or file a scenario flies: the command line's, else the file's, else the
/// default.
pub fn aircraft_name(plant: &PlantArgs, scenario: &Scenario) -> String {
    plant_arg::aircraft_name(plant, scenario.aircraft.as_deref())
}

/// Everything a scenario run needs besides the scenario, with the plant the command line or
/// the file asks for.
pub fn prepare(plant: &PlantArgs, scenario: &Scenario, seed: u64) -> Result<RunSetup> {
    let r = plant_arg::resolve(plant, scenario.aircraft.as_deref(), scenario.plant)?;
    Ok(RunSetup {
        aircraft: r.aircraft,
        gains: r.gains,
        lpv: r.lpv,
        nonlinear_steps: sim::nonlinear::Steps::OWN,
        seed,
    })
}

/// Prints a run's verdict.
pub fn print_verdict(run: &Run, wall_time_s: f64) {
    let v = &run.verdict;
    println!(
        "{} on the {} plant (seed {}): {} in {:.1} s simulated, {:.2} s wall",
        run.scenario.name,
        scenario_output::plant_name(run),
        run.seed,
        if v.passed { "PASSED" } else { "FAILED" },
        v.figures.flight_time_s,
        wall_time_s
    );
    if let Some(why) = &run.aborted {
        println!("  aborted: {why}");
    }
    for c in &v.checks {
        println!(
            "  {:<28} {:>10.3}  limit {:>8.3}  {}",
            c.name,
            c.value,
            c.limit,
            if c.passed { "ok" } else { "FAIL" }
        );
    }
    let f = &v.figures;
    println!(
        "  peak ground speed {:.2} m/s, RMS speed error {:.3} m/s, RMS heading error {:.3}°, touch-down {:.2} m/s at {:.2} m from the start",
        f.peak_ground_speed_m_s,
        f.rms_speed_error_m_s,
        f.rms_heading_error_deg,
        f.touchdown_speed_m_s,
        f.landing_distance_m
    );
}

/// RMS differences between two runs of the same scenario over their common samples: ground
/// speed (m/s), height (m), roll, pitch, heading (deg).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunDifference {
    pub ground_speed_m_s: f64,
    pub height_m: f64,
    pub roll_deg: f64,
    pub pitch_deg: f64,
    pub heading_deg: f64,
    pub samples: usize,
}

/// The RMS differences of `b` against `a`, sample by sample (both log at the same rate).
pub fn difference(a: &Run, b: &Run) -> RunDifference {
    let n = a.samples.len().min(b.samples.len());
    let mut sums = [0.0; 5];
    for (x, y) in a.samples.iter().zip(&b.samples).take(n) {
        let (xs, ys) = (&x.state, &y.state);
        let (xe, ye) = (xs.euler_rad(), ys.euler_rad());
        let d = [
            xs.ground_speed_m_s() - ys.ground_speed_m_s(),
            xs.height_agl_m - ys.height_agl_m,
            (xe.0 - ye.0).to_degrees(),
            (xe.1 - ye.1).to_degrees(),
            sim::angle::wrap_pi(xe.2 - ye.2).to_degrees(),
        ];
        for (s, v) in sums.iter_mut().zip(d) {
            *s += v * v;
        }
    }
    let rms = |s: f64| (s / n.max(1) as f64).sqrt();
    RunDifference {
        ground_speed_m_s: rms(sums[0]),
        height_m: rms(sums[1]),
        roll_deg: rms(sums[2]),
        pitch_deg: rms(sums[3]),
        heading_deg: rms(sums[4]),
        samples: n,
    }
}

/// Flies one scenario on one plant, prints and writes it; returns the run.
fn fly_and_write(
    args: &ScenarioArgs,
    plant: &PlantArgs,
    scenario: &Scenario,
    seed: u64,
) -> Result<Run> {
    let setup = prepare(plant, scenario, seed)?;
    let start = Instant::now();
    let run = scenario::run(scenario, setup)?;
    let wall = start.elapsed().as_secs_f64();
    print_verdict(&run, wall);
    for p in scenario_output::write_outputs(&run, &args.out, wall)? {
        eprintln!("wrote {}", p.display());
    }
    Ok(run)
}

pub fn run(args: &ScenarioArgs) -> Result<()> {
    let scenario = scenario::load(&args.scenario)?;
    let seed = args.seed.unwrap_or(scenario.seed);
    let runs = if args.compare_plants {
        let on = |kind| PlantArgs {
            plant: Some(kind),
            aircraft: args.plant.aircraft.clone(),
            lpv: args.plant.lpv.clone(),
            gains: args.plant.gains.clone(),
        };
        let nl = fly_and_write(args, &on(PlantKind::Nonlinear), &scenario, seed)?;
        let lpv = fly_and_write(args, &on(PlantKind::Lpv), &scenario, seed)?;
        let d = difference(&nl, &lpv);
        println!(
            "LPV against nonlinear over {} samples (RMS): ground speed {:.3} m/s, height {:.3} m, roll {:.3}°, pitch {:.3}°, heading {:.3}°",
            d.samples, d.ground_speed_m_s, d.height_m, d.roll_deg, d.pitch_deg, d.heading_deg
        );
        vec![nl, lpv]
    } else {
        vec![fly_and_write(args, &args.plant, &scenario, seed)?]
    };
    if runs.iter().any(|r| !r.verdict.passed) {
        bail!("scenario {} failed", scenario.name);
    }
    Ok(())
}
