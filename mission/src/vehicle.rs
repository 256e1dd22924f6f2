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
//! at most once per [`REPEAT_TEXT_S`] of link time, the next one saying how many were held back
//! (a setpoint refused at 20 Hz says so every few seconds, not 20 times a second). MAVLink FTP
//! serves the parameter file ([`crate::ftp`]).
//!
//! Two clocks come in: simulation time (in the flight's state; everything the flight does) and
//! link time (wall seconds since start; used only for what concerns the ground station: the
//! velocity-setpoint timeout, stream rates and the mission-transfer timeouts).

// Clients still send the superseded frames (GLOBAL_INT, BODY_NED, ...), SET_MODE,
// REQUEST_DATA_STREAM, GET_HOME_POSITION and REQUEST_AUTOPILOT_CAPABILITIES: they are served.
#![allow(deprecated)]

use crate::dialect::*;
use crate::executor::{Executor, ExecutorEvent};
use crate::flight::FlightSystem;
use crate::ftp::FtpServer;
use crate::geo::{GeoOrigin, Geodetic};
use crate::link::{Address, Destination, Outgoing};
use crate::params::{Params, names};
use crate::plan::Mission;
use crate::store;
use crate::telemetry::{self, FlightMode, Home, MissionProgress, Scheduler, Snapshot};
use crate::transfer::{Handled, MissionContext, MissionTransfer};
use autopilot::failsafe::{self, Detected, FailureKind, Response};
use autopilot::goal::Goal;
use autopilot::guidance::{BANK_MAX_TUNABLE, GuidanceLimits};
use mavlink::MessageData;
use nalgebra::Vector3;
use sim::actuators::Actuators;
use sim::angle::wrap_pi;
use std::cell::{Cell, RefCell};
use std::path::PathBuf;

/// Our component id (the autopilot).
pub const COMPONENT_ID: u8 = 1;

/// COMPONENT_ARM_DISARM param 2 that forces arming or disarming (ArduPilot's magic numbers).
const FORCE_ARM_MAGIC: f32 = 2989.0;
const FORCE_DISARM_MAGIC: f32 = 21196.0;

/// Link time (s) within which a STATUSTEXT of the same text is not sent again.
pub const REPEAT_TEXT_S: f64 = 5.0;
/// Turn rate of a CONDITION_YAW that gives none (deg/s): the guidance's hover yaw-rate limit,
/// which also bounds faster requests.
pub const DEFAULT_YAW_RATE_DEG_S: f64 = 15.0;
/// Distinct texts remembered for the repeat limit.
const MAX_RECENT_TEXTS: usize = 64;
/// Closer than this to the ROI (m, horizontally), the heading is kept.
const ROI_MIN_DISTANCE_M: f64 = 1.0;

/// Modes in which the vehicle may be armed (as ArduCopter: not in RTL, LAND or BRAKE).
const ARMABLE_MODES: [FlightMode; 6] = [
    FlightMode::Stabilize,
    FlightMode::AltHold,
    FlightMode::Guided,
    FlightMode::Loiter,
    FlightMode::PosHold,
    FlightMode::Auto,
];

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
    /// Link time until which the last velocity setpoint holds (s).
    velocity_until_link_s: Option<f64>,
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
    /// Link time of the message being handled or the poll (s), for the STATUSTEXT limit.
    link_now_s: Cell<f64>,
    /// Texts sent recently: text, link time sent, repeats held back since.
    recent_texts: RefCell<Vec<(String, f64, u32)>>,
}

/// A CONDITION_YAW turn: the goal's heading moves from `heading_rad` to `target_rad` at
/// `rate_rad_s` in the direction `direction` (+1 clockwise, −1 anticlockwise).
#[derive(Debug, Clone, Copy, PartialEq)]
struct YawSlew {
    heading_rad: f64,
    target_rad: f64,
    rate_rad_s: f64,
    direction: f64,
}

/// The stages of the link-loss failsafe (FS_GCS_*): hold first, then return to launch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LinkFailsafe {
    Hold,
    Rtl,
}

/// A COMMAND_LONG or COMMAND_INT, with COMMAND_INT's coordinates as degrees (global frames)
/// or metres (local frames).
#[derive(Debug, Clone, Copy)]
struct Command {
    command: MavCmd,
    params: [f32; 4],
    /// param 5/6: latitude/longitude (deg) in a global frame.
    x: f64,
    y: f64,
    /// param 7.
    z: f32,
    /// The COMMAND_INT's frame; `None` for COMMAND_LONG (global, altitude above sea level).
    frame: Option<MavFrame>,
}

/// How a command was answered, and why when not accepted.
type Reply = (MavResult, Option<String>);

fn accepted() -> Reply {
    (MavResult::MAV_RESULT_ACCEPTED, None)
}

fn denied(why: impl Into<String>) -> Reply {
    (MavResult::MAV_RESULT_DENIED, Some(why.into()))
}

