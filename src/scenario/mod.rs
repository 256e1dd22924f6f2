//! Scripted flight tests: a scenario file (TOML) holds the start, plant, wind and seed, a
//! timeline of guidance goals and the pass/fail criteria; [`run`] flies it headless on a
//! [`Flight`] as fast as the plant integrates and returns the time history and the verdict.
//! The binary's `scenario` command writes the CSV, the summary JSON and the paper's Fig. 6
//! figures of a run.
//!
//! Built-in scenarios live in `src/scenario/*.toml`; `envelope` is the paper's profile, the
//! others fly a failure (an engine, an actuator) and the response to it.

mod criteria;
mod file;

pub use criteria::Verdict;
pub use file::{Scenario, Step, StepGoal};

use crate::flight::{Flight, FlightSetup, PlantKind, Start};
use anyhow::{Context, Result, bail};
use autopilot::failsafe::{self, Detected, Response};
use autopilot::gains::GainSchedule;
use autopilot::goal::Goal;
use autopilot::guidance::GuidanceLimits;
use mission::flight::FlightSystem;
use nalgebra::Vector3;
use sim::aircraft::Aircraft;
use sim::lpv::LpvModel;

/// Built-in scenarios: name and file text.
pub const BUILTIN: [(&str, &str); 14] = [
    ("envelope", include_str!("envelope.toml")),
    ("engine_failure_60", include_str!("engine_failure_60.toml")),
    (
        "engine_failure_hover",
        include_str!("engine_failure_hover.toml"),
    ),
    ("one_engine_out_68", include_str!("one_engine_out_68.toml")),
    ("jam_a1_40", include_str!("jam_a1_40.toml")),
    ("jam_b1_40", include_str!("jam_b1_40.toml")),
    ("jam_delta_r_40", include_str!("jam_delta_r_40.toml")),
    ("jam_pa_40", include_str!("jam_pa_40.toml")),
    ("jam_pd_40", include_str!("jam_pd_40.toml")),
    ("jam_theta0_40", include_str!("jam_theta0_40.toml")),
    ("prop_left_hover", include_str!("prop_left_hover.toml")),
    ("prop_right_hover", include_str!("prop_right_hover.toml")),
    ("prop_left_60", include_str!("prop_left_60.toml")),
    ("prop_right_60", include_str!("prop_right_60.toml")),
];

/// Every how many control periods a row is logged (10 Hz at the 100 Hz control rate).
const LOG_DECIMATION: usize = 10;

/// One logged instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub time_s: f64,
    pub state: autopilot::state::VehicleState,
    pub reference: Option<autopilot::reference::Reference>,
    pub commands: sim::controls::Controls,
    /// Index of the timeline step being flown.
    pub step: usize,
    /// Trim pitch attitude of the schedule at the scheduling speed (rad), if scheduled.
    pub pitch_trim_rad: Option<f64>,
    /// Propeller blade pitches at 0.75 R from the applied Pa, Pd (rad), in file order.
    pub propeller_pitch_rad: [f64; 2],
    /// The governor's rotor-speed reference at the true airspeed, as the governor's (rad/s).
    pub rotor_speed_reference_rad_s: f64,
    /// How many failures the aircraft's monitors have reported so far.
    pub failures_detected: usize,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Run {
    pub scenario: Scenario,
    pub plant: PlantKind,
    pub seed: u64,
    pub samples: Vec<Sample>,
    pub verdict: Verdict,
    /// The flight ended early: a plant fault, a step timeout, or the time limit.
    pub aborted: Option<String>,
    /// The failures the monitors reported, with their times; the timeline gave way to the
    /// response to the first ([`autopilot::failsafe::response`]).
    pub failures: Vec<Detected>,
}

