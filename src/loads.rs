//! `compound-sitl loads`: the loads of every component for a frozen flight condition, averaged
//! over one rotor revolution after the blades and inflow have reached their periodic state.

use crate::aircraft_arg;
use crate::cli::LoadsArgs;
use anyhow::{Context, Result, bail};
use nalgebra::Vector3;
use serde_json::{Map, Value, json};
use sim::controls::Controls;
use sim::drivetrain::RAD_S_PER_RPM;
use sim::nonlinear::{NonlinearPlant, Report};
use sim::periodic::{self, PeriodicOptions};
use sim::plant::Environment;
use sim::rigid_body::{self, RigidBodyState, ned_from_body_euler};
use sim::trim::{self, TrimCondition};

fn check(name: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
    if !(v.is_finite() && (lo..=hi).contains(&v)) {
        bail!("--{name} = {v} is out of range: allowed {lo} to {hi}");
    }
    Ok(v)
}

pub fn run(args: &LoadsArgs) -> Result<()> {
    let aircraft = aircraft_arg::load(&args.aircraft.aircraft)?;
    let speed = check("speed", args.speed, -30.0, 120.0)?;
    let climb = check("climb-rate", args.climb_rate, -20.0, 20.0)?;
    let beta = check("sideslip-deg", args.sideslip_deg, -90.0, 90.0)?.to_radians();
    let altitude = check("altitude", args.altitude, -500.0, 8000.0)?;
    let pitch = check("pitch-deg", args.pitch_deg, -60.0, 60.0)?.to_radians();
    let roll = check("roll-deg", args.roll_deg, -80.0, 80.0)?.to_radians();
    let deg = |name: &str, v: f64| check(name, v, -90.0, 90.0).map(f64::to_radians);
    let controls = Controls {
        a1_rad: deg("a1-deg", args.a1_deg)?,
        b1_rad: deg("b1-deg", args.b1_deg)?,
        pd_rad: deg("pd-deg", args.pd_deg)?,
        theta0_rad: deg("theta0-deg", args.theta0_deg)?,
        pa_rad: deg("pa-deg", args.pa_deg)?,
        delta_r_rad: deg("delta-r-deg", args.delta_r_deg)?,
    };
    let controls = aircraft.actuators.clamp_command(&controls);
    let omega = crate::rotor_speed_arg::parse(args.rotor_speed_rpm)?
        .unwrap_or_else(|| aircraft.drivetrain.reference_rad_s(speed.abs()));
    let plant = NonlinearPlant::new(aircraft);
    let (controls, pitch, roll) = if args.trim {
        let cond = TrimCondition {
            airspeed_m_s: speed,
            climb_rate_m_s: climb,
            sideslip_rad: beta,
            altitude_m: altitude,
            rotor_speed_rad_s: Some(omega),
        };
        let t = trim::trim(&plant, &cond, None).context("trim")?;
        (t.controls, t.pitch_rad, t.roll_rad)
    } else {
        (controls, pitch, roll)
    };
    let env = Environment {
        origin_altitude_m: altitude,
        rotor_speed_reference_rad_s: Some(omega),
        ..Environment::free_air()
    };
    let att = ned_from_body_euler(roll, pitch, 0.0);
    let vel_ned = Vector3::new(speed * beta.cos(), speed * beta.sin(), -climb);
    let rate = |name: &str, v: f64| check(name, v, -200.0, 200.0).map(f64::to_radians);
    let rb = RigidBodyState {
        ned_from_body: att,
        vel_body: att.inverse_transform_vector(&vel_ned),
        omega_body: Vector3::new(
            rate("roll-rate-deg-s", args.roll_rate_deg_s)?,
            rate("pitch-rate-deg-s", args.pitch_rate_deg_s)?,
            rate("yaw-rate-deg-s", args.yaw_rate_deg_s)?,
        ),
        ..Default::default()
    };
    let x0 = plant.initial_state(&rb, &controls, &env);
    let sol = periodic::converge(
        &plant,
        &x0,
        &controls,
        &env,
        &PeriodicOptions::default(),
        true,
    );
    let report = Report::mean(&sol.reports);
    let shares = report.lift_shares();
    let mean = serde_json::to_value(&report)?;
    let d = &sol.mean_derivative;
    let accel = json!({
        "vel_dot_body_m_s2": &d[rigid_body::VELOCITY],
        "omega_dot_body_rad_s2": &d[rigid_body::RATES],
    });
    let out = json!({
        "aircraft": plant.aircraft.name,
        "condition": {
            "speed_m_s": speed, "climb_rate_m_s": climb, "sideslip_deg": args.sideslip_deg,
            "altitude_m": altitude, "body_rates_deg_s": [args.roll_rate_deg_s, args.pitch_rate_deg_s, args.yaw_rate_deg_s], "pitch_deg": pitch.to_degrees(), "roll_deg": roll.to_degrees(), "trimmed": args.trim,
            "rotor_speed_rpm": omega / RAD_S_PER_RPM,
            "controls_deg": Controls::NAMES.iter().zip(controls.to_array()).map(|(n, v)| (n.to_string(), json!(v.to_degrees()))).collect::<Map<_, _>>(),
        },
        "flap_repeat_error_rad": sol.flap_repeat_error_rad,
        "mean_over_revolution": mean,
        "lift_share": shares,
        "accelerations_with_gravity": accel,
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print_table(&out);
    }
    Ok(())
}

fn print_table(out: &Value) {
    let m = &out["mean_over_revolution"];
    let f = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
    let vec3 = |v: &Value| format!("{:>10.0} {:>10.0} {:>10.0}", f(&v[0]), f(&v[1]), f(&v[2]));
    println!(
        "{} — frozen condition, mean over one revolution",
        out["aircraft"].as_str().unwrap_or("")
    );
    println!("condition: {}", out["condition"]);
    println!(
        "\n{:<22} {:>10} {:>10} {:>10}   {:>10} {:>10} {:>10}",
        "component", "X N", "Y N", "Z N", "L N m", "M N m", "N N m"
    );
    let row = |name: &str, l: &Value| {
        println!(
            "{name:<22} {}   {}",
            vec3(&l["force_body_n"]),
            vec3(&l["moment_body_n_m"])
        )
    };
    for r in m["rotors"].as_array().into_iter().flatten() {
        let name = r["name"].as_str().unwrap_or("");
        row(&format!("rotor {name}"), &r["aero"]);
        row(&format!("rotor {name} blades"), &r["inertial"]);
    }
    for p in m["propellers"].as_array().into_iter().flatten() {
        row(
            &format!("propeller {}", p["name"].as_str().unwrap_or("")),
            &p["loads"],
        );
    }
    for s in m["surfaces"].as_array().into_iter().flatten() {
        row(s["name"].as_str().unwrap_or(""), &s["loads"]);
    }
    row("fuselage", &m["fuselage"]["loads"]);
    row("gear", &m["gear"]["loads"]);
    row("total (no gravity)", &m["total"]);
    println!();
    for r in m["rotors"].as_array().into_iter().flatten() {
        println!(
            "rotor {}: thrust {:.0} N, torque {:.0} N m, power {:.1} kW, CT {:.5}, mu {:.3}, flapping b0/b1c/b1s {:.2}/{:.2}/{:.2} deg",
            r["name"].as_str().unwrap_or(""),
            f(&r["thrust_n"]),
            f(&r["torque_n_m"]),
            f(&r["power_w"]) / 1e3,
            f(&r["thrust_coefficient"]),
            f(&r["advance_ratio"]),
            f(&r["flapping_rad"][0]).to_degrees(),
            f(&r["flapping_rad"][1]).to_degrees(),
            f(&r["flapping_rad"][2]).to_degrees()
        );
    }
    for p in m["propellers"].as_array().into_iter().flatten() {
        println!(
            "propeller {}: pitch {:.1} deg, thrust {:.0} N, power {:.1} kW",
            p["name"].as_str().unwrap_or(""),
            f(&p["pitch_rad"]).to_degrees(),
            f(&p["thrust_n"]),
            f(&p["power_w"]) / 1e3
        );
    }
    println!(
        "lift share: rotors {:.3}, surfaces {:.3}",
        f(&out["lift_share"]["rotors"]),
        f(&out["lift_share"]["surfaces"])
    );
    println!(
        "accelerations (gravity included): {}",
        out["accelerations_with_gravity"]
    );
}
