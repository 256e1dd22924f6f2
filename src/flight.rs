//! The simulated aircraft flown by its autopilot: a plant (nonlinear or LPV) integrated by RK4
//! in fixed steps, wind and seeded turbulence, and the autopilot (guidance, SCAS) run every
//! control period on the measured state. Simulation time only; the same setup, seed and goal
//! sequence give the same flight, bit for bit. The scenario runner ([`crate::scenario`]), the
//! MAVLink vehicle ([`mission::flight::FlightSystem`]) and the closed-loop tests all fly this.

use anyhow::{Context, Result, bail};
use autopilot::autorotation::CollectiveLaw;
use autopilot::failsafe::{
    self, Detected, FailureKind, HeldControl, Monitor, RunOnSpeed, YawReserve,
};
use autopilot::gains::{CHANNELS, GainSchedule};
use autopilot::goal::{Goal, GuidanceStatus};
use autopilot::guidance::{Guidance, GuidanceLimits, Output};
use autopilot::reference::Reference;
use autopilot::scas::Scas;
use autopilot::state::VehicleState;
use mission::flight::{FlightSystem, Tunable};
use nalgebra::Vector3;
use sim::aircraft::Aircraft;
use sim::controls::Controls;
use sim::drivetrain::RAD_S_PER_RPM;
use sim::failures::{ActuatorFault, EngineFailure, Failures};
use sim::integrator::{Propagator, Rk4};
use sim::lpv::LpvModel;
use sim::lpv_plant::LpvPlant;
use sim::nonlinear::{NonlinearPlant, Steps};
use sim::plant::Schedule;
use sim::plant::{Environment, Plant};
use sim::rigid_body::{RigidBodyState, ned_from_body_euler};
use sim::wind::{Wind, WindConfig};
use std::sync::Arc;

/// Control period of the autopilot (s): 100 Hz.
pub const CONTROL_PERIOD_S: f64 = 0.01;
/// How many equal steps a control period is cut into for a plant whose step is `step_s` (s):
/// the fewest no longer than it.
pub fn period_substeps(step_s: f64) -> usize {
    (CONTROL_PERIOD_S / step_s).ceil() as usize
}

/// Body rate beyond which the state counts as diverged (rad/s).
const DIVERGED_RATE_RAD_S: f64 = 10.0;
/// Speed beyond which the state counts as diverged (m/s).
const DIVERGED_SPEED_M_S: f64 = 200.0;

/// Which plant flies.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// The nonlinear model: individual blades, dynamic inflow, governor.
    Nonlinear,
    /// The qLPV model interpolated from the point models.
    Lpv,
}

/// The plant a flight flies, shared by the flight's clones (a plant is immutable: its
/// derivative is a pure function of the state).
#[derive(Clone)]
struct SharedPlant(Arc<dyn Plant + Send + Sync>);

impl std::fmt::Debug for SharedPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Plant({} states)", self.0.state_len())
    }
}

/// Where the flight starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// At rest on the gear at the origin, rotor turning at flat pitch.
    OnGround { heading_rad: f64 },
    /// In trimmed level flight at an airspeed and height above the ground (of the reference
    /// point: the gear's height), autopilot engaged and continuing at the trimmed velocity.
    Trimmed {
        airspeed_m_s: f64,
        height_m: f64,
        heading_rad: f64,
    },
}

/// Everything a flight is made of.
#[derive(Debug, Clone)]
pub struct FlightSetup {
    pub aircraft: Aircraft,
    /// The LPV model when the LPV plant flies; `None` flies the nonlinear plant.
    pub lpv: Option<LpvModel>,
    /// The nonlinear plant's steps ([`Steps::OWN`]; a shorter reference for the step-accuracy
    /// comparison); the LPV plant takes its own.
    pub nonlinear_steps: Steps,
    pub gains: GainSchedule,
    pub guidance: GuidanceLimits,
    pub wind: WindConfig,
    /// Seed of the turbulence.
    pub seed: u64,
    pub start: Start,
}

