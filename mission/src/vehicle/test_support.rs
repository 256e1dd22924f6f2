//! The vehicle tests' fixture: a vehicle on the kinematic flight double and the messages a
//! ground station sends.

use super::*;
pub(super) use crate::testing::PointMass;

pub(super) use crate::testing::GCS;

pub(super) fn origin() -> GeoOrigin {
    GeoOrigin::new(crate::testing::FIXTURE_ORIGIN)
}

pub(super) fn vehicle(flight: &PointMass, state_dir: Option<&std::path::Path>) -> Vehicle {
    let config = VehicleConfig {
        state_dir: state_dir.map(|d| d.to_path_buf()),
        ..crate::testing::vehicle_config(crate::testing::FIXTURE_ORIGIN, 1_700_000_000_000_000)
    };
    Vehicle::new(config, Params::new(flight.tunables(), state_dir))
}

/// A COMMAND_LONG to system 1 with params 1, 2, ... `leading`, the rest zero.
pub(super) fn long(command: MavCmd, leading: &[f32]) -> MavMessage {
    let mut p = [0.0; 7];
    p[..leading.len()].copy_from_slice(leading);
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

pub(super) const NAN: f32 = f32::NAN;

/// The result of the one COMMAND_ACK in `out`, checking it is addressed to the GCS.
pub(super) fn ack(out: &[Outgoing], command: MavCmd) -> MavResult {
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

/// What the vehicle answers to [`long`]`(cmd, leading)`.
pub(super) fn command(
    v: &mut Vehicle,
    f: &mut PointMass,
    cmd: MavCmd,
    leading: &[f32],
) -> Vec<Outgoing> {
    v.handle(0.0, GCS, &long(cmd, leading), f)
}

/// The result of [`long`]`(cmd, leading)` (its one ACK checked).
pub(super) fn send(v: &mut Vehicle, f: &mut PointMass, cmd: MavCmd, leading: &[f32]) -> MavResult {
    ack(&command(v, f, cmd, leading), cmd)
}

/// Steps the flight for `seconds` of simulation time; returns the STATUSTEXTs.
pub(super) fn fly(v: &mut Vehicle, f: &mut PointMass, seconds: f64) -> Vec<String> {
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

pub(super) fn set_mode(v: &mut Vehicle, f: &mut PointMass, mode: FlightMode) -> MavResult {
    send(
        v,
        f,
        MavCmd::MAV_CMD_DO_SET_MODE,
        &[1.0, mode.custom_mode() as f32],
    )
}

pub(super) fn arm(v: &mut Vehicle, f: &mut PointMass) -> MavResult {
    send(v, f, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, &[1.0])
}

pub(super) fn takeoff(v: &mut Vehicle, f: &mut PointMass, height: f32) -> MavResult {
    send(
        v,
        f,
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        &[0.0, 0.0, 0.0, NAN, NAN, NAN, height],
    )
}

/// Armed in GUIDED, hovering at 10 m.
pub(super) fn airborne() -> (Vehicle, PointMass) {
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

/// The HEARTBEAT due once the flight's clock has moved on by one second (HEARTBEAT's
/// interval; the clock is moved, the flight not stepped).
pub(super) fn heartbeat(v: &mut Vehicle, f: &mut PointMass) -> HEARTBEAT_DATA {
    f.time_s += 1.0;
    v.poll(f.time_s, f)
        .into_iter()
        .find_map(|o| match o.message {
            MavMessage::HEARTBEAT(h) => Some(h),
            _ => None,
        })
        .expect("a heartbeat is due")
}

pub(super) fn gcs_heartbeat(v: &mut Vehicle, f: &mut PointMass) -> Vec<Outgoing> {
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

pub(super) fn goal_heading(f: &PointMass) -> f64 {
    match f.goal {
        Goal::Hold { heading_rad, .. }
        | Goal::GoTo { heading_rad, .. }
        | Goal::Velocity { heading_rad, .. } => heading_rad.expect("a heading"),
        g => panic!("{g:?}"),
    }
}

pub(super) fn texts(out: &[Outgoing]) -> Vec<String> {
    out.iter()
        .filter_map(|o| match &o.message {
            MavMessage::STATUSTEXT(s) => Some(s.text.to_str().unwrap_or("").to_string()),
            _ => None,
        })
        .collect()
}

pub(super) fn param_set(name: &str, value: f32) -> MavMessage {
    MavMessage::PARAM_SET(PARAM_SET_DATA {
        target_system: 1,
        target_component: 1,
        param_id: name.into(),
        param_value: value,
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    })
}

pub(super) fn param_values(out: &[Outgoing]) -> Vec<(String, f32)> {
    out.iter()
        .filter_map(|o| match &o.message {
            MavMessage::PARAM_VALUE(p) => {
                Some((p.param_id.to_str().unwrap().to_string(), p.param_value))
            }
            _ => None,
        })
        .collect()
}

pub(super) fn velocity_setpoint(v: [f32; 3], mask: u16) -> MavMessage {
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
pub(super) const VELOCITY_ONLY: u16 = 0b111 | (0b111 << 6) | (1 << 10) | (1 << 11);
