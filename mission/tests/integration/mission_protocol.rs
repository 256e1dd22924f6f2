//! The mission transfer protocol driven as a ground station would, without sockets: uploads
//! (MISSION_ITEM_INT and legacy MISSION_ITEM), lost messages, aborts, rejections, downloads,
//! clearing, unsupported plan types and competing peers.

// The legacy MISSION_ITEM / MISSION_REQUEST are deprecated in the dialect but still sent.
#![allow(deprecated)]

use crate::support;

use mission::dialect::{
    MISSION_ACK_DATA, MISSION_CLEAR_ALL_DATA, MISSION_COUNT_DATA, MISSION_ITEM_DATA,
    MISSION_REQUEST_DATA, MISSION_REQUEST_INT_DATA, MISSION_REQUEST_LIST_DATA,
    MISSION_WRITE_PARTIAL_LIST_DATA, MavCmd, MavFrame, MavMessage, MavMissionResult,
    MavMissionType,
};
use mission::geo::Geodetic;
use mission::link::{Address, Destination, Outgoing};
use mission::plan::{Mission, MissionItem};
use mission::transfer::{Handled, MissionContext, MissionTransfer, STALL_TIMEOUT_S};
use support::testing::{GCS, do_item, item_int, small_mission};

const VEHICLE: Address = Address {
    system_id: 1,
    component_id: 1,
};
const OTHER_GCS: Address = Address {
    system_id: 246,
    component_id: 190,
};
const MISSION: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;
/// The vehicle's home (item 0 of a download) and the distance limit of uploads.
const HOME: Geodetic = Geodetic {
    lat_deg: 45.0,
    lon_deg: 7.0,
    alt_m: 300.0,
};
const CTX: MissionContext = MissionContext {
    home: HOME,
    max_distance_m: 100_000.0,
};

/// Home, take-off to 20 m, a waypoint 100 m north, change speed, land.
fn mission_items() -> Vec<MissionItem> {
    let mut items = small_mission().items().to_vec();
    let land = items.pop().expect("a landing");
    items.push(do_item(3, MavCmd::MAV_CMD_DO_CHANGE_SPEED, 1.0, 30.0));
    items.push(MissionItem { seq: 4, ..land });
    items
}

fn count(n: u16, mission_type: MavMissionType) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: n,
        target_system: VEHICLE.system_id,
        target_component: VEHICLE.component_id,
        mission_type,
        opaque_id: 0,
    })
}

fn item_legacy(it: &MissionItem) -> MavMessage {
    let global = it.frame != MavFrame::MAV_FRAME_MISSION;
    let s = if global { 1e-7 } else { 1.0 };
    MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
        param1: it.param1,
        param2: it.param2,
        param3: it.param3,
        param4: it.param4,
        x: (f64::from(it.x) * s) as f32,
        y: (f64::from(it.y) * s) as f32,
        z: it.z,
        seq: it.seq,
        command: it.command,
        target_system: VEHICLE.system_id,
        target_component: VEHICLE.component_id,
        frame: it.frame,
        current: it.current,
        autocontinue: it.autocontinue,
        mission_type: MISSION,
    })
}

/// A transfer to which GCS has announced an upload of `n` items (nothing stored), and its
/// answer.
fn announced(n: u16) -> (MissionTransfer, Vec<Outgoing>) {
    let mut t = MissionTransfer::new(VEHICLE);
    let mut out = Vec::new();
    t.handle(
        0.0,
        GCS,
        &count(n, MISSION),
        &Mission::default(),
        &CTX,
        &mut out,
    );
    (t, out)
}

fn request_list(mission_type: MavMissionType) -> MavMessage {
    MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
        target_system: VEHICLE.system_id,
        target_component: VEHICLE.component_id,
        mission_type,
    })
}

/// The MISSION_REQUEST_INT for item `seq` of the mission.
fn request_int(seq: u16) -> MavMessage {
    MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: VEHICLE.system_id,
        target_component: VEHICLE.component_id,
        mission_type: MISSION,
    })
}

fn gcs_ack(result: MavMissionResult) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: VEHICLE.system_id,
        target_component: VEHICLE.component_id,
        mavtype: result,
        mission_type: MISSION,
        opaque_id: 0,
    })
}

