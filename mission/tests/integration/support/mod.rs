//! Shared by the hostile-input tests: the kinematic flight double of the crate's unit tests, a
//! vehicle on it, and a snapshot of everything a refused message must leave as it was. Each
//! test file uses a part of it.
// SET_MODE and REQUEST_DATA_STREAM are deprecated but still sent by clients.
#![allow(deprecated)]

#[path = "../../../src/testing.rs"]
pub mod testing;

use autopilot::goal::Goal;
use mission::dialect::*;
use mission::flight::FlightSystem;
use mission::link::Outgoing;
use mission::params::Params;
use mission::plan::MissionItem;
use mission::telemetry::FlightMode;
use mission::vehicle::Vehicle;
use testing::PointMass;

pub use testing::GCS;

/// A vehicle with system id 1, home at Toulouse, nothing stored on disk.
pub fn vehicle(flight: &mut PointMass) -> Vehicle {
    let config = testing::vehicle_config(testing::FIXTURE_ORIGIN, 1_700_000_000_000_000);
    let mut v = Vehicle::new(config, Params::new(flight.tunables(), None));
    v.start(flight);
    v
}

/// Whether every number in a goal is finite.
pub fn goal_is_finite(goal: &Goal) -> bool {
    let heading = |h: &Option<f64>| h.is_none_or(f64::is_finite);
    let point =
        |p: &Option<nalgebra::Vector3<f64>>| p.is_none_or(|p| p.iter().all(|c| c.is_finite()));
    match goal {
        Goal::Idle => true,
        Goal::Land { at_ned_m } => point(at_ned_m),
        Goal::Autorotate { toward_ned_m } => point(toward_ned_m),
        Goal::Takeoff { height_m } => height_m.is_finite(),
        Goal::Hold {
            position_ned_m,
            heading_rad,
        } => position_ned_m.iter().all(|c| c.is_finite()) && heading(heading_rad),
        Goal::GoTo {
            position_ned_m,
            cruise_speed_m_s,
            exit_speed_m_s,
            heading_rad,
        } => {
            position_ned_m.iter().all(|c| c.is_finite())
                && cruise_speed_m_s.is_finite()
                && exit_speed_m_s.is_finite()
                && heading(heading_rad)
        }
        Goal::Velocity {
            velocity_ned_m_s,
            heading_rad,
        } => velocity_ned_m_s.iter().all(|c| c.is_finite()) && heading(heading_rad),
    }
}

/// What a refused message must not change.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    pub mode: FlightMode,
    pub armed: bool,
    pub goal: Goal,
    pub cruise_speed_m_s: f64,
    /// Every parameter as PARAM_VALUE reports it (name, value).
    pub params: Vec<(String, f32)>,
    pub mission: Vec<MissionItem>,
}

impl State {
    pub fn of(vehicle: &mut Vehicle, flight: &mut PointMass) -> Self {
        let list = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
        });
        let params = vehicle
            .handle(0.0, GCS, &list, flight)
            .into_iter()
            .filter_map(|o: Outgoing| match o.message {
                MavMessage::PARAM_VALUE(p) => {
                    Some((p.param_id.to_str().ok()?.to_string(), p.param_value))
                }
                _ => None,
            })
            .collect();
        Self {
            mode: vehicle.mode(),
            armed: vehicle.armed(),
            goal: flight.goal(),
            cruise_speed_m_s: vehicle.cruise_speed_m_s(),
            params,
            mission: vehicle.mission().items().to_vec(),
        }
    }
}

/// The hostile values of a float field.
pub const HOSTILE_FLOATS: [f32; 9] = [
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    1e30,
    -1e30,
    -1.0,
    -1000.0,
    // Beyond every parameter's range (the widest, MIS_MAX_DIST, ends at 1000 km).
    1e7,
    f32::MAX,
];

/// Every command the vehicle answers other than UNSUPPORTED.
pub const COMMANDS: [MavCmd; 19] = [
    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
    MavCmd::MAV_CMD_NAV_TAKEOFF,
    MavCmd::MAV_CMD_NAV_LAND,
    MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
    MavCmd::MAV_CMD_DO_SET_MODE,
    MavCmd::MAV_CMD_DO_CHANGE_SPEED,
    MavCmd::MAV_CMD_DO_REPOSITION,
    MavCmd::MAV_CMD_DO_SET_HOME,
    MavCmd::MAV_CMD_MISSION_START,
    MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT,
    MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
    MavCmd::MAV_CMD_REQUEST_MESSAGE,
    MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
    MavCmd::MAV_CMD_GET_HOME_POSITION,
    MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL,
    MavCmd::MAV_CMD_CONDITION_YAW,
    MavCmd::MAV_CMD_DO_SET_ROI,
    MavCmd::MAV_CMD_DO_SET_ROI_LOCATION,
    MavCmd::MAV_CMD_NAV_LOITER_UNLIM,
];

/// Frames a client may put in a COMMAND_INT, a setpoint or a mission item.
pub const FRAMES: [MavFrame; 8] = [
    MavFrame::MAV_FRAME_GLOBAL,
    MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT,
    MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MavFrame::MAV_FRAME_LOCAL_NED,
    MavFrame::MAV_FRAME_LOCAL_OFFSET_NED,
    MavFrame::MAV_FRAME_BODY_OFFSET_NED,
    MavFrame::MAV_FRAME_MISSION,
];