/// Reads a scenario by built-in name or file path.
pub fn load(name_or_path: &str) -> Result<Scenario> {
    if let Some((_, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
        return Scenario::from_toml_str(text).with_context(|| format!("built-in {name_or_path}"));
    }
    let text = std::fs::read_to_string(name_or_path).with_context(|| {
        format!(
            "{name_or_path} is neither a built-in scenario ({}) nor a readable file",
            BUILTIN.map(|b| b.0).join(", ")
        )
    })?;
    Scenario::from_toml_str(&text).with_context(|| format!("scenario file {name_or_path}"))
}

/// What a run needs beyond the scenario: the aircraft, the gains and the LPV model if the
/// LPV plant flies.
#[derive(Debug, Clone)]
pub struct RunSetup {
    pub aircraft: Aircraft,
    pub gains: GainSchedule,
    pub lpv: Option<LpvModel>,
    /// The nonlinear plant's steps (its own, [`sim::nonlinear::Steps::OWN`], but in the
    /// step-accuracy comparison).
    pub nonlinear_steps: sim::nonlinear::Steps,
    pub seed: u64,
}

/// Flies a scenario to its end (or abort) and judges it.
pub fn run(scenario: &Scenario, setup: RunSetup) -> Result<Run> {
    let plant = if setup.lpv.is_some() {
        PlantKind::Lpv
    } else {
        PlantKind::Nonlinear
    };
    let start = match scenario.start.airspeed_m_s {
        None => Start::OnGround {
            heading_rad: scenario.start.heading_deg.to_radians(),
        },
        Some(v) => Start::Trimmed {
            airspeed_m_s: v,
            height_m: scenario.start.height_m,
            heading_rad: scenario.start.heading_deg.to_radians(),
        },
    };
    let aircraft = setup.aircraft;
    // Every failure names a part of this aircraft: resolved, or refused, before anything flies.
    let step_failures = scenario
        .steps
        .iter()
        .enumerate()
        .map(|(i, step)| {
            step.fail
                .as_ref()
                .map(|spec| spec.resolve(&aircraft))
                .transpose()
                .with_context(|| format!("step[{}]", i + 1))
        })
        .collect::<Result<Vec<_>>>()?;
    let drivetrain = aircraft.drivetrain.clone();
    let pitch_table = aircraft.trim.pitch_rad.clone();
    let propellers = aircraft.propellers.clone();
    if propellers.len() != 2 {
        bail!(
            "the scenario log expects two propellers; {} has {}",
            aircraft.name,
            propellers.len()
        );
    }
    let mut flight = Flight::new(FlightSetup {
        aircraft,
        lpv: setup.lpv,
        nonlinear_steps: setup.nonlinear_steps,
        gains: setup.gains,
        guidance: GuidanceLimits::default(),
        wind: scenario.wind.clone(),
        seed: setup.seed,
        start,
    })?;
    let home = flight.state().pos_ned_m;
    let period = flight.period_s();
    let max_periods = (scenario.duration_s / period).ceil() as usize;

    let mut samples = Vec::with_capacity(max_periods / LOG_DECIMATION + 2);
    let mut step_index = 0;
    let mut step_started_s = 0.0;
    let mut reached_at: Option<f64> = None;
    let mut aborted = None;
    let mut done = false;
    // Set once a failure has been responded to: the timeline is over, the response flies on
    // until the aircraft is down.
    let mut responding = false;
    let begin_step = |flight: &mut Flight, index: usize| -> Result<()> {
        flight.set_goal(scenario.steps[index].goal(&flight.state()));
        if let Some(f) = step_failures[index] {
            flight
                .set_failures(flight.failures().with(f))
                .map_err(|why| anyhow::anyhow!("{why}"))?;
        }
        Ok(())
    };
    if !scenario.steps.is_empty() {
        begin_step(&mut flight, 0)?;
    }
    for k in 0..=max_periods {
        let state = flight.state();
        if k % LOG_DECIMATION == 0 || done {
            let v = state.schedule.airspeed_m_s;
            let c = state.controls;
            samples.push(Sample {
                time_s: state.time_s,
                state,
                reference: flight.reference(),
                commands: flight.commands(),
                step: step_index,
                pitch_trim_rad: pitch_table.as_ref().map(|t| t.at(v)),
                propeller_pitch_rad: [
                    propellers[0].mixed_pitch_rad(c.pa_rad, c.pd_rad),
                    propellers[1].mixed_pitch_rad(c.pa_rad, c.pd_rad),
                ],
                rotor_speed_reference_rad_s: drivetrain.reference_rad_s(state.airspeed_m_s()),
                failures_detected: flight.detected_failures().len(),
            });
        }
        if done {
            break;
        }
        if let Some(fault) = flight.fault() {
            aborted = Some(format!("plant fault: {fault}"));
            break;
        }
        // A failure reported: the response replaces the timeline (as the vehicle's failsafe
        // does: AROT_ENABLE on, a lost propeller lands).
        let status = flight.status();
        if !responding && let Some(first) = flight.detected_failures().first() {
            responding = true;
            if !state.on_ground {
                let goal = match failsafe::response(first.kind, true, false) {
                    Response::Autorotate => Goal::Autorotate {
                        toward_ned_m: Some(home),
                    },
                    Response::Land | Response::ReturnToLaunch => Goal::Land { at_ned_m: None },
                };
                flight.set_goal(goal);
            }
        }
        if responding {
            if status.landed {
                done = true;
                continue;
            }
        } else {
            // Timeline.
            let step = &scenario.steps[step_index];
            let t = state.time_s;
            if reached_at.is_none() && status.reached {
                reached_at = Some(t);
            }
            let finished = match reached_at {
                Some(at) => t - at >= step.dwell_s,
                None => false,
            };
            if finished {
                step_index += 1;
                reached_at = None;
                step_started_s = t;
                if step_index == scenario.steps.len() {
                    done = true;
                    continue;
                }
                begin_step(&mut flight, step_index)?;
            } else if let Some(limit) = step.timeout_s
                && t - step_started_s > limit
            {
                aborted = Some(format!(
                    "step {} ({}) not reached within its timeout of {limit} s",
                    step_index + 1,
                    step.goal.name()
                ));
                break;
            }
        }
        if k == max_periods {
            aborted = Some(if responding {
                format!(
                    "time limit duration_s = {} s reached before the landing after the failure",
                    scenario.duration_s
                )
            } else {
                format!(
                    "time limit duration_s = {} s reached in step {} ({})",
                    scenario.duration_s,
                    step_index + 1,
                    scenario.steps[step_index].goal.name()
                )
            });
            break;
        }
        flight.step();
    }
    let landed = flight.status().landed;
    let verdict = criteria::judge(
        &scenario.criteria,
        &samples,
        &home,
        aborted.as_deref(),
        landed,
    );
    Ok(Run {
        scenario: scenario.clone(),
        plant,
        seed: setup.seed,
        samples,
        verdict,
        aborted,
        failures: flight.detected_failures().to_vec(),
    })
}

impl Step {
    /// The guidance goal of this step, from the state where it starts. Heights are those of
    /// the flight's reference point (the gear's) above the ground, which is at z = 0.
    fn goal(&self, state: &autopilot::state::VehicleState) -> Goal {
        let down = |height_m: f64| -height_m;
        let heading = self.heading_deg.map(f64::to_radians);
        match self.goal {
            StepGoal::Takeoff { height_m } => Goal::Takeoff { height_m },
            StepGoal::Hold {
                north_m,
                east_m,
                height_m,
            } => Goal::Hold {
                position_ned_m: Vector3::new(
                    north_m.unwrap_or(state.pos_ned_m.x),
                    east_m.unwrap_or(state.pos_ned_m.y),
                    height_m.map_or(state.pos_ned_m.z, down),
                ),
                heading_rad: heading,
            },
            StepGoal::GoTo {
                north_m,
                east_m,
                height_m,
                speed_m_s,
                exit_speed_m_s,
            } => Goal::GoTo {
                position_ned_m: Vector3::new(north_m, east_m, down(height_m)),
                cruise_speed_m_s: speed_m_s,
                exit_speed_m_s,
                heading_rad: heading,
            },
            StepGoal::Land => Goal::Land { at_ned_m: None },
        }
    }
}
