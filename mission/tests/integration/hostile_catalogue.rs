//! The hostile-value catalogue: every message the vehicle acts on, sent with NaN, ±inf, huge,
//! negative and out-of-envelope values in each numeric field in turn, on the ground and in
//! flight. The answer must be a refusal (a COMMAND_ACK other than ACCEPTED, a MISSION_ACK
//! other than ACCEPTED, a PARAM_VALUE with the old value, a STATUSTEXT for a setpoint) that
//! leaves mode, arming, goal, cruise speed, parameters and the stored mission as they were, or
//! an acceptance whose goal holds only finite numbers within reach of the origin. Answers the
//! README documents (NaN keeps the current value, −1 stops a stream, ...) are checked by name.

// SET_MODE and REQUEST_DATA_STREAM are deprecated but still sent by clients.
#![allow(deprecated)]

use crate::support;

use autopilot::goal::Goal;
use mavlink::MessageData;
use mission::dialect::*;
use mission::flight::FlightSystem;
use mission::link::{Destination, Outgoing};
use mission::vehicle::Vehicle;
use support::testing::PointMass;
use support::{COMMANDS, GCS, HOSTILE_FLOATS as FLOATS, Kind, State, build};

const NAN: f32 = f32::NAN;

/// The hostile values of an integer field (coordinates in 1e-7 degrees, ids, counts).
const INTS: [i32; 6] = [i32::MAX, i32::MIN, -1, 0, 900_000_001, 1_800_000_001];

/// Where a message arrives.
#[derive(Debug, Clone, Copy)]
enum Start {
    /// Disarmed on the ground in STABILIZE.
    Ground,
    /// Hovering at 10 m in GUIDED after a take-off.
    Flying,
}

/// How the vehicle answered one message.
#[derive(Debug, PartialEq)]
enum Answer {
    Ack(MavResult),
    Mission(MavMissionResult),
    Param(f32),
    /// No reply to the sender (setpoints answer only with a STATUSTEXT when refused).
    Silent {
        warned: bool,
    },
}

impl Answer {
    fn refused(&self, before: &State, after: &State) -> bool {
        match self {
            Answer::Ack(r) => *r != MavResult::MAV_RESULT_ACCEPTED,
            Answer::Mission(r) => *r != MavMissionResult::MAV_MISSION_ACCEPTED,
            Answer::Param(_) => after.params == before.params,
            Answer::Silent { warned } => *warned,
        }
    }
}

fn answer(out: &[Outgoing]) -> Answer {
    let to_gcs = |o: &&Outgoing| o.destination == Destination::To(GCS);
    let acks: Vec<_> = out
        .iter()
        .filter(to_gcs)
        .filter_map(|o| match &o.message {
            MavMessage::COMMAND_ACK(a) => Some(Answer::Ack(a.result)),
            MavMessage::MISSION_ACK(a) => Some(Answer::Mission(a.mavtype)),
            _ => None,
        })
        .chain(out.iter().filter_map(|o| match &o.message {
            MavMessage::PARAM_VALUE(p) => Some(Answer::Param(p.param_value)),
            _ => None,
        }))
        .collect();
    assert!(acks.len() <= 1, "several answers: {acks:?}");
    acks.into_iter().next().unwrap_or(Answer::Silent {
        warned: out
            .iter()
            .any(|o| matches!(o.message, MavMessage::STATUSTEXT(_))),
    })
}

fn start(at: Start) -> (Vehicle, PointMass) {
    let mut flight = PointMass::new();
    let mut vehicle = support::vehicle(&mut flight);
    if let Start::Flying = at {
        support::take_off(&mut vehicle, &mut flight);
        assert!(
            matches!(flight.goal(), Goal::Hold { .. }),
            "{:?}",
            flight.goal()
        );
    }
    (vehicle, flight)
}

/// Farthest an accepted goal may lie from the origin (m): the NED tangent plane is meant for
/// a flight's neighbourhood.
const REACH_M: f64 = 1e6;
/// Highest an accepted goal may lie above the origin (m).
const CEILING_M: f64 = 1e4;

fn goal_within_reach(goal: &Goal) -> bool {
    let near = |p: &nalgebra::Vector3<f64>| p.xy().norm() <= REACH_M && -p.z <= CEILING_M;
    match goal {
        Goal::Hold { position_ned_m, .. } | Goal::GoTo { position_ned_m, .. } => {
            near(position_ned_m)
        }
        Goal::Takeoff { height_m } => *height_m <= 1000.0,
        _ => true,
    }
}

