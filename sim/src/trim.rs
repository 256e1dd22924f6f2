//! Trim: the controls and attitudes at which the aircraft, with its rotor in periodic steady
//! state, has zero mean body accelerations over a revolution.
//!
//! Six equations — the body accelerations u̇, v̇, ẇ, ṗ, q̇, ṙ averaged over one revolution — and
//! more than six ways to meet them: a compound has six controls (A1, B1, Pd, θ0, Pa, δr) and two
//! free attitudes (φ, θ). The redundancy is resolved as the paper's control scheme does, by
//! schedules over airspeed declared in the aircraft file (`[trim]`):
//!
//! - **pitch attitude** follows `pitch_deg(V)` when the file gives one (compound helicopters:
//!   forward force is then balanced by the mean propeller pitch Pa, an unknown); without a
//!   schedule θ is an unknown and Pa is held at 0 (conventional helicopters, whose Pa does
//!   nothing);
//! - **yaw** is one command c (rad) shared by the differential propeller pitch and the rudder,
//!   Pd = k_pd(V)·c and δr = k_r(V)·c, with the two non-dimensional factors in [0, 1] the paper
//!   schedules on speed (Pd in hover, the rudder at speed).
//!
//! Unknowns: θ0, A1, B1, c, φ and either Pa (scheduled pitch) or θ. Quasi-Newton iteration
//! with a backtracking line search: a forward-difference Jacobian (its columns settled for
//! fewer revolutions than a residual: it only steers the steps) carried between iterations by
//! Broyden's rank-one updates while each step at least halves the residual, taken afresh after
//! one that does not or after a carried one that gives no descent. Every residual re-converges
//! blade flap and inflow from the last solution (warm start); a sweep starts each condition
//! from the previous trim ([`trim_from`]): its unknowns, its periodic rotor state and its
//! Jacobian. Convergence is judged on the residual alone ([`TOLERANCE`]), however the
//! Jacobian was had. A condition
//! that cannot be trimmed within the actuator, propeller-pitch or power limits is reported with
//! the limiting quantity, never returned as a trim.

use crate::controls::Controls;
use crate::nonlinear::{NonlinearPlant, Report};
use crate::periodic::{self, PeriodicOptions};
use crate::plant::{Environment, Plant};
use crate::propeller::zero_thrust_pa_rad;
use crate::rigid_body::{self, RigidBodyState, ned_from_body_euler};
use crate::table::Table1;
use crate::validate::{self, ConfigError};
use nalgebra::{Matrix6, Vector3, Vector6};
use serde::Deserialize;
use thiserror::Error;

/// The `[trim]` section of an aircraft file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTrimSchedule {
    /// Breakpoints (m/s).
    pub schedule_airspeed_m_s: Vec<f64>,
    /// Pitch attitude at each breakpoint (deg); absent: pitch is trimmed, Pa held at 0.
    #[serde(default)]
    pub pitch_deg: Option<Vec<f64>>,
    /// Share of the yaw command given to Pd at each breakpoint (0…1).
    pub yaw_pd_factor: Vec<f64>,
    /// Share of the yaw command given to the rudder at each breakpoint (0…1).
    pub yaw_rudder_factor: Vec<f64>,
}

/// Validated trim schedules over airspeed (clamped outside the breakpoints).
#[derive(Debug, Clone)]
pub struct TrimSchedule {
    /// Pitch attitude (rad) against airspeed, if scheduled.
    pub pitch_rad: Option<Table1>,
    pub yaw_pd_factor: Table1,
    pub yaw_rudder_factor: Table1,
}

impl Default for TrimSchedule {
    /// Conventional: pitch trimmed, yaw by Pd alone.
    fn default() -> Self {
        let constant = |v: f64| {
            Table1::new("trim", vec![0.0, 1.0], vec![v, v]).expect("a constant table is valid")
        };
        Self {
            pitch_rad: None,
            yaw_pd_factor: constant(1.0),
            yaw_rudder_factor: constant(0.0),
        }
    }
}