/// A flight in progress.
#[derive(Debug, Clone)]
pub struct Flight {
    plant: SharedPlant,
    aircraft: Aircraft,
    x: Vec<f64>,
    /// The propagator that integrates the plant's equations (apart from them).
    propagator: Rk4,
    env: Environment,
    wind: Wind,
    scas: Scas,
    guidance: Guidance,
    /// The SCAS is flying (guidance asks for flight).
    engaged: bool,
    /// Actuator commands of the last period (rad).
    commands: Controls,
    /// Collective and other controls while on the ground: flat pitch (rad).
    ground_controls: Controls,
    reference: Option<Reference>,
    status: GuidanceStatus,
    state: VehicleState,
    fault: Option<String>,
    time_s: f64,
    /// Height of the CG above the ground when the aircraft stands level on its extended gear
    /// (m): the reported position is the CG lowered by it (see [`Flight::measure`]).
    rest_height_m: f64,
    /// The failure monitors and what they have reported, in order.
    monitor: Monitor,
    detected: Vec<Detected>,
    /// The remaining yaw control's reserve after the other is lost (run-on landings).
    yaw_reserve: YawReserve,
    /// A jammed or run-away control and the run-on speed its position allows.
    held: HeldControl,
    /// The collective and propellers in an autorotation.
    autorotation: CollectiveLaw,
}

impl Flight {
    /// Builds the plant, places the aircraft and engages nothing (or, for a trimmed start,
    /// the SCAS in a hold).
    pub fn new(setup: FlightSetup) -> Result<Self> {
        setup.wind.validate()?;
        let aircraft = setup.aircraft;
        let plant: Arc<dyn Plant + Send + Sync> = match setup.lpv {
            Some(m) => Arc::new(LpvPlant::new(m, aircraft.clone())),
            None => {
                Arc::new(NonlinearPlant::new(aircraft.clone()).with_steps(setup.nonlinear_steps))
            }
        };
        let ground_controls = aircraft.flat_pitch();
        let env = Environment::default();
        let (x, commands) = match setup.start {
            Start::OnGround { heading_rad } => {
                let rb = RigidBodyState {
                    pos_ned: Vector3::new(0.0, 0.0, -rest_height_m(&aircraft)),
                    ned_from_body: ned_from_body_euler(0.0, 0.0, heading_rad),
                    ..Default::default()
                };
                let x = plant.initial_state(&rb, &ground_controls, &env);
                (x, ground_controls)
            }
            Start::Trimmed {
                airspeed_m_s,
                height_m,
                heading_rad,
            } => {
                if height_m.is_nan() || height_m <= 0.0 {
                    bail!("start.height_m = {height_m} must be above the ground (> 0 m)");
                }
                let cg_height_m = height_m + rest_height_m(&aircraft);
                trimmed_start(plant.as_ref(), airspeed_m_s, cg_height_m, heading_rad)?
            }
        };
        let scas = Scas::new(&aircraft, setup.gains).context("building the SCAS")?;
        let mut flight = Self {
            propagator: Rk4::new(x.len()),
            x,
            env,
            wind: Wind::new(&setup.wind, setup.seed),
            scas,
            guidance: Guidance::new(setup.guidance),
            engaged: false,
            commands,
            ground_controls,
            reference: None,
            status: GuidanceStatus::AT_REST,
            state: VehicleState {
                time_s: 0.0,
                pos_ned_m: Vector3::zeros(),
                vel_ned_m_s: Vector3::zeros(),
                air_vel_body_m_s: Vector3::zeros(),
                ned_from_body: Default::default(),
                omega_body_rad_s: Vector3::zeros(),
                schedule: Schedule {
                    airspeed_m_s: 0.0,
                    rotor_speed_rad_s: 0.0,
                },
                power_fraction: 0.0,
                height_agl_m: 0.0,
                on_ground: true,
                controls: Controls::default(),
            },
            fault: None,
            time_s: 0.0,
            rest_height_m: rest_height_m(&aircraft),
            monitor: Monitor::new(aircraft.actuators, commands),
            detected: Vec::new(),
            yaw_reserve: YawReserve::default(),
            held: HeldControl::default(),
            autorotation: CollectiveLaw::default(),
            plant: SharedPlant(plant),
            aircraft,
        };
        flight.env.wind_ned = flight.wind.steady_ned();
        flight.state = flight.measure();
        if let Start::Trimmed { .. } = setup.start {
            // Engaged, continuing at the trimmed velocity.
            let goal = Goal::Velocity {
                velocity_ned_m_s: flight.state.vel_ned_m_s,
                heading_rad: None,
            };
            flight.guidance.set_goal(goal, &flight.state);
            flight.engage_scas();
        }
        Ok(flight)
    }

