//! Fuzz targets of the MAVLink input: the inbound path ([`mission::inbound`], datagram bytes to
//! the vehicle's messages, signing check included) and the vehicle take arbitrary bytes without
//! a panic, a hang or unbounded output.
//!
//! Each target is a `bolero::check!` harness. Under `cargo test` it runs as an ordinary test on
//! the stable toolchain with a bounded number of random inputs; with a fuzzing engine installed
//! the same harness runs coverage-guided, for example
//! `cargo bolero test --package mission --test fuzz vehicle` (or `datagram`, `signed_datagram`,
//! `vehicle_raw`).
//!
//! - `datagram`: a datagram of garbage, MAVLink 1 and 2 frames built from the input and
//!   truncated frames, through the inbound path with signing off: whole frames come out as
//!   sent;
//! - `signed_datagram`: frames signed with the key, with a wrong signature, or unsigned, on a
//!   link that requires signing: exactly the well-signed ones come out;
//! - `vehicle`: the input as a script of messages of every accepted kind with arbitrary
//!   numbers, senders and link times, interleaved with flight steps, `poll`, `after_step` and
//!   take-offs, on the kinematic flight double;
//! - `vehicle_raw`: arbitrary payloads of every message id framed, with garbage around, through
//!   the inbound path to the vehicle.
//!
//! After every call: no panic, at most a bounded number of messages out, every one encodes, and
//! the flight's goal holds only finite numbers.

// Superseded messages (MISSION_ITEM, MISSION_REQUEST, SET_MODE, ...) are still sent by clients.
#![allow(deprecated)]

use crate::support;

use mavlink::{
    MAVLinkV2MessageRaw, MavHeader, MavlinkReader, MavlinkVersion, Message, MessageData,
};
use mission::dialect::*;
use mission::flight::FlightSystem;
use mission::inbound::{self, Decoded};
use mission::link::{Address, Outgoing};
use mission::signing::{Key, LinkConfig, Signing};
use mission::vehicle::Vehicle;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use support::testing::{self, PointMass};
use support::{COMMANDS, FRAMES, HOSTILE_FLOATS, Kind, build};

/// Inputs per target under `cargo test`, and a time cap in case the machine is slow.
const ITERATIONS: usize = 200_000;
const TIME_CAP: Duration = Duration::from_millis(1500);

/// Ids of the messages the vehicle acts on, for the frames and payloads built from the input.
const IDS: [u32; 20] = [
    COMMAND_LONG_DATA::ID,
    COMMAND_INT_DATA::ID,
    SET_MODE_DATA::ID,
    PARAM_SET_DATA::ID,
    PARAM_REQUEST_READ_DATA::ID,
    PARAM_REQUEST_LIST_DATA::ID,
    REQUEST_DATA_STREAM_DATA::ID,
    SET_POSITION_TARGET_LOCAL_NED_DATA::ID,
    SET_POSITION_TARGET_GLOBAL_INT_DATA::ID,
    SET_ATTITUDE_TARGET_DATA::ID,
    MISSION_ITEM_INT_DATA::ID,
    MISSION_ITEM_DATA::ID,
    MISSION_COUNT_DATA::ID,
    MISSION_REQUEST_LIST_DATA::ID,
    MISSION_REQUEST_DATA::ID,
    MISSION_REQUEST_INT_DATA::ID,
    MISSION_CLEAR_ALL_DATA::ID,
    MISSION_SET_CURRENT_DATA::ID,
    MISSION_ACK_DATA::ID,
    HEARTBEAT_DATA::ID,
];

/// Reads the input as numbers, then zeros when it runs out.
struct Input<'a>(&'a [u8]);