impl TrimSchedule {
    pub fn from_raw(section: &str, raw: &RawTrimSchedule) -> Result<Self, ConfigError> {
        let k = |n: &str| validate::key(section, n);
        let x = raw.schedule_airspeed_m_s.clone();
        validate::all_in_range(&k("schedule_airspeed_m_s"), &x, -50.0, 150.0)?;
        let pitch_rad = match &raw.pitch_deg {
            Some(p) => {
                validate::all_in_range(&k("pitch_deg"), p, -30.0, 30.0)?;
                Some(Table1::new(
                    &k("pitch_deg"),
                    x.clone(),
                    p.iter().map(|d| d.to_radians()).collect(),
                )?)
            }
            None => None,
        };
        validate::all_in_range(&k("yaw_pd_factor"), &raw.yaw_pd_factor, 0.0, 1.0)?;
        validate::all_in_range(&k("yaw_rudder_factor"), &raw.yaw_rudder_factor, 0.0, 1.0)?;
        for (i, (a, b)) in raw
            .yaw_pd_factor
            .iter()
            .zip(&raw.yaw_rudder_factor)
            .enumerate()
        {
            if a + b <= 0.0 {
                return Err(ConfigError::invalid(
                    format!("{section}.yaw_pd_factor[{i}]"),
                    "Pd and rudder factors are both 0: nothing controls yaw",
                ));
            }
        }
        Ok(Self {
            pitch_rad,
            yaw_pd_factor: Table1::new(&k("yaw_pd_factor"), x.clone(), raw.yaw_pd_factor.clone())?,
            yaw_rudder_factor: Table1::new(
                &k("yaw_rudder_factor"),
                x,
                raw.yaw_rudder_factor.clone(),
            )?,
        })
    }
}

/// A steady flight condition to trim for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimCondition {
    /// Airspeed (m/s), still air; negative flies backwards.
    pub airspeed_m_s: f64,
    /// Climb rate (m/s, positive up).
    pub climb_rate_m_s: f64,
    /// Sideslip of the flight path from the heading (rad, positive: air from the right).
    pub sideslip_rad: f64,
    /// Geometric altitude (m).
    pub altitude_m: f64,
    /// Rotor speed (rad/s); `None` takes the governor's schedule at this airspeed.
    pub rotor_speed_rad_s: Option<f64>,
}

impl TrimCondition {
    /// Level flight at sea level on the rotor-speed schedule.
    pub fn level(airspeed_m_s: f64) -> Self {
        Self {
            airspeed_m_s,
            climb_rate_m_s: 0.0,
            sideslip_rad: 0.0,
            altitude_m: 0.0,
            rotor_speed_rad_s: None,
        }
    }

    /// Level flight at sea level with the rotor speed held at `rotor_speed_rad_s` (a grid
    /// point (V, Ω)).
    pub fn level_at(airspeed_m_s: f64, rotor_speed_rad_s: f64) -> Self {
        Self {
            rotor_speed_rad_s: Some(rotor_speed_rad_s),
            ..Self::level(airspeed_m_s)
        }
    }
}

/// A trimmed flight condition.
#[derive(Debug, Clone)]
pub struct Trim {
    pub condition: TrimCondition,
    pub controls: Controls,
    pub pitch_rad: f64,
    pub roll_rad: f64,
    /// The shared yaw command c (rad): Pd = k_pd·c, δr = k_r·c.
    pub yaw_command_rad: f64,
    /// The converged plant state (rotor periodic, drivetrain balanced).
    pub state: Vec<f64>,
    /// Remaining mean accelerations u̇ v̇ ẇ (m/s²) and ṗ q̇ ṙ (rad/s²).
    pub residual: [f64; 6],
    pub iterations: usize,
    /// ∂(residual)/∂(unknowns) near the trim: rows u̇ v̇ ẇ (m/s² per rad) and ṗ q̇ ṙ (rad/s² per
    /// rad), columns in the order of [`TrimUnknowns`]' vector. A forward difference, or its
    /// Broyden updates along the last steps: the first Jacobian of a neighbouring trim.
    pub jacobian: Matrix6<f64>,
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

