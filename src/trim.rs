//! `compound-sitl trim`: one trimmed flight condition or a sweep over speed, as a table, JSON or
//! CSV (units in every column), with the paper's Fig. 3 (controls, attitudes, lift shares and
//! power against speed) written as PNG and SVG for sweeps.

use crate::cli::TrimArgs;
use crate::plot::{Panel, PanelKind, Series};
use crate::{aircraft_arg, progress, sweep_arg};
use anyhow::{Context, Result, bail};
use serde::Serialize;
use sim::drivetrain::RAD_S_PER_RPM;
use sim::nonlinear::NonlinearPlant;
use sim::trim::{self, Trim, TrimCondition};
use std::path::{Path, PathBuf};

/// One row of the output: a trimmed condition or the reason it did not trim.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub airspeed_m_s: f64,
    pub rotor_speed_rpm: f64,
    pub theta0_deg: f64,
    pub a1_deg: f64,
    pub b1_deg: f64,
    pub pd_deg: f64,
    pub pa_deg: f64,
    pub delta_r_deg: f64,
    pub pitch_deg: f64,
    pub roll_deg: f64,
    /// Blade pitch of each propeller (deg), in file order.
    pub propeller_pitch_deg: Vec<f64>,
    pub rotor_thrust_n: f64,
    pub rotor_lift_share: f64,
    pub surface_lift_share: f64,
    pub rotor_power_kw: f64,
    pub propeller_power_kw: f64,
    pub shaft_power_kw: f64,
    pub residual_max: f64,
    pub iterations: usize,
    /// Why the condition did not trim (the other fields are then NaN).
    pub error: Option<String>,
}

impl Row {
    fn from_trim(plant: &NonlinearPlant, t: &Trim) -> Self {
        let r = t.mean_report(plant);
        let c = &t.controls;
        let shares = r.lift_shares();
        let rotor_power: f64 = r.rotors.iter().map(|x| x.power_w).sum();
        let prop_power: f64 = r.propellers.iter().map(|x| x.power_w).sum();
        Self {
            airspeed_m_s: t.condition.airspeed_m_s,
            rotor_speed_rpm: r.drivetrain.rotor_speed_rad_s / RAD_S_PER_RPM,
            theta0_deg: c.theta0_rad.to_degrees(),
            a1_deg: c.a1_rad.to_degrees(),
            b1_deg: c.b1_rad.to_degrees(),
            pd_deg: c.pd_rad.to_degrees(),
            pa_deg: c.pa_rad.to_degrees(),
            delta_r_deg: c.delta_r_rad.to_degrees(),
            pitch_deg: t.pitch_rad.to_degrees(),
            roll_deg: t.roll_rad.to_degrees(),
            propeller_pitch_deg: r
                .propellers
                .iter()
                .map(|p| p.pitch_rad.to_degrees())
                .collect(),
            rotor_thrust_n: r.rotors.iter().map(|x| x.thrust_n).sum(),
            rotor_lift_share: shares.rotors,
            surface_lift_share: shares.surfaces,
            rotor_power_kw: rotor_power / 1e3,
            propeller_power_kw: prop_power / 1e3,
            shaft_power_kw: r.shaft_power_w() / 1e3,
            residual_max: t.residual.iter().fold(0.0, |m, x| m.max(x.abs())),
            iterations: t.iterations,
            error: None,
        }
    }

    fn failed(plant: &NonlinearPlant, cond: &TrimCondition, why: String) -> Self {
        let nan = f64::NAN;
        let omega = cond.rotor_speed_rad_s.unwrap_or_else(|| {
            plant
                .aircraft
                .drivetrain
                .reference_rad_s(cond.airspeed_m_s.abs())
        });
        Self {
            airspeed_m_s: cond.airspeed_m_s,
            rotor_speed_rpm: omega / RAD_S_PER_RPM,
            theta0_deg: nan,
            a1_deg: nan,
            b1_deg: nan,
            pd_deg: nan,
            pa_deg: nan,
            delta_r_deg: nan,
            pitch_deg: nan,
            roll_deg: nan,
            propeller_pitch_deg: vec![nan; plant.aircraft.propellers.len()],
            rotor_thrust_n: nan,
            rotor_lift_share: nan,
            surface_lift_share: nan,
            rotor_power_kw: nan,
            propeller_power_kw: nan,
            shaft_power_kw: nan,
            residual_max: nan,
            iterations: 0,
            error: Some(why),
        }
    }
}