impl Input<'_> {
    fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }

    fn bytes(&mut self, n: usize) -> &[u8] {
        let (head, rest) = self.0.split_at(n.min(self.0.len()));
        self.0 = rest;
        head
    }

    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }

    /// A float: half the time a hostile or an ordinary value from the tables, else arbitrary
    /// bits.
    fn f32(&mut self) -> f32 {
        const ORDINARY: [f32; 5] = [0.0, 1.0, 4.0, 10.0, f32::MIN_POSITIVE];
        let tag = self.u8();
        if tag < 128 {
            let i = usize::from(tag) % (HOSTILE_FLOATS.len() + ORDINARY.len());
            match HOSTILE_FLOATS.get(i) {
                Some(&v) => v,
                None => ORDINARY[i - HOSTILE_FLOATS.len()],
            }
        } else {
            f32::from_bits(self.u32())
        }
    }

    fn i32(&mut self) -> i32 {
        match self.u8() % 4 {
            0 => i32::MAX,
            1 => i32::MIN,
            2 => 436_000_000 + i32::from(self.u8()) * 1000,
            _ => self.u32() as i32,
        }
    }

    fn pick<T: Copy>(&mut self, of: &[T]) -> T {
        of[usize::from(self.u8()) % of.len()]
    }
}

/// Runs `target` on bolero's inputs of up to `max_len` bytes; under `cargo test`, checks the
/// bounded run did run and says how many inputs it took and how long.
fn fuzz(name: &str, max_len: usize, target: impl Fn(&[u8]) + std::panic::RefUnwindSafe) {
    let runs = AtomicUsize::new(0);
    let bytes_in = AtomicUsize::new(0);
    let started = Instant::now();
    bolero::check!()
        .with_iterations(ITERATIONS)
        .with_test_time(TIME_CAP)
        .with_max_len(max_len)
        .for_each(|bytes: &[u8]| {
            runs.fetch_add(1, Ordering::Relaxed);
            bytes_in.fetch_add(bytes.len(), Ordering::Relaxed);
            target(bytes);
        });
    let runs = runs.into_inner();
    eprintln!(
        "{name}: {runs} inputs ({} bytes on average) in {:.2?}",
        bytes_in.into_inner() / runs.max(1),
        started.elapsed()
    );
    assert!(runs >= 100, "{name}: only {runs} inputs ran");
}

fn encode(version: MavlinkVersion, message: &MavMessage) -> Vec<u8> {
    let header = testing::gcs_header(0);
    let mut bytes = Vec::new();
    match version {
        MavlinkVersion::V1 => mavlink::write_v1_msg(&mut bytes, header, message),
        MavlinkVersion::V2 => mavlink::write_v2_msg(&mut bytes, header, message),
    }
    .expect("a message encodes");
    bytes
}

/// A message of `id` with the payload from the input, when it decodes.
fn payload_message(input: &mut Input, version: MavlinkVersion) -> Option<MavMessage> {
    let id = input.pick(&IDS);
    let len = usize::from(input.u8());
    MavMessage::parse(version, id, input.bytes(len)).ok()
}

/// The vehicle's (system id, component id): the frames of the targets come from 255/190.
const OWN: (u8, u8) = (1, 1);
/// The signing timestamp of the wall clock the targets run at.
const WALL: u64 = 1_000_000;

/// A datagram through the inbound path on link 0; checks it reads no more frames than its
/// bytes allow.
fn decode(bytes: &[u8], signing: &mut Signing) -> Decoded {
    let mut seen = 0u64;
    let decoded = inbound::decode(bytes, 0, OWN, signing, WALL, |frame| {
        assert!(!frame.is_empty());
        seen += 1;
    });
    assert_eq!(seen, decoded.frames, "every frame read is shown");
    // A frame takes at least 8 bytes: the reader cannot go round forever.
    assert!(
        decoded.frames as usize <= bytes.len() / 8,
        "more frames than bytes allow"
    );
    assert!(decoded.messages.len() as u64 <= decoded.frames);
    decoded
}

fn ids(decoded: &Decoded) -> Vec<u32> {
    decoded
        .messages
        .iter()
        .map(|(_, m)| m.message_id())
        .collect()
}