    /// Every component's contribution averaged over one revolution at the trimmed state.
    pub fn mean_report(&self, plant: &NonlinearPlant) -> Report {
        let opts = PeriodicOptions {
            settle_revolutions: 0,
            ..Default::default()
        };
        let sol = periodic::converge(
            plant,
            &self.state,
            &self.controls,
            &self.environment,
            &opts,
            true,
        );
        Report::mean(&sol.reports)
    }

    /// The unknowns of this trim, to warm-start a neighbouring one.
    pub fn unknowns(&self, plant: &NonlinearPlant) -> TrimUnknowns {
        let scheduled = plant.aircraft.trim.pitch_rad.is_some();
        TrimUnknowns {
            theta0_rad: self.controls.theta0_rad,
            a1_rad: self.controls.a1_rad,
            b1_rad: self.controls.b1_rad,
            yaw_command_rad: self.yaw_command_rad,
            free_rad: if scheduled {
                self.controls.pa_rad
            } else {
                self.pitch_rad
            },
            roll_rad: self.roll_rad,
        }
    }
}

/// The six unknowns of the Newton iteration (its vector: `Vector6`, in the order of
/// `TrimUnknowns::entries`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrimUnknowns {
    /// Collective θ0 (rad).
    pub theta0_rad: f64,
    /// Lateral cyclic A1 (rad).
    pub a1_rad: f64,
    /// Longitudinal cyclic B1 (rad).
    pub b1_rad: f64,
    /// The shared yaw command c (rad): Pd = k_pd·c, δr = k_r·c.
    pub yaw_command_rad: f64,
    /// The mean propeller pitch Pa when the pitch attitude is scheduled, else the pitch
    /// attitude θ (rad).
    pub free_rad: f64,
    /// Roll attitude φ (rad).
    pub roll_rad: f64,
}

impl TrimUnknowns {
    /// The unknowns in the order of the iteration's vector: the one place that order is written.
    fn entries(&mut self) -> [&mut f64; 6] {
        [
            &mut self.theta0_rad,
            &mut self.a1_rad,
            &mut self.b1_rad,
            &mut self.yaw_command_rad,
            &mut self.free_rad,
            &mut self.roll_rad,
        ]
    }
}

impl From<Vector6<f64>> for TrimUnknowns {
    fn from(z: Vector6<f64>) -> Self {
        let mut u = Self::default();
        for (entry, v) in u.entries().into_iter().zip(z.iter()) {
            *entry = *v;
        }
        u
    }
}

impl From<TrimUnknowns> for Vector6<f64> {
    fn from(mut u: TrimUnknowns) -> Self {
        Vector6::from_iterator(u.entries().map(|entry| *entry))
    }
}

/// Why a condition did not trim.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrimError {
    #[error("trim needs {control} = {value_deg:.2} deg, beyond its limit {limit_deg:.2} deg")]
    ControlLimit {
        control: String,
        value_deg: f64,
        limit_deg: f64,
    },
    #[error("trim needs {required_kw:.0} kW, beyond the power limit {limit_kw:.0} kW")]
    PowerLimit { required_kw: f64, limit_kw: f64 },
    #[error(
        "trim did not converge in {iterations} iterations (largest mean acceleration {residual:.3e})"
    )]
    NotConverged { iterations: usize, residual: f64 },
    #[error("trim condition `{field}` = {value} is out of range: allowed {allowed}")]
    BadCondition {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
}

