//! `compound-sitl linearize`: the paper's point models (Eq. 8) — A and B with the names and
//! units of states and inputs — at one trimmed condition or over the scheduling grid.

use crate::cli::LinearizeArgs;
use crate::{aircraft_arg, progress};
use anyhow::{Context, Result, bail};
use serde_json::json;
use sim::drivetrain::RAD_S_PER_RPM;
use sim::grid::Grid;
use sim::linearize::{LinearModel, LinearizeOptions, ModelOrder};
use sim::nonlinear::NonlinearPlant;
use sim::point_model::PointModel;
use sim::trim::TrimCondition;

pub fn run(args: &LinearizeArgs) -> Result<()> {
    let plant = NonlinearPlant::new(aircraft_arg::load(&args.aircraft.aircraft)?);
    let points: Vec<(f64, Option<f64>)> = if args.grid || args.grid_file.is_some() {
        let grid = match &args.grid_file {
            Some(f) => Grid::from_file(f).with_context(|| format!("grid file {}", f.display()))?,
            None => Grid::default_for(&plant.aircraft.drivetrain),
        };
        grid.points()
            .into_iter()
            .map(|(v, w)| (v, Some(w)))
            .collect()
    } else {
        let omega = crate::rotor_speed_arg::parse(args.rotor_speed_rpm)?;
        vec![(args.speed, omega)]
    };
    let conditions: Vec<TrimCondition> = points
        .iter()
        .map(|&(v, w)| TrimCondition {
            rotor_speed_rad_s: w,
            ..TrimCondition::level(v)
        })
        .collect();
    let opts = LinearizeOptions {
        order: if args.full {
            ModelOrder::Full
        } else {
            ModelOrder::RigidBody
        },
        ..Default::default()
    };
    let results = progress::point_models(&plant, &conditions, &opts, "linearize");

    let mut out = Vec::new();
    let mut failed = 0;
    for (c, r) in conditions.iter().zip(&results) {
        match r {
            Ok(pm) => out.push(point_json(pm)),
            Err(e) => {
                failed += 1;
                out.push(json!({ "airspeed_m_s": c.airspeed_m_s, "error": e.to_string() }));
            }
        }
    }
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for pm in results.iter().flatten() {
            let name = format!(
                "linear_{:+05.1}ms_{:.0}rpm.csv",
                pm.trim.condition.airspeed_m_s,
                rotor_speed_rpm(pm)
            );
            let path = dir.join(name);
            std::fs::write(&path, pm.model.to_csv())
                .with_context(|| format!("writing {}", path.display()))?;
        }
        let path = dir.join("linear_models.json");
        std::fs::write(&path, serde_json::to_string_pretty(&out)?)
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!(
            "wrote {} models to {}",
            results.iter().flatten().count(),
            dir.display()
        );
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        for (c, r) in conditions.iter().zip(&results) {
            match r {
                Ok(pm) => print_model(pm),
                Err(e) => println!("V = {:.1} m/s: no model: {e}", c.airspeed_m_s),
            }
        }
    }
    if failed > 0 {
        bail!("{failed} of {} conditions gave no model", conditions.len());
    }
    Ok(())
}

fn rotor_speed_rpm(pm: &PointModel) -> f64 {
    pm.trim
        .environment
        .rotor_speed_reference_rad_s
        .unwrap_or(0.0)
        / RAD_S_PER_RPM
}

fn point_json(pm: &PointModel) -> serde_json::Value {
    json!({
        "airspeed_m_s": pm.trim.condition.airspeed_m_s,
        "rotor_speed_rpm": rotor_speed_rpm(pm),
        "trim": {
            "controls_rad": pm.trim.controls,
            "pitch_rad": pm.trim.pitch_rad,
            "roll_rad": pm.trim.roll_rad,
        },
        "model": pm.model,
    })
}

fn print_model(pm: &PointModel) {
    let m: &LinearModel = &pm.model;
    println!(
        "V = {:.1} m/s, rotor {:.1} rpm — ẋ = A x + B u (SI units, rad)",
        pm.trim.condition.airspeed_m_s,
        rotor_speed_rpm(pm)
    );
    let short = |n: &str| n.split('_').next().unwrap_or(n).to_string();
    print!("{:>10}", "");
    for n in &m.state_names {
        print!(" {:>9}", short(n));
    }
    print!("  |");
    for n in &m.input_names {
        print!(" {:>8}", short(n));
    }
    println!();
    for (i, n) in m.state_names.iter().enumerate() {
        print!("{:>10}", short(n));
        for j in 0..m.a.ncols() {
            print!(" {:>9.4}", m.a[(i, j)]);
        }
        print!("  |");
        for j in 0..m.b.ncols() {
            print!(" {:>8.3}", m.b[(i, j)]);
        }
        println!();
    }
    println!();
}