    /// Upsets the aircraft where it is: `f` changes its rigid-body state (CG position NED, m;
    /// body-axis velocity, m/s; attitude; body rates, rad/s) and its actuator positions (rad)
    /// in place. The measured state follows at once; guidance and the SCAS meet the upset at
    /// the next period, as they would a disturbance.
    pub fn upset(&mut self, f: impl FnOnce(&mut RigidBodyState, &mut Controls)) {
        let plant = self.plant.0.as_ref();
        let mut rb = plant.rigid_body(&self.x);
        let mut controls = plant.actuator_positions(&self.x);
        f(&mut rb, &mut controls);
        plant.set_rigid_body(&mut self.x, &rb);
        plant.set_actuator_positions(&mut self.x, &controls);
        self.state = self.measure();
    }

    /// Engages the SCAS afresh at the measured state: bumpless from the actuators' positions
    /// in the air, from the law itself on the ground (as a lift-off and a trimmed start do).
    pub fn engage_scas(&mut self) {
        self.scas.reset(&self.state);
        self.engaged = true;
    }

    /// The actuator commands of the last period (rad).
    pub fn commands(&self) -> Controls {
        self.commands
    }

    /// The SCAS reference of the last period (`None` on the ground).
    pub fn reference(&self) -> Option<Reference> {
        self.reference
    }

    /// The measured state from the plant state. The position is that of the aircraft's
    /// reference point: the CG lowered by its rest height above the gear contacts (aircraft
    /// data), i.e. the point on the ground under the CG while the aircraft stands level on its
    /// extended gear. Home, relative altitudes and take-off heights all count from it, so they
    /// read 0 on the ground and the commanded height in the air, as ArduPilot's do (its EKF
    /// origin is where the vehicle stands).
    fn measure(&self) -> VehicleState {
        let plant = self.plant.0.as_ref();
        let rb = plant.rigid_body(&self.x);
        let (height_agl_m, on_ground) = gear_height(&self.aircraft, &rb, self.env.ground_down_m);
        // A plant without a drivetrain (the LPV model) reports no power.
        let power_fraction = plant.power_fraction(&self.x).unwrap_or(0.0);
        VehicleState {
            time_s: self.time_s,
            pos_ned_m: rb.pos_ned + Vector3::new(0.0, 0.0, self.rest_height_m),
            vel_ned_m_s: rb.vel_ned(),
            air_vel_body_m_s: rb.vel_body - self.env.wind_body(&rb),
            ned_from_body: rb.ned_from_body,
            omega_body_rad_s: rb.omega_body,
            schedule: plant.schedule(&self.x, &self.env),
            power_fraction,
            height_agl_m,
            on_ground,
            controls: plant.actuator_positions(&self.x),
        }
    }

    /// The first non-finite value of the plant state, named, if any.
    fn non_finite_state(&self) -> Option<String> {
        let i = self.x.iter().position(|v| !v.is_finite())?;
        let name = self
            .plant
            .0
            .state_names()
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("x[{i}]"));
        Some(format!("state {name} is {}", self.x[i]))
    }

    /// A diverged quantity of the measured state, if any.
    fn diverged(&self) -> Option<String> {
        let s = &self.state;
        let rate = s.omega_body_rad_s.norm();
        if rate > DIVERGED_RATE_RAD_S {
            return Some(format!(
                "body rate {rate:.1} rad/s exceeds {DIVERGED_RATE_RAD_S} rad/s"
            ));
        }
        let speed = s.vel_ned_m_s.norm();
        if speed > DIVERGED_SPEED_M_S {
            return Some(format!(
                "speed {speed:.1} m/s exceeds {DIVERGED_SPEED_M_S} m/s"
            ));
        }
        None
    }
}

