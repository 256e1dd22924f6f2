//! Test code only: a kinematic stand-in for the real flight, so that the vehicle protocol and
//! the SITL loop are tested without the plant and the SCAS. It moves a point mass straight at
//! the goal with fixed speed limits; nothing of it is a flight model. Also the mission-item
//! builders and the small mission every mission test starts from, the vehicle configuration
//! of the tests and their ground station's address.

use crate::flight::{FlightSystem, Tunable};
use crate::geo::{GeoOrigin, Geodetic};
use crate::link::Address;
use crate::plan::{Mission, MissionItem};
use crate::vehicle::VehicleConfig;
use crate::wire::deg_to_e7;
use autopilot::failsafe::{Detected, FailureKind};
use autopilot::goal::{Goal, GuidanceStatus};
use autopilot::state::VehicleState;
use mavlink::MavHeader;
use mavlink::dialects::ardupilotmega::{MavCmd, MavFrame, MavMessage};
use nalgebra::{UnitQuaternion, Vector3};
use sim::actuators::Actuators;
use sim::aircraft::Aircraft;
use sim::controls::Controls;
use sim::failures::{EngineFailure, Failures};
use sim::plant::Schedule;

/// The ground station of the tests: MAVProxy's system and component ids.
pub const GCS: Address = Address {
    system_id: 255,
    component_id: 190,
};

/// The header of frame `sequence` from [`GCS`].
pub fn gcs_header(sequence: u8) -> MavHeader {
    MavHeader {
        system_id: u32::from(GCS.system_id),
        component_id: GCS.component_id,
        sequence,
    }
}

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
        let ned_from_body = UnitQuaternion::from_euler_angles(0.0, 0.0, self.heading_rad);
        let air_vel_body_m_s =
            ned_from_body.inverse_transform_vector(&(self.vel_ned_m_s - self.wind_ned_m_s));
        VehicleState {
            time_s: self.time_s,
            pos_ned_m: self.pos_ned_m,
            vel_ned_m_s: self.vel_ned_m_s,
            air_vel_body_m_s,
            ned_from_body,
            omega_body_rad_s: Vector3::zeros(),
            schedule: Schedule {
                airspeed_m_s: sim::schedule::airspeed_m_s(&ned_from_body, &air_vel_body_m_s),
                rotor_speed_rad_s: 30.0,
            },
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

/// Home of the mission fixtures: item 0 at 45° N, 7° E, 300 m above sea level.
pub fn fixture_home() -> MissionItem {
    mission_item(
        0,
        MavCmd::MAV_CMD_NAV_WAYPOINT,
        MavFrame::MAV_FRAME_GLOBAL,
        45.0,
        7.0,
        300.0,
    )
}

/// A mission item at (`lat_deg`, `lon_deg`) and `z` (m in a global frame), params 1–3 zero,
/// param 4 (yaw) left open, auto-continue.
pub fn mission_item(
    seq: u16,
    command: MavCmd,
    frame: MavFrame,
    lat_deg: f64,
    lon_deg: f64,
    z: f32,
) -> MissionItem {
    MissionItem {
        seq,
        frame,
        command,
        current: 0,
        autocontinue: 1,
        param1: 0.0,
        param2: 0.0,
        param3: 0.0,
        param4: f32::NAN,
        x: deg_to_e7(lat_deg),
        y: deg_to_e7(lon_deg),
        z,
    }
}

/// A DO_ item (MISSION frame) with params 1 and 2.
pub fn do_item(seq: u16, command: MavCmd, param1: f32, param2: f32) -> MissionItem {
    MissionItem {
        param1,
        param2,
        ..mission_item(seq, command, MavFrame::MAV_FRAME_MISSION, 0.0, 0.0, 0.0)
    }
}

/// [`fixture_home`], take-off to 20 m, a waypoint 100 m north at 30 m, land (heights above
/// home).
pub fn small_mission() -> Mission {
    Mission::validate(small_mission_items()).expect("the small mission is valid")
}

/// The items of [`small_mission`].
pub fn small_mission_items() -> Vec<MissionItem> {
    let rel = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT;
    vec![
        fixture_home(),
        mission_item(1, MavCmd::MAV_CMD_NAV_TAKEOFF, rel, 0.0, 0.0, 20.0),
        mission_item(2, MavCmd::MAV_CMD_NAV_WAYPOINT, rel, 45.0009, 7.0, 30.0),
        mission_item(3, MavCmd::MAV_CMD_NAV_LAND, rel, 0.0, 0.0, 0.0),
    ]
}

/// The MISSION_ITEM_INT that carries `it` to system 1, component 1.
pub fn item_int(it: &MissionItem) -> MavMessage {
    MavMessage::MISSION_ITEM_INT(crate::wire::item_to_int(
        it,
        crate::link::Address {
            system_id: 1,
            component_id: 1,
        },
    ))
}

/// Where the vehicle fixtures stand: Toulouse, ground at 150 m above sea level.
pub const FIXTURE_ORIGIN: Geodetic = Geodetic {
    lat_deg: 43.6,
    lon_deg: 1.45,
    alt_m: 150.0,
};

/// The default aircraft's actuators, read once.
static ACTUATORS: std::sync::OnceLock<Actuators> = std::sync::OnceLock::new();

/// A test vehicle's configuration: system 1, the NED origin at `origin`, the default
/// aircraft's actuators, started at `start_unix_us` (µs), nothing stored on disk.
pub fn vehicle_config(origin: Geodetic, start_unix_us: u64) -> VehicleConfig {
    VehicleConfig {
        system_id: 1,
        origin: GeoOrigin::new(origin),
        actuators: *ACTUATORS.get_or_init(|| Aircraft::default_aircraft().actuators),
        start_unix_us,
        state_dir: None,
    }
}
