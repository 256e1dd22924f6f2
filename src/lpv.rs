//! `compound-sitl lpv`: the paper's LPV model (section 4). `build` trims and linearises over
//! the scheduling grid and writes the tables as JSON with provenance; `check` measures the
//! model ([`crate::lpv_check`]: at the grid nodes, every 1 m/s from −10 to 68 m/s and in
//! doublets), prints the numbers, writes `lpv_check.csv`, `lpv_doublets.csv` and figures
//! ([`crate::lpv_check_output`]), and fails when a threshold is exceeded. Also the LPV plant of
//! a flight (from a file, or built once and cached, [`crate::lpv_cache`]) and its real-time
//! factor for the bench.

use crate::cli::{LpvBuildArgs, LpvCheckArgs};
use crate::lpv_check::{self, DoubletPlan, Tolerances};
use crate::{aircraft_arg, progress};
use anyhow::{Context, Result, bail};
use sim::aircraft::{Aircraft, BUILTIN};
use sim::grid::Grid;
use sim::integrator::{Propagator, Rk4};
use sim::lpv::{EdgePolicy, LpvModel, Provenance};
use sim::lpv_plant::LpvPlant;
use sim::nonlinear::NonlinearPlant;
use sim::plant::Environment;

/// The aircraft and its file text (for the provenance hash).
fn aircraft_and_text(name_or_path: &str) -> Result<(Aircraft, String)> {
    let aircraft = aircraft_arg::load(name_or_path)?;
    let text = match BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
        Some((_, t)) => t.to_string(),
        None => std::fs::read_to_string(name_or_path)
            .with_context(|| format!("reading {name_or_path}"))?,
    };
    Ok((aircraft, text))
}