/// A float parameter left open: NaN (the MAVLink convention), or −1 where a command uses it.
fn open(v: f32) -> bool {
    v.is_nan()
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
            velocity_until_link_s: None,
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
            link_now_s: Cell::new(0.0),
            recent_texts: RefCell::new(Vec::new()),
            config,
        }
    }

    /// Replaces the stored mission (a `--mission` file or the state directory's) and saves
    /// it; not while AUTO flies one.
    pub fn set_mission(&mut self, mission: Mission) -> Result<(), String> {
        if self.mode == FlightMode::Auto && self.armed {
            return Err("the mission cannot be replaced while AUTO flies it".into());
        }
        self.store_mission(mission)
    }

    /// The stored mission.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    fn store_mission(&mut self, mission: Mission) -> Result<(), String> {
        self.mission = mission;
        self.executor.reset();
        self.mission_finished = false;
        match &self.config.state_dir {
            Some(dir) => store::save(dir, &self.mission)
                .map_err(|e| format!("cannot save the mission in {}: {e}", dir.display())),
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
        self.link_now_s.set(link_s);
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
                let cmd = Command {
                    command: c.command,
                    params: [c.param1, c.param2, c.param3, c.param4],
                    x: f64::from(c.param5),
                    y: f64::from(c.param6),
                    z: c.param7,
                    frame: None,
                };
                self.command(link_s, from, &cmd, flight, &mut out);
            }
            MavMessage::COMMAND_INT(c) if self.for_us(c.target_system, c.target_component) => {
                let global = is_global(c.frame);
                let scale = if global { 1e-7 } else { 1e-4 };
                let coord = |v: i32| {
                    if v == i32::MAX {
                        f64::NAN
                    } else {
                        f64::from(v) * scale
                    }
                };
                let cmd = Command {
                    command: c.command,
                    params: [c.param1, c.param2, c.param3, c.param4],
                    x: coord(c.x),
                    y: coord(c.y),
                    z: c.z,
                    frame: Some(c.frame),
                };
                self.command(link_s, from, &cmd, flight, &mut out);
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
                    out.extend(self.warning(&why));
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
                    link_s,
                );
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(s)
                if self.for_us(s.target_system, s.target_component) =>
            {
                let r = self.local_setpoint(link_s, s, flight);
                if let Err(why) = r {
                    out.extend(self.warning(&why));
                }
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(s)
                if self.for_us(s.target_system, s.target_component) =>
            {
                let r = self.global_setpoint(link_s, s, flight);
                if let Err(why) = r {
                    out.extend(self.warning(&why));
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
                    Err(why) => out.extend(self.warning(&why)),
                }
            }
            MavMessage::MISSION_ITEM_INT(m)
                if m.current == 2 && self.for_us(m.target_system, m.target_component) =>
            {
                let target = GuidedItem {
                    command: m.command,
                    frame: m.frame,
                    lat_deg: f64::from(m.x) * 1e-7,
                    lon_deg: f64::from(m.y) * 1e-7,
                    alt_m: m.z,
                };
                self.guided_item(from, &target, flight, &mut out);
            }
            MavMessage::MISSION_ITEM(m)
                if m.current == 2 && self.for_us(m.target_system, m.target_component) =>
            {
                let target = GuidedItem {
                    command: m.command,
                    frame: m.frame,
                    lat_deg: f64::from(m.x),
                    lon_deg: f64::from(m.y),
                    alt_m: m.z,
                };
                self.guided_item(from, &target, flight, &mut out);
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

    /// A completed upload or a clear: stored (and saved); AUTO in flight holds where it is,
    /// as the mission it flew is gone.
    fn mission_replaced(
        &mut self,
        mission: Mission,
        flight: &mut dyn FlightSystem,
        out: &mut Vec<Outgoing>,
    ) {
        let flying_auto = self.mode == FlightMode::Auto && self.executor.running();
        if let Err(why) = self.store_mission(mission) {
            out.extend(self.warning(&why));
        }
        if flying_auto {
            self.enter_mode(FlightMode::Loiter, flight);
            out.extend(self.warning("mission replaced: holding in LOITER"));
        }
        out.push(broadcast(
            self.snapshot_message(flight, MISSION_CURRENT_DATA::ID),
        ));
    }

    /// MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT.
    fn set_current(&mut self, seq: u16, flight: &mut dyn FlightSystem) -> Result<(), String> {
        self.executor.set_current(&self.mission, seq)?;
        self.mission_finished = false;
        if self.mode == FlightMode::Auto && self.armed {
            self.run_executor(flight, &mut Vec::new());
        }
        Ok(())
    }

    /// Whether the stored mission has an item to fly after home.
    fn has_mission(&self) -> bool {
        self.mission.len() > 1
    }

    /// Switches to AUTO and, when armed, starts the executor at `from_seq`.
    fn start_mission(&mut self, from_seq: u16, flight: &mut dyn FlightSystem) {
        self.mode = FlightMode::Auto;
        self.yaw_slew = None;
        self.roi_ned_m = None;
        self.rtl = None;
        self.velocity_until_link_s = None;
        self.mission_finished = false;
        if self.armed {
            self.executor.start(&self.mission, from_seq);
            self.run_executor(flight, &mut Vec::new());
        }
    }

    /// One executor update: its goal to the flight, its events as messages.
    fn run_executor(&mut self, flight: &mut dyn FlightSystem, out: &mut Vec<Outgoing>) {
        let state = flight.state();
        let status = flight.status();
        // Turns are planned at the bank guidance flies them (a flight without the tunable:
        // guidance's default).
        let bank_max_deg = self
            .params
            .get(BANK_MAX_TUNABLE)
            .unwrap_or(GuidanceLimits::default().bank_max_deg);
        let (goal, events) = self.executor.update(
            &self.mission,
            &state,
            &status,
            &self.config.origin,
            self.cruise_speed_m_s,
            bank_max_deg,
        );
        if let Some(goal) = goal {
            self.set_goal(flight, goal);
        }
        for event in events {
            match event {
                ExecutorEvent::Reached(seq) => {
                    out.push(broadcast(MavMessage::MISSION_ITEM_REACHED(
                        MISSION_ITEM_REACHED_DATA { seq },
                    )));
                }
                ExecutorEvent::CurrentChanged(_) => {
                    out.push(broadcast(
                        self.snapshot_message(flight, MISSION_CURRENT_DATA::ID),
                    ));
                }
                ExecutorEvent::SetHome(position) => {
                    self.home = Home {
                        position,
                        pos_ned_m: self.config.origin.to_ned(&position),
                    };
                    out.push(broadcast(
                        self.snapshot_message(flight, HOME_POSITION_DATA::ID),
                    ));
                }
                ExecutorEvent::SpeedChanged(v) => {
                    self.cruise_speed_m_s = v.clamp(0.1, self.params.vehicle(names::SPEED_MAX));
                }
                ExecutorEvent::Finished => {
                    self.mission_finished = true;
                    out.extend(self.info("Mission complete"));
                }
                ExecutorEvent::LandedDisarm => {
                    self.disarm(flight);
                    out.extend(self.info("Landed: disarmed"));
                }
            }
        }
    }

    /// A WARNING (refusals), rate-limited: nothing when the same text went out less than
    /// [`REPEAT_TEXT_S`] ago (the next one sent says how many were held back).
    fn warning(&self, text: &str) -> Vec<Outgoing> {
        let now = self.link_now_s.get();
        let mut recent = self.recent_texts.borrow_mut();
        recent.retain(|(_, sent, held)| now - sent < REPEAT_TEXT_S || *held > 0);
        let held_back = match recent.iter_mut().find(|(t, ..)| t == text) {
            Some((_, sent, held)) if now - *sent < REPEAT_TEXT_S => {
                *held += 1;
                return Vec::new();
            }
            Some((_, sent, held)) => {
                *sent = now;
                std::mem::take(held)
            }
            None => {
                if recent.len() >= MAX_RECENT_TEXTS {
                    recent.remove(0);
                }
                recent.push((text.to_string(), now, 0));
                0
            }
        };
        drop(recent);
        let full = if held_back > 0 {
            format!("{text} ({held_back} more)")
        } else {
            text.to_string()
        };
        self.text(MavSeverity::MAV_SEVERITY_WARNING, &full)
    }

    fn info(&self, text: &str) -> Vec<Outgoing> {
        self.text(MavSeverity::MAV_SEVERITY_INFO, text)
    }

    /// A STATUSTEXT to every peer, in chunks when longer than 50 bytes.
    fn text(&self, severity: MavSeverity, text: &str) -> Vec<Outgoing> {
        self.text_id.set(self.text_id.get().wrapping_add(1).max(1));
        telemetry::statustexts(severity, text, self.text_id.get())
            .into_iter()
            .map(broadcast)
            .collect()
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

    fn command(
        &mut self,
        link_s: f64,
        from: Address,
        cmd: &Command,
        flight: &mut dyn FlightSystem,
        out: &mut Vec<Outgoing>,
    ) {
        let mut follow_up = None;
        let mut extra = None;
        let (result, why) = match cmd.command {
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => self.arm_disarm(cmd, flight),
            MavCmd::MAV_CMD_NAV_TAKEOFF => self.takeoff(cmd, flight),
            MavCmd::MAV_CMD_NAV_LAND => self.land(flight),
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => self.set_mode(FlightMode::Rtl, flight),
            MavCmd::MAV_CMD_DO_SET_MODE => {
                let base = cmd.params[0];
                if open(base) || (base as u32) & 1 == 0 {
                    denied("DO_SET_MODE: param1 lacks MAV_MODE_FLAG_CUSTOM_MODE_ENABLED")
                } else {
                    self.set_mode_number(f64::from(cmd.params[1]), flight)
                }
            }
            MavCmd::MAV_CMD_DO_CHANGE_SPEED => self.change_speed(cmd, flight),
            MavCmd::MAV_CMD_DO_REPOSITION => self.reposition(cmd, flight),
            MavCmd::MAV_CMD_DO_SET_HOME => {
                let r = self.set_home(cmd, flight);
                if r.0 == MavResult::MAV_RESULT_ACCEPTED {
                    follow_up = Some((Destination::Broadcast, HOME_POSITION_DATA::ID));
                }
                r
            }
            MavCmd::MAV_CMD_MISSION_START => {
                let first = cmd.params[0];
                if !self.has_mission() {
                    denied("MISSION_START refused: no mission")
                } else if !self.armed {
                    denied("MISSION_START refused: disarmed")
                } else {
                    let from = if open(first) || first < 1.0 {
                        1
                    } else {
                        first as u16
                    };
                    self.start_mission(from, flight);
                    accepted()
                }
            }
            MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT => {
                let seq = cmd.params[0];
                if open(seq) || seq < 0.0 || seq.fract() != 0.0 {
                    denied(format!("DO_SET_MISSION_CURRENT: {seq} is not an item"))
                } else {
                    match self.set_current(seq as u16, flight) {
                        Ok(()) => {
                            follow_up = Some((Destination::Broadcast, MISSION_CURRENT_DATA::ID));
                            accepted()
                        }
                        Err(why) => denied(why),
                    }
                }
            }
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => {
                let id = cmd.params[0];
                if open(id) || id < 0.0 || id.fract() != 0.0 {
                    denied(format!(
                        "SET_MESSAGE_INTERVAL: message id {id} is not an id"
                    ))
                } else {
                    match self
                        .scheduler
                        .set_interval_us(id as u32, cmd.params[1], link_s)
                    {
                        Ok(()) => accepted(),
                        Err(e @ telemetry::IntervalError::NotStreamed(_)) => {
                            (MavResult::MAV_RESULT_UNSUPPORTED, Some(e.to_string()))
                        }
                        Err(e) => denied(e.to_string()),
                    }
                }
            }
            MavCmd::MAV_CMD_REQUEST_MESSAGE => {
                let id = cmd.params[0];
                let known = !open(id)
                    && id >= 0.0
                    && id.fract() == 0.0
                    && (id as u32 == AUTOPILOT_VERSION_DATA::ID
                        || self.scheduler.streams(id as u32));
                if known {
                    follow_up = Some((Destination::To(from), id as u32));
                    accepted()
                } else {
                    (
                        MavResult::MAV_RESULT_UNSUPPORTED,
                        Some(format!("REQUEST_MESSAGE: message {id} is not available")),
                    )
                }
            }
            MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
                follow_up = Some((Destination::To(from), AUTOPILOT_VERSION_DATA::ID));
                accepted()
            }
            MavCmd::MAV_CMD_GET_HOME_POSITION => {
                follow_up = Some((Destination::To(from), HOME_POSITION_DATA::ID));
                accepted()
            }
            MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL => {
                let id = cmd.params[0];
                if open(id) || !(0.0..=65_535.0).contains(&id) || id.fract() != 0.0 {
                    denied(format!(
                        "GET_MESSAGE_INTERVAL: message id {id} is not an id"
                    ))
                } else {
                    let id = id as u32;
                    // As the message defines: −1 stopped, 0 not available, else the interval.
                    let interval_us = if self.scheduler.streams(id) {
                        self.scheduler
                            .interval_s(id)
                            .map_or(-1, |s| (s * 1e6).round() as i32)
                    } else {
                        0
                    };
                    extra = Some(MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
                        interval_us,
                        message_id: id as u16,
                    }));
                    accepted()
                }
            }
            MavCmd::MAV_CMD_CONDITION_YAW => self.condition_yaw(cmd, flight),
            MavCmd::MAV_CMD_DO_SET_ROI | MavCmd::MAV_CMD_DO_SET_ROI_LOCATION => self.set_roi(cmd),
            MavCmd::MAV_CMD_DO_SET_ROI_NONE => {
                self.roi_ned_m = None;
                accepted()
            }
            // As ArduCopter: loiter here, i.e. switch to LOITER.
            MavCmd::MAV_CMD_NAV_LOITER_UNLIM => self.set_mode(FlightMode::Loiter, flight),
            MavCmd::MAV_CMD_DO_SET_SERVO | MavCmd::MAV_CMD_DO_REPEAT_SERVO => denied(format!(
                "{}: refused, servos 1-6 are the flight controls, driven by the SCAS; there \
                 are no others",
                command_name(cmd.command)
            )),
            other => match absent_equipment(other) {
                Some(why) => (
                    MavResult::MAV_RESULT_UNSUPPORTED,
                    Some(format!("{}: unsupported, {why}", command_name(other))),
                ),
                None => (MavResult::MAV_RESULT_UNSUPPORTED, None),
            },
        };
        out.push(Outgoing {
            destination: Destination::To(from),
            message: MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                command: cmd.command,
                result,
                progress: 0,
                result_param2: 0,
                target_system: from.system_id,
                target_component: from.component_id,
            }),
        });
        if let Some(why) = why {
            out.extend(self.warning(&why));
        }
        if let Some(message) = extra {
            out.push(Outgoing {
                destination: Destination::To(from),
                message,
            });
        }
        if let Some((destination, id)) = follow_up {
            let message = if id == AUTOPILOT_VERSION_DATA::ID {
                telemetry::autopilot_version(self.config.system_id)
            } else {
                self.snapshot_message(flight, id)
            };
            out.push(Outgoing {
                destination,
                message,
            });
        }
    }

    /// CONDITION_YAW: p1 angle (deg, 0–360), p2 rate (deg/s, 0 = [`DEFAULT_YAW_RATE_DEG_S`]),
    /// p3 direction (−1 anticlockwise, 0 shortest, 1 clockwise), p4 0 absolute or 1 relative
    /// to the current heading (clockwise unless p3 = −1), as ArduCopter reads them. Ends an ROI.
    fn condition_yaw(&mut self, cmd: &Command, flight: &mut dyn FlightSystem) -> Reply {
        let [angle, rate, direction, relative] = cmd.params;
        if !(0.0..=360.0).contains(&angle) {
            return denied(format!("CONDITION_YAW: angle {angle} outside 0..=360 deg"));
        }
        if !(open(rate) || (0.0..=360.0).contains(&rate)) {
            return denied(format!("CONDITION_YAW: rate {rate} outside 0..=360 deg/s"));
        }
        let direction = if open(direction) { 0.0 } else { direction };
        if ![-1.0, 0.0, 1.0].contains(&direction) {
            return denied(format!(
                "CONDITION_YAW: direction {direction} is not -1, 0 or 1"
            ));
        }
        if !(relative == 0.0 || relative == 1.0) {
            return denied(format!("CONDITION_YAW: param4 {relative} is not 0 or 1"));
        }
        if self.mode == FlightMode::Auto {
            return denied("CONDITION_YAW refused in AUTO: the mission items give the heading");
        }
        if let Err(why) = self.flying(flight) {
            return denied(format!("CONDITION_YAW {why}"));
        }
        let heading = match flight.goal() {
            Goal::Hold { heading_rad, .. }
            | Goal::GoTo { heading_rad, .. }
            | Goal::Velocity { heading_rad, .. } => {
                heading_rad.unwrap_or_else(|| flight.state().euler_rad().2)
            }
            _ => return denied("CONDITION_YAW refused: taking off or landing"),
        };
        let angle = f64::from(angle).to_radians();
        let tau = std::f64::consts::TAU;
        let (target, direction) = if relative == 1.0 {
            let sign = if direction < 0.0 { -1.0 } else { 1.0 };
            (heading + sign * angle, sign)
        } else {
            let cw = (angle - heading).rem_euclid(tau);
            let sign = match direction {
                d if d > 0.0 => 1.0,
                d if d < 0.0 => -1.0,
                _ if cw <= std::f64::consts::PI => 1.0,
                _ => -1.0,
            };
            let turn = if sign > 0.0 { cw } else { cw - tau };
            (heading + turn, sign)
        };
        let rate = if open(rate) || rate == 0.0 {
            DEFAULT_YAW_RATE_DEG_S
        } else {
            f64::from(rate)
        };
        self.roi_ned_m = None;
        self.yaw_slew = Some(YawSlew {
            heading_rad: heading,
            target_rad: target,
            rate_rad_s: rate.to_radians(),
            direction,
        });
        accepted()
    }

    /// DO_SET_ROI (p1 MAV_ROI: 0 or 3 with a location) and DO_SET_ROI_LOCATION (p5–p7):
    /// the heading points at the location while flying; latitude and longitude 0 clear it, as
    /// ArduCopter reads them.
    fn set_roi(&mut self, cmd: &Command) -> Reply {
        let name = command_name(cmd.command);
        if cmd.command == MavCmd::MAV_CMD_DO_SET_ROI {
            let mode = cmd.params[0];
            if !(open(mode) || mode == 0.0 || mode == 3.0) {
                return (
                    MavResult::MAV_RESULT_UNSUPPORTED,
                    Some(format!(
                        "{name}: ROI mode {mode} unsupported, only a location (3)"
                    )),
                );
            }
        }
        let (lat, lon) = (cmd.x, cmd.y);
        let unset = |v: f64| v.is_nan() || v == 0.0;
        if unset(lat) && unset(lon) {
            self.roi_ned_m = None;
            return accepted();
        }
        if !(lat.is_finite() && lon.is_finite() && lat.abs() <= 90.0 && lon.abs() <= 180.0) {
            return denied(format!("{name}: {lat}, {lon} is not a position"));
        }
        let ned = self.config.origin.to_ned(&Geodetic {
            lat_deg: lat,
            lon_deg: lon,
            alt_m: self.home.position.alt_m,
        });
        if let Err(why) = within_reach(&ned) {
            return denied(format!("{name}: {why}"));
        }
        self.yaw_slew = None;
        self.roi_ned_m = Some(ned);
        accepted()
    }

    /// After a step: the CONDITION_YAW turn moved on, or the heading pointed at the ROI, in the
    /// goal flown (hold, go-to, velocity).
    fn steer_heading(&mut self, flight: &mut dyn FlightSystem) {
        let state = flight.state();
        let heading = if let Some(slew) = &mut self.yaw_slew {
            let left = (slew.target_rad - slew.heading_rad) * slew.direction;
            let step = slew.rate_rad_s * flight.period_s();
            let heading = if left <= step {
                let target = slew.target_rad;
                self.yaw_slew = None;
                target
            } else {
                slew.heading_rad += slew.direction * step;
                slew.heading_rad
            };
            Some(wrap_pi(heading))
        } else if let Some(roi) = self.roi_ned_m {
            let d = roi - state.pos_ned_m;
            (d.xy().norm() > ROI_MIN_DISTANCE_M).then(|| d.y.atan2(d.x))
        } else {
            None
        };
        let Some(h) = heading else {
            return;
        };
        let goal = match flight.goal() {
            Goal::Hold { position_ned_m, .. } => Goal::Hold {
                position_ned_m,
                heading_rad: Some(h),
            },
            Goal::GoTo {
                position_ned_m,
                cruise_speed_m_s,
                exit_speed_m_s,
                ..
            } => Goal::GoTo {
                position_ned_m,
                cruise_speed_m_s,
                exit_speed_m_s,
                heading_rad: Some(h),
            },
            Goal::Velocity {
                velocity_ned_m_s, ..
            } => Goal::Velocity {
                velocity_ned_m_s,
                heading_rad: Some(h),
            },
            _ => return,
        };
        self.set_goal(flight, goal);
    }

    /// Whether the pre-arm checks are on (ARMING_CHECK ≠ 0).
    fn arming_checks(&self) -> bool {
        self.params.vehicle(names::ARMING_CHECK) != 0.0
    }

    fn arm_disarm(&mut self, cmd: &Command, flight: &mut dyn FlightSystem) -> Reply {
        let [p1, p2, ..] = cmd.params;
        let force = p2 == FORCE_ARM_MAGIC || p2 == FORCE_DISARM_MAGIC;
        let state = flight.state();
        if p1 == 1.0 {
            if self.armed {
                return accepted();
            }
            if let Some(fault) = flight.fault() {
                return (
                    MavResult::MAV_RESULT_FAILED,
                    Some(format!("arming refused: plant fault {fault}")),
                );
            }
            if !force && self.arming_checks() && !state.on_ground {
                return denied("arming refused: not on the ground (ARMING_CHECK)");
            }
            if !force && !ARMABLE_MODES.contains(&self.mode) {
                return denied(format!("arming refused in {}", self.mode.name()));
            }
            if self.mode == FlightMode::Auto && !self.has_mission() {
                return denied("arming refused in AUTO: no mission");
            }
            self.armed = true;
            self.set_goal(flight, Goal::Idle);
            if self.mode == FlightMode::Auto {
                self.start_mission(self.executor.current().max(1), flight);
            }
            accepted()
        } else if p1 == 0.0 {
            if !self.armed {
                return accepted();
            }
            if !force && !state.on_ground {
                return denied("disarming refused in flight (force with 21196)");
            }
            self.disarm(flight);
            accepted()
        } else {
            denied(format!("COMPONENT_ARM_DISARM: param1 {p1} is not 0 or 1"))
        }
    }

    fn disarm(&mut self, flight: &mut dyn FlightSystem) {
        self.armed = false;
        self.executor.reset();
        self.rtl = None;
        self.velocity_until_link_s = None;
        self.set_goal(flight, Goal::Idle);
    }

    fn takeoff(&mut self, cmd: &Command, flight: &mut dyn FlightSystem) -> Reply {
        if !self.armed {
            return denied("takeoff refused: disarmed");
        }
        if self.mode != FlightMode::Guided {
            return denied(format!("takeoff needs GUIDED, not {}", self.mode.name()));
        }
        let height = if open(cmd.z) {
            self.params.vehicle(names::TKOFF_HEIGHT)
        } else {
            f64::from(cmd.z)
        };
        if !(1.0..=1000.0).contains(&height) {
            return denied(format!("takeoff height {height} m outside 1..=1000"));
        }
        match flight.goal() {
            Goal::Idle => {}
            Goal::Takeoff { .. } => {}
            _ => return denied("takeoff refused: already flying"),
        }
        self.set_goal(flight, Goal::Takeoff { height_m: height });
        accepted()
    }

    fn land(&mut self, flight: &mut dyn FlightSystem) -> Reply {
        if !self.armed {
            return denied("land refused: disarmed");
        }
        self.enter_mode(FlightMode::Land, flight);
        accepted()
    }

    /// DO_SET_MODE / SET_MODE with an ArduCopter custom-mode number.
    fn set_mode_number(&mut self, number: f64, flight: &mut dyn FlightSystem) -> Reply {
        let mode = (number.fract() == 0.0 && (0.0..=255.0).contains(&number))
            .then(|| FlightMode::from_custom_mode(number as u32))
            .flatten();
        match mode {
            Some(m) => self.set_mode(m, flight),
            None => (
                MavResult::MAV_RESULT_UNSUPPORTED,
                Some(format!("mode {number} is not flown by this vehicle")),
            ),
        }
    }

    fn set_mode(&mut self, mode: FlightMode, flight: &mut dyn FlightSystem) -> Reply {
        if mode == self.mode {
            return accepted();
        }
        match mode {
            FlightMode::Rtl if !self.armed || flight.state().on_ground => {
                denied("RTL refused: not flying")
            }
            FlightMode::Auto if !self.has_mission() => denied("AUTO refused: no mission"),
            FlightMode::Autorotate => {
                denied("AUTOROTATE is entered by the vehicle on a total power loss only")
            }
            FlightMode::Auto => {
                self.start_mission(self.executor.current().max(1), flight);
                accepted()
            }
            _ => {
                self.enter_mode(mode, flight);
                accepted()
            }
        }
    }

    /// Switches mode and sets the goal the new mode starts with.
    fn enter_mode(&mut self, mode: FlightMode, flight: &mut dyn FlightSystem) {
        self.mode = mode;
        self.yaw_slew = None;
        self.roi_ned_m = None;
        self.rtl = None;
        self.velocity_until_link_s = None;
        let state = flight.state();
        let flying = self.armed && !matches!(flight.goal(), Goal::Idle);
        match mode {
            FlightMode::Land if self.armed && state.on_ground && !flying => self.disarm(flight),
            FlightMode::Land if flying => self.set_goal(flight, Goal::Land { at_ned_m: None }),
            FlightMode::Rtl => {
                self.rtl = Some(Rtl::Return);
                let goal = self.rtl_goal(flight);
                self.set_goal(flight, goal);
            }
            FlightMode::Autorotate if flying => self.set_goal(
                flight,
                Goal::Autorotate {
                    toward_ned_m: Some(self.home.pos_ned_m),
                },
            ),
            _ if flying => self.hold_here(flight),
            _ => {}
        }
    }

    /// The link-loss failsafe, judged in simulation time: with FS_GCS_ENABLE set, airborne,
    /// and a ground station heard once, FS_GCS_TIMEOUT of silence switches to LOITER (hold)
    /// and FS_GCS_RTL_DELAY more to RTL. A ground-station HEARTBEAT ends it (the mode stays).
    fn link_failsafe_check(&mut self, flight: &mut dyn FlightSystem, out: &mut Vec<Outgoing>) {
        let (Some(heard), true) = (
            self.gcs_heartbeat_sim_s,
            self.params.vehicle(names::FS_GCS_ENABLE) >= 0.5,
        ) else {
            return;
        };
        let state = flight.state();
        if state.on_ground {
            return;
        }
        let silence = state.time_s - heard;
        let hold_after = self.params.vehicle(names::FS_GCS_TIMEOUT);
        let rtl_after = hold_after + self.params.vehicle(names::FS_GCS_RTL_DELAY);
        match self.link_failsafe {
            None if silence > hold_after => {
                self.link_failsafe = Some(LinkFailsafe::Hold);
                self.enter_mode(FlightMode::Loiter, flight);
                out.extend(
                    self.warning(&format!("Link lost for {silence:.1} s: holding position")),
                );
            }
            Some(LinkFailsafe::Hold) if silence > rtl_after => {
                self.link_failsafe = Some(LinkFailsafe::Rtl);
                self.enter_mode(FlightMode::Rtl, flight);
                out.extend(self.warning(&format!(
                    "Link lost for {silence:.1} s: returning to launch"
                )));
            }
            _ => {}
        }
    }

    /// Hold the current position and heading.
    fn hold_here(&mut self, flight: &mut dyn FlightSystem) {
        let state = flight.state();
        let (_, _, yaw) = state.euler_rad();
        self.set_goal(
            flight,
            Goal::Hold {
                position_ned_m: state.pos_ned_m,
                heading_rad: Some(yaw),
            },
        );
    }

    /// Holds where a take-off ends: here, at the take-off height above the ground under the
    /// aircraft (guidance reports the take-off reached within a metre of it; the hold climbs
    /// the rest, so that the aircraft settles at the commanded height as ArduPilot's does).
    fn hold_at_takeoff_height(&mut self, flight: &mut dyn FlightSystem, height_m: f64) {
        let state = flight.state();
        let (_, _, yaw) = state.euler_rad();
        let ground_down_m = state.pos_ned_m.z + state.height_agl_m;
        let p = state.pos_ned_m;
        self.set_goal(
            flight,
            Goal::Hold {
                position_ned_m: Vector3::new(p.x, p.y, ground_down_m - height_m),
                heading_rad: Some(yaw),
            },
        );
    }

    /// The go-to home at the return height: RTL_HEIGHT above home or the current height,
    /// whichever is higher.
    fn rtl_goal(&self, flight: &dyn FlightSystem) -> Goal {
        let state = flight.state();
        let down =
            (self.home.pos_ned_m.z - self.params.vehicle(names::RTL_HEIGHT)).min(state.pos_ned_m.z);
        Goal::GoTo {
            position_ned_m: Vector3::new(self.home.pos_ned_m.x, self.home.pos_ned_m.y, down),
            cruise_speed_m_s: self.cruise_speed_m_s,
            exit_speed_m_s: 0.0,
            heading_rad: None,
        }
    }

    fn set_goal(&self, flight: &mut dyn FlightSystem, goal: Goal) {
        if flight.goal() != goal {
            flight.set_goal(goal);
        }
    }

    fn change_speed(&mut self, cmd: &Command, flight: &mut dyn FlightSystem) -> Reply {
        let [kind, speed, ..] = cmd.params;
        if !(open(kind) || kind == 0.0 || kind == 1.0) {
            return (
                MavResult::MAV_RESULT_UNSUPPORTED,
                Some(format!(
                    "DO_CHANGE_SPEED type {kind}: only air (0) and ground (1) speed"
                )),
            );
        }
        if open(speed) || speed == -1.0 || speed == -2.0 {
            return accepted();
        }
        let max = self.params.vehicle(names::SPEED_MAX);
        let speed = f64::from(speed);
        if !(speed > 0.0 && speed <= max) {
            return denied(format!("speed {speed} m/s outside 0..={max}"));
        }
        self.cruise_speed_m_s = speed;
        if let Goal::GoTo {
            position_ned_m,
            exit_speed_m_s,
            heading_rad,
            ..
        } = flight.goal()
        {
            self.set_goal(
                flight,
                Goal::GoTo {
                    position_ned_m,
                    cruise_speed_m_s: speed,
                    exit_speed_m_s,
                    heading_rad,
                },
            );
        }
        accepted()
    }

    /// Whether the aircraft is armed and off the ground (or taking off), so that it can be
    /// sent somewhere.
    fn flying(&self, flight: &dyn FlightSystem) -> Result<(), String> {
        if !self.armed {
            Err("refused: disarmed".into())
        } else if matches!(flight.goal(), Goal::Idle) {
            Err("refused: on the ground (take off first)".into())
        } else {
            Ok(())
        }
    }

    fn reposition(&mut self, cmd: &Command, flight: &mut dyn FlightSystem) -> Reply {
        if let Err(why) = self.flying(flight) {
            return denied(format!("DO_REPOSITION {why}"));
        }
        let [speed, _flags, _, yaw_deg] = cmd.params;
        let max = self.params.vehicle(names::SPEED_MAX);
        let speed = if open(speed) || speed <= 0.0 {
            self.cruise_speed_m_s
        } else {
            f64::from(speed)
        };
        if speed > max {
            return denied(format!("DO_REPOSITION speed {speed} m/s above {max}"));
        }
        let state = flight.state();
        let here = self.config.origin.to_geodetic(&state.pos_ned_m);
        let target = Geodetic {
            lat_deg: if cmd.x.is_nan() { here.lat_deg } else { cmd.x },
            lon_deg: if cmd.y.is_nan() { here.lon_deg } else { cmd.y },
            alt_m: if open(cmd.z) {
                here.alt_m
            } else {
                match self.altitude_amsl(cmd.frame.unwrap_or(MavFrame::MAV_FRAME_GLOBAL), cmd.z) {
                    Ok(a) => a,
                    Err(why) => return (MavResult::MAV_RESULT_UNSUPPORTED, Some(why)),
                }
            },
        };
        let position = match self.target_ned(&target) {
            Ok(p) => p,
            Err(why) => return denied(why),
        };
        if !(open(yaw_deg) || yaw_deg.is_finite()) {
            return denied(format!("DO_REPOSITION yaw {yaw_deg} is not a heading"));
        }
        let heading = (!open(yaw_deg)).then(|| f64::from(yaw_deg).to_radians());
        self.enter_guided();
        if heading.is_some() {
            self.yaw_slew = None;
            self.roi_ned_m = None;
        }
        self.set_goal(
            flight,
            Goal::GoTo {
                position_ned_m: position,
                cruise_speed_m_s: speed,
                exit_speed_m_s: 0.0,
                heading_rad: heading,
            },
        );
        accepted()
    }

    /// Switch to GUIDED (keeping the current goal, which the caller replaces).
    fn enter_guided(&mut self) {
        if self.mode != FlightMode::Guided {
            self.yaw_slew = None;
            self.roi_ned_m = None;
        }
        self.mode = FlightMode::Guided;
        self.rtl = None;
        self.velocity_until_link_s = None;
    }

    /// Altitude above mean sea level of an altitude given in a global frame.
    fn altitude_amsl(&self, frame: MavFrame, alt_m: f32) -> Result<f64, String> {
        let alt = f64::from(alt_m);
        match frame {
            MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT => Ok(alt),
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => Ok(self.home.position.alt_m + alt),
            // The ground is flat at the origin's altitude.
            MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => {
                Ok(self.config.origin.origin().alt_m + alt)
            }
            other => Err(format!("frame {other:?} is not a global frame")),
        }
    }

    /// The NED position of a geodetic target, refused when not finite, outside the latitude
    /// and longitude ranges or below the ground.
    fn target_ned(&self, target: &Geodetic) -> Result<Vector3<f64>, String> {
        if !(target.lat_deg.is_finite()
            && target.lon_deg.is_finite()
            && target.alt_m.is_finite()
            && target.lat_deg.abs() <= 90.0
            && target.lon_deg.abs() <= 180.0)
        {
            return Err(format!(
                "target {:.7}, {:.7}, {} m is not a position",
                target.lat_deg, target.lon_deg, target.alt_m
            ));
        }
        let ned = self.config.origin.to_ned(target);
        self.check_height(&ned)?;
        Ok(ned)
    }

    /// A target below the ground, above [`CEILING_M`] or farther than [`REACH_M`] from the
    /// origin is refused.
    fn check_height(&self, ned: &Vector3<f64>) -> Result<(), String> {
        if ned.z > 0.0 {
            Err(format!("target {:.1} m below the ground", ned.z))
        } else {
            within_reach(ned)
        }
    }

    fn set_home(&mut self, cmd: &Command, flight: &mut dyn FlightSystem) -> Reply {
        let state = flight.state();
        let position = if cmd.params[0] == 1.0 {
            self.config.origin.to_geodetic(&state.pos_ned_m)
        } else {
            let alt = if open(cmd.z) {
                f64::NAN
            } else {
                match self.altitude_amsl(cmd.frame.unwrap_or(MavFrame::MAV_FRAME_GLOBAL), cmd.z) {
                    Ok(a) => a,
                    Err(why) => return (MavResult::MAV_RESULT_UNSUPPORTED, Some(why)),
                }
            };
            let p = Geodetic {
                lat_deg: cmd.x,
                lon_deg: cmd.y,
                alt_m: alt,
            };
            if !(p.lat_deg.is_finite()
                && p.lon_deg.is_finite()
                && p.alt_m.is_finite()
                && p.lat_deg.abs() <= 90.0
                && p.lon_deg.abs() <= 180.0)
            {
                return denied("DO_SET_HOME: latitude, longitude and altitude needed");
            }
            if let Err(why) = within_reach(&self.config.origin.to_ned(&p)) {
                return denied(format!("DO_SET_HOME: {why}"));
            }
            p
        };
        self.home = Home {
            position,
            pos_ned_m: self.config.origin.to_ned(&position),
        };
        self.executor.set_home(position);
        accepted()
    }

    /// SET_POSITION_TARGET_LOCAL_NED.
    fn local_setpoint(
        &mut self,
        link_s: f64,
        s: &SET_POSITION_TARGET_LOCAL_NED_DATA,
        flight: &mut dyn FlightSystem,
    ) -> Result<(), String> {
        let state = flight.state();
        let (_, _, yaw) = state.euler_rad();
        // Body frames: offsets and velocities along the heading (x forward, y right).
        let (s_yaw, c_yaw) = yaw.sin_cos();
        let rotate = |v: Vector3<f64>| {
            Vector3::new(c_yaw * v.x - s_yaw * v.y, s_yaw * v.x + c_yaw * v.y, v.z)
        };
        let p = Vector3::new(f64::from(s.x), f64::from(s.y), f64::from(s.z));
        let v = Vector3::new(f64::from(s.vx), f64::from(s.vy), f64::from(s.vz));
        let (position, velocity) = match s.coordinate_frame {
            MavFrame::MAV_FRAME_LOCAL_NED => (p, v),
            MavFrame::MAV_FRAME_LOCAL_OFFSET_NED => (state.pos_ned_m + p, v),
            MavFrame::MAV_FRAME_BODY_NED | MavFrame::MAV_FRAME_BODY_OFFSET_NED => {
                (state.pos_ned_m + rotate(p), rotate(v))
            }
            other => {
                return Err(format!(
                    "SET_POSITION_TARGET_LOCAL_NED: frame {other:?} unsupported"
                ));
            }
        };
        self.setpoint(
            link_s,
            s.type_mask.bits(),
            position,
            velocity,
            s.yaw,
            flight,
        )
    }

    /// SET_POSITION_TARGET_GLOBAL_INT.
    fn global_setpoint(
        &mut self,
        link_s: f64,
        s: &SET_POSITION_TARGET_GLOBAL_INT_DATA,
        flight: &mut dyn FlightSystem,
    ) -> Result<(), String> {
        let mask = s.type_mask.bits();
        let position = if mask & POSITION_IGNORED != 0 {
            Vector3::zeros()
        } else {
            let alt = self
                .altitude_amsl(s.coordinate_frame, s.alt)
                .map_err(|e| format!("SET_POSITION_TARGET_GLOBAL_INT: {e}"))?;
            self.target_ned(&Geodetic {
                lat_deg: f64::from(s.lat_int) * 1e-7,
                lon_deg: f64::from(s.lon_int) * 1e-7,
                alt_m: alt,
            })
            .map_err(|e| format!("setpoint refused: {e}"))?
        };
        let v = Vector3::new(f64::from(s.vx), f64::from(s.vy), f64::from(s.vz));
        self.setpoint(link_s, mask, position, v, s.yaw, flight)
    }

    /// A position, velocity or yaw setpoint in GUIDED, per POSITION_TARGET_TYPEMASK: all three
    /// position components → go-to; else all three velocity components → velocity; else a yaw
    /// alone → hold here with that heading. Yaw rate and accelerations are not flown (a
    /// setpoint that asks only for them is refused).
    fn setpoint(
        &mut self,
        link_s: f64,
        mask: u16,
        position: Vector3<f64>,
        velocity: Vector3<f64>,
        yaw_rad: f32,
        flight: &mut dyn FlightSystem,
    ) -> Result<(), String> {
        if self.mode != FlightMode::Guided {
            return Err(format!("setpoint ignored in {}", self.mode.name()));
        }
        self.flying(flight).map_err(|e| format!("setpoint {e}"))?;
        let heading = if mask & YAW_IGNORED == 0 {
            if !yaw_rad.is_finite() {
                return Err("setpoint refused: yaw not finite".into());
            }
            self.yaw_slew = None;
            self.roi_ned_m = None;
            Some(f64::from(yaw_rad))
        } else {
            None
        };
        let max = self.params.vehicle(names::SPEED_MAX);
        let goal = if mask & POSITION_IGNORED == 0 {
            if !position.iter().all(|c| c.is_finite()) {
                return Err("setpoint refused: position not finite".into());
            }
            self.check_height(&position)
                .map_err(|e| format!("setpoint refused: {e}"))?;
            Goal::GoTo {
                position_ned_m: position,
                cruise_speed_m_s: self.cruise_speed_m_s,
                exit_speed_m_s: 0.0,
                heading_rad: heading,
            }
        } else if mask & VELOCITY_IGNORED == 0 {
            if !velocity.iter().all(|c| c.is_finite()) {
                return Err("setpoint refused: velocity not finite".into());
            }
            if velocity.norm() > max {
                return Err(format!(
                    "setpoint refused: {:.1} m/s above {max}",
                    velocity.norm()
                ));
            }
            self.velocity_until_link_s = Some(link_s + self.params.vehicle(names::SETPT_TIMEOUT));
            flight.set_goal(Goal::Velocity {
                velocity_ned_m_s: velocity,
                heading_rad: heading,
            });
            return Ok(());
        } else if mask & POSITION_IGNORED == POSITION_IGNORED
            && mask & VELOCITY_IGNORED == VELOCITY_IGNORED
            && heading.is_some()
        {
            Goal::Hold {
                position_ned_m: flight.state().pos_ned_m,
                heading_rad: heading,
            }
        } else {
            return Err(format!(
                "setpoint refused: type_mask {mask:#06x} needs x, y, z or vx, vy, vz together"
            ));
        };
        self.velocity_until_link_s = None;
        self.set_goal(flight, goal);
        Ok(())
    }

    /// MISSION_ITEM_INT or MISSION_ITEM with current = 2: a NAV_WAYPOINT go-to in GUIDED
    /// (MAVProxy's `guided`, dronekit's `simple_goto`), answered with a MISSION_ACK.
    fn guided_item(
        &mut self,
        from: Address,
        item: &GuidedItem,
        flight: &mut dyn FlightSystem,
        out: &mut Vec<Outgoing>,
    ) {
        let result = if item.command != MavCmd::MAV_CMD_NAV_WAYPOINT {
            out.extend(self.warning(&format!(
                "guided item {:?} unsupported: only NAV_WAYPOINT",
                item.command
            )));
            MavMissionResult::MAV_MISSION_UNSUPPORTED
        } else {
            match self.guided_goto_item(item, flight) {
                Ok(()) => MavMissionResult::MAV_MISSION_ACCEPTED,
                Err(why) => {
                    out.extend(self.warning(&why));
                    MavMissionResult::MAV_MISSION_DENIED
                }
            }
        };
        out.push(Outgoing {
            destination: Destination::To(from),
            message: MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                target_system: from.system_id,
                target_component: from.component_id,
                mavtype: result,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                opaque_id: 0,
            }),
        });
    }

    fn guided_goto_item(
        &mut self,
        m: &GuidedItem,
        flight: &mut dyn FlightSystem,
    ) -> Result<(), String> {
        if self.mode != FlightMode::Guided {
            return Err(format!("guided go-to ignored in {}", self.mode.name()));
        }
        self.flying(flight)
            .map_err(|e| format!("guided go-to {e}"))?;
        let alt = self.altitude_amsl(m.frame, m.alt_m)?;
        let position = self.target_ned(&Geodetic {
            lat_deg: m.lat_deg,
            lon_deg: m.lon_deg,
            alt_m: alt,
        })?;
        self.velocity_until_link_s = None;
        self.set_goal(
            flight,
            Goal::GoTo {
                position_ned_m: position,
                cruise_speed_m_s: self.cruise_speed_m_s,
                exit_speed_m_s: 0.0,
                heading_rad: None,
            },
        );
        Ok(())
    }

    /// After each step of the flight (simulation time): take-off complete → hold, RTL's
    /// sequence, touch-down → disarm, a plant fault reported once.
    pub fn after_step(&mut self, flight: &mut dyn FlightSystem) -> Vec<Outgoing> {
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

    /// Announces each failure the aircraft's monitors report (a CRITICAL STATUSTEXT naming
    /// it; SYS_STATUS and HEARTBEAT follow from `failures_seen`) and, armed in the air, takes
    /// the response of [`failsafe::response`]: AUTOROTATE on a total power loss (with
    /// AROT_ENABLE), RTL after a lost propeller with FS_PROP_ACTION = 1, else LAND. An
    /// autorotation is never given up for a later, lesser failure.
    fn failure_check(&mut self, flight: &mut dyn FlightSystem, out: &mut Vec<Outgoing>) {
        let new: Vec<Detected> = flight.detected_failures()[self.failures_seen.len()..].to_vec();
        for d in new {
            self.failures_seen.push(d.kind);
            out.extend(self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                &format!("{} at {:.1} s", d.description, d.time_s),
            ));
            let state = flight.state();
            if !self.armed || state.on_ground || self.mode == FlightMode::Autorotate {
                continue;
            }
            let response = failsafe::response(
                d.kind,
                self.params.vehicle(names::AROT_ENABLE) >= 0.5,
                self.params.vehicle(names::FS_PROP_ACTION) >= 0.5,
            );
            let (mode, what) = match response {
                Response::Autorotate => (FlightMode::Autorotate, "autorotating toward home"),
                Response::ReturnToLaunch => (FlightMode::Rtl, "returning to launch"),
                Response::Land => (FlightMode::Land, "precautionary landing"),
            };
            let could_not = match d.kind {
                FailureKind::ActuatorFailed(i) => format!(
                    "; {} held by the SCAS's other channels only",
                    ["roll", "pitch", "yaw", "climb", "speed", "yaw"][i]
                ),
                FailureKind::PropellerLost(_) => "; yaw and speed by what is left".to_string(),
                _ => String::new(),
            };
            self.enter_mode(mode, flight);
            out.extend(self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                &format!("{}: {what}{could_not}", mode.name()),
            ));
        }
    }

    /// Link-time work: the velocity-setpoint watchdog and the telemetry due at `link_s`.
    pub fn poll(&mut self, link_s: f64, flight: &mut dyn FlightSystem) -> Vec<Outgoing> {
        self.link_now_s.set(link_s);
        let mut out = Vec::new();
        self.transfer.poll(link_s, &mut out);
        if let Some(until) = self.velocity_until_link_s
            && link_s > until
        {
            self.velocity_until_link_s = None;
            if matches!(flight.goal(), Goal::Velocity { .. }) {
                self.hold_here(flight);
                out.extend(self.warning("velocity setpoints stopped: holding position"));
            }
        }
        let ids = self.scheduler.due(link_s);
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

/// Farthest a target or home may lie from the origin horizontally (m): the NED tangent plane
/// serves a flight's neighbourhood.
const REACH_M: f64 = 1.0e6;
/// Highest a target or home may lie above the origin (m).
const CEILING_M: f64 = 1.0e4;

fn within_reach(ned: &Vector3<f64>) -> Result<(), String> {
    if ned.xy().norm() > REACH_M || -ned.z > CEILING_M {
        Err(format!(
            "target {:.0} m away and {:.0} m up: beyond {REACH_M} m or {CEILING_M} m",
            ned.xy().norm(),
            -ned.z
        ))
    } else {
        Ok(())
    }
}

/// type_mask bits of POSITION_TARGET_TYPEMASK.
const POSITION_IGNORED: u16 = 0b111;
const VELOCITY_IGNORED: u16 = 0b111 << 3;
const YAW_IGNORED: u16 = 1 << 10;

fn is_global(frame: MavFrame) -> bool {
    matches!(
        frame,
        MavFrame::MAV_FRAME_GLOBAL
            | MavFrame::MAV_FRAME_GLOBAL_INT
            | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
            | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT
            | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT
    )
}

/// A guided go-to item (MISSION_ITEM_INT or MISSION_ITEM with current = 2), coordinates in
/// degrees.
struct GuidedItem {
    command: MavCmd,
    frame: MavFrame,
    lat_deg: f64,
    lon_deg: f64,
    alt_m: f32,
}

/// Why a command for equipment this vehicle does not have is refused.
fn absent_equipment(command: MavCmd) -> Option<&'static str> {
    use MavCmd::*;
    Some(match command {
        MAV_CMD_DO_FENCE_ENABLE => "there is no geofence on this vehicle",
        MAV_CMD_DO_SET_RELAY | MAV_CMD_DO_REPEAT_RELAY => "there are no relays",
        MAV_CMD_DO_DIGICAM_CONFIGURE
        | MAV_CMD_DO_DIGICAM_CONTROL
        | MAV_CMD_DO_SET_CAM_TRIGG_DIST
        | MAV_CMD_IMAGE_START_CAPTURE
        | MAV_CMD_VIDEO_START_CAPTURE => "there is no camera",
        MAV_CMD_DO_MOUNT_CONTROL
        | MAV_CMD_DO_MOUNT_CONFIGURE
        | MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW => "there is no mount or gimbal",
        MAV_CMD_DO_GRIPPER => "there is no gripper",
        MAV_CMD_DO_PARACHUTE => "there is no parachute",
        MAV_CMD_DO_WINCH => "there is no winch",
        _ => return None,
    })
}

