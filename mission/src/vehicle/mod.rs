//! The MAVLink vehicle, sans-IO: decoded messages in (with the link time, the sender's address
//! and the flight to act on), messages out and guidance goals set on the [`FlightSystem`].
//!
//! It holds the vehicle's state that is not the aircraft's: armed or not, the flight mode
//! (ArduCopter numbers, see [`FlightMode`]), home, the cruise speed, the velocity-setpoint
//! watchdog, the RTL sequence. Modes become goals:
//!
//! - disarmed: [`Goal::Idle`]; armed on the ground: `Idle` until a take-off (NAV_TAKEOFF in
//!   GUIDED) or a mission (AUTO);
//! - GUIDED: take-off, go-to (DO_REPOSITION, position setpoints, MISSION_ITEM_INT or the
//!   legacy MISSION_ITEM with current = 2 and NAV_WAYPOINT, as dronekit's `simple_goto` sends),
//!   velocity setpoints, otherwise hold;
//! - headings, in every mode that holds or flies to a point (not AUTO, whose items give
//!   theirs): CONDITION_YAW turns to an angle (absolute, or relative clockwise or
//!   anticlockwise) at its rate, slewing the goal's heading in simulation time; DO_SET_ROI /
//!   DO_SET_ROI_LOCATION point the heading at a location while flying until DO_SET_ROI_NONE,
//!   a CONDITION_YAW, a setpoint with a yaw or a mode change; NAV_LOITER_UNLIM switches to
//!   LOITER (hold), as ArduCopter does;
//! - STABILIZE, ALT_HOLD, LOITER, POSHOLD, BRAKE: there are no sticks, so each holds the
//!   position and heading it had on entry;
//! - LAND: descend where it is; RTL: climb to RTL_HEIGHT above home (or stay higher), fly home
//!   at the cruise speed, land;
//! - AUTO: the mission executor's goals;
//! - touch-down in LAND, RTL, AUTOROTATE or at a mission's landing disarms;
//! - a failure the flight's monitors report is announced (a CRITICAL STATUSTEXT; SYS_STATUS and
//!   HEARTBEAT follow it) and, armed in the air, answered by [`failsafe::response`]: AUTOROTATE
//!   (26, entered on a total power loss only), RTL or LAND.
//!
//! Commands for equipment the vehicle does not have (DO_SET_SERVO, DO_SET_RELAY, the fence,
//! camera, mount, gripper, parachute, winch) are refused with a STATUSTEXT saying why.
//! STATUSTEXTs longer than 50 bytes go in chunks (id and chunk_seq); the same warning is sent
//! at most once per [`REPEAT_TEXT_S`] of simulation time, the next one saying how many were held back
//! (a setpoint refused at 20 Hz says so every few seconds, not 20 times a second). MAVLink FTP
//! serves the parameter file ([`crate::ftp`]).
//!
//! The messages are read into typed requests, SI units and frames resolved, by [`crate::wire`];
//! the handlers are split by what they serve: `modes` (arming, take-off, LAND, mode changes,
//! the link-loss and failure responses), `commands` (COMMAND_LONG / COMMAND_INT and their
//! ACK), `setpoints` (GUIDED setpoints and guided go-to items), `auto` (AUTO and the stored
//! mission) and `texts` (STATUSTEXT chunking and the repeat limit).
//!
//! Two clocks come in, as in ArduPilot's SITL: simulation time (in the flight's state) for
//! everything the vehicle does, the velocity-setpoint timeout, the link-loss failsafe, stream
//! rates and the STATUSTEXT repeat limit included (at a speed-up, a ground station sees the
//! vehicle's behaviour sped up, as the flight); link time (wall seconds since start) only for
//! the mission transfer's retries and time-outs, which pace the ground station's exchange.

// Clients still send the superseded frames (GLOBAL_INT, BODY_NED, ...), SET_MODE,
// REQUEST_DATA_STREAM, GET_HOME_POSITION and REQUEST_AUTOPILOT_CAPABILITIES: they are served.
#![allow(deprecated)]