/// The seqs the vehicle asked for, and whether with the legacy MISSION_REQUEST, in `out`,
/// checking each is addressed to `to`.
fn requests(out: &[Outgoing], to: Address) -> Vec<(u16, bool)> {
    out.iter()
        .filter_map(|o| {
            let r = match &o.message {
                MavMessage::MISSION_REQUEST_INT(r) => Some((r.seq, false, r.target_system)),
                MavMessage::MISSION_REQUEST(r) => Some((r.seq, true, r.target_system)),
                _ => None,
            }?;
            assert_eq!(o.destination, Destination::To(to));
            assert_eq!(r.2, to.system_id);
            Some((r.0, r.1))
        })
        .collect()
}

/// The single MISSION_ACK in `out`, checking its address.
fn the_ack(out: &[Outgoing], to: Address) -> MISSION_ACK_DATA {
    let acks: Vec<_> = out
        .iter()
        .filter_map(|o| match &o.message {
            MavMessage::MISSION_ACK(a) => {
                assert_eq!(o.destination, Destination::To(to));
                assert_eq!(
                    (a.target_system, a.target_component),
                    (to.system_id, to.component_id)
                );
                Some(a.clone())
            }
            _ => None,
        })
        .collect();
    assert_eq!(acks.len(), 1, "expected one MISSION_ACK in {out:?}");
    acks[0].clone()
}

/// Uploads `items` from GCS, answering every request at once with the kind of item `send`
/// makes; returns what the last item produced and the final output.
fn upload(
    t: &mut MissionTransfer,
    items: &[MissionItem],
    send: fn(&MissionItem) -> MavMessage,
) -> (Handled, Vec<Outgoing>) {
    let stored = Mission::default();
    let mut out = Vec::new();
    assert_eq!(
        t.handle(
            0.0,
            GCS,
            &count(items.len() as u16, MISSION),
            &stored,
            &CTX,
            &mut out
        ),
        Handled::Handled
    );
    let mut now = 0.0;
    loop {
        let reqs = requests(&out, GCS);
        if reqs.is_empty() {
            panic!("upload stalled: {out:?}");
        }
        let (seq, _) = reqs[reqs.len() - 1];
        out.clear();
        now += 0.01;
        let h = t.handle(
            now,
            GCS,
            &send(&items[usize::from(seq)]),
            &stored,
            &CTX,
            &mut out,
        );
        if usize::from(seq) + 1 == items.len() {
            return (h, out);
        }
        assert_eq!(h, Handled::Handled);
    }
}

#[test]
fn upload_with_mission_item_int_replaces_the_mission() {
    let items = mission_items();
    let (mut t, out) = announced(5);
    assert_eq!(
        requests(&out, GCS),
        vec![(0, false)],
        "asks for item 0 with MISSION_REQUEST_INT"
    );
    let (h, out) = upload(&mut t, &items, item_int);
    let want = Mission::validate(items).unwrap();
    let ack = the_ack(&out, GCS);
    assert_eq!(ack.mavtype, MavMissionResult::MAV_MISSION_ACCEPTED);
    // The id of what a download gives: item 0 is the vehicle's home.
    assert_eq!(ack.opaque_id, want.with_home(&HOME).opaque_id());
    assert_ne!(ack.opaque_id, 0);
    assert_eq!(h, Handled::Replaced(want));
    assert!(!t.uploading());
}