/// Trims every speed of `speeds` (in parallel on the machine's cores), with a progress bar.
pub fn rows(plant: &NonlinearPlant, conditions: &[TrimCondition]) -> Vec<Row> {
    let pb = progress::bar(conditions.len(), "trim");
    let threads = sim::parallel::available_threads();
    let results = trim::sweep_parallel(plant, conditions, threads, &|| pb.inc(1));
    pb.finish_and_clear();
    results
        .iter()
        .zip(conditions)
        .map(|(r, c)| match r {
            Ok(t) => Row::from_trim(plant, t),
            Err(e) => Row::failed(plant, c, e.to_string()),
        })
        .collect()
}

pub fn run(args: &TrimArgs) -> Result<()> {
    let plant = NonlinearPlant::new(aircraft_arg::load(&args.aircraft.aircraft)?);
    let speeds = match &args.sweep {
        Some(s) => sweep_arg::parse("sweep", s, -30.0, 120.0)?,
        None => vec![args.speed],
    };
    let omega = crate::rotor_speed_arg::parse(args.rotor_speed_rpm)?;
    let conditions: Vec<TrimCondition> = speeds
        .iter()
        .map(|&v| TrimCondition {
            airspeed_m_s: v,
            climb_rate_m_s: args.climb_rate,
            sideslip_rad: args.sideslip_deg.to_radians(),
            altitude_m: args.altitude,
            rotor_speed_rad_s: omega,
        })
        .collect();
    let rows = rows(&plant, &conditions);
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let csv_path = dir.join("trim.csv");
        write_csv(&csv_path, &plant, &rows)?;
        eprintln!("wrote {}", csv_path.display());
        if rows.len() > 1 {
            for p in write_figure(&dir.join("trim_sweep"), &plant, &rows)? {
                eprintln!("wrote {}", p.display());
            }
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        print_table(&plant, &rows);
    }
    let failed = rows.iter().filter(|r| r.error.is_some()).count();
    if failed > 0 {
        bail!("{failed} of {} conditions did not trim", rows.len());
    }
    Ok(())
}