/// A command's name without the `MAV_CMD_` prefix.
fn command_name(command: MavCmd) -> String {
    let name = format!("{command:?}");
    name.strip_prefix("MAV_CMD_").unwrap_or(&name).to_string()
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
    use crate::testing::PointMass;
    use sim::failures::{EngineFailure, Failures};

    const GCS: Address = Address {
        system_id: 255,
        component_id: 190,
    };

    fn origin() -> GeoOrigin {
        GeoOrigin::new(Geodetic {
            lat_deg: 43.6,
            lon_deg: 1.45,
            alt_m: 150.0,
        })
    }

    fn vehicle(flight: &PointMass, state_dir: Option<&std::path::Path>) -> Vehicle {
        let config = VehicleConfig {
            system_id: 1,
            origin: origin(),
            actuators: sim::aircraft::Aircraft::default_aircraft().actuators,
            start_unix_us: 1_700_000_000_000_000,
            state_dir: state_dir.map(|d| d.to_path_buf()),
        };
        Vehicle::new(config, Params::new(flight.tunables(), state_dir))
    }

    fn long(command: MavCmd, p: [f32; 7]) -> MavMessage {
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            target_system: 1,
            target_component: 1,
            command,
            confirmation: 0,
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            param5: p[4],
            param6: p[5],
            param7: p[6],
        })
    }

    const NAN: f32 = f32::NAN;

    /// The result of the one COMMAND_ACK in `out`, checking it is addressed to the GCS.
    fn ack(out: &[Outgoing], command: MavCmd) -> MavResult {
        let acks: Vec<_> = out
            .iter()
            .filter_map(|o| match &o.message {
                MavMessage::COMMAND_ACK(a) => Some((o.destination, a)),
                _ => None,
            })
            .collect();
        assert_eq!(acks.len(), 1, "one ACK expected in {out:?}");
        let (dest, a) = acks[0];
        assert_eq!(dest, Destination::To(GCS));
        assert_eq!(a.command, command);
        assert_eq!((a.target_system, a.target_component), (255, 190));
        a.result
    }

    fn send(v: &mut Vehicle, f: &mut PointMass, cmd: MavCmd, p: [f32; 7]) -> MavResult {
        let out = v.handle(0.0, GCS, &long(cmd, p), f);
        ack(&out, cmd)
    }

    /// Steps the flight for `seconds` of simulation time; returns the STATUSTEXTs.
    fn fly(v: &mut Vehicle, f: &mut PointMass, seconds: f64) -> Vec<String> {
        let mut texts = Vec::new();
        for _ in 0..(seconds / f.period_s()).round() as usize {
            f.step();
            for o in v.after_step(f) {
                if let MavMessage::STATUSTEXT(s) = o.message {
                    texts.push(s.text.to_str().unwrap_or("").to_string());
                }
            }
        }
        texts
    }

    fn set_mode(v: &mut Vehicle, f: &mut PointMass, mode: FlightMode) -> MavResult {
        send(
            v,
            f,
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, mode.custom_mode() as f32, 0.0, 0.0, 0.0, 0.0, 0.0],
        )
    }

    fn arm(v: &mut Vehicle, f: &mut PointMass) -> MavResult {
        send(
            v,
            f,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        )
    }

    fn takeoff(v: &mut Vehicle, f: &mut PointMass, height: f32) -> MavResult {
        send(
            v,
            f,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, NAN, NAN, NAN, height],
        )
    }

    /// Armed in GUIDED, hovering at 10 m.
    fn airborne() -> (Vehicle, PointMass) {
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Guided),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_ACCEPTED);
        assert_eq!(
            takeoff(&mut v, &mut f, 10.0),
            MavResult::MAV_RESULT_ACCEPTED
        );
        fly(&mut v, &mut f, 6.0);
        assert!(matches!(f.goal, Goal::Hold { .. }), "{:?}", f.goal);
        (v, f)
    }

    fn heartbeat(v: &mut Vehicle, f: &mut PointMass, link_s: f64) -> HEARTBEAT_DATA {
        v.poll(link_s, f)
            .into_iter()
            .find_map(|o| match o.message {
                MavMessage::HEARTBEAT(h) => Some(h),
                _ => None,
            })
            .expect("a heartbeat is due")
    }

    fn gcs_heartbeat(v: &mut Vehicle, f: &mut PointMass) -> Vec<Outgoing> {
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 0,
            mavtype: MavType::MAV_TYPE_GCS,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            base_mode: MavModeFlag::empty(),
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        });
        v.handle(0.0, GCS, &hb, f)
    }

    /// A total power loss in the air: announced at CRITICAL, AUTOROTATE (26) toward home,
    /// HEARTBEAT in EMERGENCY and SYS_STATUS's propulsion unhealthy; landed, disarmed.
    /// AUTOROTATE is not a mode to ask for; with AROT_ENABLE = 0 the vehicle lands instead.
    #[test]
    fn a_power_loss_autorotates_announces_and_disarms_on_the_ground() {
        let (mut v, mut f) = airborne();
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Autorotate),
            MavResult::MAV_RESULT_DENIED
        );
        f.set_failures(Failures {
            engine: EngineFailure::Total,
            ..Failures::NONE
        })
        .unwrap();
        let texts = fly(&mut v, &mut f, 0.05);
        assert!(
            texts.iter().any(|t| t.contains("total power loss")),
            "{texts:?}"
        );
        assert!(texts.iter().any(|t| t.contains("AUTOROTATE")), "{texts:?}");
        assert_eq!(v.mode, FlightMode::Autorotate);
        assert!(matches!(
            f.goal,
            Goal::Autorotate {
                toward_ned_m: Some(_)
            }
        ));
        let hb = heartbeat(&mut v, &mut f, 100.0);
        assert_eq!(hb.custom_mode, 26);
        assert_eq!(hb.system_status, MavState::MAV_STATE_EMERGENCY);
        let state = f.state();
        let status = f.status();
        let goal = f.goal();
        let MavMessage::SYS_STATUS(sys) = v.snapshot(&f, &state, &status, &goal).sys_status()
        else {
            unreachable!()
        };
        let propulsion = MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_PROPULSION;
        assert!(sys.onboard_control_sensors_present.contains(propulsion));
        assert!(!sys.onboard_control_sensors_health.contains(propulsion));
        let texts = fly(&mut v, &mut f, 10.0);
        assert!(!v.armed, "{texts:?}");
        assert!(texts.iter().any(|t| t.contains("disarmed")), "{texts:?}");

        let (mut v, mut f) = airborne();
        v.params
            .set_transient(names::AROT_ENABLE, 0.0, &mut f)
            .unwrap();
        f.set_failures(Failures {
            engine: EngineFailure::Total,
            ..Failures::NONE
        })
        .unwrap();
        fly(&mut v, &mut f, 0.05);
        assert_eq!(v.mode, FlightMode::Land);
    }

    #[test]
    fn link_loss_failsafe_is_off_by_default_then_holds_and_returns_in_simulation_time() {
        // Off: silence changes nothing.
        let (mut v, mut f) = airborne();
        gcs_heartbeat(&mut v, &mut f);
        fly(&mut v, &mut f, 30.0);
        assert_eq!(v.mode, FlightMode::Guided);
        // On: hold after FS_GCS_TIMEOUT, RTL after FS_GCS_RTL_DELAY more.
        let (mut v, mut f) = airborne();
        v.params
            .set_transient(names::FS_GCS_ENABLE, 1.0, &mut f)
            .unwrap();
        gcs_heartbeat(&mut v, &mut f);
        let texts = fly(&mut v, &mut f, 4.0);
        assert_eq!(v.mode, FlightMode::Guided, "{texts:?}");
        let texts = fly(&mut v, &mut f, 2.0);
        assert_eq!(v.mode, FlightMode::Loiter);
        assert!(texts.iter().any(|t| t.contains("holding")), "{texts:?}");
        let texts = fly(&mut v, &mut f, 10.0);
        assert_eq!(v.mode, FlightMode::Rtl);
        assert!(texts.iter().any(|t| t.contains("returning")), "{texts:?}");
        // A ground station back: the failsafe ends, the mode stays.
        let out = gcs_heartbeat(&mut v, &mut f);
        assert!(
            out.iter()
                .any(|o| matches!(&o.message, MavMessage::STATUSTEXT(s)
            if s.text.to_str().unwrap_or("").contains("regained")))
        );
        fly(&mut v, &mut f, 20.0);
        assert_eq!(v.mode, FlightMode::Rtl);
    }

    #[test]
    fn heartbeat_says_arducopter_heli_and_follows_arming() {
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        let h = heartbeat(&mut v, &mut f, 0.0);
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
        let h = heartbeat(&mut v, &mut f, 1.0);
        assert_eq!(h.custom_mode, 4);
        assert!(
            h.base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED)
        );
        assert_eq!(h.system_status, MavState::MAV_STATE_ACTIVE);
        // SYS_STATUS: armed, so arming is no longer "armable"; the absent fence is not breached
        let status = v
            .poll(1.5, &mut f)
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
    fn arm_takeoff_land_and_auto_disarm() {
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        // take-off while disarmed is denied and changes nothing
        assert_eq!(takeoff(&mut v, &mut f, 10.0), MavResult::MAV_RESULT_DENIED);
        assert!(f.goals_set.is_empty());
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Guided),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_ACCEPTED);
        // a retried arm is accepted and idempotent
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_ACCEPTED);
        assert!(v.armed());
        assert_eq!(
            takeoff(&mut v, &mut f, 10.0),
            MavResult::MAV_RESULT_ACCEPTED
        );
        fly(&mut v, &mut f, 1.0);
        let goals = f.goals_set.len();
        assert_eq!(
            takeoff(&mut v, &mut f, 10.0),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(
            f.goals_set.len(),
            goals,
            "a retried take-off sets nothing new"
        );
        let texts = fly(&mut v, &mut f, 5.0);
        assert!(texts.iter().any(|t| t == "Takeoff complete"), "{texts:?}");
        assert!(
            (f.pos_ned_m.z + 10.0).abs() < 0.6,
            "height {}",
            -f.pos_ned_m.z
        );
        assert!(matches!(f.goal, Goal::Hold { .. }));
        // disarming in flight is refused without the force magic
        assert_eq!(
            send(
                &mut v,
                &mut f,
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                [0.0; 7]
            ),
            MavResult::MAV_RESULT_DENIED
        );
        // a second take-off while flying is refused
        assert_eq!(takeoff(&mut v, &mut f, 20.0), MavResult::MAV_RESULT_DENIED);
        assert_eq!(
            send(
                &mut v,
                &mut f,
                MavCmd::MAV_CMD_NAV_LAND,
                [0.0, 0.0, 0.0, NAN, NAN, NAN, NAN]
            ),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(v.mode(), FlightMode::Land);
        let texts = fly(&mut v, &mut f, 6.0);
        assert!(texts.iter().any(|t| t == "Landed: disarmed"), "{texts:?}");
        assert!(!v.armed());
        assert_eq!(f.goal, Goal::Idle);
    }

    #[test]
    fn arming_is_refused_in_the_air_and_in_rtl_land_brake() {
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        for mode in [FlightMode::Land, FlightMode::Brake] {
            assert_eq!(
                set_mode(&mut v, &mut f, mode),
                MavResult::MAV_RESULT_ACCEPTED
            );
            assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_DENIED);
        }
        // forced arming skips the mode check
        assert_eq!(
            send(
                &mut v,
                &mut f,
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                [1.0, 2989.0, 0.0, 0.0, 0.0, 0.0, 0.0]
            ),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert!(v.armed());
        // RTL on the ground is refused
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Rtl),
            MavResult::MAV_RESULT_DENIED
        );
        f.pos_ned_m.z = -5.0;
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_DENIED);
    }

    #[test]
    fn every_command_gets_an_honest_ack() {
        let (mut v, mut f) = airborne();
        use MavCmd::*;
        use MavResult::*;
        let cases: [(MavCmd, [f32; 7], MavResult); 17] = [
            (
                MAV_CMD_DO_SET_MODE,
                [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_UNSUPPORTED,
            ),
            (
                MAV_CMD_DO_SET_MODE,
                [0.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_DENIED,
            ),
            (
                MAV_CMD_DO_SET_MODE,
                [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_ACCEPTED,
            ),
            (
                MAV_CMD_DO_CHANGE_SPEED,
                [1.0, 80.0, -1.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_DENIED,
            ),
            (
                MAV_CMD_DO_CHANGE_SPEED,
                [1.0, 30.0, -1.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_ACCEPTED,
            ),
            (
                MAV_CMD_DO_CHANGE_SPEED,
                [1.0, NAN, -1.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_ACCEPTED,
            ),
            (
                MAV_CMD_DO_CHANGE_SPEED,
                [2.0, 3.0, -1.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_UNSUPPORTED,
            ),
            (
                MAV_CMD_SET_MESSAGE_INTERVAL,
                [30.0, 20000.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_ACCEPTED,
            ),
            (
                MAV_CMD_SET_MESSAGE_INTERVAL,
                [147.0, 20000.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_UNSUPPORTED,
            ),
            (
                MAV_CMD_SET_MESSAGE_INTERVAL,
                [30.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_DENIED,
            ),
            (
                MAV_CMD_REQUEST_MESSAGE,
                [148.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_ACCEPTED,
            ),
            (
                MAV_CMD_REQUEST_MESSAGE,
                [9999.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_UNSUPPORTED,
            ),
            (
                MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
                [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_ACCEPTED,
            ),
            (MAV_CMD_GET_HOME_POSITION, [0.0; 7], MAV_RESULT_ACCEPTED),
            (
                MAV_CMD_DO_SET_HOME,
                [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_ACCEPTED,
            ),
            (
                MAV_CMD_DO_SET_HOME,
                [0.0, 0.0, 0.0, 0.0, NAN, NAN, NAN],
                MAV_RESULT_DENIED,
            ),
            (
                MAV_CMD_DO_FLIGHTTERMINATION,
                [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                MAV_RESULT_UNSUPPORTED,
            ),
        ];
        for (cmd, p, expected) in cases {
            assert_eq!(send(&mut v, &mut f, cmd, p), expected, "{cmd:?} {p:?}");
        }
        assert_eq!(v.cruise_speed_m_s(), 30.0, "NaN speed kept the last one");
        // REQUEST_MESSAGE answers with the message, to the requester, after the ACK
        let out = v.handle(
            0.0,
            GCS,
            &long(
                MAV_CMD_REQUEST_MESSAGE,
                [148.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
            &mut f,
        );
        let version = out.iter().find_map(|o| match &o.message {
            MavMessage::AUTOPILOT_VERSION(a) => Some((o.destination, a.clone())),
            _ => None,
        });
        let (dest, version) = version.expect("AUTOPILOT_VERSION");
        assert_eq!(dest, Destination::To(GCS));
        assert!(
            version
                .capabilities
                .contains(MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_INT)
        );
        assert!(
            !version
                .capabilities
                .contains(MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET)
        );
        assert_eq!(
            &version.flight_custom_version,
            telemetry::CUSTOM_VERSION_TAG
        );
        // commands for another system are ignored
        let mut other = long(MAV_CMD_NAV_LAND, [0.0; 7]);
        if let MavMessage::COMMAND_LONG(c) = &mut other {
            c.target_system = 7;
        }
        assert!(v.handle(0.0, GCS, &other, &mut f).is_empty());
        // RTL flies home and lands
        assert_eq!(
            send(&mut v, &mut f, MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0; 7]),
            MAV_RESULT_ACCEPTED
        );
        assert_eq!(v.mode(), FlightMode::Rtl);
        let texts = fly(&mut v, &mut f, 40.0);
        assert!(!v.armed(), "{texts:?} {:?}", f.goal);
    }

    fn goal_heading(f: &PointMass) -> f64 {
        match f.goal {
            Goal::Hold { heading_rad, .. }
            | Goal::GoTo { heading_rad, .. }
            | Goal::Velocity { heading_rad, .. } => heading_rad.expect("a heading"),
            g => panic!("{g:?}"),
        }
    }

    fn texts(out: &[Outgoing]) -> Vec<String> {
        out.iter()
            .filter_map(|o| match &o.message {
                MavMessage::STATUSTEXT(s) => Some(s.text.to_str().unwrap_or("").to_string()),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn condition_yaw_slews_at_its_rate_in_its_direction() {
        let (mut v, mut f) = airborne();
        let start = goal_heading(&f);
        assert!(start.abs() < 1e-9, "{start}");
        // absolute 90° clockwise at 10°/s: 10° after 1 s, there after 9 s more
        assert_eq!(
            send(
                &mut v,
                &mut f,
                MavCmd::MAV_CMD_CONDITION_YAW,
                [90.0, 10.0, 1.0, 0.0, 0.0, 0.0, 0.0]
            ),
            MavResult::MAV_RESULT_ACCEPTED
        );
        fly(&mut v, &mut f, 1.0);
        assert!(
            (goal_heading(&f).to_degrees() - 10.0).abs() < 0.5,
            "{}",
            goal_heading(&f).to_degrees()
        );
        fly(&mut v, &mut f, 9.5);
        assert!((goal_heading(&f).to_degrees() - 90.0).abs() < 1e-6);
        // absolute 0° anticlockwise: the short way (90° back) at the default rate
        send(
            &mut v,
            &mut f,
            MavCmd::MAV_CMD_CONDITION_YAW,
            [0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0],
        );
        fly(&mut v, &mut f, 1.0);
        let h = goal_heading(&f).to_degrees();
        assert!((h - (90.0 - DEFAULT_YAW_RATE_DEG_S)).abs() < 0.5, "{h}");
        fly(&mut v, &mut f, 6.0);
        assert!(goal_heading(&f).abs() < 1e-6);
        // absolute 90° anticlockwise from 0°: the long way round, through 270°
        send(
            &mut v,
            &mut f,
            MavCmd::MAV_CMD_CONDITION_YAW,
            [90.0, 30.0, -1.0, 0.0, 0.0, 0.0, 0.0],
        );
        fly(&mut v, &mut f, 3.0);
        assert!(
            (goal_heading(&f).to_degrees() + 90.0).abs() < 1.0,
            "{}",
            goal_heading(&f).to_degrees()
        );
        fly(&mut v, &mut f, 7.0);
        assert!((goal_heading(&f).to_degrees() - 90.0).abs() < 1e-6);
        // relative 45° anticlockwise
        send(
            &mut v,
            &mut f,
            MavCmd::MAV_CMD_CONDITION_YAW,
            [45.0, 0.0, -1.0, 1.0, 0.0, 0.0, 0.0],
        );
        fly(&mut v, &mut f, 5.0);
        assert!((goal_heading(&f).to_degrees() - 45.0).abs() < 1e-6);
        // bad fields are refused and change nothing
        for p in [
            [361.0, 0.0, 0.0, 0.0],
            [10.0, -1.0, 0.0, 0.0],
            [10.0, 0.0, 2.0, 0.0],
            [10.0, 0.0, 0.0, 3.0],
        ] {
            assert_eq!(
                send(
                    &mut v,
                    &mut f,
                    MavCmd::MAV_CMD_CONDITION_YAW,
                    [p[0], p[1], p[2], p[3], 0.0, 0.0, 0.0]
                ),
                MavResult::MAV_RESULT_DENIED,
                "{p:?}"
            );
        }
        fly(&mut v, &mut f, 1.0);
        assert!((goal_heading(&f).to_degrees() - 45.0).abs() < 1e-6);
    }

    #[test]
    fn roi_points_the_heading_while_flying_until_cleared() {
        let (mut v, mut f) = airborne();
        let east = origin().to_geodetic(&Vector3::new(0.0, 300.0, 0.0));
        assert_eq!(
            send(
                &mut v,
                &mut f,
                MavCmd::MAV_CMD_DO_SET_ROI_LOCATION,
                [
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    east.lat_deg as f32,
                    east.lon_deg as f32,
                    0.0
                ]
            ),
            MavResult::MAV_RESULT_ACCEPTED
        );
        fly(&mut v, &mut f, 0.1);
        assert!((goal_heading(&f).to_degrees() - 90.0).abs() < 0.5);
        // flying north of it, the heading follows the ROI (south-east)
        f.pos_ned_m = Vector3::new(300.0, 0.0, -10.0);
        fly(&mut v, &mut f, 0.1);
        let h = goal_heading(&f).to_degrees();
        assert!((h - 135.0).abs() < 1.0, "{h}");
        // ROI modes other than a location are unsupported; all zeros clears it
        assert_eq!(
            send(
                &mut v,
                &mut f,
                MavCmd::MAV_CMD_DO_SET_ROI,
                [4.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0]
            ),
            MavResult::MAV_RESULT_UNSUPPORTED
        );
        assert_eq!(
            send(&mut v, &mut f, MavCmd::MAV_CMD_DO_SET_ROI, [0.0; 7]),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let before = f.goal;
        fly(&mut v, &mut f, 0.1);
        assert_eq!(
            goal_heading(&f),
            match before {
                Goal::Hold { heading_rad, .. } => heading_rad.unwrap(),
                g => panic!("{g:?}"),
            }
        );
        // a mode change ends an ROI
        send(
            &mut v,
            &mut f,
            MavCmd::MAV_CMD_DO_SET_ROI_LOCATION,
            [
                0.0,
                0.0,
                0.0,
                0.0,
                east.lat_deg as f32,
                east.lon_deg as f32,
                0.0,
            ],
        );
        assert_eq!(
            send(&mut v, &mut f, MavCmd::MAV_CMD_NAV_LOITER_UNLIM, [0.0; 7]),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(v.mode(), FlightMode::Loiter);
        let held = goal_heading(&f);
        fly(&mut v, &mut f, 0.5);
        assert_eq!(goal_heading(&f), held);
    }

    #[test]
    fn message_intervals_equipment_refusals_and_legacy_guided_items() {
        let (mut v, mut f) = airborne();
        let interval = |v: &mut Vehicle, f: &mut PointMass, id: f32| {
            let out = v.handle(
                0.0,
                GCS,
                &long(
                    MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL,
                    [id, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                ),
                f,
            );
            assert_eq!(
                ack(&out, MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL),
                MavResult::MAV_RESULT_ACCEPTED
            );
            out.iter()
                .find_map(|o| match &o.message {
                    MavMessage::MESSAGE_INTERVAL(m) => {
                        assert_eq!(o.destination, Destination::To(GCS));
                        Some((m.message_id, m.interval_us))
                    }
                    _ => None,
                })
                .expect("MESSAGE_INTERVAL")
        };
        assert_eq!(interval(&mut v, &mut f, 30.0), (30, 100_000));
        assert_eq!(interval(&mut v, &mut f, 193.0), (193, 500_000));
        assert_eq!(interval(&mut v, &mut f, 147.0), (147, 0));
        send(
            &mut v,
            &mut f,
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [30.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        assert_eq!(interval(&mut v, &mut f, 30.0), (30, -1));
        // no servos, relays, fence: refused with the reason
        let out = v.handle(
            0.0,
            GCS,
            &long(
                MavCmd::MAV_CMD_DO_SET_SERVO,
                [9.0, 1500.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
            &mut f,
        );
        assert_eq!(
            ack(&out, MavCmd::MAV_CMD_DO_SET_SERVO),
            MavResult::MAV_RESULT_DENIED
        );
        assert!(
            texts(&out).concat().contains("SET_SERVO"),
            "{:?}",
            texts(&out)
        );
        let out = v.handle(
            0.0,
            GCS,
            &long(
                MavCmd::MAV_CMD_DO_FENCE_ENABLE,
                [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
            &mut f,
        );
        assert_eq!(
            ack(&out, MavCmd::MAV_CMD_DO_FENCE_ENABLE),
            MavResult::MAV_RESULT_UNSUPPORTED
        );
        assert!(texts(&out).concat().contains("geofence"));
        // the legacy MISSION_ITEM with current = 2 (dronekit's simple_goto) is a go-to
        let target = origin().to_geodetic(&Vector3::new(50.0, -30.0, 0.0));
        let item = |command| {
            MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
                target_system: 0,
                target_component: 0,
                seq: 0,
                frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
                command,
                current: 2,
                autocontinue: 0,
                x: target.lat_deg as f32,
                y: target.lon_deg as f32,
                z: 15.0,
                ..MISSION_ITEM_DATA::DEFAULT
            })
        };
        let mission_ack = |out: &[Outgoing]| {
            out.iter()
                .find_map(|o| match &o.message {
                    MavMessage::MISSION_ACK(a) => Some(a.mavtype),
                    _ => None,
                })
                .expect("MISSION_ACK")
        };
        let out = v.handle(0.0, GCS, &item(MavCmd::MAV_CMD_NAV_LAND), &mut f);
        assert_eq!(mission_ack(&out), MavMissionResult::MAV_MISSION_UNSUPPORTED);
        let out = v.handle(0.0, GCS, &item(MavCmd::MAV_CMD_NAV_WAYPOINT), &mut f);
        assert_eq!(mission_ack(&out), MavMissionResult::MAV_MISSION_ACCEPTED);
        match f.goal {
            Goal::GoTo { position_ned_m, .. } => {
                // f32 degrees: a few decimetres
                assert!(
                    (position_ned_m - Vector3::new(50.0, -30.0, -15.0)).norm() < 1.0,
                    "{position_ned_m}"
                )
            }
            g => panic!("{g:?}"),
        }
        // the stored mission was not touched
        assert_eq!(v.mission().len(), 0);
    }

    #[test]
    fn repeated_texts_are_limited_and_long_ones_chunked() {
        let (mut v, mut f) = airborne();
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Loiter),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let sp = velocity_setpoint([1.0, 0.0, 0.0], 0b110111000111);
        let mut said = 0;
        for i in 0..100 {
            // 20 Hz for 5 s of link time
            let out = v.handle(f64::from(i) * 0.05, GCS, &sp, &mut f);
            said += texts(&out).len();
        }
        assert_eq!(said, 1);
        let out = v.handle(5.01, GCS, &sp, &mut f);
        assert_eq!(
            texts(&out),
            vec!["setpoint ignored in LOITER (99 more)".to_string()]
        );
        // a text longer than 50 bytes goes in chunks with one id
        let out = v.handle(
            20.0,
            GCS,
            &long(
                MavCmd::MAV_CMD_DO_SET_SERVO,
                [9.0, 1500.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
            &mut f,
        );
        let chunks: Vec<_> = out
            .iter()
            .filter_map(|o| match &o.message {
                MavMessage::STATUSTEXT(s) => {
                    Some((s.id, s.chunk_seq, s.text.to_str().unwrap_or("").to_string()))
                }
                _ => None,
            })
            .collect();
        assert!(chunks.len() >= 2, "{chunks:?}");
        assert!(chunks.iter().all(|c| c.0 == chunks[0].0 && c.0 != 0));
        assert_eq!(
            chunks.iter().map(|c| c.1).collect::<Vec<_>>(),
            (0..chunks.len() as u8).collect::<Vec<_>>()
        );
        let whole: String = chunks.iter().map(|c| c.2.as_str()).collect();
        assert!(
            whole.starts_with("DO_SET_SERVO: refused") && whole.ends_with("no others"),
            "{whole}"
        );
    }

    #[test]
    fn arming_check_zero_skips_the_ground_check_only() {
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        f.pos_ned_m.z = -20.0;
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Guided),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_DENIED);
        v.handle(0.0, GCS, &param_set(names::ARMING_CHECK, 0.0), &mut f);
        assert_eq!(v.params().get(names::ARMING_CHECK), Some(0.0));
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_ACCEPTED);
        // the mode check stays
        let mut v = vehicle(&f, None);
        v.handle(0.0, GCS, &param_set(names::ARMING_CHECK, 0.0), &mut f);
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Land),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_DENIED);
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
    fn reposition_is_a_guided_goto_and_holds_switch_to_hold() {
        let (mut v, mut f) = airborne();
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Loiter),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let here = f.pos_ned_m;
        match f.goal {
            Goal::Hold { position_ned_m, .. } => assert!((position_ned_m - here).norm() < 1e-9),
            g => panic!("LOITER holds, not {g:?}"),
        }
        let target = origin().to_geodetic(&Vector3::new(100.0, 50.0, -20.0));
        let mut cmd = long(
            MavCmd::MAV_CMD_DO_REPOSITION,
            [15.0, 1.0, 0.0, NAN, 0.0, 0.0, target.alt_m as f32],
        );
        if let MavMessage::COMMAND_LONG(c) = &mut cmd {
            c.param5 = target.lat_deg as f32;
            c.param6 = target.lon_deg as f32;
        }
        let out = v.handle(0.0, GCS, &cmd, &mut f);
        assert_eq!(
            ack(&out, MavCmd::MAV_CMD_DO_REPOSITION),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(v.mode(), FlightMode::Guided);
        match f.goal {
            Goal::GoTo {
                position_ned_m,
                cruise_speed_m_s,
                ..
            } => {
                // f32 degrees: about a metre of resolution
                assert!((position_ned_m - Vector3::new(100.0, 50.0, -20.0)).norm() < 2.0);
                assert_eq!(cruise_speed_m_s, 15.0);
            }
            g => panic!("DO_REPOSITION flies a go-to, not {g:?}"),
        }
        // above the envelope: denied, goal unchanged
        let before = f.goal;
        let out = v.handle(
            0.0,
            GCS,
            &long(
                MavCmd::MAV_CMD_DO_REPOSITION,
                [80.0, 1.0, 0.0, NAN, NAN, NAN, NAN],
            ),
            &mut f,
        );
        assert_eq!(
            ack(&out, MavCmd::MAV_CMD_DO_REPOSITION),
            MavResult::MAV_RESULT_DENIED
        );
        assert_eq!(f.goal, before);
    }

    fn velocity_setpoint(v: [f32; 3], mask: u16) -> MavMessage {
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            time_boot_ms: 0,
            target_system: 1,
            target_component: 1,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            type_mask: PositionTargetTypemask::from_bits_truncate(mask),
            x: 0.0,
            y: 0.0,
            z: 0.0,
            vx: v[0],
            vy: v[1],
            vz: v[2],
            afx: 0.0,
            afy: 0.0,
            afz: 0.0,
            yaw: 0.0,
            yaw_rate: 0.0,
        })
    }

    /// type_mask of a velocity-only setpoint: position, acceleration, yaw and yaw rate ignored.
    const VELOCITY_ONLY: u16 = 0b111 | (0b111 << 6) | (1 << 10) | (1 << 11);

    #[test]
    fn setpoints_in_guided_are_checked_and_time_out_to_a_hold() {
        let (mut v, mut f) = airborne();
        let before = f.goal;
        // (NaN and infinity get the same text: the second one is said REPEAT_TEXT_S later)
        for (link_s, bad) in [
            (0.0, [f32::NAN, 0.0, 0.0]),
            (REPEAT_TEXT_S, [f32::INFINITY, 0.0, 0.0]),
            (REPEAT_TEXT_S, [80.0, 0.0, 0.0]),
        ] {
            let out = v.handle(link_s, GCS, &velocity_setpoint(bad, VELOCITY_ONLY), &mut f);
            assert!(
                out.iter()
                    .any(|o| matches!(o.message, MavMessage::STATUSTEXT(_))),
                "a refusal is said"
            );
            assert_eq!(f.goal, before, "refused setpoint {bad:?} changed the goal");
        }
        v.handle(
            10.0,
            GCS,
            &velocity_setpoint([5.0, 0.0, 0.0], VELOCITY_ONLY),
            &mut f,
        );
        assert_eq!(
            f.goal,
            Goal::Velocity {
                velocity_ned_m_s: Vector3::new(5.0, 0.0, 0.0),
                heading_rad: None
            }
        );
        // still fresh 2.9 s later (link time), holding after the 3 s timeout
        v.poll(12.9, &mut f);
        assert!(matches!(f.goal, Goal::Velocity { .. }));
        let out = v.poll(13.1, &mut f);
        assert!(matches!(f.goal, Goal::Hold { .. }), "{:?}", f.goal);
        assert!(
            out.iter()
                .any(|o| matches!(o.message, MavMessage::STATUSTEXT(_)))
        );
        // outside GUIDED setpoints are ignored
        set_mode(&mut v, &mut f, FlightMode::PosHold);
        let before = f.goal;
        v.handle(
            20.0,
            GCS,
            &velocity_setpoint([5.0, 0.0, 0.0], VELOCITY_ONLY),
            &mut f,
        );
        assert_eq!(f.goal, before);
        // attitude targets are refused
        let out = v.handle(
            21.0,
            GCS,
            &MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
                target_system: 1,
                target_component: 1,
                q: [1.0, 0.0, 0.0, 0.0],
                thrust: 0.5,
                ..SET_ATTITUDE_TARGET_DATA::DEFAULT
            }),
            &mut f,
        );
        assert_eq!(f.goal, before);
        // the refusal alone (its text, in two chunks: it is longer than 50 bytes)
        assert!(
            !out.is_empty()
                && out
                    .iter()
                    .all(|o| matches!(o.message, MavMessage::STATUSTEXT(_)))
        );
    }

    #[test]
    fn position_setpoints_and_guided_items_are_go_tos() {
        let (mut v, mut f) = airborne();
        let mut sp = velocity_setpoint([0.0; 3], 0);
        if let MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) = &mut sp {
            s.type_mask =
                PositionTargetTypemask::from_bits_truncate(0b111 << 3 | 0b111 << 6 | 1 << 11);
            s.x = 30.0;
            s.y = -10.0;
            s.z = -15.0;
            s.yaw = 1.0;
        }
        v.handle(0.0, GCS, &sp, &mut f);
        match f.goal {
            Goal::GoTo {
                position_ned_m,
                heading_rad,
                ..
            } => {
                assert_eq!(position_ned_m, Vector3::new(30.0, -10.0, -15.0));
                assert_eq!(heading_rad, Some(1.0));
            }
            g => panic!("{g:?}"),
        }
        // below the ground: refused
        if let MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) = &mut sp {
            s.z = 5.0;
        }
        let before = f.goal;
        v.handle(0.0, GCS, &sp, &mut f);
        assert_eq!(f.goal, before);
        // MISSION_ITEM_INT current = 2
        let target = origin().to_geodetic(&Vector3::new(-40.0, 20.0, 0.0));
        let item = MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            target_system: 1,
            target_component: 1,
            seq: 0,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            current: 2,
            autocontinue: 0,
            x: (target.lat_deg * 1e7).round() as i32,
            y: (target.lon_deg * 1e7).round() as i32,
            z: 25.0,
            ..MISSION_ITEM_INT_DATA::DEFAULT
        });
        let out = v.handle(0.0, GCS, &item, &mut f);
        assert!(out.iter().any(|o| matches!(&o.message,
            MavMessage::MISSION_ACK(a) if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED)));
        match f.goal {
            Goal::GoTo { position_ned_m, .. } => {
                assert!((position_ned_m - Vector3::new(-40.0, 20.0, -25.0)).norm() < 0.05)
            }
            g => panic!("{g:?}"),
        }
    }

    fn param_set(name: &str, value: f32) -> MavMessage {
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
            param_value: value,
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        })
    }

    fn param_values(out: &[Outgoing]) -> Vec<(String, f32)> {
        out.iter()
            .filter_map(|o| match &o.message {
                MavMessage::PARAM_VALUE(p) => {
                    Some((p.param_id.to_str().unwrap().to_string(), p.param_value))
                }
                _ => None,
            })
            .collect()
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
                    v.poll(from + i as f64 * 1e-3, f)
                        .iter()
                        .filter(|o| matches!(o.message, MavMessage::ATTITUDE(_)))
                        .count()
                })
                .sum::<usize>()
        };
        assert_eq!(count(&mut v, &mut f, 0.0), 10);
        let out = v.handle(
            1.0,
            GCS,
            &long(
                MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
                [30.0, 20_000.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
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
            v.handle(
                0.0,
                GCS,
                &long(
                    MavCmd::MAV_CMD_REQUEST_MESSAGE,
                    [36.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                ),
                f,
            )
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

    fn item_int(
        seq: u16,
        command: MavCmd,
        frame: MavFrame,
        ned: Vector3<f64>,
        z: f32,
    ) -> MavMessage {
        let g = origin().to_geodetic(&ned);
        MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            target_system: 1,
            target_component: 1,
            seq,
            frame,
            command,
            current: 0,
            autocontinue: 1,
            x: (g.lat_deg * 1e7).round() as i32,
            y: (g.lon_deg * 1e7).round() as i32,
            z,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            ..MISSION_ITEM_INT_DATA::DEFAULT
        })
    }

    /// Uploads `items` through the protocol; returns the final MISSION_ACK result.
    fn upload(v: &mut Vehicle, f: &mut PointMass, items: &[MavMessage]) -> MavMissionResult {
        let count = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            target_system: 1,
            target_component: 1,
            count: items.len() as u16,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 0,
        });
        let mut out = v.handle(0.0, GCS, &count, f);
        for _ in 0..=items.len() {
            let mut next = None;
            for o in &out {
                match &o.message {
                    MavMessage::MISSION_ACK(a) => return a.mavtype,
                    MavMessage::MISSION_REQUEST(r) => next = Some(r.seq),
                    MavMessage::MISSION_REQUEST_INT(r) => next = Some(r.seq),
                    _ => {}
                }
            }
            let seq = next.expect("a request or the ACK");
            out = v.handle(0.0, GCS, &items[seq as usize], f);
        }
        panic!("the upload did not end");
    }

    #[test]
    fn uploaded_mission_flies_in_auto_and_disarms_at_the_landing() {
        let dir = std::env::temp_dir().join(format!("vehicle-mission-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut f = PointMass::new();
        let mut v = vehicle(&f, Some(&dir));
        // AUTO without a mission is refused
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Auto),
            MavResult::MAV_RESULT_DENIED
        );
        let rel = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT;
        let far = Vector3::new(60.0, 0.0, 0.0);
        let items = [
            item_int(
                0,
                MavCmd::MAV_CMD_NAV_WAYPOINT,
                MavFrame::MAV_FRAME_GLOBAL,
                Vector3::zeros(),
                150.0,
            ),
            item_int(1, MavCmd::MAV_CMD_NAV_TAKEOFF, rel, Vector3::zeros(), 10.0),
            item_int(2, MavCmd::MAV_CMD_NAV_WAYPOINT, rel, far, 10.0),
            item_int(3, MavCmd::MAV_CMD_NAV_LAND, rel, far, 0.0),
        ];
        assert_eq!(
            upload(&mut v, &mut f, &items),
            MavMissionResult::MAV_MISSION_ACCEPTED
        );
        assert_eq!(v.mission().len(), 4);
        assert!(
            crate::store::load(&dir).unwrap().is_some(),
            "the mission is saved"
        );
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Guided),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_ACCEPTED);
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Auto),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let mut reached = Vec::new();
        for _ in 0..6000 {
            f.step();
            for o in v.after_step(&mut f) {
                if let MavMessage::MISSION_ITEM_REACHED(r) = o.message {
                    reached.push(r.seq);
                }
            }
            if !v.armed() {
                break;
            }
        }
        assert!(!v.armed(), "landed and disarmed; goal {:?}", f.goal);
        assert_eq!(reached, vec![1, 2, 3]);
        assert!(
            (f.pos_ned_m - far).norm() < 2.5, // the last waypoint's 2 m acceptance radius
            "landed at {:?}",
            f.pos_ned_m
        );
        // a rejected upload keeps the stored mission
        let mut bad = items.clone();
        bad[2] = item_int(
            2,
            MavCmd::MAV_CMD_DO_SET_SERVO,
            MavFrame::MAV_FRAME_MISSION,
            Vector3::zeros(),
            0.0,
        );
        assert_ne!(
            upload(&mut v, &mut f, &bad),
            MavMissionResult::MAV_MISSION_ACCEPTED
        );
        assert_eq!(v.mission().len(), 4);
        assert_eq!(
            v.mission().get(2).unwrap().command,
            MavCmd::MAV_CMD_NAV_WAYPOINT
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