/// Residual tolerance: every mean acceleration below this (m/s² and rad/s² alike).
pub const TOLERANCE: f64 = 1e-4;
const MAX_ITERATIONS: usize = 30;
/// Forward-difference step of every unknown (rad).
const JACOBIAN_STEP_RAD: f64 = 1e-4;
/// Revolutions settled before the averaging one in every forward-difference column (from the
/// current periodic state): a column's mean accelerations are then within about 0.6 % of their
/// settled change (a 1e-4 rad collective step at 30 m/s, the slowest-settling case measured;
/// 3 % after one revolution, 1e-4 after six), ample for the Jacobian of a Newton step.
const JACOBIAN_SETTLE_REVOLUTIONS: usize = 2;
/// Largest Newton step of any unknown (rad): the Jacobian is only locally valid.
const MAX_STEP_RAD: f64 = 0.0873;
/// A step with a carried (Broyden) Jacobian must bring the residual norm below this fraction
/// of its last value, else the next iteration takes a fresh forward difference.
const BROYDEN_MIN_REDUCTION: f64 = 0.5;

/// Maps the unknowns to controls and attitudes.
struct Unknowns<'a> {
    plant: &'a NonlinearPlant,
    cond: &'a TrimCondition,
}

impl Unknowns<'_> {
    /// (controls, pitch, roll) for unknowns `z`.
    fn decode(&self, z: &Vector6<f64>) -> (Controls, f64, f64) {
        let s = &self.plant.aircraft.trim;
        let v = self.cond.airspeed_m_s;
        let z = TrimUnknowns::from(*z);
        let yaw = z.yaw_command_rad;
        let (pa, pitch) = match &s.pitch_rad {
            Some(p) => (z.free_rad, p.at(v)),
            None => (0.0, z.free_rad),
        };
        let controls = Controls {
            theta0_rad: z.theta0_rad,
            a1_rad: z.a1_rad,
            b1_rad: z.b1_rad,
            pd_rad: s.yaw_pd_factor.at(v) * yaw,
            pa_rad: pa,
            delta_r_rad: s.yaw_rudder_factor.at(v) * yaw,
        };
        (controls, pitch, z.roll_rad)
    }

    /// The plant state for unknowns `z`, from `warm` when given.
    fn state(
        &self,
        z: &Vector6<f64>,
        warm: Option<&[f64]>,
        env: &Environment,
    ) -> (Vec<f64>, Controls) {
        let (controls, pitch, roll) = self.decode(z);
        let c = self.cond;
        let att = ned_from_body_euler(roll, pitch, 0.0);
        let (sb, cb) = c.sideslip_rad.sin_cos();
        let vel_ned = Vector3::new(c.airspeed_m_s * cb, c.airspeed_m_s * sb, -c.climb_rate_m_s);
        let rb = RigidBodyState {
            ned_from_body: att,
            vel_body: att.inverse_transform_vector(&vel_ned),
            ..Default::default()
        };
        let mut x = match warm {
            Some(w) => w.to_vec(),
            None => self.plant.initial_state(&rb, &controls, env),
        };
        self.plant.set_rigid_body(&mut x, &rb);
        (x, controls)
    }

    /// Mean body accelerations for `z`, and the converged state: from `warm` (settling 6
    /// revolutions) or cold (14).
    fn residual(
        &self,
        z: &Vector6<f64>,
        warm: Option<&[f64]>,
        env: &Environment,
    ) -> (Vector6<f64>, Vec<f64>) {
        self.residual_settled(z, warm, env, if warm.is_some() { 6 } else { 14 })
    }

    /// Forward-difference Jacobian ∂r/∂z at `z` (residual `r`, periodic state `x`).
    fn jacobian(
        &self,
        z: &Vector6<f64>,
        r: &Vector6<f64>,
        x: &[f64],
        env: &Environment,
    ) -> Matrix6<f64> {
        let mut jac = Matrix6::zeros();
        for j in 0..6 {
            let mut zp = *z;
            zp[j] += JACOBIAN_STEP_RAD;
            let (rp, _) = self.residual_settled(&zp, Some(x), env, JACOBIAN_SETTLE_REVOLUTIONS);
            jac.set_column(j, &((rp - r) / JACOBIAN_STEP_RAD));
        }
        jac
    }

    /// As [`Self::residual`] with `settle` revolutions before the averaging one.
    fn residual_settled(
        &self,
        z: &Vector6<f64>,
        warm: Option<&[f64]>,
        env: &Environment,
        settle: usize,
    ) -> (Vector6<f64>, Vec<f64>) {
        let (x, controls) = self.state(z, warm, env);
        let opts = PeriodicOptions {
            settle_revolutions: settle,
            ..Default::default()
        };
        let sol = periodic::converge(self.plant, &x, &controls, env, &opts, false);
        let d = &sol.mean_derivative;
        let accelerations = d[rigid_body::VELOCITY].iter().chain(&d[rigid_body::RATES]);
        (Vector6::from_iterator(accelerations.copied()), sol.state)
    }
}