#[test]
fn upload_with_legacy_mission_item_is_asked_with_legacy_requests() {
    let items = mission_items();
    let mut t = MissionTransfer::new(VEHICLE);
    let stored = Mission::default();
    let mut out = Vec::new();
    t.handle(0.0, GCS, &count(5, MISSION), &stored, &CTX, &mut out);
    out.clear();
    t.handle(0.01, GCS, &item_legacy(&items[0]), &stored, &CTX, &mut out);
    assert_eq!(
        requests(&out, GCS),
        vec![(1, true)],
        "a legacy peer gets MISSION_REQUEST"
    );
    let (h, out) = upload(&mut t, &items, item_legacy);
    assert_eq!(
        the_ack(&out, GCS).mavtype,
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    let Handled::Replaced(m) = h else {
        panic!("expected a new mission, got {h:?}");
    };
    assert_eq!(m.len(), 5);
    for (got, want) in m.items().iter().zip(&items) {
        // float degrees carry ~1e-6 deg (0.1 m) at 45°
        assert!((got.x - want.x).abs() <= 20, "lat {} vs {}", got.x, want.x);
        assert!((got.y - want.y).abs() <= 20, "lon {} vs {}", got.y, want.y);
        assert_eq!(
            (got.command, got.frame, got.z),
            (want.command, want.frame, want.z)
        );
    }
}

#[test]
fn lost_messages_are_recovered_by_retries_and_out_of_order_items() {
    let items = mission_items();
    let stored = Mission::default();
    let mut t = MissionTransfer::new(VEHICLE);
    let mut out = Vec::new();
    t.handle(0.0, GCS, &count(5, MISSION), &stored, &CTX, &mut out);
    out.clear();
    // The reply to the first request is lost: nothing before 1.5 s, a repeat after (the
    // legacy form, in case the peer knows only that one; the answer settles the form).
    t.poll(1.4, &mut out);
    assert!(out.is_empty(), "{out:?}");
    t.poll(1.51, &mut out);
    assert_eq!(requests(&out, GCS), vec![(0, true)]);
    out.clear();
    t.handle(1.6, GCS, &item_int(&items[0]), &stored, &CTX, &mut out);
    assert_eq!(requests(&out, GCS), vec![(1, true)]);
    out.clear();
    // Later items wait 0.25 s.
    t.poll(1.8, &mut out);
    assert!(out.is_empty());
    t.poll(1.86, &mut out);
    assert_eq!(requests(&out, GCS), vec![(1, true)]);
    out.clear();
    t.handle(1.9, GCS, &item_int(&items[1]), &stored, &CTX, &mut out);
    out.clear();
    // A late duplicate of item 1 is ignored; item 3 ahead of 2 makes it ask for 2 again.
    t.handle(1.91, GCS, &item_int(&items[1]), &stored, &CTX, &mut out);
    assert!(out.is_empty(), "duplicate answered: {out:?}");
    t.handle(1.92, GCS, &item_int(&items[3]), &stored, &CTX, &mut out);
    assert_eq!(requests(&out, GCS), vec![(2, true)]);
    out.clear();
    for (i, it) in items.iter().enumerate().skip(2) {
        let h = t.handle(
            2.0 + i as f64 * 0.01,
            GCS,
            &item_int(it),
            &stored,
            &CTX,
            &mut out,
        );
        if i == 4 {
            assert!(matches!(h, Handled::Replaced(_)), "{h:?}");
        }
    }
    assert_eq!(
        the_ack(&out, GCS).mavtype,
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
}

#[test]
fn a_peer_answering_only_legacy_requests_is_found_by_the_first_retry() {
    let items = mission_items();
    let stored = Mission::default();
    let mut t = MissionTransfer::new(VEHICLE);
    let mut out = Vec::new();
    t.handle(0.0, GCS, &count(5, MISSION), &stored, &CTX, &mut out);
    assert_eq!(requests(&out, GCS), vec![(0, false)]);
    out.clear();
    // It ignores MISSION_REQUEST_INT; the repeat is a MISSION_REQUEST, which it answers (with
    // MISSION_ITEM_INT, as MAVProxy does); it is asked the legacy way from then on.
    t.poll(1.51, &mut out);
    assert_eq!(requests(&out, GCS), vec![(0, true)]);
    out.clear();
    t.handle(1.6, GCS, &item_int(&items[0]), &stored, &CTX, &mut out);
    assert_eq!(requests(&out, GCS), vec![(1, true)]);
    let mut h = Handled::Handled;
    for (i, it) in items.iter().enumerate().skip(1) {
        out.clear();
        h = t.handle(
            1.7 + i as f64 * 0.01,
            GCS,
            &item_int(it),
            &stored,
            &CTX,
            &mut out,
        );
        if i < 4 {
            assert_eq!(requests(&out, GCS), vec![(i as u16 + 1, true)]);
        }
    }
    assert_eq!(h, Handled::Replaced(Mission::validate(items).unwrap()));
}

#[test]
fn unanswered_upload_is_abandoned_after_the_stall_timeout() {
    let items = mission_items();
    let stored = Mission::validate(items.clone()).unwrap();
    let mut t = MissionTransfer::new(VEHICLE);
    let mut out = Vec::new();
    t.handle(0.0, GCS, &count(5, MISSION), &stored, &CTX, &mut out);
    t.handle(0.1, GCS, &item_int(&items[0]), &stored, &CTX, &mut out);
    out.clear();
    let mut now = 0.1;
    while now < 0.1 + STALL_TIMEOUT_S - 0.05 {
        now += 0.01;
        t.poll(now, &mut out);
    }
    assert!(t.uploading(), "still waiting just before the stall timeout");
    while now < 0.1 + STALL_TIMEOUT_S + 0.05 {
        now += 0.01;
        t.poll(now, &mut out);
    }
    // A repeat of the outstanding request every item timeout (0.25 s, polled every 10 ms)
    // until the stall timeout.
    let asked: Vec<_> = requests(&out, GCS);
    assert!(
        (22..=23).contains(&asked.len()) && asked.iter().all(|&r| r == (1, false)),
        "{asked:?}"
    );
    let ack = the_ack(&out, GCS);
    assert_eq!(
        ack.mavtype,
        MavMissionResult::MAV_MISSION_OPERATION_CANCELLED
    );
    assert!(!t.uploading());
    // The aborted upload leaves nothing behind: a late item changes nothing, and a download
    // still gives the stored mission.
    out.clear();
    assert_eq!(
        t.handle(7.0, GCS, &item_int(&items[1]), &stored, &CTX, &mut out),
        Handled::Handled
    );
    assert!(out.is_empty());
    t.handle(5.2, GCS, &request_list(MISSION), &stored, &CTX, &mut out);
    match &out[0].message {
        MavMessage::MISSION_COUNT(c) => {
            assert_eq!(c.count, 5);
            assert_eq!(c.opaque_id, stored.with_home(&HOME).opaque_id());
        }
        m => panic!("expected MISSION_COUNT, got {m:?}"),
    }
}

/// Makes one item of a mission invalid.
type Spoil = fn(&mut [MissionItem]);

#[test]
fn invalid_items_are_refused_with_the_matching_result() {
    let cases: [(Spoil, MavMissionResult); 5] = [
        (
            |m| m[2].command = MavCmd::MAV_CMD_DO_SET_SERVO,
            MavMissionResult::MAV_MISSION_UNSUPPORTED,
        ),
        (
            |m| m[2].frame = MavFrame::MAV_FRAME_LOCAL_NED,
            MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
        ),
        (
            |m| m[3].param2 = 80.0,
            MavMissionResult::MAV_MISSION_INVALID_PARAM2,
        ),
        (
            |m| m[2].x = 950_000_000,
            MavMissionResult::MAV_MISSION_INVALID_PARAM5_X,
        ),
        (
            |m| m[2].z = f32::NAN,
            MavMissionResult::MAV_MISSION_INVALID_PARAM7,
        ),
    ];
    for (spoil, want) in cases {
        let mut items = mission_items();
        spoil(&mut items);
        let mut t = MissionTransfer::new(VEHICLE);
        let (h, out) = upload(&mut t, &items, item_int);
        assert_eq!(h, Handled::Handled, "no new mission for {want:?}");
        let ack = the_ack(&out, GCS);
        assert_eq!(ack.mavtype, want);
        assert_eq!(ack.opaque_id, 0);
    }
}

#[test]
fn repeated_last_item_gets_the_same_ack_again() {
    let items = mission_items();
    let mut t = MissionTransfer::new(VEHICLE);
    let (_, out) = upload(&mut t, &items, item_int);
    let first = the_ack(&out, GCS);
    let mut out = Vec::new();
    let h = t.handle(
        9.0,
        GCS,
        &item_int(&items[4]),
        &Mission::default(),
        &CTX,
        &mut out,
    );
    assert_eq!(h, Handled::Handled, "no second replacement");
    assert_eq!(the_ack(&out, GCS), first);
}

#[test]
fn download_answers_what_was_asked() {
    let stored = Mission::validate(mission_items()).unwrap();
    let mut t = MissionTransfer::new(VEHICLE);
    let got = download(&mut t, &stored, &CTX);
    assert_eq!(got.len(), 5);
    // Items 1.. as stored, item 0 the vehicle's home (not the uploaded item 0).
    assert_eq!(&got.items()[1..], &stored.items()[1..]);
    assert_eq!(got.items()[0], Mission::home_item(&HOME));
    assert_ne!(got.items()[0], stored.items()[0]);
    assert_eq!(
        got.opaque_id(),
        stored.with_home(&HOME).opaque_id(),
        "same contents"
    );
    // Legacy request → legacy item, in degrees.
    let mut out = Vec::new();
    let legacy = MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
        seq: 2,
        target_system: 1,
        target_component: 1,
        mission_type: MISSION,
    });
    t.handle(0.2, GCS, &legacy, &stored, &CTX, &mut out);
    let MavMessage::MISSION_ITEM(i) = &out[0].message else {
        panic!("expected MISSION_ITEM, got {out:?}");
    };
    assert!((f64::from(i.x) - 45.0009).abs() < 1e-5, "lat {}", i.x);
    // Past the end: INVALID_SEQUENCE.
    out.clear();
    let past = request_int(5);
    t.handle(0.3, GCS, &past, &stored, &CTX, &mut out);
    assert_eq!(
        the_ack(&out, GCS).mavtype,
        MavMissionResult::MAV_MISSION_INVALID_SEQUENCE
    );
    // The ground station's ACK ends the download silently.
    out.clear();
    let h = t.handle(
        0.4,
        GCS,
        &gcs_ack(MavMissionResult::MAV_MISSION_ACCEPTED),
        &stored,
        &CTX,
        &mut out,
    );
    assert_eq!(h, Handled::Handled);
    assert!(out.is_empty());
}