impl FlightSystem for Flight {
    fn period_s(&self) -> f64 {
        CONTROL_PERIOD_S
    }

    fn step(&mut self) {
        if self.fault.is_some() {
            return;
        }
        let state = self.state;
        let (output, status) = self.guidance.update(CONTROL_PERIOD_S, &state);
        self.status = status;
        match output {
            Output::Fly(reference) => {
                if !self.engaged {
                    self.engage_scas();
                }
                self.commands = self.scas.update(CONTROL_PERIOD_S, &reference, &state);
                self.reference = Some(reference);
                // A landing after a yaw control is lost slows down only while the other one
                // has travel to spare; then it runs on at the speed reached.
                let reserve_spent = self.yaw_reserve.update(
                    CONTROL_PERIOD_S,
                    &self.commands,
                    &self.aircraft.actuators,
                    &state,
                );
                if !self.guidance.runs_on() && matches!(self.guidance.goal(), Goal::Land { .. }) {
                    match reserve_spent {
                        Some(RunOnSpeed::Ground(v)) => self.guidance.set_minimum_speed(v),
                        Some(RunOnSpeed::Air(v)) => self.guidance.set_minimum_airspeed(v),
                        None => {}
                    }
                }
                // Below the speed at which the other controls balance a jammed or run-away
                // one, level flight cannot be held: a landing runs on at it.
                let run_on = self.held.run_on_speed(
                    self.scas.gains(),
                    &self.aircraft.drivetrain,
                    &state.controls,
                );
                if let Some(v) = run_on.filter(|&v| v > self.guidance.minimum_speed_m_s()) {
                    self.guidance.set_minimum_speed(v);
                }
            }
            Output::Autorotate(reference, phase) => {
                if !self.engaged {
                    self.engage_scas();
                }
                let scas = self.scas.update(CONTROL_PERIOD_S, &reference, &state);
                self.commands = self.autorotation.shape(
                    &self.aircraft,
                    self.guidance.autorotation_limits(),
                    CONTROL_PERIOD_S,
                    phase,
                    &state,
                    scas,
                );
                self.reference = Some(reference);
            }
            Output::Ground => {
                self.engaged = false;
                self.commands = self.ground_controls;
                self.reference = None;
            }
        }
        // The turbulence advances once a control period and is held over it, so that a seed
        // gives the same gusts whatever step the plant takes (its spectrum lies far below the
        // 50 Hz a period resolves).
        self.wind.step(
            CONTROL_PERIOD_S,
            state.height_agl_m.max(0.0),
            state.airspeed_m_s(),
        );
        self.env.gust_body = self.wind.gust_body();
        // The plant's own step, chosen at the start of the period, a whole number per period.
        let plant = self.plant.0.as_ref();
        let substeps = period_substeps(plant.step_s(&self.x, &self.env));
        let h = CONTROL_PERIOD_S / substeps as f64;
        for _ in 0..substeps {
            self.propagator
                .step(plant, &mut self.x, &self.commands, &self.env, h);
        }
        self.time_s += CONTROL_PERIOD_S;
        // A non-finite state keeps the last good measurement; either fault stops the flight.
        if let Some(what) = self.non_finite_state() {
            self.fault = Some(format!("t = {:.2} s: {what}", self.time_s));
            return;
        }
        self.state = self.measure();
        let failures = self.env.failures;
        for kind in self.monitor.update(
            CONTROL_PERIOD_S,
            &failures,
            &self.commands,
            &self.state.controls,
        ) {
            let names: Vec<String> = self
                .aircraft
                .propellers
                .iter()
                .map(|p| p.name.clone())
                .collect();
            let mut description = kind.describe(&names);
            if let FailureKind::ActuatorFailed(lost) = kind {
                let designed = self.scas.reallocate(lost, &self.state);
                let from = self.scas.gains().reallocation_min_airspeed_m_s(lost);
                description.push_str(&failsafe::reallocation_note(lost, designed, from));
                self.yaw_reserve = YawReserve::after_actuator_loss(lost);
                self.held = HeldControl::after_loss(lost, self.scas.gains());
            }
            if let FailureKind::PropellerLost(_) = kind {
                let designed = self.scas.set_aside(Controls::PA, &self.state);
                let from = self
                    .scas
                    .gains()
                    .reallocation_min_airspeed_m_s(Controls::PA);
                description.push_str(&failsafe::propeller_loss_note(designed, from));
                self.yaw_reserve = YawReserve::after_propeller_loss();
                self.held = HeldControl::after_loss(Controls::PA, self.scas.gains());
            }
            self.detected.push(Detected {
                time_s: self.time_s,
                kind,
                description,
            });
        }
        if let Some(what) = self.diverged() {
            self.fault = Some(format!("t = {:.2} s: {what}", self.time_s));
        }
    }