/// Trims `plant` for `cond`, starting from `guess` (the unknowns of a neighbouring trim, see
/// [`Trim::unknowns`]) or a hover-like default, with the rotor started cold.
pub fn trim(
    plant: &NonlinearPlant,
    cond: &TrimCondition,
    guess: Option<TrimUnknowns>,
) -> Result<Trim, TrimError> {
    solve(plant, cond, guess, None)
}

/// Trims `plant` for `cond` starting from a neighbouring trim: from `guess` (or the
/// neighbour's unknowns), with the rotor warm-started from the neighbour's periodic state and
/// the neighbour's Jacobian as the first one (see the module documentation).
pub fn trim_from(
    plant: &NonlinearPlant,
    cond: &TrimCondition,
    neighbour: &Trim,
    guess: Option<TrimUnknowns>,
) -> Result<Trim, TrimError> {
    let guess = guess.unwrap_or_else(|| neighbour.unknowns(plant));
    solve(plant, cond, Some(guess), Some(neighbour))
}

fn solve(
    plant: &NonlinearPlant,
    cond: &TrimCondition,
    guess: Option<TrimUnknowns>,
    neighbour: Option<&Trim>,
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
    check("sideslip_rad", cond.sideslip_rad, -1.6, 1.6, "-1.6 to 1.6")?;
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
    let u = Unknowns { plant, cond };
    let theta0 = &ac.actuators.channels[Controls::THETA0];
    let mut z = Vector6::from(guess.unwrap_or(TrimUnknowns {
        theta0_rad: 0.5 * (theta0.min_rad + theta0.max_rad),
        a1_rad: 0.0,
        b1_rad: 0.0,
        yaw_command_rad: 0.0,
        free_rad: match ac.trim.pitch_rad {
            // A cold start at the propellers' zero-thrust pitch: from Pa = 0 at high speed
            // their sections sit past negative stall, where the thrust falls as the pitch
            // rises, and Newton walked the wrong way (above 65 m/s it did not converge).
            Some(_) => zero_thrust_pa_rad(&ac.propellers, cond.airspeed_m_s, omega),
            None => 0.0,
        },
        roll_rad: 0.0,
    }));
    // The neighbour's rotor, at this condition's rotor speed (the first revolution's
    // drivetrain balance sets the engine to the load).
    let warm = neighbour.map(|n| {
        let mut x = n.state.clone();
        plant.set_drivetrain_state(&mut x, &ac.drivetrain.trimmed_state(omega, 0.0));
        x
    });
    let (mut r, mut x) = u.residual(&z, warm.as_deref(), &env);
    // The Jacobian ∂r/∂z: a forward difference at the current unknowns (`fresh`), or carried
    // from the neighbour or the last iteration by Broyden updates.
    let mut jac = neighbour.map(|n| n.jacobian);
    // The latest estimate, kept for the trim even where the next iteration would refresh it.
    let mut estimate = jac;
    let mut fresh = false;
    let mut iterations = 0;
    while r.amax() >= TOLERANCE {
        if iterations == MAX_ITERATIONS {
            return Err(TrimError::NotConverged {
                iterations,
                residual: r.amax(),
            });
        }
        let j = match jac {
            Some(j) => j,
            None => {
                fresh = true;
                u.jacobian(&z, &r, &x, &env)
            }
        };
        let Some(dz) = j.lu().solve(&(-r)) else {
            if fresh {
                return Err(TrimError::NotConverged {
                    iterations,
                    residual: r.amax(),
                });
            }
            jac = None;
            continue;
        };
        let dz = dz / (dz.amax() / MAX_STEP_RAD).max(1.0);
        // Backtracking: halve the step until the residual falls (the loads are strongly
        // nonlinear where the rotor wake sweeps over the tail in transition).
        let mut alpha = 1.0;
        let (zt, rt, xt) = loop {
            let zt = z + dz * alpha;
            let (rt, xt) = u.residual(&zt, Some(&x), &env);
            if rt.norm() < r.norm() || alpha < 1.0 / 32.0 {
                break (zt, rt, xt);
            }
            if !fresh {
                // A carried Jacobian that does not give a descent direction: take a fresh one
                // here rather than backtracking along it.
                break (z, r, x.clone());
            }
            alpha *= 0.5;
        };
        iterations += 1;
        if zt == z {
            jac = None;
            continue;
        }
        // Broyden's rank-one update along the step taken; a step that did not at least
        // halve the residual takes a fresh Jacobian at the next iteration.
        let s = zt - z;
        let updated = j + (rt - r - j * s) * s.transpose() / s.norm_squared();
        jac = (rt.norm() < BROYDEN_MIN_REDUCTION * r.norm()).then_some(updated);
        estimate = Some(updated);
        fresh = false;
        (z, r, x) = (zt, rt, xt);
    }
    let jacobian = match estimate {
        Some(j) => j,
        None => u.jacobian(&z, &r, &x, &env),
    };
    finish(&u, z, x, r, iterations, jacobian, env)
}