#[test]
fn clear_all_and_an_empty_upload_clear_the_mission() {
    let stored = Mission::validate(mission_items()).unwrap();
    let mut t = MissionTransfer::new(VEHICLE);
    let mut out = Vec::new();
    let clear = MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        target_component: 0,
        mission_type: MISSION,
    });
    assert_eq!(
        t.handle(0.0, GCS, &clear, &stored, &CTX, &mut out),
        Handled::Cleared
    );
    assert_eq!(
        the_ack(&out, GCS).mavtype,
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    out.clear();
    assert_eq!(
        t.handle(0.1, GCS, &count(0, MISSION), &stored, &CTX, &mut out),
        Handled::Cleared
    );
    let ack = the_ack(&out, GCS);
    assert_eq!(
        (ack.mavtype, ack.opaque_id),
        (MavMissionResult::MAV_MISSION_ACCEPTED, 0)
    );
}

#[test]
fn fence_and_rally_are_unsupported() {
    let stored = Mission::default();
    let mut t = MissionTransfer::new(VEHICLE);
    for (msg, ty) in [
        (
            count(3, MavMissionType::MAV_MISSION_TYPE_FENCE),
            MavMissionType::MAV_MISSION_TYPE_FENCE,
        ),
        (
            request_list(MavMissionType::MAV_MISSION_TYPE_RALLY),
            MavMissionType::MAV_MISSION_TYPE_RALLY,
        ),
    ] {
        let mut out = Vec::new();
        assert_eq!(
            t.handle(0.0, GCS, &msg, &stored, &CTX, &mut out),
            Handled::Handled
        );
        let ack = the_ack(&out, GCS);
        assert_eq!(ack.mavtype, MavMissionResult::MAV_MISSION_UNSUPPORTED);
        assert_eq!(ack.mission_type, ty);
        assert!(!t.uploading());
    }
}