/// The shape of an accepted message; its numbers come separately (see [`build`]).
#[derive(Debug, Clone, Copy)]
pub enum Kind<'a> {
    CommandLong(MavCmd),
    CommandInt(MavCmd, MavFrame),
    SetMode,
    ParamSet(&'a str),
    LocalTarget(MavFrame, u16),
    GlobalTarget(MavFrame, u16),
    AttitudeTarget,
    /// MISSION_ITEM_INT with current = 2 (a guided go-to).
    GuidedItem(MavFrame),
    /// A mission item of an upload (MISSION_ITEM_INT, current = 0).
    UploadItem(u16, MavCmd, MavFrame),
    MissionCount,
    DataStream,
}

/// The message of `kind` addressed to system 1, with its float fields from `f` in wire order
/// (params 1–7, x y z vx vy vz yaw, the quaternion and thrust...) and its integer fields
/// (COMMAND_INT x y, lat/lon, custom mode, count, stream id and rate) from `i`.
pub fn build(kind: Kind<'_>, f: [f32; 7], i: [i32; 2]) -> MavMessage {
    match kind {
        Kind::CommandLong(command) => MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            target_system: 1,
            target_component: 1,
            command,
            confirmation: 0,
            param1: f[0],
            param2: f[1],
            param3: f[2],
            param4: f[3],
            param5: f[4],
            param6: f[5],
            param7: f[6],
        }),
        Kind::CommandInt(command, frame) => MavMessage::COMMAND_INT(COMMAND_INT_DATA {
            target_system: 1,
            target_component: 1,
            command,
            frame,
            param1: f[0],
            param2: f[1],
            param3: f[2],
            param4: f[3],
            x: i[0],
            y: i[1],
            z: f[6],
            ..Default::default()
        }),
        Kind::SetMode => MavMessage::SET_MODE(SET_MODE_DATA {
            target_system: 1,
            base_mode: MavModeFlag::from_bits_retain(i[1] as u8),
            custom_mode: i[0] as u32,
        }),
        Kind::ParamSet(name) => MavMessage::PARAM_SET(PARAM_SET_DATA {
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
            param_value: f[0],
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
        Kind::LocalTarget(coordinate_frame, mask) => {
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
                target_system: 1,
                target_component: 1,
                coordinate_frame,
                type_mask: PositionTargetTypemask::from_bits_retain(mask),
                x: f[0],
                y: f[1],
                z: f[2],
                vx: f[3],
                vy: f[4],
                vz: f[5],
                yaw: f[6],
                ..Default::default()
            })
        }
        Kind::GlobalTarget(coordinate_frame, mask) => {
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
                target_system: 1,
                target_component: 1,
                coordinate_frame,
                type_mask: PositionTargetTypemask::from_bits_retain(mask),
                lat_int: i[0],
                lon_int: i[1],
                alt: f[2],
                vx: f[3],
                vy: f[4],
                vz: f[5],
                yaw: f[6],
                ..Default::default()
            })
        }
        Kind::AttitudeTarget => MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
            target_system: 1,
            target_component: 1,
            q: [f[0], f[1], f[2], f[3]],
            body_roll_rate: f[4],
            body_pitch_rate: f[5],
            thrust: f[6],
            ..Default::default()
        }),
        Kind::GuidedItem(frame) | Kind::UploadItem(_, _, frame) => {
            let (seq, command, current) = match kind {
                Kind::UploadItem(seq, command, _) => (seq, command, 0),
                _ => (0, MavCmd::MAV_CMD_NAV_WAYPOINT, 2),
            };
            MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
                target_system: 1,
                target_component: 1,
                seq,
                frame,
                command,
                current,
                autocontinue: 1,
                param1: f[0],
                param2: f[1],
                param3: f[2],
                param4: f[3],
                x: i[0],
                y: i[1],
                z: f[6],
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            })
        }
        Kind::MissionCount => MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            target_system: 1,
            target_component: 1,
            count: i[0] as u16,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 0,
        }),
        Kind::DataStream => MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
            target_system: 1,
            target_component: 1,
            req_stream_id: num_traits::FromPrimitive::from_i32(i[0])
                .unwrap_or(MavDataStream::MAV_DATA_STREAM_ALL),
            req_message_rate: i[1] as u16,
            start_stop: 1,
        }),
    }
}

/// Arms in GUIDED and takes off to 10 m: the vehicle then holds there.
pub fn take_off(vehicle: &mut Vehicle, flight: &mut PointMass) {
    let command = |cmd, p1: f32, p2: f32, p7: f32| {
        build(
            Kind::CommandLong(cmd),
            [p1, p2, 0.0, 0.0, 0.0, 0.0, p7],
            [0, 0],
        )
    };
    for m in [
        command(MavCmd::MAV_CMD_DO_SET_MODE, 1.0, 4.0, 0.0),
        command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0, 0.0),
        command(MavCmd::MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, 10.0),
    ] {
        vehicle.handle(0.0, GCS, &m, flight);
    }
    for _ in 0..1000 {
        flight.step();
        vehicle.after_step(flight);
        if matches!(flight.goal(), Goal::Hold { .. }) {
            return;
        }
    }
}