mod auto;
mod commands;
mod modes;
mod setpoints;
#[cfg(test)]
mod test_support;
mod texts;

pub use commands::DEFAULT_YAW_RATE_DEG_S;
pub use texts::REPEAT_TEXT_S;

use crate::dialect::*;
use crate::executor::{Executor, ExecutorEvent, SetCurrentError};
use crate::flight::FlightSystem;
use crate::ftp::FtpServer;
use crate::geo::{GeoOrigin, Geodetic};
use crate::link::{Address, Destination, Outgoing};
use crate::params::{Params, names};
use crate::plan::Mission;
use crate::store;
use crate::streams::{self, Scheduler};
use crate::telemetry::{self, FlightMode, Home, MissionProgress, Snapshot};
use crate::transfer::{Handled, MissionContext, MissionTransfer};
use crate::wire::{self, AltitudeRef, Command, FrameError, GuidedItem, Setpoint};
use autopilot::failsafe::{self, Detected, FailureKind, Response};
use autopilot::goal::Goal;
use autopilot::guidance::{BANK_MAX_TUNABLE, GuidanceLimits};
use commands::YawSlew;
use mavlink::MessageData;
use modes::{ARMABLE_MODES, LinkFailsafe, NotFlying};
use nalgebra::Vector3;
use setpoints::{SetpointError, within_reach};
use sim::actuators::Actuators;
use sim::angle::wrap_pi;
use std::cell::{Cell, RefCell};
use std::path::PathBuf;

/// Our component id (the autopilot).
pub const COMPONENT_ID: u8 = 1;

/// Fixed settings of one vehicle.
#[derive(Debug, Clone)]
pub struct VehicleConfig {
    /// Our system id.
    pub system_id: u8,
    /// The NED origin of the flight (initial home): the `--home` position.
    pub origin: GeoOrigin,
    /// The actuators' position ranges, for the PWM mapping of SERVO_OUTPUT_RAW.
    pub actuators: Actuators,
    /// Wall-clock UNIX time at the start (µs), for SYSTEM_TIME.
    pub start_unix_us: u64,
    /// Where the stored mission is kept (`None`: in memory only).
    pub state_dir: Option<PathBuf>,
}

/// Why a mission was not stored.
#[derive(Debug)]
pub enum MissionStoreError {
    /// AUTO is flying the stored mission.
    FlyingAuto,
    /// It was taken but could not be saved in the state directory `dir`.
    Save { dir: PathBuf, error: std::io::Error },
}

impl std::fmt::Display for MissionStoreError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::FlyingAuto => write!(f, "the mission cannot be replaced while AUTO flies it"),
            Self::Save { dir, error } => {
                write!(f, "cannot save the mission in {}: {error}", dir.display())
            }
        }
    }
}

impl std::error::Error for MissionStoreError {}

/// The RTL sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rtl {
    /// Flying home at the return height.
    Return,
    /// Descending at home.
    Landing,
}

/// The vehicle protocol state.
pub struct Vehicle {
    config: VehicleConfig,
    params: Params,
    scheduler: Scheduler,
    mode: FlightMode,
    armed: bool,
    home: Home,
    /// Speed of go-to goals (m/s): CRUISE_SPEED until DO_CHANGE_SPEED.
    cruise_speed_m_s: f64,
    /// Simulation time until which the last velocity setpoint holds (s).
    velocity_until_sim_s: Option<f64>,
    rtl: Option<Rtl>,
    fault_reported: bool,
    /// The failures reported by the aircraft's monitors and announced, in order.
    failures_seen: Vec<FailureKind>,
    /// The stored mission (item 0 is home).
    mission: Mission,
    transfer: MissionTransfer,
    executor: Executor,
    /// The executor has completed the last item.
    mission_finished: bool,
    /// Simulation time of the last ground-station HEARTBEAT (s).
    gcs_heartbeat_sim_s: Option<f64>,
    /// The link-loss failsafe's stage, while it is active.
    link_failsafe: Option<LinkFailsafe>,
    /// MAVLink FTP (the parameter file).
    ftp: FtpServer,
    /// A CONDITION_YAW turn in progress.
    yaw_slew: Option<YawSlew>,
    /// The region of interest the heading points at (NED, m).
    roi_ned_m: Option<Vector3<f64>>,
    /// The id of the last chunked STATUSTEXT.
    text_id: Cell<u16>,
    /// Simulation time of the message being handled, the step or the poll (s), for the
    /// STATUSTEXT repeat limit.
    now_sim_s: Cell<f64>,
    /// Texts sent recently: text, simulation time sent, repeats held back since.
    recent_texts: RefCell<Vec<(String, f64, u32)>>,
}