/// Today's UTC date (ISO 8601) from the system clock.
fn today_utc() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Proleptic Gregorian date of a day count since 1970-01-01 (H. Hinnant's algorithm).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// Builds the LPV plant of an aircraft on a grid file or its default grid (not cached).
pub fn build_model(aircraft_name: &str, grid_file: Option<&std::path::Path>) -> Result<LpvPlant> {
    let (aircraft, text) = aircraft_and_text(aircraft_name)?;
    let plant = NonlinearPlant::new(aircraft);
    let grid = match grid_file {
        Some(f) => Grid::from_file(f).with_context(|| format!("grid file {}", f.display()))?,
        None => Grid::default_for(&plant.aircraft.drivetrain),
    };
    let model = build_on(&plant, &grid, &text)?;
    Ok(LpvPlant::new(model, plant.aircraft))
}

/// Builds the LPV model of `plant` (from the aircraft file `text`) on `grid`, on every core,
/// with a progress bar.
fn build_on(plant: &NonlinearPlant, grid: &Grid, text: &str) -> Result<LpvModel> {
    let pb = progress::bar(grid.points().len(), "lpv build");
    let model = LpvModel::build(
        plant,
        grid,
        Provenance::new(&plant.aircraft.name, text, &today_utc()),
        sim::parallel::available_threads(),
        &|| pb.inc(1),
    )?;
    pb.finish_and_clear();
    Ok(model)
}

/// The LPV model of an aircraft on its default grid, from the user's cache, built (once)
/// when it is not there ([`crate::lpv_cache`]).
fn cached_model(aircraft_name: &str) -> Result<LpvPlant> {
    let (aircraft, text) = aircraft_and_text(aircraft_name)?;
    let plant = NonlinearPlant::new(aircraft);
    let grid = Grid::default_for(&plant.aircraft.drivetrain);
    let key = crate::lpv_cache::CacheKey::new(aircraft_name, &text, &grid);
    let dir = crate::lpv_cache::cache_dir();
    let started = std::time::Instant::now();
    let (model, outcome) =
        crate::lpv_cache::load_or_build(dir.as_deref(), &key, || build_on(&plant, &grid, &text))?;
    if !matches!(outcome, crate::lpv_cache::Outcome::Hit(_)) {
        eprintln!(
            "built the LPV model in {:.1} s",
            started.elapsed().as_secs_f64()
        );
    }
    Ok(LpvPlant::new(model, plant.aircraft))
}

pub fn build(args: &LpvBuildArgs) -> Result<()> {
    let lpv = build_model(&args.aircraft.aircraft, args.grid.as_deref())?;
    std::fs::write(&args.output, lpv.model.to_json(true)?)
        .with_context(|| format!("writing {}", args.output.display()))?;
    eprintln!(
        "wrote the LPV model ({} nodes) to {}",
        lpv.model.nodes.len(),
        args.output.display()
    );
    Ok(())
}

pub fn check(args: &LpvCheckArgs) -> Result<()> {
    let a = args.doublet_amplitude_deg;
    if !(a > 0.0 && a <= crate::lpv_doublets::MAX_AMPLITUDE_DEG) {
        bail!(
            "--doublet-amplitude-deg {a} must be in (0, {}]",
            crate::lpv_doublets::MAX_AMPLITUDE_DEG
        );
    }
    let lpv = plant_for(&args.aircraft.aircraft, args.lpv.as_deref())?;
    let speeds: Vec<f64> = (0..=78).map(|i| -10.0 + i as f64).collect();
    let report = lpv_check::run(
        &lpv,
        &speeds,
        &DoubletPlan {
            speeds: &crate::lpv_doublets::DOUBLET_SPEEDS_M_S,
            amplitude_deg: a,
            reported_amplitude_deg: (a != crate::lpv_doublets::REPORTED_AMPLITUDE_DEG)
                .then_some(crate::lpv_doublets::REPORTED_AMPLITUDE_DEG),
        },
    )?;
    let tol = Tolerances {
        trim_deg: args.trim_tolerance_deg,
        eigen: args.eigen_tolerance,
        doublet: args.doublet_tolerance,
    };
    print!("{}", crate::lpv_check_output::text(&report, &tol));
    if let Some(dir) = args.out.as_deref() {
        crate::lpv_check_output::write(&report, dir)?;
    }
    let failures = report.failures(&tol);
    if !failures.is_empty() {
        bail!("LPV check failed: {}", failures.join("; "));
    }
    Ok(())
}

/// Simulated seconds per wall second of the LPV plant with RK4 at its own step in the air (the
/// step the flight uses there), from its trim at grid node `node` with the trim controls held,
/// over `seconds` simulated; and that step (s).
pub fn real_time_factor(lpv: &LpvPlant, node: usize, seconds: f64) -> (f64, f64) {
    use sim::plant::Plant;
    let n = &lpv.model.nodes[node];
    let (mut x, controls) = lpv
        .trim_at(
            &sim::plant::Schedule {
                airspeed_m_s: n.airspeed_m_s,
                rotor_speed_rad_s: n.rotor_speed_rad_s,
            },
            EdgePolicy::Clamp,
        )
        .expect("a grid node lies on the grid");
    let env = Environment {
        rotor_speed_reference_rad_s: Some(n.rotor_speed_rad_s),
        ..Environment::free_air()
    };
    let mut rk = Rk4::new(lpv.state_len());
    let dt_s = lpv.step_s(&x, &env);
    let steps = (seconds / dt_s).round() as usize;
    let start = std::time::Instant::now();
    for _ in 0..steps {
        rk.step(lpv, &mut x, &controls, &env, dt_s);
    }
    (steps as f64 * dt_s / start.elapsed().as_secs_f64(), dt_s)
}

/// The LPV plant of an aircraft: from a model file (refused when it was built from another
/// aircraft file), or built on the default grid and cached for the next start.
pub fn plant_for(aircraft_name: &str, file: Option<&std::path::Path>) -> Result<LpvPlant> {
    let Some(f) = file else {
        return cached_model(aircraft_name);
    };
    let text = std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
    let model = LpvModel::from_json(&text).with_context(|| format!("{}", f.display()))?;
    let (aircraft, aircraft_text) = aircraft_and_text(aircraft_name)?;
    let expected = Provenance::new(&aircraft.name, &aircraft_text, "");
    if model.provenance.aircraft_hash != expected.aircraft_hash {
        bail!(
            "{} was built from aircraft file hash {} (\"{}\"), not from {aircraft_name} (hash {}): rebuild it with `lpv build`",
            f.display(),
            model.provenance.aircraft_hash,
            model.provenance.aircraft_name,
            expected.aircraft_hash
        );
    }
    Ok(LpvPlant::new(model, aircraft))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_model_file_built_from_another_aircraft_file_is_refused() {
        let plant = NonlinearPlant::new(Aircraft::default_aircraft());
        let grid = Grid::from_raw(&sim::grid::RawGrid {
            airspeed_m_s: vec![0.0, 10.0],
            rotor_speed_rpm: vec![318.0],
        })
        .unwrap();
        let model = LpvModel::build(
            &plant,
            &grid,
            Provenance::new("x3", "not the x3 file", "2026-01-01"),
            1,
            &|| {},
        )
        .unwrap();
        let path = std::env::temp_dir().join(format!("lpv-provenance-{}.json", std::process::id()));
        std::fs::write(&path, model.to_json(true).unwrap()).unwrap();
        let err = plant_for("x3", Some(&path)).unwrap_err().to_string();
        std::fs::remove_file(&path).unwrap();
        assert!(err.contains("rebuild it"), "{err}");
    }

    #[test]
    fn civil_dates_from_day_counts() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(19_723), (2024, 1, 1));
        assert_eq!(civil_from_days(19_782), (2024, 2, 29));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
    }
}