    fn state(&self) -> VehicleState {
        self.state
    }

    fn set_goal(&mut self, goal: Goal) {
        if matches!(goal, Goal::Autorotate { .. }) {
            // A fresh rotor-speed loop, bumpless from the collective's position.
            self.autorotation = CollectiveLaw::default();
        }
        self.guidance.set_goal(goal, &self.state);
        // The last status belongs to the previous goal.
        self.status.reached = false;
    }

    fn goal(&self) -> Goal {
        self.guidance.goal()
    }

    fn status(&self) -> GuidanceStatus {
        self.status
    }

    fn set_wind(&mut self, wind_ned_m_s: Vector3<f64>) {
        self.env.wind_ned = wind_ned_m_s;
    }

    fn fault(&self) -> Option<String> {
        self.fault.clone()
    }

    fn tunables(&self) -> Vec<Tunable> {
        let (k_lo, k_hi) = autopilot::scas::GAIN_SCALE_RANGE;
        let mut t: Vec<Tunable> = self
            .guidance
            .limits()
            .knobs()
            .into_iter()
            .map(|(name, value, min, max)| Tunable {
                name: name.to_string(),
                value,
                min,
                max,
                persist: true,
            })
            .collect();
        for (channel, k) in self.scas.gain_scale().iter().enumerate() {
            t.push(Tunable {
                name: scas_knob(channel),
                value: *k,
                min: k_lo,
                max: k_hi,
                persist: true,
            });
        }
        t.push(Tunable {
            name: ROTOR_RPM_KNOB.to_string(),
            value: self
                .env
                .rotor_speed_reference_rad_s
                .map_or(0.0, |w| w / RAD_S_PER_RPM),
            min: 0.0,
            max: ROTOR_RPM_MAX,
            persist: true,
        });
        let f = self.env.failures;
        let jammed = f.actuators.iter().position(|a| *a == ActuatorFault::Jammed);
        let runaway = f.actuators.iter().enumerate().find_map(|(i, a)| match a {
            ActuatorFault::Runaway { toward_max } => {
                Some(if *toward_max { 1.0 } else { -1.0 } * (i + 1) as f64)
            }
            _ => None,
        });
        let failure = |name: &str, value: f64, min: f64, max: f64| Tunable {
            name: name.to_string(),
            value,
            min,
            max,
            persist: false,
        };
        t.push(failure(
            ENG_FAIL_KNOB,
            match f.engine {
                EngineFailure::None => 0.0,
                EngineFailure::Total => 1.0,
                EngineFailure::OneEngineOut => 2.0,
            },
            0.0,
            2.0,
        ));
        t.push(failure(
            PROP_FAIL_KNOB,
            (0..self.aircraft.propellers.len())
                .find(|&i| f.propeller_lost(i))
                .map_or(0.0, |i| (i + 1) as f64),
            0.0,
            self.aircraft.propellers.len() as f64,
        ));
        let n = Controls::COUNT as f64;
        t.push(failure(
            ACT_JAM_KNOB,
            jammed.map_or(0.0, |i| (i + 1) as f64),
            0.0,
            n,
        ));
        t.push(failure(ACT_RUNAWAY_KNOB, runaway.unwrap_or(0.0), -n, n));
        t
    }