#[test]
fn a_second_peer_is_denied_while_an_upload_runs_and_the_first_restarts_at_will() {
    let items = mission_items();
    let stored = Mission::default();
    let mut t = MissionTransfer::new(VEHICLE);
    let mut out = Vec::new();
    t.handle(0.0, GCS, &count(5, MISSION), &stored, &CTX, &mut out);
    t.handle(0.01, GCS, &item_int(&items[0]), &stored, &CTX, &mut out);
    out.clear();
    t.handle(0.02, OTHER_GCS, &count(2, MISSION), &stored, &CTX, &mut out);
    assert_eq!(
        the_ack(&out, OTHER_GCS).mavtype,
        MavMissionResult::MAV_MISSION_DENIED
    );
    assert!(requests(&out, GCS).is_empty());
    // The first peer restarts with a shorter mission: asked for item 0 again.
    out.clear();
    t.handle(0.03, GCS, &count(2, MISSION), &stored, &CTX, &mut out);
    assert_eq!(requests(&out, GCS), vec![(0, false)]);
    out.clear();
    t.handle(0.04, GCS, &item_int(&items[0]), &stored, &CTX, &mut out);
    let h = t.handle(0.05, GCS, &item_int(&items[1]), &stored, &CTX, &mut out);
    let Handled::Replaced(m) = h else {
        panic!("expected the restarted upload to complete: {h:?}");
    };
    assert_eq!(m.len(), 2);
    // Free again: the other peer may upload now.
    out.clear();
    t.handle(0.06, OTHER_GCS, &count(2, MISSION), &stored, &CTX, &mut out);
    assert_eq!(requests(&out, OTHER_GCS), vec![(0, false)]);
}

