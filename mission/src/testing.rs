//! Test code only: a kinematic stand-in for the real flight, so that the vehicle protocol and
//! the SITL loop are tested without the plant and the SCAS. It moves a point mass straight at
//! the goal with fixed speed limits; nothing of it is a flight model.

use crate::flight::{FlightSystem, Tunable};
use autopilot::failsafe::{Detected, FailureKind};
use autopilot::goal::{Goal, GuidanceStatus};
use autopilot::state::VehicleState;
use nalgebra::{UnitQuaternion, Vector3};
use sim::controls::Controls;
use sim::failures::{EngineFailure, Failures};

/// Climb and descent rate of the double (m/s).
const VERTICAL_SPEED_M_S: f64 = 3.0;
/// Distance at which a target counts as reached (m).
const ACCEPT_M: f64 = 0.5;

/// The kinematic test double of a [`FlightSystem`].
pub struct PointMass {
    pub time_s: f64,
    pub pos_ned_m: Vector3<f64>,
    pub vel_ned_m_s: Vector3<f64>,
    pub heading_rad: f64,
    pub goal: Goal,
    pub status: GuidanceStatus,
    pub wind_ned_m_s: Vector3<f64>,
    pub gain: f64,
    /// Every goal set, in order.
    pub goals_set: Vec<Goal>,
    /// Wall time each step burns, to stand in for an expensive plant.
    pub busy_per_step: std::time::Duration,
    pub failures: Failures,
    /// What set_failures reported, at once (the double has no monitors to wait for).
    pub detected: Vec<Detected>,
}

impl PointMass {
    /// On the ground at the origin, idle.
    pub fn new() -> Self {
        Self {
            time_s: 0.0,
            pos_ned_m: Vector3::zeros(),
            vel_ned_m_s: Vector3::zeros(),
            heading_rad: 0.0,
            goal: Goal::Idle,
            status: GuidanceStatus::AT_REST,
            wind_ned_m_s: Vector3::zeros(),
            gain: 1.0,
            goals_set: Vec::new(),
            busy_per_step: std::time::Duration::ZERO,
            failures: Failures::NONE,
            detected: Vec::new(),
        }
    }

    /// Moves towards `target` at up to `speed`; returns whether it is there.
    fn move_to(&mut self, target: Vector3<f64>, speed_m_s: f64, dt: f64) -> bool {
        let d = target - self.pos_ned_m;
        let dist = d.norm();
        self.status.distance_to_target_m = d.xy().norm();
        if dist < ACCEPT_M {
            self.vel_ned_m_s = Vector3::zeros();
            return true;
        }
        let step = (speed_m_s * dt).min(dist);
        self.vel_ned_m_s = d / dist * (step / dt);
        self.pos_ned_m += d / dist * step;
        false
    }
}

impl FlightSystem for PointMass {
    fn period_s(&self) -> f64 {
        0.01
    }

    fn step(&mut self) {
        let busy_until = std::time::Instant::now() + self.busy_per_step;
        while std::time::Instant::now() < busy_until {
            std::hint::spin_loop();
        }
        let dt = self.period_s();
        self.time_s += dt;
        let here = self.pos_ned_m;
        self.status.reached = match self.goal {
            Goal::Idle => {
                self.vel_ned_m_s = Vector3::zeros();
                false
            }
            Goal::Takeoff { height_m } => self.move_to(
                Vector3::new(here.x, here.y, -height_m),
                VERTICAL_SPEED_M_S,
                dt,
            ),
            Goal::Hold { position_ned_m, .. } => self.move_to(position_ned_m, 5.0, dt),
            Goal::GoTo {
                position_ned_m,
                cruise_speed_m_s,
                ..
            } => self.move_to(position_ned_m, cruise_speed_m_s, dt),
            Goal::Velocity {
                velocity_ned_m_s, ..
            } => {
                self.vel_ned_m_s = velocity_ned_m_s;
                self.pos_ned_m += velocity_ned_m_s * dt;
                self.pos_ned_m.z = self.pos_ned_m.z.min(0.0);
                false
            }
            Goal::Land { .. } | Goal::Autorotate { .. } => {
                let down = self.move_to(Vector3::new(here.x, here.y, 0.0), VERTICAL_SPEED_M_S, dt);
                if down {
                    self.pos_ned_m.z = 0.0;
                }
                down
            }
        };
        self.status.landed = self.pos_ned_m.z > -0.01 && self.vel_ned_m_s.norm() < 1e-9;
    }

    fn state(&self) -> VehicleState {
        VehicleState {
            time_s: self.time_s,
            pos_ned_m: self.pos_ned_m,
            vel_ned_m_s: self.vel_ned_m_s,
            air_vel_body_m_s: self.vel_ned_m_s - self.wind_ned_m_s,
            ned_from_body: UnitQuaternion::from_euler_angles(0.0, 0.0, self.heading_rad),
            omega_body_rad_s: Vector3::zeros(),
            rotor_speed_rad_s: 30.0,
            power_fraction: if self.pos_ned_m.z < 0.0 { 0.6 } else { 0.1 },
            height_agl_m: -self.pos_ned_m.z,
            on_ground: self.pos_ned_m.z > -0.01,
            controls: Controls {
                theta0_rad: 0.1,
                ..Controls::default()
            },
        }
    }

    fn set_goal(&mut self, goal: Goal) {
        self.goal = goal;
        self.goals_set.push(goal);
    }

    fn goal(&self) -> Goal {
        self.goal
    }

    fn status(&self) -> GuidanceStatus {
        self.status
    }

    fn set_wind(&mut self, wind_ned_m_s: Vector3<f64>) {
        self.wind_ned_m_s = wind_ned_m_s;
    }

    fn fault(&self) -> Option<String> {
        None
    }

    fn tunables(&self) -> Vec<Tunable> {
        vec![Tunable {
            name: "TEST_GAIN".into(),
            value: self.gain,
            min: 0.0,
            max: 10.0,
            persist: true,
        }]
    }

    fn set_tunable(&mut self, name: &str, value: f64) -> Result<(), String> {
        if name != "TEST_GAIN" {
            return Err(format!("unknown tunable {name}"));
        }
        if !(0.0..=10.0).contains(&value) {
            return Err(format!("TEST_GAIN = {value} outside 0..=10"));
        }
        self.gain = value;
        Ok(())
    }

    fn failures(&self) -> Failures {
        self.failures
    }

    fn set_failures(&mut self, failures: Failures) -> Result<(), String> {
        if failures.engine != EngineFailure::None && self.failures.engine == EngineFailure::None {
            let kind = match failures.engine {
                EngineFailure::Total => FailureKind::EnginesOut,
                _ => FailureKind::OneEngineOut,
            };
            self.detected.push(Detected {
                time_s: self.time_s,
                kind,
                description: kind.describe(&[]),
            });
        }
        self.failures = failures;
        Ok(())
    }

    fn detected_failures(&self) -> &[Detected] {
        &self.detected
    }
}