/// Writes the rows as CSV, one column per quantity with its unit.
pub fn write_csv(path: &Path, plant: &NonlinearPlant, rows: &[Row]) -> Result<()> {
    type Column = (&'static str, fn(&Row) -> f64);
    const BEFORE: [Column; 10] = [
        ("airspeed_m_s", |r| r.airspeed_m_s),
        ("rotor_speed_rpm", |r| r.rotor_speed_rpm),
        ("theta0_deg", |r| r.theta0_deg),
        ("a1_deg", |r| r.a1_deg),
        ("b1_deg", |r| r.b1_deg),
        ("pd_deg", |r| r.pd_deg),
        ("pa_deg", |r| r.pa_deg),
        ("delta_r_deg", |r| r.delta_r_deg),
        ("pitch_deg", |r| r.pitch_deg),
        ("roll_deg", |r| r.roll_deg),
    ];
    const AFTER: [Column; 8] = [
        ("rotor_thrust_n", |r| r.rotor_thrust_n),
        ("rotor_lift_share", |r| r.rotor_lift_share),
        ("surface_lift_share", |r| r.surface_lift_share),
        ("rotor_power_kw", |r| r.rotor_power_kw),
        ("propeller_power_kw", |r| r.propeller_power_kw),
        ("shaft_power_kw", |r| r.shaft_power_kw),
        ("residual_max", |r| r.residual_max),
        ("iterations", |r| r.iterations as f64),
    ];
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
    let props = plant
        .aircraft
        .propellers
        .iter()
        .map(|p| format!("propeller_{}_pitch_deg", p.name));
    let header: Vec<String> = BEFORE
        .iter()
        .map(|c| c.0.to_string())
        .chain(props)
        .chain(AFTER.iter().map(|c| c.0.to_string()))
        .chain(["error".to_string()])
        .collect();
    w.write_record(&header)?;
    for r in rows {
        let rec: Vec<String> = BEFORE
            .iter()
            .map(|c| c.1(r).to_string())
            .chain(r.propeller_pitch_deg.iter().map(|v| v.to_string()))
            .chain(AFTER.iter().map(|c| c.1(r).to_string()))
            .chain([r.error.clone().unwrap_or_default()])
            .collect();
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}

fn print_table(plant: &NonlinearPlant, rows: &[Row]) {
    println!(
        "{} — trim (angles in deg, power in kW)",
        plant.aircraft.name
    );
    let props: String = plant
        .aircraft
        .propellers
        .iter()
        .map(|p| format!(" {:>7}", format!("P_{}", &p.name[..p.name.len().min(5)])))
        .collect();
    println!(
        "{:>6} {:>5} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}{props} {:>6} {:>6} {:>7} {:>7}",
        "V m/s",
        "rpm",
        "θ0",
        "A1",
        "B1",
        "Pd",
        "Pa",
        "δr",
        "θ",
        "φ",
        "rotorL",
        "surfL",
        "P rotor",
        "P total"
    );
    for r in rows {
        if let Some(e) = &r.error {
            println!(
                "{:>6.1} {:>5.0}  did not trim: {e}",
                r.airspeed_m_s, r.rotor_speed_rpm
            );
            continue;
        }
        let props: String = r
            .propeller_pitch_deg
            .iter()
            .map(|p| format!(" {p:>7.2}"))
            .collect();
        println!(
            "{:>6.1} {:>5.0} {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>6.2}{props} {:>6.3} {:>6.3} {:>7.0} {:>7.0}",
            r.airspeed_m_s,
            r.rotor_speed_rpm,
            r.theta0_deg,
            r.a1_deg,
            r.b1_deg,
            r.pd_deg,
            r.pa_deg,
            r.delta_r_deg,
            r.pitch_deg,
            r.roll_deg,
            r.rotor_lift_share,
            r.surface_lift_share,
            r.rotor_power_kw,
            r.shaft_power_kw
        );
    }
}

/// The paper's Fig. 3 and more: attitudes and rotor controls, propeller controls, lift shares
/// and power against airspeed.
pub fn write_figure(stem: &Path, plant: &NonlinearPlant, rows: &[Row]) -> Result<Vec<PathBuf>> {
    let v: Vec<f64> = rows.iter().map(|r| r.airspeed_m_s).collect();
    let series = |label: &str, f: &dyn Fn(&Row) -> f64| Series {
        label: label.to_string(),
        x: v.clone(),
        y: rows.iter().map(f).collect(),
    };
    let panel = |title: &str, y_label: &str, series: Vec<Series>| Panel {
        title: title.to_string(),
        x_label: "airspeed (m/s)".to_string(),
        y_label: y_label.to_string(),
        series,
        kind: PanelKind::Lines,
    };
    let mut props = vec![
        series("Pa", &|r| r.pa_deg),
        series("Pd", &|r| r.pd_deg),
        series("rudder", &|r| r.delta_r_deg),
    ];
    for (i, p) in plant.aircraft.propellers.iter().enumerate() {
        props.push(series(
            &format!("{} propeller pitch", p.name),
            &|r: &Row| r.propeller_pitch_deg.get(i).copied().unwrap_or(f64::NAN),
        ));
    }
    let panels = [
        panel(
            "pitch attitude, collective and cyclic",
            "angle (deg)",
            vec![
                series("pitch θ", &|r| r.pitch_deg),
                series("roll φ", &|r| r.roll_deg),
                series("collective θ0", &|r| r.theta0_deg),
                series("lateral cyclic A1", &|r| r.a1_deg),
                series("longitudinal cyclic B1", &|r| r.b1_deg),
            ],
        ),
        panel("propellers and rudder", "angle (deg)", props),
        panel(
            "share of the lift",
            "fraction of the vertical force",
            vec![
                series("rotor", &|r| r.rotor_lift_share),
                series("lifting surfaces", &|r| r.surface_lift_share),
            ],
        ),
        panel(
            "power",
            "shaft power (kW)",
            vec![
                series("main rotor", &|r| r.rotor_power_kw),
                series("propellers", &|r| r.propeller_power_kw),
                series("total", &|r| r.shaft_power_kw),
            ],
        ),
        panel(
            "rotor speed",
            "rotor speed (rpm)",
            vec![series("rotor speed", &|r| r.rotor_speed_rpm)],
        ),
    ];
    crate::plot::write_figure(
        stem,
        &format!("{} — trim over airspeed", plant.aircraft.name),
        &panels,
        2,
    )
}