/// How a command was answered, and why when not accepted.
type Reply = (MavResult, Option<String>);

fn accepted() -> Reply {
    (MavResult::MAV_RESULT_ACCEPTED, None)
}

fn denied(why: impl Into<String>) -> Reply {
    (MavResult::MAV_RESULT_DENIED, Some(why.into()))
}

fn unsupported(why: impl Into<String>) -> Reply {
    (MavResult::MAV_RESULT_UNSUPPORTED, Some(why.into()))
}

/// A float parameter left open: NaN (the MAVLink convention), or −1 where a command uses it.
fn open(v: f32) -> bool {
    v.is_nan()
}

/// A float parameter that is a whole number, 0 or more (an item, a message id).
fn whole(v: f32) -> bool {
    !open(v) && v >= 0.0 && v.fract() == 0.0
}

impl Vehicle {
    /// A disarmed vehicle in STABILIZE with home at the origin. `params` is the loaded
    /// parameter table ([`Params::load`] has been applied).
    pub fn new(config: VehicleConfig, params: Params) -> Self {
        let origin = config.origin.origin();
        let cruise = params.vehicle(names::CRUISE_SPEED);
        Self {
            home: Home {
                position: origin,
                pos_ned_m: Vector3::zeros(),
            },
            params,
            scheduler: Scheduler::new(),
            mode: FlightMode::Stabilize,
            armed: false,
            cruise_speed_m_s: cruise,
            velocity_until_sim_s: None,
            rtl: None,
            fault_reported: false,
            failures_seen: Vec::new(),
            mission: Mission::default(),
            transfer: MissionTransfer::new(Address {
                system_id: config.system_id,
                component_id: COMPONENT_ID,
            }),
            executor: Executor::new(),
            mission_finished: false,
            gcs_heartbeat_sim_s: None,
            link_failsafe: None,
            ftp: FtpServer::new(),
            yaw_slew: None,
            roi_ned_m: None,
            text_id: Cell::new(0),
            now_sim_s: Cell::new(0.0),
            recent_texts: RefCell::new(Vec::new()),
            config,
        }
    }

    /// Replaces the stored mission (a `--mission` file or the state directory's) and saves
    /// it; not while AUTO flies one.
    pub fn set_mission(&mut self, mission: Mission) -> Result<(), MissionStoreError> {
        if self.mode == FlightMode::Auto && self.armed {
            return Err(MissionStoreError::FlyingAuto);
        }
        self.store_mission(mission)
    }