#[test]
fn too_many_items_is_no_space() {
    let (t, out) = announced(701);
    assert_eq!(
        the_ack(&out, GCS).mavtype,
        MavMissionResult::MAV_MISSION_NO_SPACE
    );
    assert!(!t.uploading());
}

#[test]
fn the_peer_cancelling_ends_the_upload() {
    let (mut t, mut out) = announced(5);
    out.clear();
    let cancel = gcs_ack(MavMissionResult::MAV_MISSION_OPERATION_CANCELLED);
    assert_eq!(
        t.handle(0.1, GCS, &cancel, &Mission::default(), &CTX, &mut out),
        Handled::Handled
    );
    assert!(!t.uploading());
    t.poll(10.0, &mut out);
    assert!(out.is_empty(), "nothing more is sent: {out:?}");
}

#[test]
fn partial_lists_are_unsupported() {
    let mut t = MissionTransfer::new(VEHICLE);
    let mut out = Vec::new();
    let partial = MavMessage::MISSION_WRITE_PARTIAL_LIST(MISSION_WRITE_PARTIAL_LIST_DATA {
        start_index: 1,
        end_index: 2,
        target_system: 1,
        target_component: 1,
        mission_type: MISSION,
    });
    assert_eq!(
        t.handle(0.0, GCS, &partial, &Mission::default(), &CTX, &mut out),
        Handled::Handled
    );
    assert_eq!(
        the_ack(&out, GCS).mavtype,
        MavMissionResult::MAV_MISSION_UNSUPPORTED
    );
    assert!(!t.uploading());
}

#[test]
fn guided_go_to_and_other_targets_are_not_ours() {
    let mut t = MissionTransfer::new(VEHICLE);
    let mut out = Vec::new();
    let mut goto = mission_items()[2];
    goto.current = 2;
    assert_eq!(
        t.handle(
            0.0,
            GCS,
            &item_int(&goto),
            &Mission::default(),
            &CTX,
            &mut out
        ),
        Handled::Ignored
    );
    let elsewhere = MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
        target_system: 7,
        target_component: 1,
        mission_type: MISSION,
    });
    assert_eq!(
        t.handle(0.0, GCS, &elsewhere, &Mission::default(), &CTX, &mut out),
        Handled::Ignored
    );
    assert!(out.is_empty());
}