    fn set_tunable(&mut self, name: &str, value: f64) -> Result<(), String> {
        if let Some(channel) = (0..CHANNELS.len()).find(|&c| scas_knob(c) == name) {
            return self.scas.set_gain_scale(channel, value);
        }
        if name == ROTOR_RPM_KNOB {
            if value == 0.0 {
                self.env.rotor_speed_reference_rad_s = None;
                return Ok(());
            }
            if !(ROTOR_RPM_MIN..=ROTOR_RPM_MAX).contains(&value) {
                return Err(format!(
                    "{name} = {value} must be 0 (the governor's schedule) or within {ROTOR_RPM_MIN}…{ROTOR_RPM_MAX} rpm"
                ));
            }
            self.env.rotor_speed_reference_rad_s = Some(value * RAD_S_PER_RPM);
            return Ok(());
        }
        if [
            ENG_FAIL_KNOB,
            PROP_FAIL_KNOB,
            ACT_JAM_KNOB,
            ACT_RUNAWAY_KNOB,
        ]
        .contains(&name)
        {
            return self.set_failure_knob(name, value);
        }
        self.guidance.limits_mut().set(name, value)
    }

    fn failures(&self) -> Failures {
        self.env.failures
    }

    fn set_failures(&mut self, failures: Failures) -> Result<(), String> {
        if let Some(why) = self.plant.0.as_ref().unmodelled_failure(&failures) {
            return Err(why.to_string());
        }
        self.env.failures = failures;
        Ok(())
    }

    fn detected_failures(&self) -> &[Detected] {
        &self.detected
    }
}

impl Flight {
    /// Applies one failure parameter (`SIM_ENG_FAIL` and the others).
    fn set_failure_knob(&mut self, name: &str, value: f64) -> Result<(), String> {
        let whole = value.round();
        if !value.is_finite() || (value - whole).abs() > 1e-9 {
            return Err(format!("{name} = {value} must be a whole number"));
        }
        let index = whole.abs() as usize;
        let mut f = self.env.failures;
        match name {
            ENG_FAIL_KNOB => {
                f.engine = match index {
                    0 => EngineFailure::None,
                    1 => EngineFailure::Total,
                    2 => EngineFailure::OneEngineOut,
                    _ => {
                        return Err(format!(
                            "{name} = {value} must be 0 (none), 1 (total power loss) or 2 (one engine out)"
                        ));
                    }
                }
            }
            PROP_FAIL_KNOB => {
                let n = self.aircraft.propellers.len();
                if index > n {
                    return Err(format!(
                        "{name} = {value} must be 0 (none) or a propeller 1…{n}"
                    ));
                }
                f.lost_propellers = if index == 0 { 0 } else { 1 << (index - 1) };
            }
            ACT_JAM_KNOB | ACT_RUNAWAY_KNOB => {
                if index > Controls::COUNT || (name == ACT_JAM_KNOB && whole < 0.0) {
                    return Err(format!(
                        "{name} = {value} must be 0 (none) or an actuator 1…6 (A1, B1, Pd, θ0, Pa, δr){}",
                        if name == ACT_RUNAWAY_KNOB {
                            ", negative to run to the lower limit"
                        } else {
                            ""
                        }
                    ));
                }
                let kind = |a: &ActuatorFault| match a {
                    ActuatorFault::Jammed => name == ACT_JAM_KNOB,
                    ActuatorFault::Runaway { .. } => name == ACT_RUNAWAY_KNOB,
                    ActuatorFault::None => false,
                };
                for a in f.actuators.iter_mut().filter(|a| kind(a)) {
                    *a = ActuatorFault::None;
                }
                if index > 0 {
                    if f.actuators[index - 1] != ActuatorFault::None {
                        return Err(format!(
                            "{name} = {value}: actuator {} has failed already ({:?})",
                            Controls::NAMES[index - 1],
                            f.actuators[index - 1]
                        ));
                    }
                    f.actuators[index - 1] = if name == ACT_JAM_KNOB {
                        ActuatorFault::Jammed
                    } else {
                        ActuatorFault::Runaway {
                            toward_max: whole > 0.0,
                        }
                    };
                }
            }
            _ => unreachable!("not a failure parameter: {name}"),
        }
        self.set_failures(f)
    }
}