    /// The stored mission.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    fn store_mission(&mut self, mission: Mission) -> Result<(), MissionStoreError> {
        self.mission = mission;
        self.executor.reset();
        self.mission_finished = false;
        match &self.config.state_dir {
            Some(dir) => store::save(dir, &self.mission).map_err(|error| MissionStoreError::Save {
                dir: dir.clone(),
                error,
            }),
            None => Ok(()),
        }
    }

    /// Our system id.
    pub fn system_id(&self) -> u8 {
        self.config.system_id
    }

    /// The current flight mode.
    pub fn mode(&self) -> FlightMode {
        self.mode
    }

    /// Whether the vehicle is armed.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// The parameter table.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The SITL loop's speed-up (SIM_SPEEDUP).
    pub fn speedup(&self) -> f64 {
        self.params.vehicle(names::SIM_SPEEDUP)
    }

    /// The cruise speed of go-to goals (m/s).
    pub fn cruise_speed_m_s(&self) -> f64 {
        self.cruise_speed_m_s
    }

    /// Applies the wind parameters to the flight, puts home where the aircraft stands (the
    /// point on the ground under its CG, at the `--home` ground altitude: the flight reports
    /// the position of that point, so relative altitudes and LOCAL_POSITION_NED z read 0 on
    /// the ground and take-off heights count from there, as ArduPilot's do) and announces
    /// the vehicle: a STATUSTEXT that names compound-sitl, and HOME_POSITION.
    pub fn start(&mut self, flight: &mut dyn FlightSystem) -> Vec<Outgoing> {
        self.apply_wind(flight);
        let here = flight.state().pos_ned_m;
        self.home = Home {
            position: self.config.origin.to_geodetic(&here),
            pos_ned_m: here,
        };
        self.executor.set_home(self.home.position);
        let mut out = self.text(
            MavSeverity::MAV_SEVERITY_INFO,
            &format!(
                "compound-sitl {} (not ArduPilot): compound helicopter",
                env!("CARGO_PKG_VERSION")
            ),
        );
        out.push(broadcast(
            self.snapshot_message(flight, HOME_POSITION_DATA::ID),
        ));
        out
    }

    fn apply_wind(&self, flight: &mut dyn FlightSystem) {
        let speed = self.params.vehicle(names::SIM_WIND_SPD);
        // The wind blows *from* SIM_WIND_DIR: the air moves the opposite way.
        let from = self.params.vehicle(names::SIM_WIND_DIR).to_radians();
        flight.set_wind(Vector3::new(-speed * from.cos(), -speed * from.sin(), 0.0));
    }

    fn snapshot_message(&self, flight: &dyn FlightSystem, id: u32) -> MavMessage {
        let state = flight.state();
        let status = flight.status();
        let goal = flight.goal();
        self.snapshot(flight, &state, &status, &goal)
            .build(id)
            .expect("a streamed message id")
    }

    fn snapshot<'a>(
        &'a self,
        flight: &dyn FlightSystem,
        state: &'a autopilot::state::VehicleState,
        status: &'a autopilot::goal::GuidanceStatus,
        goal: &'a Goal,
    ) -> Snapshot<'a> {
        let faulted = flight.fault().is_some();
        Snapshot {
            state,
            status,
            goal,
            origin: &self.config.origin,
            home: &self.home,
            actuators: &self.config.actuators,
            mode: self.mode,
            armed: self.armed,
            armable: !self.armed
                && !faulted
                && (state.on_ground || !self.arming_checks())
                && ARMABLE_MODES.contains(&self.mode),
            faulted,
            failures: &self.failures_seen,
            mission: MissionProgress {
                current_seq: self.executor.current(),
                count: self.mission.len(),
                active: self.mode == FlightMode::Auto && self.executor.running(),
                finished: self.mission_finished,
            },
            start_unix_us: self.config.start_unix_us,
        }
    }

    /// Home and the distance limit of mission uploads (MIS_MAX_DIST).
    pub fn mission_context(&self) -> MissionContext {
        MissionContext {
            home: self.home.position,
            max_distance_m: self.params.vehicle(names::MIS_MAX_DIST),
        }
    }

    /// Whether a message addressed to (`system`, `component`) is for us: 0 or ours.
    fn for_us(&self, system: u8, component: u8) -> bool {
        (system == 0 || system == self.config.system_id)
            && (component == 0 || component == COMPONENT_ID)
    }

    /// One received message from `from` at link time `link_s`.
    pub fn handle(
        &mut self,
        link_s: f64,
        from: Address,
        msg: &MavMessage,
        flight: &mut dyn FlightSystem,
    ) -> Vec<Outgoing> {
        self.now_sim_s.set(flight.state().time_s);
        let mut out = Vec::new();
        let ctx = self.mission_context();
        match self
            .transfer
            .handle(link_s, from, msg, &self.mission, &ctx, &mut out)
        {
            Handled::Ignored => {}
            Handled::Handled => return out,
            Handled::Replaced(mission) => {
                self.mission_replaced(mission, flight, &mut out);
                return out;
            }
            Handled::Cleared => {
                self.mission_replaced(Mission::default(), flight, &mut out);
                return out;
            }
        }
        match msg {
            MavMessage::COMMAND_LONG(c) if self.for_us(c.target_system, c.target_component) => {
                self.command(from, &Command::from_long(c), flight, &mut out);
            }
            MavMessage::COMMAND_INT(c) if self.for_us(c.target_system, c.target_component) => {
                self.command(from, &Command::from_int(c), flight, &mut out);
            }
            MavMessage::HEARTBEAT(h) if h.mavtype == MavType::MAV_TYPE_GCS => {
                self.gcs_heartbeat_sim_s = Some(flight.state().time_s);
                if self.link_failsafe.take().is_some() {
                    out.extend(self.info("Link regained"));
                }
            }
            MavMessage::SET_MODE(m)
                if self.for_us(m.target_system, 0)
                    && m.base_mode
                        .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) =>
            {
                let (_, why) = self.set_mode_number(f64::from(m.custom_mode), flight);
                if let Some(why) = why {
                    out.extend(self.warning(&why.to_string()));
                }
            }
            MavMessage::PARAM_REQUEST_LIST(p)
                if self.for_us(p.target_system, p.target_component) =>
            {
                self.params.handle_request_list(from, &mut out);
            }
            MavMessage::PARAM_REQUEST_READ(p)
                if self.for_us(p.target_system, p.target_component) =>
            {
                self.params.handle_request_read(from, p, &mut out);
            }
            MavMessage::PARAM_SET(p) if self.for_us(p.target_system, p.target_component) => {
                match self.params.handle_set(p, flight, &mut out) {
                    Ok(name) => self.param_changed(&name, flight),
                    Err(e) => out.extend(self.warning(&e.to_string())),
                }
            }
            MavMessage::REQUEST_DATA_STREAM(r)
                if self.for_us(r.target_system, r.target_component) =>
            {
                self.scheduler.request_data_stream(
                    r.req_stream_id as u8,
                    r.req_message_rate,
                    r.start_stop == 1,
                    flight.state().time_s,
                );
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(s)
                if self.for_us(s.target_system, s.target_component) =>
            {
                let r = Setpoint::from_local(s)
                    .map_err(SetpointError::Frame)
                    .and_then(|sp| self.setpoint(&sp, flight));
                if let Err(why) = r {
                    out.extend(self.warning(&why.to_string()));
                }
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(s)
                if self.for_us(s.target_system, s.target_component) =>
            {
                let r = Setpoint::from_global(s)
                    .map_err(SetpointError::Frame)
                    .and_then(|sp| self.setpoint(&sp, flight));
                if let Err(why) = r {
                    out.extend(self.warning(&why.to_string()));
                }
            }
            // The SCAS tracks velocities and heading, not attitudes: refused (the text is
            // rate-limited as every repeated one).
            MavMessage::SET_ATTITUDE_TARGET(s)
                if self.for_us(s.target_system, s.target_component) =>
            {
                out.extend(self.warning("SET_ATTITUDE_TARGET unsupported: use velocity setpoints"));
            }
            MavMessage::MISSION_SET_CURRENT(m)
                if self.for_us(m.target_system, m.target_component) =>
            {
                match self.set_current(m.seq, flight) {
                    Ok(()) => out.push(broadcast(
                        self.snapshot_message(flight, MISSION_CURRENT_DATA::ID),
                    )),
                    Err(why) => out.extend(self.warning(&why.to_string())),
                }
            }
            MavMessage::MISSION_ITEM_INT(m)
                if m.current == 2 && self.for_us(m.target_system, m.target_component) =>
            {
                self.guided_item(from, &GuidedItem::from_int(m), flight, &mut out);
            }
            MavMessage::MISSION_ITEM(m)
                if m.current == 2 && self.for_us(m.target_system, m.target_component) =>
            {
                self.guided_item(from, &GuidedItem::from_float(m), flight, &mut out);
            }
            MavMessage::FILE_TRANSFER_PROTOCOL(m)
                if m.target_network == 0 && self.for_us(m.target_system, m.target_component) =>
            {
                out.extend(self.ftp.handle(from, m, &self.params));
            }
            _ => {}
        }
        out
    }

    fn param_changed(&mut self, name: &str, flight: &mut dyn FlightSystem) {
        match name {
            names::SIM_WIND_SPD | names::SIM_WIND_DIR => self.apply_wind(flight),
            names::CRUISE_SPEED => {
                self.cruise_speed_m_s = self.params.vehicle(names::CRUISE_SPEED);
            }
            names::SPEED_MAX => {
                self.cruise_speed_m_s = self
                    .cruise_speed_m_s
                    .min(self.params.vehicle(names::SPEED_MAX));
            }
            _ => {}
        }
    }

    fn set_goal(&self, flight: &mut dyn FlightSystem, goal: Goal) {
        if flight.goal() != goal {
            flight.set_goal(goal);
        }
    }

    /// After each step of the flight (simulation time): take-off complete → hold, RTL's
    /// sequence, touch-down → disarm, a plant fault reported once.
    pub fn after_step(&mut self, flight: &mut dyn FlightSystem) -> Vec<Outgoing> {
        self.now_sim_s.set(flight.state().time_s);
        let mut out = Vec::new();
        if let Some(fault) = flight.fault()
            && !self.fault_reported
        {
            self.fault_reported = true;
            out.extend(self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                &format!("plant fault: {fault}"),
            ));
        }
        self.failure_check(flight, &mut out);
        if !self.armed {
            return out;
        }
        self.link_failsafe_check(flight, &mut out);
        self.setpoint_timeout_check(flight, &mut out);
        if self.mode == FlightMode::Auto {
            self.run_executor(flight, &mut out);
            self.steer_heading(flight);
            return out;
        }
        let status = flight.status();
        match flight.goal() {
            Goal::Takeoff { height_m } if status.reached => {
                self.hold_at_takeoff_height(flight, height_m);
                out.extend(self.info("Takeoff complete"));
            }
            Goal::GoTo { .. } if self.rtl == Some(Rtl::Return) && status.reached => {
                self.rtl = Some(Rtl::Landing);
                self.set_goal(flight, Goal::Land { at_ned_m: None });
            }
            Goal::Land { .. } | Goal::Autorotate { .. } if status.landed => {
                self.disarm(flight);
                out.extend(self.info("Landed: disarmed"));
            }
            _ => {}
        }
        self.steer_heading(flight);
        out
    }

    /// Between steps: the mission transfer's retries and time-outs at link time `link_s`, and
    /// the telemetry due at the flight's simulation time.
    pub fn poll(&mut self, link_s: f64, flight: &mut dyn FlightSystem) -> Vec<Outgoing> {
        let now_s = flight.state().time_s;
        self.now_sim_s.set(now_s);
        let mut out = Vec::new();
        self.transfer.poll(link_s, &mut out);
        let ids = self.scheduler.due(now_s);
        if !ids.is_empty() {
            let state = flight.state();
            let status = flight.status();
            let goal = flight.goal();
            let snap = self.snapshot(flight, &state, &status, &goal);
            out.extend(
                ids.into_iter()
                    .filter_map(|id| snap.build(id))
                    .map(broadcast),
            );
        }
        out
    }
}