/// The MISSION_COUNT answering a request list, and every item it announces, downloaded from
/// `t` with `stored` and `ctx`.
fn download(t: &mut MissionTransfer, stored: &Mission, ctx: &MissionContext) -> Mission {
    let mut out = Vec::new();
    assert_eq!(
        t.handle(0.0, GCS, &request_list(MISSION), stored, ctx, &mut out),
        Handled::Handled
    );
    let MavMessage::MISSION_COUNT(c) = &out[0].message else {
        panic!("expected MISSION_COUNT, got {out:?}");
    };
    assert_eq!(out[0].destination, Destination::To(GCS));
    let (count, opaque_id) = (c.count, c.opaque_id);
    let mut items = Vec::new();
    for seq in 0..count {
        out.clear();
        let req = request_int(seq);
        t.handle(0.1, GCS, &req, stored, ctx, &mut out);
        let MavMessage::MISSION_ITEM_INT(i) = &out[0].message else {
            panic!("expected MISSION_ITEM_INT, got {out:?}");
        };
        assert_eq!(
            (i.target_system, i.target_component),
            (GCS.system_id, GCS.component_id)
        );
        items.push(mission::wire::item_from_int(i));
    }
    let m = Mission::validate(items).unwrap();
    assert_eq!(
        m.opaque_id(),
        opaque_id,
        "the count's id is that of the items"
    );
    m
}

#[test]
fn an_empty_mission_downloads_as_home_alone() {
    // ArduPilot's convention: the mission always holds home as item 0.
    let mut t = MissionTransfer::new(VEHICLE);
    let m = download(&mut t, &Mission::default(), &CTX);
    assert_eq!(m.len(), 1);
    let home = m.items()[0];
    assert_eq!(home.seq, 0);
    assert_eq!(home.command, MavCmd::MAV_CMD_NAV_WAYPOINT);
    assert_eq!(home.frame, MavFrame::MAV_FRAME_GLOBAL);
    assert_eq!((home.x, home.y), (450_000_000, 70_000_000));
    assert_eq!(home.z, 300.0);
    // Past home: INVALID_SEQUENCE.
    let mut out = Vec::new();
    let past = request_int(1);
    t.handle(0.0, GCS, &past, &Mission::default(), &CTX, &mut out);
    assert_eq!(
        the_ack(&out, GCS).mavtype,
        MavMissionResult::MAV_MISSION_INVALID_SEQUENCE
    );
}

#[test]
fn item_0_follows_home() {
    let stored = Mission::validate(mission_items()).unwrap();
    let mut t = MissionTransfer::new(VEHICLE);
    let before = download(&mut t, &stored, &CTX);
    let moved = MissionContext {
        home: Geodetic {
            lat_deg: 45.001,
            lon_deg: 7.002,
            alt_m: 310.5,
        },
        ..CTX
    };
    let after = download(&mut t, &stored, &moved);
    assert_eq!(after.items()[0], Mission::home_item(&moved.home));
    assert_eq!(
        (after.items()[0].x, after.items()[0].y),
        (450_010_000, 70_020_000)
    );
    assert_eq!(after.items()[0].z, 310.5);
    assert_eq!(&after.items()[1..], &before.items()[1..]);
    // A ground station comparing ids sees the change.
    assert_ne!(after.opaque_id(), before.opaque_id());
}

#[test]
fn an_item_too_far_from_home_is_refused_and_the_old_mission_stays() {
    // One degree of latitude on the mean sphere: π·6 371 008.8 m / 180 = 111 195 m.
    let one_degree_m = std::f64::consts::PI * 6_371_008.8 / 180.0;
    let mut items = mission_items();
    items[2].x = 460_000_000; // 46° N: one degree north of home
    for (limit_m, accepted) in [(one_degree_m + 50.0, true), (one_degree_m - 50.0, false)] {
        let ctx = MissionContext {
            max_distance_m: limit_m,
            ..CTX
        };
        let mut t = MissionTransfer::new(VEHICLE);
        let mut out = Vec::new();
        t.handle(
            0.0,
            GCS,
            &count(5, MISSION),
            &Mission::default(),
            &ctx,
            &mut out,
        );
        let mut h = Handled::Handled;
        for (i, it) in items.iter().enumerate() {
            out.clear();
            h = t.handle(
                0.01 * i as f64,
                GCS,
                &item_int(it),
                &Mission::default(),
                &ctx,
                &mut out,
            );
        }
        let ack = the_ack(&out, GCS);
        let texts: Vec<String> = out
            .iter()
            .filter_map(|o| match &o.message {
                MavMessage::STATUSTEXT(s) => Some(s.text.to_str().unwrap_or("").to_string()),
                _ => None,
            })
            .collect();
        if accepted {
            assert_eq!(ack.mavtype, MavMissionResult::MAV_MISSION_ACCEPTED);
            assert!(matches!(h, Handled::Replaced(_)), "{h:?}");
            assert!(texts.is_empty(), "{texts:?}");
        } else {
            assert_eq!(ack.mavtype, MavMissionResult::MAV_MISSION_INVALID_PARAM5_X);
            // No replacement: the stored mission stays as it was.
            assert_eq!(h, Handled::Handled);
            // The refusal is longer than one STATUSTEXT: it comes in chunks of 50 bytes.
            assert!(
                texts.len() >= 2 && texts.iter().all(|t| t.len() <= 50),
                "{out:?}"
            );
            let t = texts.concat();
            assert!(t.starts_with("Mission item 2: 111 km from home"), "{t}");
            assert!(t.contains("MIS_MAX_DIST"), "{t}");
        }
    }
}