/// The failure parameters (see [`mission::params::names`]): they take effect when set and
/// are not persisted unless `SIM_FAIL_SAVE` asks.
const ENG_FAIL_KNOB: &str = mission::params::names::SIM_ENG_FAIL;
const PROP_FAIL_KNOB: &str = mission::params::names::SIM_PROP_FAIL;
const ACT_JAM_KNOB: &str = mission::params::names::SIM_ACT_JAM;
const ACT_RUNAWAY_KNOB: &str = mission::params::names::SIM_ACT_RUNAWAY;

/// Parameter name of a SCAS channel's gain factor (`SCAS_K_B1`, …).
fn scas_knob(channel: usize) -> String {
    format!("SCAS_K_{}", CHANNELS[channel].to_uppercase())
}

/// Parameter of the governor's rotor-speed reference: 0 follows the aircraft's schedule over
/// airspeed, any other value (rpm) is held.
const ROTOR_RPM_KNOB: &str = "GOV_RPM_REF";
/// Allowed held rotor speeds (rpm): around the default aircraft's 270–318 rpm schedule (the
/// LPV model clamps outside its grid).
const ROTOR_RPM_MIN: f64 = 250.0;
const ROTOR_RPM_MAX: f64 = 340.0;

/// CG height above the ground with the lowest gear contact point just touching, level (m):
/// the offset between the CG and the reported position (0 without gear).
fn rest_height_m(aircraft: &Aircraft) -> f64 {
    aircraft
        .gear
        .iter()
        .map(|leg| leg.contact_body.z)
        .fold(0.0, f64::max)
}

/// Height of the lowest gear contact point above the ground (m; negative when compressed) and
/// whether any leg touches. Without gear, the CG's height.
fn gear_height(aircraft: &Aircraft, rb: &RigidBodyState, ground_down_m: f64) -> (f64, bool) {
    let height = sim::ground::gear_height_m(
        &aircraft.gear,
        &rb.pos_ned,
        &rb.ned_from_body,
        ground_down_m,
    );
    (height, !aircraft.gear.is_empty() && height <= 0.0)
}