/// Sends `message`, checks the refusal-or-sane-acceptance rule and returns the answer.
fn send(at: Start, message: &MavMessage) -> (Answer, State, State) {
    let (mut vehicle, mut flight) = start(at);
    let before = State::of(&mut vehicle, &mut flight);
    let out = vehicle.handle(1.0, GCS, message, &mut flight);
    let after = State::of(&mut vehicle, &mut flight);
    let a = answer(&out);
    if a.refused(&before, &after) {
        assert_eq!(
            after, before,
            "{message:?} refused ({a:?}) but changed the state"
        );
    }
    assert!(
        support::goal_is_finite(&after.goal) && goal_within_reach(&after.goal),
        "{message:?} ({a:?}) set the goal {:?}",
        after.goal
    );
    assert!(after.cruise_speed_m_s.is_finite() && after.cruise_speed_m_s > 0.0);
    (a, before, after)
}

/// Each float field of `kind` (indices into `build`'s `f`) with every hostile value, and each
/// integer field with every hostile integer, from a base of sane numbers. Returns the count.
fn sweep(
    at: Start,
    kind: Kind<'_>,
    base_f: [f32; 7],
    floats: &[usize],
    base_i: [i32; 2],
    ints: &[usize],
) -> usize {
    let mut n = 0;
    for &k in floats {
        for v in FLOATS {
            let mut f = base_f;
            f[k] = v;
            send(at, &build(kind, f, base_i));
            n += 1;
        }
    }
    for &k in ints {
        for v in INTS {
            let mut i = base_i;
            i[k] = v;
            send(at, &build(kind, base_f, i));
            n += 1;
        }
    }
    n
}

/// Toulouse, 100 m north of the origin, in 1e-7 degrees.
const LAT_E7: i32 = 436_009_000;
const LON_E7: i32 = 14_500_000;