fn broadcast(message: MavMessage) -> Outgoing {
    Outgoing {
        destination: Destination::Broadcast,
        message,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::test_support::*;

    #[test]
    fn heartbeat_says_arducopter_heli_and_follows_arming() {
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        let h = heartbeat(&mut v, &mut f);
        assert_eq!(h.mavtype, MavType::MAV_TYPE_HELICOPTER);
        assert_eq!(h.autopilot, MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA);
        assert_eq!(h.custom_mode, 0);
        assert!(
            h.base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
        );
        assert!(
            !h.base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED)
        );
        assert_eq!(h.system_status, MavState::MAV_STATE_STANDBY);
        set_mode(&mut v, &mut f, FlightMode::Guided);
        arm(&mut v, &mut f);
        let h = heartbeat(&mut v, &mut f);
        assert_eq!(h.custom_mode, 4);
        assert!(
            h.base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED)
        );
        assert_eq!(h.system_status, MavState::MAV_STATE_ACTIVE);
        // SYS_STATUS: armed, so arming is no longer "armable"; the absent fence is not breached
        f.time_s += 0.5;
        let status = v
            .poll(0.0, &mut f)
            .into_iter()
            .find_map(|o| match o.message {
                MavMessage::SYS_STATUS(s) => Some(s),
                _ => None,
            })
            .expect("SYS_STATUS at 2 Hz");
        let prearm = MavSysStatusSensor::MAV_SYS_STATUS_PREARM_CHECK;
        let fence = MavSysStatusSensor::MAV_SYS_STATUS_GEOFENCE;
        assert!(status.onboard_control_sensors_present.contains(prearm));
        assert!(!status.onboard_control_sensors_health.contains(prearm));
        assert!(status.onboard_control_sensors_health.contains(fence));
        assert!(!status.onboard_control_sensors_present.contains(fence));
        assert!(
            status
                .onboard_control_sensors_health
                .contains(MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_GPS)
        );
        // the start-up text names the simulator
        let start = v.start(&mut f);
        assert!(start.iter().any(|o| matches!(&o.message,
            MavMessage::STATUSTEXT(s) if s.text.to_str().unwrap().contains("compound-sitl"))));
    }

    #[test]
    fn parameters_go_out_with_their_types_and_over_ftp() {
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        let out = v.handle(0.0, GCS, &param_set(names::SYSID_THISMAV, 3.0), &mut f);
        let value = out
            .iter()
            .find_map(|o| match &o.message {
                MavMessage::PARAM_VALUE(p) => Some(p.clone()),
                _ => None,
            })
            .unwrap();
        assert_eq!(value.param_type, MavParamType::MAV_PARAM_TYPE_INT16);
        assert_eq!(value.param_value, 3.0);
        let out = v.handle(0.0, GCS, &param_set(names::SYSID_THISMAV, 3.5), &mut f);
        assert!(
            texts(&out).concat().contains("whole number"),
            "{:?}",
            texts(&out)
        );
        assert_eq!(v.params().get(names::SYSID_THISMAV), Some(3.0));
        // FILE_TRANSFER_PROTOCOL reaches the FTP server; replies go to the requester
        let open = crate::ftp::Payload {
            seq: 1,
            session: 0,
            opcode: crate::ftp::op::OPEN_FILE_RO,
            req_opcode: 0,
            burst_complete: false,
            offset: 0,
            data: crate::ftp::PARAM_FILE.as_bytes().to_vec(),
        };
        let msg = MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload: open.encode(),
        });
        let out = v.handle(0.0, GCS, &msg, &mut f);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].destination, Destination::To(GCS));
        match &out[0].message {
            MavMessage::FILE_TRANSFER_PROTOCOL(p) => {
                let reply = crate::ftp::Payload::decode(&p.payload);
                assert_eq!(reply.opcode, crate::ftp::op::ACK);
                let size = u32::from_le_bytes(reply.data[..4].try_into().unwrap()) as usize;
                assert_eq!(
                    size,
                    v.params()
                        .packed(false, 0, usize::MAX, crate::ftp::DATA_MAX)
                        .len()
                );
            }
            m => panic!("{m:?}"),
        }
    }
    #[test]
    fn params_refuse_out_of_range_and_persist() {
        let dir = std::env::temp_dir().join(format!("vehicle-params-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut f = PointMass::new();
        let mut v = vehicle(&f, Some(&dir));
        // out of range: the old value is echoed, nothing changes
        let out = v.handle(0.0, GCS, &param_set("CRUISE_SPEED", 90.0), &mut f);
        assert_eq!(param_values(&out), vec![("CRUISE_SPEED".to_string(), 20.0)]);
        assert!(!dir.join(crate::params::PARAMS_FILE).exists());
        let out = v.handle(0.0, GCS, &param_set("CRUISE_SPEED", 45.0), &mut f);
        assert_eq!(param_values(&out), vec![("CRUISE_SPEED".to_string(), 45.0)]);
        assert_eq!(v.cruise_speed_m_s(), 45.0);
        // a tunable of the flight goes to the flight
        v.handle(0.0, GCS, &param_set("TEST_GAIN", 2.5), &mut f);
        assert_eq!(f.gain, 2.5);
        // wind
        v.handle(0.0, GCS, &param_set("SIM_WIND_SPD", 10.0), &mut f);
        v.handle(0.0, GCS, &param_set("SIM_WIND_DIR", 90.0), &mut f);
        assert!((f.wind_ned_m_s - Vector3::new(0.0, -10.0, 0.0)).norm() < 1e-9);
        // the list: every parameter, indexed, counted
        let out = v.handle(
            0.0,
            GCS,
            &MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
                target_system: 1,
                target_component: 1,
            }),
            &mut f,
        );
        let values = param_values(&out);
        assert_eq!(values.len(), v.params().len());
        assert!(values.contains(&("TEST_GAIN".to_string(), 2.5)));
        // a restart reads them back
        let mut f2 = PointMass::new();
        let mut params = Params::new(f2.tunables(), Some(&dir));
        assert!(params.load(&mut f2).is_empty());
        assert_eq!(params.get("CRUISE_SPEED"), Some(45.0));
        assert_eq!(f2.gain, 2.5);
        // read by name
        let v2 = Vehicle::new(v.config.clone(), params);
        let mut out = Vec::new();
        v2.params().handle_request_read(
            GCS,
            &PARAM_REQUEST_READ_DATA {
                target_system: 1,
                target_component: 1,
                param_id: "SIM_WIND_DIR".into(),
                param_index: -1,
            },
            &mut out,
        );
        assert_eq!(param_values(&out), vec![("SIM_WIND_DIR".to_string(), 90.0)]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn message_interval_changes_the_stream_rate() {
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        let count = |v: &mut Vehicle, f: &mut PointMass, from: f64| {
            (0..1000)
                .map(|i| {
                    f.time_s = from + i as f64 * 1e-3;
                    v.poll(0.0, f)
                        .iter()
                        .filter(|o| matches!(o.message, MavMessage::ATTITUDE(_)))
                        .count()
                })
                .sum::<usize>()
        };
        // Rates count simulation time: the link time passed to poll stays at 0.
        assert_eq!(count(&mut v, &mut f, 0.0), 10);
        f.time_s = 1.0;
        let out = v.handle(
            1.0,
            GCS,
            &long(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, &[30.0, 20_000.0]),
            &mut f,
        );
        assert_eq!(
            ack(&out, MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(count(&mut v, &mut f, 1.0), 50);
    }

    #[test]
    fn servo_outputs_map_the_actuator_range_to_pwm() {
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        let act = v.config.actuators;
        let theta0 = &act.channels[3];
        let mid = 0.5 * (theta0.min_rad + theta0.max_rad);
        f.pos_ned_m.z = 0.0;
        let servo = |v: &mut Vehicle, f: &mut PointMass| {
            command(v, f, MavCmd::MAV_CMD_REQUEST_MESSAGE, &[36.0])
                .into_iter()
                .find_map(|o| match o.message {
                    MavMessage::SERVO_OUTPUT_RAW(s) => Some(s),
                    _ => None,
                })
                .unwrap()
        };
        // the double's θ0 is 0.1 rad
        let s = servo(&mut v, &mut f);
        assert_eq!(
            s.servo4_raw,
            telemetry::pwm_us(0.1, theta0.min_rad, theta0.max_rad)
        );
        assert!(s.servo4_raw > 1000 && s.servo4_raw < 2000);
        assert_eq!(telemetry::pwm_us(mid, theta0.min_rad, theta0.max_rad), 1500);
        assert_eq!(s.servo7_raw, 0);
    }
}