fn finish(
    u: &Unknowns,
    z: Vector6<f64>,
    mut x: Vec<f64>,
    r: Vector6<f64>,
    iterations: usize,
    jacobian: Matrix6<f64>,
    env: Environment,
) -> Result<Trim, TrimError> {
    let plant = u.plant;
    let (controls, pitch, roll) = u.decode(&z);
    let arr = controls.to_array();
    for (i, ch) in plant.aircraft.actuators.channels.iter().enumerate() {
        if arr[i] < ch.min_rad || arr[i] > ch.max_rad {
            return Err(TrimError::ControlLimit {
                control: Controls::NAMES[i].to_string(),
                value_deg: arr[i].to_degrees(),
                limit_deg: arr[i].clamp(ch.min_rad, ch.max_rad).to_degrees(),
            });
        }
    }
    for p in &plant.aircraft.propellers {
        let pitch = p.mixed_pitch_rad(controls.pa_rad, controls.pd_rad);
        if pitch < p.pitch_min_rad || pitch > p.pitch_max_rad {
            return Err(TrimError::ControlLimit {
                control: format!("propeller {} pitch", p.name),
                value_deg: pitch.to_degrees(),
                limit_deg: pitch.clamp(p.pitch_min_rad, p.pitch_max_rad).to_degrees(),
            });
        }
    }
    // Balance the drivetrain at this rotor speed and load, and check the power.
    let mut dx = vec![0.0; x.len()];
    let mut report = Report::default();
    plant.evaluate(&x, &controls, &env, &mut dx, Some(&mut report));
    let dt = &plant.aircraft.drivetrain;
    let omega = plant.drivetrain_state(&x).rotor_speed_rad_s;
    let load = report.drivetrain.load_torque_n_m;
    let required_w = load * omega / dt.efficiency();
    if required_w > dt.power_max_w() {
        return Err(TrimError::PowerLimit {
            required_kw: required_w / 1e3,
            limit_kw: dt.power_max_w() / 1e3,
        });
    }
    plant.set_drivetrain_state(&mut x, &dt.trimmed_state(omega, load));
    Ok(Trim {
        condition: *u.cond,
        controls,
        pitch_rad: pitch,
        roll_rad: roll,
        yaw_command_rad: TrimUnknowns::from(z).yaw_command_rad,
        state: x,
        residual: r.into(),
        iterations,
        jacobian,
        environment: env,
    })
}