#[test]
fn datagram() {
    fuzz("datagram", 2048, |bytes| {
        let mut input = Input(bytes);
        let mut stream = Vec::new();
        let mut sent = Vec::new();
        let mut clean = true;
        while !input.0.is_empty() {
            match input.u8() % 4 {
                0 => {
                    let n = usize::from(input.u8());
                    stream.extend_from_slice(input.bytes(n));
                    clean = false;
                }
                tag => {
                    let version = if tag == 1 {
                        MavlinkVersion::V1
                    } else {
                        MavlinkVersion::V2
                    };
                    if let Some(m) = payload_message(&mut input, version) {
                        let mut frame = encode(version, &m);
                        if tag == 3 {
                            frame.truncate(usize::from(input.u8()) % frame.len());
                            clean = false;
                        }
                        sent.push(m.message_id());
                        stream.extend_from_slice(&frame);
                    }
                }
            }
        }
        let decoded = decode(&stream, &mut Signing::new(vec![LinkConfig::default()]));
        assert!(
            decoded.signing_changes.is_empty(),
            "signing off: no key change"
        );
        if clean {
            assert_eq!(ids(&decoded), sent, "whole frames decode back");
            assert_eq!(decoded.frames as usize, sent.len());
        }
    });
}

#[test]
fn signed_datagram() {
    let key = || Key::from_passphrase("fuzz");
    let passed = AtomicUsize::new(0);
    let dropped = AtomicUsize::new(0);
    fuzz("signed_datagram", 2048, |bytes| {
        let mut input = Input(bytes);
        let mut gcs = Signing::new(vec![LinkConfig::default()]);
        gcs.override_key(key());
        let mut vehicle = Signing::new(vec![LinkConfig::default()]);
        vehicle.override_key(key());
        let mut stream = Vec::new();
        let mut well_signed = Vec::new();
        let header = testing::gcs_header(0);
        while !input.0.is_empty() {
            let tag = input.u8() % 3;
            let Some(m) = payload_message(&mut input, MavlinkVersion::V2) else {
                continue;
            };
            if tag == 2 {
                stream.extend(encode(MavlinkVersion::V2, &m));
                continue;
            }
            let mut frame = MAVLinkV2MessageRaw::new();
            frame.serialize_message_for_signing(header, &m);
            gcs.sign(&mut frame, 0, WALL);
            if tag == 1 {
                // A signature not made with the key (the CRC still holds: it does not cover
                // the signature).
                let at = usize::from(input.u8()) % 6;
                frame.signature_value_mut()[at] ^= 1 + input.u8() % 255;
            } else if !matches!(m, MavMessage::SETUP_SIGNING(_)) {
                well_signed.push(m.message_id());
            }
            stream.extend_from_slice(frame.raw_bytes());
        }
        let decoded = decode(&stream, &mut vehicle);
        if decoded.signing_changes.is_empty() {
            assert_eq!(
                ids(&decoded),
                well_signed,
                "exactly the well-signed frames pass"
            );
        }
        passed.fetch_add(decoded.messages.len(), Ordering::Relaxed);
        dropped.fetch_add(
            decoded.frames as usize - decoded.messages.len(),
            Ordering::Relaxed,
        );
    });
    // The inputs reached both sides of the check.
    let (passed, dropped) = (passed.into_inner(), dropped.into_inner());
    eprintln!("signed_datagram: {passed} frames passed, {dropped} dropped");
    assert!(passed > 0 && dropped > 0);
}

/// Checks one call's messages out: a bounded count, each encodes and decodes back.
fn check_out(vehicle: &Vehicle, flight: &PointMass, out: &[Outgoing]) {
    assert!(
        out.len() <= vehicle.params().len() + 24,
        "{} messages out for one input",
        out.len()
    );
    for o in out {
        let bytes = encode(MavlinkVersion::V2, &o.message);
        let (_, back) = MavlinkReader::new(&bytes[..])
            .read_any_message::<MavMessage>()
            .expect("an outgoing message decodes");
        assert_eq!(back.message_id(), o.message.message_id());
    }
    assert!(
        support::goal_is_finite(&flight.goal()),
        "goal {:?}",
        flight.goal()
    );
    let cruise = vehicle.cruise_speed_m_s();
    assert!(cruise.is_finite() && cruise > 0.0, "cruise speed {cruise}");
}