/// A trimmed level-flight state at `airspeed_m_s`, the CG `cg_height_m` above the ground,
/// heading `heading_rad`, with its trim controls.
fn trimmed_start(
    plant: &dyn Plant,
    airspeed_m_s: f64,
    cg_height_m: f64,
    heading_rad: f64,
) -> Result<(Vec<f64>, Controls)> {
    let (mut x, controls) = plant
        .level_trim(airspeed_m_s)
        .map_err(|e| anyhow::anyhow!(e))
        .with_context(|| format!("trim at {airspeed_m_s} m/s for the start"))?;
    let mut rb = plant.rigid_body(&x);
    let (phi, theta, _) = rb.euler_rad();
    rb.ned_from_body = ned_from_body_euler(phi, theta, heading_rad);
    rb.pos_ned = Vector3::new(0.0, 0.0, -cg_height_m);
    plant.set_rigid_body(&mut x, &rb);
    Ok((x, controls))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tunables_set_the_scas_factors_and_the_rotor_speed_and_refuse_bad_values() {
        let a = Aircraft::default_aircraft();
        let mut f = Flight::new(FlightSetup {
            gains: GainSchedule::builtin("x3").unwrap(),
            aircraft: a,
            lpv: None,
            nonlinear_steps: Steps::OWN,
            guidance: GuidanceLimits::default(),
            wind: WindConfig::default(),
            seed: 0,
            start: Start::OnGround { heading_rad: 0.0 },
        })
        .unwrap();
        let names: Vec<String> = f.tunables().into_iter().map(|t| t.name).collect();
        for n in ["GD_ACCEL", "SCAS_K_B1", "SCAS_K_THETA0", "GOV_RPM_REF"] {
            assert!(names.iter().any(|m| m == n), "{n} in {names:?}");
        }
        assert!(names.iter().all(|n| n.len() <= 16));
        f.set_tunable("SCAS_K_B1", 1.2).unwrap();
        assert!(f.set_tunable("SCAS_K_B1", 9.0).is_err());
        f.set_tunable("GOV_RPM_REF", 300.0).unwrap();
        assert!(f.set_tunable("GOV_RPM_REF", 100.0).is_err());
        let value = |f: &Flight, n: &str| {
            f.tunables()
                .into_iter()
                .find(|t| t.name == n)
                .unwrap()
                .value
        };
        assert_eq!(value(&f, "SCAS_K_B1"), 1.2);
        assert!((value(&f, "GOV_RPM_REF") - 300.0).abs() < 1e-9);
        f.set_tunable("GOV_RPM_REF", 0.0).unwrap();
        assert_eq!(value(&f, "GOV_RPM_REF"), 0.0);
    }

    fn setup(start: Start) -> FlightSetup {
        FlightSetup {
            gains: GainSchedule::builtin("x3").unwrap(),
            aircraft: Aircraft::default_aircraft(),
            lpv: None,
            nonlinear_steps: Steps::OWN,
            guidance: GuidanceLimits::default(),
            wind: WindConfig::default(),
            seed: 0,
            start,
        }
    }

    #[test]
    fn the_reported_position_is_the_ground_under_the_cg_at_rest() {
        let mut f = Flight::new(setup(Start::OnGround { heading_rad: 0.3 })).unwrap();
        let rest = rest_height_m(&f.aircraft);
        // The default aircraft's CG stands 1.6 m above its gear contacts.
        assert!((rest - 1.6).abs() < 0.05, "{rest}");
        assert_eq!(f.state().pos_ned_m, Vector3::zeros());
        // Settled on the gear for 2 s: within the legs' static compression of 0.
        for _ in 0..200 {
            f.step();
        }
        let s = f.state();
        let cg = f.plant.0.rigid_body(&f.x).pos_ned;
        assert!((s.pos_ned_m - cg - Vector3::new(0.0, 0.0, rest)).norm() < 1e-12);
        assert!(s.on_ground && s.pos_ned_m.z.abs() < 0.1, "{}", s.pos_ned_m);
        // On a flat ground, the reported z and the gear height agree (level, at rest).
        assert!((s.pos_ned_m.z + s.height_agl_m).abs() < 0.02, "{s:?}");
    }

    #[test]
    fn a_trimmed_start_puts_the_gear_at_its_height() {
        let f = Flight::new(setup(Start::Trimmed {
            airspeed_m_s: 30.0,
            height_m: 100.0,
            heading_rad: 0.0,
        }))
        .unwrap();
        let s = f.state();
        assert!((s.pos_ned_m.z + 100.0).abs() < 1e-9, "{}", s.pos_ned_m);
        // The gear's height differs from the reference point's by the pitch attitude only.
        assert!((s.height_agl_m - 100.0).abs() < 0.5, "{}", s.height_agl_m);
        let e = Flight::new(setup(Start::Trimmed {
            airspeed_m_s: 30.0,
            height_m: 0.0,
            heading_rad: 0.0,
        }))
        .unwrap_err();
        assert!(e.to_string().contains("start.height_m"), "{e}");
    }

    #[test]
    fn the_gear_touches_at_the_rest_height() {
        let a = Aircraft::default_aircraft();
        let rb = RigidBodyState {
            pos_ned: Vector3::new(0.0, 0.0, -rest_height_m(&a)),
            ..Default::default()
        };
        let (h, touching) = gear_height(&a, &rb, 0.0);
        assert!(h.abs() < 1e-12 && touching, "{h} {touching}");
        let up = RigidBodyState {
            pos_ned: Vector3::new(0.0, 0.0, -rest_height_m(&a) - 2.0),
            ..rb
        };
        let (h, touching) = gear_height(&a, &up, 0.0);
        assert!((h - 2.0).abs() < 1e-12 && !touching);
    }
}