/// Trims a sequence of conditions, each warm-started from the last success; `progress` is
/// called after each.
pub fn sweep(
    plant: &NonlinearPlant,
    conditions: &[TrimCondition],
    progress: &(dyn Fn() + Sync),
) -> Vec<Result<Trim, TrimError>> {
    let mut trims = Vec::with_capacity(conditions.len());
    sweep_each(plant, conditions, |t| {
        trims.push(t);
        progress();
    });
    trims
}

/// As [`sweep`], handing each result to `each` as soon as it is had, in the order of
/// `conditions`.
pub fn sweep_each(
    plant: &NonlinearPlant,
    conditions: &[TrimCondition],
    mut each: impl FnMut(Result<Trim, TrimError>),
) {
    let mut last: Option<Trim> = None;
    for c in conditions {
        let t = match &last {
            Some(n) => trim_from(plant, c, n, None),
            None => trim(plant, c, None),
        }
        .or_else(|e| match (&e, &last) {
            // A warm start can lead Newton astray after a large jump: retry cold.
            (TrimError::NotConverged { .. }, Some(_)) => trim(plant, c, None),
            _ => Err(e),
        });
        if let Ok(t) = &t {
            last = Some(t.clone());
        }
        each(t);
    }
}

/// As [`sweep`], split into `threads` contiguous chunks trimmed in parallel (each chunk its own
/// warm-start chain); results in the order of `conditions`.
pub fn sweep_parallel(
    plant: &NonlinearPlant,
    conditions: &[TrimCondition],
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Vec<Result<Trim, TrimError>> {
    crate::parallel::chunked(conditions, threads, |chunk| sweep(plant, chunk, progress))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aircraft::Aircraft;
    use crate::nonlinear::evaluations;

    #[test]
    fn a_trim_from_its_neighbour_meets_the_cold_trim_for_a_fraction_of_the_cost() {
        let plant = NonlinearPlant::new(Aircraft::default_aircraft());
        let neighbour = trim(&plant, &TrimCondition::level(30.0), None).expect("30 m/s trims");
        let cond = TrimCondition::level(31.0);
        let before = evaluations();
        let cold = trim(&plant, &cond, None).expect("31 m/s trims");
        let cold_cost = evaluations() - before;
        let before = evaluations();
        let warm = trim_from(&plant, &cond, &neighbour, None).expect("31 m/s trims warm");
        let warm_cost = evaluations() - before;
        assert!(warm.residual.iter().all(|r| r.abs() < TOLERANCE));
        assert!(2 * warm_cost < cold_cost, "{warm_cost} vs {cold_cost}");
        // Both within the tolerance of one trim: the same controls and attitudes to far less
        // than the periodic solution's 0.01°.
        let (a, b) = (warm.controls.to_array(), cold.controls.to_array());
        for (i, (a, b)) in a.iter().zip(&b).enumerate() {
            assert!((a - b).abs() < 1e-5, "{}: {a} vs {b}", Controls::NAMES[i]);
        }
        assert!((warm.roll_rad - cold.roll_rad).abs() < 1e-5);
        // The carried Jacobian is near a fresh forward difference at the trim.
        let u = Unknowns {
            plant: &plant,
            cond: &cond,
        };
        let z = Vector6::from(warm.unknowns(&plant));
        let r = Vector6::from(warm.residual);
        let fresh = u.jacobian(&z, &r, &warm.state, &warm.environment);
        let error = (warm.jacobian - fresh).amax() / fresh.amax();
        assert!(error < 0.1, "{error}: {} vs {fresh}", warm.jacobian);
    }
}