/// Runs a script of steps; `messages` makes the messages of a handle step, with their senders.
fn run_script(bytes: &[u8], messages: fn(&mut Input) -> Vec<(Address, MavMessage)>) {
    let mut flight = PointMass::new();
    let mut vehicle = support::vehicle(&mut flight);
    let mut input = Input(bytes);
    let mut link_s = 0.0;
    while !input.0.is_empty() {
        let tag = input.u8();
        link_s += f64::from(tag >> 4) * 0.1;
        let out = match tag % 8 {
            0 => {
                for _ in 0..input.u8() % 32 {
                    flight.step();
                    let out = vehicle.after_step(&mut flight);
                    check_out(&vehicle, &flight, &out);
                }
                Vec::new()
            }
            1 => vehicle.poll(link_s, &mut flight),
            2 => {
                support::take_off(&mut vehicle, &mut flight);
                Vec::new()
            }
            _ => {
                let mut out = Vec::new();
                for (from, m) in messages(&mut input) {
                    out.extend(vehicle.handle(link_s, from, &m, &mut flight));
                }
                out
            }
        };
        check_out(&vehicle, &flight, &out);
    }
}

/// A sender from the input: ground stations, us, broadcast.
fn sender(input: &mut Input) -> Address {
    Address {
        system_id: input.pick(&[255, 254, 1, 0]),
        component_id: input.u8(),
    }
}

/// A message of an accepted kind with numbers from the input.
fn structured(input: &mut Input) -> Vec<(Address, MavMessage)> {
    let from = sender(input);
    let frame = input.pick(&FRAMES);
    let mask = u16::from_le_bytes([input.u8(), input.u8()]);
    let kind = match input.u8() % 11 {
        0 => Kind::CommandLong(input.pick(&COMMANDS)),
        1 => Kind::CommandInt(input.pick(&COMMANDS), frame),
        2 => Kind::SetMode,
        3 => Kind::ParamSet(input.pick(&[
            "CRUISE_SPEED",
            "SPEED_MAX",
            "TKOFF_HEIGHT",
            "RTL_HEIGHT",
            "SETPT_TIMEOUT",
            "SIM_SPEEDUP",
            "SIM_WIND_SPD",
            "SIM_WIND_DIR",
            "TEST_GAIN",
            "NO_SUCH",
        ])),
        4 => Kind::LocalTarget(frame, mask),
        5 => Kind::GlobalTarget(frame, mask),
        6 => Kind::AttitudeTarget,
        7 => Kind::GuidedItem(frame),
        8 => Kind::UploadItem(
            u16::from(input.u8() % 8),
            input.pick(&[
                MavCmd::MAV_CMD_NAV_WAYPOINT,
                MavCmd::MAV_CMD_NAV_TAKEOFF,
                MavCmd::MAV_CMD_NAV_LAND,
                MavCmd::MAV_CMD_NAV_LOITER_TIME,
                MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
                MavCmd::MAV_CMD_DO_CHANGE_SPEED,
                MavCmd::MAV_CMD_DO_JUMP,
                MavCmd::MAV_CMD_DO_SET_HOME,
            ]),
            frame,
        ),
        9 => Kind::MissionCount,
        _ => Kind::DataStream,
    };
    let f = std::array::from_fn(|_| input.f32());
    let i = [input.i32(), input.i32()];
    let mut m = build(kind, f, i);
    if let (Kind::MissionCount, MavMessage::MISSION_COUNT(c)) = (kind, &mut m) {
        c.count %= 10;
    }
    vec![(from, m)]
}

#[test]
fn vehicle() {
    fuzz("vehicle", 1024, |bytes| run_script(bytes, structured));
}

#[test]
fn vehicle_raw() {
    fuzz("vehicle_raw", 1024, |bytes| {
        run_script(bytes, |input| {
            let from = sender(input);
            let retarget = input.u8() % 2 == 0;
            let Some(mut m) = payload_message(input, MavlinkVersion::V2) else {
                return Vec::new();
            };
            // Mostly for us, so that the handlers run.
            if retarget {
                if let Some(s) = m.target_system_id_mut() {
                    *s = 1;
                }
                if let Some(c) = m.target_component_id_mut() {
                    *c = 1;
                }
            }
            let header = MavHeader {
                system_id: u32::from(from.system_id),
                component_id: from.component_id,
                sequence: input.u8(),
            };
            // Garbage before the frame: the reader has to find it.
            let garbage = usize::from(input.u8() % 16);
            let mut datagram = input.bytes(garbage).to_vec();
            mavlink::write_v2_msg(&mut datagram, header, &m).expect("a message encodes");
            let decoded = decode(&datagram, &mut Signing::new(vec![LinkConfig::default()]));
            decoded.messages
        })
    });
}
