//! Home and heights as ArduPilot reports them, on the kinematic flight double: home is the
//! point on the ground where the aircraft stands, relative altitude and local z read 0 there,
//! and a take-off ends holding the commanded height, not wherever "reached" was said.

#![allow(deprecated)] // MAV_CMD_GET_HOME_POSITION: what older ground stations send

use crate::support;

use autopilot::goal::Goal;
use mavlink::MessageData;
use mission::dialect::*;
use mission::flight::FlightSystem;
use support::testing::PointMass;
use support::{GCS, Kind, build};

/// The messages of `out` of one kind.
fn of<T>(out: &[mission::link::Outgoing], pick: impl Fn(&MavMessage) -> Option<T>) -> Vec<T> {
    out.iter().filter_map(|o| pick(&o.message)).collect()
}

#[test]
fn home_is_on_the_ground_and_heights_read_zero_there() {
    let mut f = PointMass::new();
    let mut v = support::vehicle(&mut f);
    let get_home = build(
        Kind::CommandLong(MavCmd::MAV_CMD_GET_HOME_POSITION),
        [0.0; 7],
        [0, 0],
    );
    let out = v.handle(0.0, GCS, &get_home, &mut f);
    let home = of(&out, |m| match m {
        MavMessage::HOME_POSITION(h) => Some(h.clone()),
        _ => None,
    });
    assert_eq!(home.len(), 1, "{out:?}");
    // The support vehicle's --home: 43.6° N 1.45° E, ground at 150 m.
    assert_eq!(
        (home[0].latitude, home[0].longitude, home[0].altitude),
        (436_000_000, 14_500_000, 150_000)
    );
    assert_eq!((home[0].x, home[0].y, home[0].z), (0.0, 0.0, 0.0));
    // GLOBAL_POSITION_INT and LOCAL_POSITION_NED on the ground.
    let ask = |id: u32| {
        build(
            Kind::CommandLong(MavCmd::MAV_CMD_REQUEST_MESSAGE),
            [id as f32, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0, 0],
        )
    };
    let out = v.handle(0.1, GCS, &ask(GLOBAL_POSITION_INT_DATA::ID), &mut f);
    let g = of(&out, |m| match m {
        MavMessage::GLOBAL_POSITION_INT(g) => Some((g.alt, g.relative_alt)),
        _ => None,
    });
    assert_eq!(g, vec![(150_000, 0)]);
    let out = v.handle(0.2, GCS, &ask(LOCAL_POSITION_NED_DATA::ID), &mut f);
    let z = of(&out, |m| match m {
        MavMessage::LOCAL_POSITION_NED(l) => Some(l.z),
        _ => None,
    });
    assert_eq!(z, vec![0.0]);
}

#[test]
fn a_take_off_holds_the_commanded_height() {
    let mut f = PointMass::new();
    let mut v = support::vehicle(&mut f);
    support::take_off(&mut v, &mut f);
    // The double calls the take-off reached within 0.5 m of 10 m (the real guidance within
    // 1 m): the hold that follows is at 10 m, where the aircraft then settles.
    let Goal::Hold { position_ned_m, .. } = f.goal() else {
        panic!("expected a hold after the take-off, got {:?}", f.goal());
    };
    assert!((position_ned_m.z + 10.0).abs() < 1e-9, "{position_ned_m}");
    assert!(f.state().pos_ned_m.z > -9.9, "reached short of 10 m");
}
