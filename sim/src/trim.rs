//! Trim: the controls and attitudes at which the aircraft, with its rotor in periodic steady
//! state, has zero mean body accelerations over a revolution.
//!
//! Unknowns: collective θ0, cyclics A1 and B1, differential propeller pitch Pd, pitch θ and
//! roll φ; equations: the six body accelerations u̇, v̇, ẇ, ṗ, q̇, ṙ averaged over one
//! revolution. The remaining controls — mean propeller pitch Pa and rudder δr, which a compound
//! has in excess of the six equations — are given by the caller. Newton iteration with a
//! forward-difference Jacobian; every residual evaluation re-converges blade flap and inflow
//! from the previous solution (warm start). A condition that cannot be trimmed within the
//! actuator limits is reported with the limiting control, never returned as a trim.

use crate::controls::Controls;
use crate::nonlinear::{NonlinearPlant, Report};
use crate::periodic::{self, PeriodicOptions};
use crate::plant::{Environment, Plant};
use crate::rigid_body::{RigidBodyState, ned_from_body_euler};
use nalgebra::{Matrix6, Vector3, Vector6};
use thiserror::Error;

/// A steady flight condition to trim for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimCondition {
    /// Horizontal airspeed along the heading (m/s), still air.
    pub airspeed_m_s: f64,
    /// Climb rate (m/s, positive up).
    pub climb_rate_m_s: f64,
    /// Geometric altitude (m).
    pub altitude_m: f64,
    /// Rotor speed (rad/s); `None` takes the governor's schedule at this airspeed.
    pub rotor_speed_rad_s: Option<f64>,
    /// Mean propeller pitch Pa (rad), held.
    pub pa_rad: f64,
    /// Rudder (rad), held.
    pub delta_r_rad: f64,
}

/// A trimmed flight condition.
#[derive(Debug, Clone)]
pub struct Trim {
    pub controls: Controls,
    pub pitch_rad: f64,
    pub roll_rad: f64,
    /// The converged plant state (rotor periodic, drivetrain balanced).
    pub state: Vec<f64>,
    /// Remaining mean accelerations u̇ v̇ ẇ (m/s²) and ṗ q̇ ṙ (rad/s²).
    pub residual: [f64; 6],
    pub iterations: usize,
    /// The environment the trim holds in (altitude, rotor-speed reference).
    pub environment: Environment,
}

impl Trim {
    /// Every component's contribution at the trimmed state.
    pub fn report(&self, plant: &NonlinearPlant) -> Report {
        let mut dx = vec![0.0; plant.state_len()];
        let mut r = Report::default();
        plant.evaluate(
            &self.state,
            &self.controls,
            &self.environment,
            &mut dx,
            Some(&mut r),
        );
        r
    }
}

/// Why a condition did not trim.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrimError {
    #[error("trim needs {control} = {value_deg:.2} deg, beyond its limit {limit_deg:.2} deg")]
    ControlLimit {
        control: &'static str,
        value_deg: f64,
        limit_deg: f64,
    },
    #[error("trim did not converge in {iterations} iterations (residual {residual:.3e})")]
    NotConverged { iterations: usize, residual: f64 },
    #[error("trim condition `{field}` = {value} is out of range: allowed {allowed}")]
    BadCondition {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
}

/// Residual tolerance: accelerations below this (m/s² and rad/s² alike).
pub const TOLERANCE: f64 = 1e-4;
const MAX_ITERATIONS: usize = 25;
const NAMES: [&str; 6] = ["theta0", "a1", "b1", "pd", "pitch", "roll"];

/// The state and environment of a frozen condition with the unknowns `z`.
fn setup(
    plant: &NonlinearPlant,
    cond: &TrimCondition,
    z: &Vector6<f64>,
    warm: Option<&[f64]>,
    env: &Environment,
) -> (Vec<f64>, Controls) {
    let controls = Controls {
        theta0_rad: z[0],
        a1_rad: z[1],
        b1_rad: z[2],
        pd_rad: z[3],
        pa_rad: cond.pa_rad,
        delta_r_rad: cond.delta_r_rad,
    };
    let att = ned_from_body_euler(z[5], z[4], 0.0);
    let vel_ned = Vector3::new(cond.airspeed_m_s, 0.0, -cond.climb_rate_m_s);
    let rb = RigidBodyState {
        ned_from_body: att,
        vel_body: att.inverse_transform_vector(&vel_ned),
        pos_ned: Vector3::new(0.0, 0.0, 0.0),
        ..Default::default()
    };
    let mut x = match warm {
        Some(w) => w.to_vec(),
        None => plant.initial_state(&rb, &controls, env),
    };
    plant.set_rigid_body(&mut x, &rb);
    (x, controls)
}

/// Mean body accelerations for the unknowns `z`; also returns the converged state.
fn residual(
    plant: &NonlinearPlant,
    cond: &TrimCondition,
    z: &Vector6<f64>,
    warm: Option<&[f64]>,
    env: &Environment,
) -> (Vector6<f64>, Vec<f64>) {
    let (x, controls) = setup(plant, cond, z, warm, env);
    let opts = PeriodicOptions {
        settle_revolutions: if warm.is_some() { 6 } else { 14 },
        ..Default::default()
    };
    let sol = periodic::converge(plant, &x, &controls, env, &opts, false);
    let d = &sol.mean_derivative;
    (
        Vector6::new(d[3], d[4], d[5], d[10], d[11], d[12]),
        sol.state,
    )
}