#[test]
fn a_mission_written_for_another_place_is_refused_by_default() {
    // A mission for ArduPilot's default location (CMAC, Australia) uploaded to a vehicle at
    // home in the Alps: 16 800 km away, far beyond the default 100 km.
    let mut items = mission_items();
    items[2].x = -353_632_610;
    items[2].y = 1_491_652_300;
    let mut t = MissionTransfer::new(VEHICLE);
    let (h, out) = upload(&mut t, &items, item_int);
    assert_eq!(h, Handled::Handled);
    assert_eq!(
        the_ack(&out, GCS).mavtype,
        MavMissionResult::MAV_MISSION_INVALID_PARAM5_X
    );
}

#[test]
fn the_vehicle_downloads_its_current_home_as_item_0() {
    let mut f = support::testing::PointMass::new();
    let mut v = support::vehicle(&mut f);
    let item_0 = |v: &mut mission::vehicle::Vehicle, f: &mut support::testing::PointMass| {
        let out = v.handle(0.0, GCS, &request_list(MISSION), f);
        let count = out
            .iter()
            .find_map(|o| match &o.message {
                MavMessage::MISSION_COUNT(c) => Some(c.count),
                _ => None,
            })
            .expect("MISSION_COUNT");
        let req = request_int(0);
        let out = v.handle(0.1, GCS, &req, f);
        let item = out
            .iter()
            .find_map(|o| match &o.message {
                MavMessage::MISSION_ITEM_INT(i) => Some((i.x, i.y, i.z)),
                _ => None,
            })
            .expect("MISSION_ITEM_INT");
        (count, item)
    };
    // Nothing uploaded: home alone, where the vehicle stands (the support vehicle's origin,
    // 43.6° N 1.45° E, ground at 150 m).
    assert_eq!(
        item_0(&mut v, &mut f),
        (1, (436_000_000, 14_500_000, 150.0))
    );
    // DO_SET_HOME to a position: item 0 follows at once.
    let set_home = support::build(
        support::Kind::CommandLong(MavCmd::MAV_CMD_DO_SET_HOME),
        [0.0, 0.0, 0.0, 0.0, 43.601, 1.452, 160.0],
        [0, 0],
    );
    v.handle(0.2, GCS, &set_home, &mut f);
    let (count, (x, y, z)) = item_0(&mut v, &mut f);
    assert_eq!(count, 1);
    assert!(
        (x - 436_010_000).abs() <= 40 && (y - 14_520_000).abs() <= 40, // f32 in COMMAND_LONG: 4e-6° at 43°
        "{x} {y}"
    );
    assert_eq!(z, 160.0);
    // And DO_SET_HOME "here" after moving puts it under the aircraft.
    f.pos_ned_m = nalgebra::Vector3::new(111.0, 0.0, 0.0);
    let here = support::build(
        support::Kind::CommandLong(MavCmd::MAV_CMD_DO_SET_HOME),
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0, 0],
    );
    v.handle(0.3, GCS, &here, &mut f);
    let (_, (x, _, z)) = item_0(&mut v, &mut f);
    // 111 m north of 43.6° N: 0.000 999 8° (meridian radius 6 367 km there).
    assert!((x - 436_009_998).abs() <= 30, "{x}");
    assert_eq!(z, 150.0);
}
