//! `compound-sitl bench`: performance figures, printed as a table or JSON.
//!
//! `nonlinear_real_time_factor`: simulated seconds per wall-clock second of the nonlinear plant
//! on one core at the given step, every blade flapping, from a hovering start with the controls
//! held (the aircraft drifts, which does not change the cost of a step).

use crate::aircraft_arg;
use crate::cli::BenchArgs;
use anyhow::{Result, bail};
use serde_json::json;
use sim::controls::Controls;
use sim::integrator::Rk4;
use sim::nonlinear::NonlinearPlant;
use sim::plant::{Environment, Plant};
use sim::rigid_body::RigidBodyState;
use std::time::Instant;

pub fn run(args: &BenchArgs) -> Result<()> {
    if !(args.dt.is_finite() && (1e-4..=0.01).contains(&args.dt)) {
        bail!("--dt = {} is out of range: allowed 0.0001 to 0.01", args.dt);
    }
    if !(args.seconds.is_finite() && (0.1..=3600.0).contains(&args.seconds)) {
        bail!(
            "--seconds = {} is out of range: allowed 0.1 to 3600",
            args.seconds
        );
    }
    let plant = NonlinearPlant::new(aircraft_arg::load(&args.aircraft.aircraft)?);
    let env = Environment::free_air();
    let controls = Controls {
        theta0_rad: 17f64.to_radians(),
        pa_rad: 5f64.to_radians(),
        pd_rad: 5f64.to_radians(),
        ..Default::default()
    };
    let mut x = plant.initial_state(&RigidBodyState::default(), &controls, &env);
    let mut rk = Rk4::new(plant.state_len());
    let steps = (args.seconds / args.dt).round() as usize;
    let start = Instant::now();
    for _ in 0..steps {
        rk.step(&plant, &mut x, &controls, &env, args.dt);
    }
    let wall = start.elapsed().as_secs_f64();
    let rtf = steps as f64 * args.dt / wall;
    let blades: usize = plant.aircraft.rotors.iter().map(|r| r.blades).sum();
    let out = json!({
        "aircraft": plant.aircraft.name,
        "step_s": args.dt,
        "blades_flapping": blades,
        "states": plant.state_len(),
        "nonlinear_real_time_factor": rtf,
        "nonlinear_step_us": wall / steps as f64 * 1e6,
        "final_state_finite": x.iter().all(|v| v.is_finite()),
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        for (k, v) in out.as_object().into_iter().flatten() {
            println!("{k:<28} {v}");
        }
    }
    Ok(())
}