/// Trims `plant` for `cond`, starting from `guess` (θ0, A1, B1, Pd, θ, φ in rad) or a hover-like
/// default.
pub fn trim(
    plant: &NonlinearPlant,
    cond: &TrimCondition,
    guess: Option<[f64; 6]>,
) -> Result<Trim, TrimError> {
    let check = |field, v: f64, lo: f64, hi: f64, allowed| {
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Err(TrimError::BadCondition {
                field,
                value: v,
                allowed,
            })
        }
    };
    check(
        "airspeed_m_s",
        cond.airspeed_m_s,
        -30.0,
        120.0,
        "-30 to 120",
    )?;
    check(
        "climb_rate_m_s",
        cond.climb_rate_m_s,
        -20.0,
        20.0,
        "-20 to 20",
    )?;
    check(
        "altitude_m",
        cond.altitude_m,
        -500.0,
        8000.0,
        "-500 to 8000",
    )?;
    if let Some(w) = cond.rotor_speed_rad_s {
        check("rotor_speed_rad_s", w, 1.0, 300.0, "1 to 300")?;
    }
    let ac = &plant.aircraft;
    let omega = cond
        .rotor_speed_rad_s
        .unwrap_or_else(|| ac.drivetrain.reference_rad_s(cond.airspeed_m_s.abs()));
    let env = Environment {
        origin_altitude_m: cond.altitude_m,
        rotor_speed_reference_rad_s: Some(omega),
        ..Environment::free_air()
    };
    let theta0_mid = 0.5 * (ac.actuators.channels[3].min_rad + ac.actuators.channels[3].max_rad);
    let mut z = Vector6::from(guess.unwrap_or([theta0_mid, 0.0, 0.0, 0.0, 0.0, 0.0]));
    let (mut r, mut x) = residual(plant, cond, &z, None, &env);
    let steps = [1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4];
    for it in 0..MAX_ITERATIONS {
        if r.amax() < TOLERANCE {
            return finish(plant, cond, z, x, r, it, &env);
        }
        let mut jac = Matrix6::zeros();
        for j in 0..6 {
            let mut zp = z;
            zp[j] += steps[j];
            let (rp, _) = residual(plant, cond, &zp, Some(&x), &env);
            jac.set_column(j, &((rp - r) / steps[j]));
        }
        let dz = jac.lu().solve(&(-r)).ok_or(TrimError::NotConverged {
            iterations: it,
            residual: r.amax(),
        })?;
        // Limit each step to 5° per unknown: the Jacobian is only locally valid.
        let scale = (dz.amax() / 5f64.to_radians()).max(1.0);
        z += dz / scale;
        let out = residual(plant, cond, &z, Some(&x), &env);
        r = out.0;
        x = out.1;
    }
    if r.amax() < TOLERANCE {
        return finish(plant, cond, z, x, r, MAX_ITERATIONS, &env);
    }
    Err(TrimError::NotConverged {
        iterations: MAX_ITERATIONS,
        residual: r.amax(),
    })
}

fn finish(
    plant: &NonlinearPlant,
    cond: &TrimCondition,
    z: Vector6<f64>,
    mut x: Vec<f64>,
    r: Vector6<f64>,
    iterations: usize,
    env: &Environment,
) -> Result<Trim, TrimError> {
    let ch = &plant.aircraft.actuators.channels;
    // Unknown index → actuator channel (Controls::NAMES order: a1, b1, pd, theta0, pa, delta_r).
    for (zi, ci) in [(0usize, 3usize), (1, 0), (2, 1), (3, 2)] {
        let v = z[zi];
        let (lo, hi) = (ch[ci].min_rad, ch[ci].max_rad);
        if v < lo || v > hi {
            let limit = if v < lo { lo } else { hi };
            return Err(TrimError::ControlLimit {
                control: NAMES[zi],
                value_deg: v.to_degrees(),
                limit_deg: limit.to_degrees(),
            });
        }
    }
    let (_, controls) = setup(plant, cond, &z, Some(&x), env);
    for p in &plant.aircraft.propellers {
        let pitch = p.mixed_pitch_rad(controls.pa_rad, controls.pd_rad);
        if pitch < p.pitch_min_rad || pitch > p.pitch_max_rad {
            return Err(TrimError::ControlLimit {
                control: "propeller pitch",
                value_deg: pitch.to_degrees(),
                limit_deg: pitch.clamp(p.pitch_min_rad, p.pitch_max_rad).to_degrees(),
            });
        }
    }
    // Balance the drivetrain at this rotor speed and load.
    let mut dx = vec![0.0; x.len()];
    let mut report = Report::default();
    plant.evaluate(&x, &controls, env, &mut dx, Some(&mut report));
    let omega = plant.drivetrain_state(&x).rotor_speed_rad_s;
    let balanced = plant
        .aircraft
        .drivetrain
        .trimmed_state(omega, report.drivetrain.load_torque_n_m);
    plant.set_drivetrain_state(&mut x, &balanced);
    Ok(Trim {
        controls,
        pitch_rad: z[4],
        roll_rad: z[5],
        state: x,
        residual: [r[0], r[1], r[2], r[3], r[4], r[5]],
        iterations,
        environment: *env,
    })
}