#[test]
fn every_command_with_hostile_parameters() {
    let mut n = 0;
    for at in [Start::Ground, Start::Flying] {
        for command in COMMANDS {
            // Sane parameters the hostile one replaces: a real position, a mode, a speed.
            let base = match command {
                MavCmd::MAV_CMD_DO_SET_MODE => [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                MavCmd::MAV_CMD_DO_CHANGE_SPEED => [1.0, 10.0, -1.0, 0.0, 0.0, 0.0, 0.0],
                MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => [
                    f32::from(ATTITUDE_DATA::ID as u8),
                    1e5,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                ],
                MavCmd::MAV_CMD_REQUEST_MESSAGE | MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL => {
                    [ATTITUDE_DATA::ID as f32, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
                }
                MavCmd::MAV_CMD_CONDITION_YAW => [90.0, 10.0, 1.0, 0.0, 0.0, 0.0, 0.0],
                MavCmd::MAV_CMD_DO_SET_ROI => [3.0, 0.0, 0.0, 0.0, 43.6009, 1.45, 20.0],
                _ => [0.0, 0.0, 0.0, NAN, 43.6009, 1.45, 20.0],
            };
            n += sweep(
                at,
                Kind::CommandLong(command),
                base,
                &[0, 1, 2, 3, 4, 5, 6],
                [0, 0],
                &[],
            );
            for frame in [
                MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                MavFrame::MAV_FRAME_LOCAL_NED,
            ] {
                n += sweep(
                    at,
                    Kind::CommandInt(command, frame),
                    base,
                    &[0, 1, 2, 3, 6],
                    [LAT_E7, LON_E7],
                    &[0, 1],
                );
            }
        }
    }
    eprintln!("commands: {n} messages");
    assert!(n > 1000);
}

#[test]
fn every_other_message_with_hostile_fields() {
    let mut n = 0;
    let all: Vec<usize> = (0..7).collect();
    let position = 0b1111_1111_1000; // x, y, z and yaw
    let velocity = 0b1101_1100_0111; // vx, vy, vz
    for at in [Start::Ground, Start::Flying] {
        n += sweep(at, Kind::SetMode, [0.0; 7], &[], [4, 1], &[0, 1]);
        for mask in [position, velocity] {
            for frame in [
                MavFrame::MAV_FRAME_LOCAL_NED,
                MavFrame::MAV_FRAME_BODY_OFFSET_NED,
            ] {
                n += sweep(
                    at,
                    Kind::LocalTarget(frame, mask),
                    [10.0, 5.0, -20.0, 1.0, 1.0, 0.0, 0.5],
                    &all,
                    [0, 0],
                    &[],
                );
            }
            n += sweep(
                at,
                Kind::GlobalTarget(MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mask),
                [0.0, 0.0, 20.0, 1.0, 1.0, 0.0, 0.5],
                &[2, 3, 4, 5, 6],
                [LAT_E7, LON_E7],
                &[0, 1],
            );
        }
        n += sweep(
            at,
            Kind::AttitudeTarget,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5],
            &all,
            [0, 0],
            &[],
        );
        for frame in [
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            MavFrame::MAV_FRAME_GLOBAL,
        ] {
            n += sweep(
                at,
                Kind::GuidedItem(frame),
                [0.0, 0.0, 0.0, NAN, 0.0, 0.0, 20.0],
                &[0, 1, 2, 3, 6],
                [LAT_E7, LON_E7],
                &[0, 1],
            );
        }
        n += sweep(at, Kind::DataStream, [0.0; 7], &[], [10, 4], &[0, 1]);
        n += sweep(at, Kind::MissionCount, [0.0; 7], &[], [3, 0], &[0]);
    }
    eprintln!("other messages: {n} messages");
    assert!(n > 300);
}

#[test]
fn every_parameter_with_hostile_values() {
    let (mut vehicle, mut flight) = start(Start::Ground);
    let names: Vec<String> = State::of(&mut vehicle, &mut flight)
        .params
        .into_iter()
        .map(|(name, _)| name)
        .collect();
    let mut n = 0;
    for name in &names {
        for v in FLOATS {
            let (a, before, after) =
                send(Start::Ground, &build(Kind::ParamSet(name), [v; 7], [0, 0]));
            let old = before.params.iter().find(|(p, _)| p == name).unwrap().1;
            // Every hostile value is outside every range: the old value is echoed and kept.
            assert_eq!(a, Answer::Param(old), "{name} = {v}");
            assert_eq!(after, before);
            n += 1;
        }
    }
    eprintln!("parameters: {n} messages");
    assert!(names.len() >= 10, "{names:?}");
    assert_eq!(n, FLOATS.len() * names.len());
}

/// Uploads home, `item` as item 1 and a landing; returns the final MISSION_ACK's result.
fn upload(item: MavMessage) -> (MavMissionResult, State, State) {
    let (mut vehicle, mut flight) = start(Start::Ground);
    let before = State::of(&mut vehicle, &mut flight);
    let rel = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT;
    let items = [
        build(
            Kind::UploadItem(0, MavCmd::MAV_CMD_NAV_WAYPOINT, MavFrame::MAV_FRAME_GLOBAL),
            [0.0; 7],
            [436_000_000, LON_E7],
        ),
        item,
        build(
            Kind::UploadItem(2, MavCmd::MAV_CMD_NAV_LAND, rel),
            [0.0, 0.0, 0.0, NAN, 0.0, 0.0, 0.0],
            [LAT_E7, LON_E7],
        ),
    ];
    let mut out = vehicle.handle(
        0.0,
        GCS,
        &build(Kind::MissionCount, [0.0; 7], [3, 0]),
        &mut flight,
    );
    let mut result = None;
    for _ in 0..10 {
        let mut next = None;
        for o in &out {
            match &o.message {
                MavMessage::MISSION_REQUEST_INT(r) => next = Some(usize::from(r.seq)),
                MavMessage::MISSION_ACK(a) => result = Some(a.mavtype),
                _ => {}
            }
        }
        match (result, next) {
            (None, Some(seq)) => out = vehicle.handle(0.0, GCS, &items[seq], &mut flight),
            _ => break,
        }
    }
    let after = State::of(&mut vehicle, &mut flight);
    (
        result.expect("the upload ends with a MISSION_ACK"),
        before,
        after,
    )
}

#[test]
fn every_mission_item_field_with_hostile_values() {
    let rel = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT;
    let mut n = 0;
    for command in [
        MavCmd::MAV_CMD_NAV_WAYPOINT,
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        MavCmd::MAV_CMD_NAV_LOITER_TIME,
        MavCmd::MAV_CMD_DO_CHANGE_SPEED,
        MavCmd::MAV_CMD_DO_JUMP,
    ] {
        let kind = Kind::UploadItem(1, command, rel);
        let base_f = match command {
            MavCmd::MAV_CMD_NAV_LOITER_TIME => [5.0, 0.0, 0.0, NAN, 0.0, 0.0, 20.0],
            MavCmd::MAV_CMD_DO_CHANGE_SPEED => [1.0, 10.0, -1.0, 0.0, 0.0, 0.0, 0.0],
            MavCmd::MAV_CMD_DO_JUMP => [2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            _ => [0.0, 0.0, 0.0, NAN, 0.0, 0.0, 20.0],
        };
        let (sane, _, _) = upload(build(kind, base_f, [LAT_E7, LON_E7]));
        assert_eq!(sane, MavMissionResult::MAV_MISSION_ACCEPTED, "{command:?}");
        let mut cases: Vec<MavMessage> = Vec::new();
        for k in [0, 1, 2, 3, 6] {
            for v in FLOATS {
                let mut f = base_f;
                f[k] = v;
                cases.push(build(kind, f, [LAT_E7, LON_E7]));
            }
        }
        for k in 0..2 {
            for v in INTS {
                let mut i = [LAT_E7, LON_E7];
                i[k] = v;
                cases.push(build(kind, base_f, i));
            }
        }
        for item in cases {
            let (result, before, after) = upload(item.clone());
            let navigates =
                command != MavCmd::MAV_CMD_DO_CHANGE_SPEED && command != MavCmd::MAV_CMD_DO_JUMP;
            if result == MavMissionResult::MAV_MISSION_ACCEPTED && navigates {
                let stored = &after.mission[1];
                assert!(
                    stored.z.is_finite()
                        && stored.lat_deg().abs() <= 90.0
                        && stored.lon_deg().abs() <= 180.0,
                    "{item:?} stored as {stored:?}"
                );
            } else if result != MavMissionResult::MAV_MISSION_ACCEPTED {
                assert_eq!(
                    after, before,
                    "{item:?} refused ({result:?}) but changed the state"
                );
            }
            n += 1;
        }
    }
    eprintln!("mission items: {n} uploads");
    assert_eq!(n, 5 * (5 * FLOATS.len() + 2 * INTS.len()));
}

/// Answers the README documents, by name.
#[test]
fn documented_answers() {
    let long = |command, f| build(Kind::CommandLong(command), f, [0, 0]);
    let ack = |at, m: &MavMessage| match send(at, m).0 {
        Answer::Ack(r) => r,
        other => panic!("{m:?}: {other:?}"),
    };
    use MavResult::*;
    // NAV_TAKEOFF: NaN height takes TKOFF_HEIGHT, infinite or outside 1..=1000 m is denied.
    let (mut vehicle, mut flight) = start(Start::Ground);
    for m in [
        long(
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        long(
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
    ] {
        vehicle.handle(0.0, GCS, &m, &mut flight);
    }
    for (h, result) in [
        (f32::INFINITY, MAV_RESULT_DENIED),
        (1e30, MAV_RESULT_DENIED),
        (-5.0, MAV_RESULT_DENIED),
        (NAN, MAV_RESULT_ACCEPTED),
    ] {
        let out = vehicle.handle(
            0.0,
            GCS,
            &long(
                MavCmd::MAV_CMD_NAV_TAKEOFF,
                [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, h],
            ),
            &mut flight,
        );
        assert_eq!(answer(&out), Answer::Ack(result), "take-off height {h}");
    }
    assert_eq!(flight.goal(), Goal::Takeoff { height_m: 10.0 });
    // DO_CHANGE_SPEED: NaN and -1 keep the cruise speed, inf and above SPEED_MAX are denied.
    for (v, result, cruise) in [
        (NAN, MAV_RESULT_ACCEPTED, 20.0),
        (-1.0, MAV_RESULT_ACCEPTED, 20.0),
        (f32::INFINITY, MAV_RESULT_DENIED, 20.0),
        (69.0, MAV_RESULT_DENIED, 20.0),
        (30.0, MAV_RESULT_ACCEPTED, 30.0),
    ] {
        let (a, _, after) = send(
            Start::Flying,
            &long(
                MavCmd::MAV_CMD_DO_CHANGE_SPEED,
                [1.0, v, -1.0, 0.0, 0.0, 0.0, 0.0],
            ),
        );
        assert_eq!(
            (a, after.cruise_speed_m_s),
            (Answer::Ack(result), cruise),
            "speed {v}"
        );
    }
    // SET_MESSAGE_INTERVAL: only 1 ms–100 s, -1 and 0.
    for (us, result) in [
        (NAN, MAV_RESULT_DENIED),
        (f32::INFINITY, MAV_RESULT_DENIED),
        (-2.0, MAV_RESULT_DENIED),
        (1e9, MAV_RESULT_DENIED),
        (-1.0, MAV_RESULT_ACCEPTED),
        (0.0, MAV_RESULT_ACCEPTED),
    ] {
        let m = long(
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [ATTITUDE_DATA::ID as f32, us, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        assert_eq!(ack(Start::Ground, &m), result, "interval {us}");
    }
    // DO_REPOSITION: NaN position keeps each coordinate; infinite ones are denied.
    let here = long(MavCmd::MAV_CMD_DO_REPOSITION, [NAN; 7]);
    let (a, _, after) = send(Start::Flying, &here);
    assert_eq!(a, Answer::Ack(MAV_RESULT_ACCEPTED));
    assert!(
        matches!(after.goal, Goal::GoTo { position_ned_m, heading_rad: None, .. } if (position_ned_m.z + 10.0).abs() < 0.5)
    );
    for field in [3, 4, 5, 6] {
        let mut f = [NAN; 7];
        f[field] = f32::INFINITY;
        assert_eq!(
            ack(Start::Flying, &long(MavCmd::MAV_CMD_DO_REPOSITION, f)),
            MAV_RESULT_DENIED,
            "param {}",
            field + 1
        );
    }
}
