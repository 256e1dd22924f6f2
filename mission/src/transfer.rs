//! The MAVLink mission transfer protocol, vehicle side, sans-IO: decoded `MISSION_*` messages
//! in, replies out (addressed to the requester), the new mission handed back only when an
//! upload has completed and validated.
//!
//! - **Upload** (ground → vehicle) is driven by the vehicle: `MISSION_COUNT` starts it, the
//!   vehicle requests item 0, 1, … with `MISSION_REQUEST_INT` and accepts `MISSION_ITEM_INT`
//!   or the legacy `MISSION_ITEM` in reply. Until the first item arrives the repeats of the
//!   request alternate with the legacy `MISSION_REQUEST`, which older scripts wait for; a peer
//!   that answered a `MISSION_REQUEST`, or answers with `MISSION_ITEM`, is asked with
//!   `MISSION_REQUEST` from then on. A request unanswered for 1.5 s (item 0) or
//!   0.25 s (later items) is repeated until 6 s pass without a new item; then the upload is
//!   abandoned with `MISSION_ACK(OPERATION_CANCELLED)`. Duplicates of received items are ignored, items ahead
//!   of the expected one make the vehicle ask again for the expected one. After the last item
//!   the mission is validated ([`crate::plan`]): `MISSION_ACK(ACCEPTED)` carrying the new
//!   mission's `opaque_id` and [`Handled::Replaced`], or the rejection's result (and no
//!   replacement). A repeated last item (the ACK was lost) is answered with the same ACK again.
//!   A new `MISSION_COUNT` from the uploading peer restarts the upload; one from another peer
//!   meanwhile gets `MISSION_ACK(DENIED)`. A count of 0 clears the mission.
//!   A validated mission with a positioned item farther from home than the vehicle's limit
//!   (MIS_MAX_DIST) is refused with `MISSION_ACK(INVALID_PARAM5_X)`; every refusal also
//!   sends the uploading peer a STATUSTEXT naming the item and the reason, and leaves the
//!   stored mission in place.
//! - **Download** (vehicle → ground) is driven by the ground station: `MISSION_REQUEST_LIST`
//!   is answered with `MISSION_COUNT` (with the `opaque_id` of what is downloaded), each
//!   `MISSION_REQUEST_INT` / `MISSION_REQUEST` with the `MISSION_ITEM_INT` / `MISSION_ITEM`
//!   asked for; the ground station's `MISSION_ACK` ends it. As in ArduPilot, item 0 is the
//!   current home (whatever was uploaded as item 0), so an empty mission downloads as one
//!   item ([`Mission::with_home`]). Downloads keep no state and may run while an upload is
//!   under way (they read the stored mission).
//! - `MISSION_CLEAR_ALL` → `MISSION_ACK(ACCEPTED)` and [`Handled::Cleared`].
//! - Fence and rally plans, and partial lists (`MISSION_WRITE_PARTIAL_LIST`,
//!   `MISSION_REQUEST_PARTIAL_LIST`), are not implemented: they get `MISSION_ACK(UNSUPPORTED)`.
//!
//! Timeouts run on link time (`now_s`, monotonic wall-clock seconds from the I/O layer), not
//! simulation time, so they hold at any speed-up. `MISSION_ITEM_INT` with `current = 2` is a
//! guided go-to, not part of this protocol: [`MissionTransfer::handle`] returns
//! [`Handled::Ignored`] for it.

// The legacy MISSION_ITEM / MISSION_REQUEST are deprecated in the dialect, and still what
// ArduPilot-era tools send: this module answers them on purpose.
#![allow(deprecated)]

use crate::dialect::{
    MISSION_ACK_DATA, MISSION_COUNT_DATA, MISSION_REQUEST_DATA, MISSION_REQUEST_INT_DATA,
    MavMessage, MavMissionResult, MavMissionType, MavSeverity,
};
use crate::geo::Geodetic;
use crate::link::{Address, Destination, Outgoing};
use crate::plan::{Mission, MissionItem, MissionLimits};
use crate::wire::{item_from_int, item_from_legacy, item_to_int, item_to_legacy};

/// What the vehicle knows that a transfer needs besides the stored mission.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionContext {
    /// The current home: item 0 of a download, the centre of the distance limit.
    pub home: Geodetic,
    /// Farthest a positioned item may lie from home over the ground (m).
    pub max_distance_m: f64,
}

/// Wait for the first requested item (s).
pub const FIRST_ITEM_TIMEOUT_S: f64 = 1.5;
/// Wait for each later item (s).
pub const ITEM_TIMEOUT_S: f64 = 0.25;
/// Link time (s) without a new item after which an upload is abandoned: the outstanding
/// request is repeated every item timeout until then, so that an upload survives heavy loss
/// (24 repeats of a later item; at 30 % loss each way a repeat succeeds half the time).
pub const STALL_TIMEOUT_S: f64 = 6.0;

/// What [`MissionTransfer::handle`] made of a message.
#[derive(Debug, Clone, PartialEq)]
pub enum Handled {
    /// Not a mission-protocol message for this vehicle (another message, another target, or a
    /// guided go-to `MISSION_ITEM_INT` with `current = 2`).
    Ignored,
    /// Consumed (replies, if any, are in `out`); the stored mission is unchanged.
    Handled,
    /// An upload completed and validated: this mission replaces the stored one.
    Replaced(Mission),
    /// The mission was cleared (`MISSION_CLEAR_ALL`, or an upload of 0 items).
    Cleared,
}

/// An upload in progress.
#[derive(Debug, Clone)]
struct Upload {
    peer: Address,
    count: u16,
    items: Vec<MissionItem>,
    /// Ask with the legacy `MISSION_REQUEST` (see the module documentation).
    legacy: bool,
    /// Link time (s) at which the outstanding request is repeated.
    deadline_s: f64,
    /// Link time (s) of the upload's start or of its last new item.
    progress_s: f64,
}

impl Upload {
    fn expected(&self) -> u16 {
        self.items.len() as u16
    }
}

/// The final ACK of the last upload, repeated when the peer repeats the last item.
#[derive(Debug, Clone)]
struct Finished {
    peer: Address,
    last_seq: u16,
    ack: Outgoing,
}

/// The vehicle's side of the mission protocol (see the module documentation).
#[derive(Debug, Clone)]
pub struct MissionTransfer {
    own: Address,
    limits: MissionLimits,
    upload: Option<Upload>,
    finished: Option<Finished>,
}

impl MissionTransfer {
    /// The protocol for the vehicle at `own`, validating uploads against the default limits.
    pub fn new(own: Address) -> Self {
        Self {
            own,
            limits: MissionLimits::default(),
            upload: None,
            finished: None,
        }
    }

    /// The limits uploads are validated against from now on (e.g. a changed speed limit).
    pub fn set_limits(&mut self, limits: MissionLimits) {
        self.limits = limits;
    }

    /// Whether an upload is in progress.
    pub fn uploading(&self) -> bool {
        self.upload.is_some()
    }

    /// Handles one decoded message from `from`, received at link time `now_s`; replies go to
    /// `out`. `stored` is the vehicle's current mission (answered on download, item 0 being
    /// `ctx.home`).
    pub fn handle(
        &mut self,
        now_s: f64,
        from: Address,
        msg: &MavMessage,
        stored: &Mission,
        ctx: &MissionContext,
        out: &mut Vec<Outgoing>,
    ) -> Handled {
        // Every mission-protocol message is addressed alike.
        macro_rules! addressing {
            ($m:expr) => {
                ($m.target_system, $m.target_component, $m.mission_type)
            };
        }
        let (target_system, target_component, mission_type) = match msg {
            MavMessage::MISSION_COUNT(m) => addressing!(m),
            // current = 2 is a guided go-to, not part of an upload (the vehicle's).
            MavMessage::MISSION_ITEM(m) if m.current != 2 => addressing!(m),
            MavMessage::MISSION_ITEM_INT(m) if m.current != 2 => addressing!(m),
            MavMessage::MISSION_REQUEST(m) => addressing!(m),
            MavMessage::MISSION_REQUEST_INT(m) => addressing!(m),
            MavMessage::MISSION_REQUEST_LIST(m) => addressing!(m),
            MavMessage::MISSION_CLEAR_ALL(m) => addressing!(m),
            MavMessage::MISSION_ACK(m) => addressing!(m),
            MavMessage::MISSION_WRITE_PARTIAL_LIST(m) => addressing!(m),
            MavMessage::MISSION_REQUEST_PARTIAL_LIST(m) => addressing!(m),
            _ => return Handled::Ignored,
        };
        let for_us = (target_system == 0 || target_system == self.own.system_id)
            && (target_component == 0 || target_component == self.own.component_id);
        if !for_us {
            return Handled::Ignored;
        }
        let clearing_all = matches!(msg, MavMessage::MISSION_CLEAR_ALL(_))
            && mission_type == MavMissionType::MAV_MISSION_TYPE_ALL;
        if mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION && !clearing_all {
            // Fence and rally plans do not exist; an ACK from the peer needs no answer.
            if !matches!(msg, MavMessage::MISSION_ACK(_)) {
                out.push(ack(
                    from,
                    MavMissionResult::MAV_MISSION_UNSUPPORTED,
                    mission_type,
                    0,
                ));
            }
            return Handled::Handled;
        }
        match msg {
            MavMessage::MISSION_COUNT(m) => self.on_count(now_s, from, m, out),
            MavMessage::MISSION_ITEM(m) => {
                self.on_item(now_s, from, item_from_legacy(m), true, ctx, out)
            }
            MavMessage::MISSION_ITEM_INT(m) => {
                self.on_item(now_s, from, item_from_int(m), false, ctx, out)
            }
            MavMessage::MISSION_REQUEST_LIST(_) => {
                let downloaded = stored.with_home(&ctx.home);
                out.push(reply(
                    from,
                    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                        count: downloaded.len(),
                        target_system: from.system_id,
                        target_component: from.component_id,
                        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                        opaque_id: downloaded.opaque_id(),
                    }),
                ));
                Handled::Handled
            }
            MavMessage::MISSION_REQUEST_INT(m) => {
                out.push(match downloaded_item(stored, ctx, m.seq) {
                    Some(it) => reply(from, MavMessage::MISSION_ITEM_INT(item_to_int(&it, from))),
                    None => sequence_error(from),
                });
                Handled::Handled
            }
            MavMessage::MISSION_REQUEST(m) => {
                out.push(match downloaded_item(stored, ctx, m.seq) {
                    Some(it) => reply(from, MavMessage::MISSION_ITEM(item_to_legacy(&it, from))),
                    None => sequence_error(from),
                });
                Handled::Handled
            }
            MavMessage::MISSION_CLEAR_ALL(_) => {
                if self.upload.as_ref().is_some_and(|u| u.peer == from) {
                    self.upload = None;
                }
                out.push(ack(
                    from,
                    MavMissionResult::MAV_MISSION_ACCEPTED,
                    mission_type,
                    0,
                ));
                Handled::Cleared
            }
            MavMessage::MISSION_WRITE_PARTIAL_LIST(_)
            | MavMessage::MISSION_REQUEST_PARTIAL_LIST(_) => {
                out.push(ack(
                    from,
                    MavMissionResult::MAV_MISSION_UNSUPPORTED,
                    mission_type,
                    0,
                ));
                Handled::Handled
            }
            MavMessage::MISSION_ACK(_) => {
                // From the uploading peer, an ACK means it gave up; otherwise it ends a download.
                if self.upload.as_ref().is_some_and(|u| u.peer == from) {
                    self.upload = None;
                }
                Handled::Handled
            }
            _ => Handled::Ignored,
        }
    }

    /// Repeats an unanswered upload request when its timeout has passed, and abandons the
    /// upload after [`STALL_TIMEOUT_S`] without a new item (`MISSION_ACK(OPERATION_CANCELLED)`;
    /// the stored mission is untouched). Call it regularly (every few tens of milliseconds of link time).
    pub fn poll(&mut self, now_s: f64, out: &mut Vec<Outgoing>) {
        let Some(up) = self.upload.as_mut() else {
            return;
        };
        if now_s - up.progress_s >= STALL_TIMEOUT_S {
            out.push(ack(
                up.peer,
                MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
                MavMissionType::MAV_MISSION_TYPE_MISSION,
                0,
            ));
            self.upload = None;
            return;
        }
        if now_s < up.deadline_s {
            return;
        }
        if up.items.is_empty() {
            // No answer yet: perhaps a peer that knows only the other request.
            up.legacy = !up.legacy;
        }
        request_next(now_s, up, out);
    }

    fn on_count(
        &mut self,
        now_s: f64,
        from: Address,
        m: &MISSION_COUNT_DATA,
        out: &mut Vec<Outgoing>,
    ) -> Handled {
        let mission = MavMissionType::MAV_MISSION_TYPE_MISSION;
        if let Some(up) = &self.upload
            && up.peer != from
        {
            out.push(ack(from, MavMissionResult::MAV_MISSION_DENIED, mission, 0));
            return Handled::Handled;
        }
        self.upload = None;
        self.finished = None;
        if m.count == 0 {
            out.push(ack(
                from,
                MavMissionResult::MAV_MISSION_ACCEPTED,
                mission,
                0,
            ));
            return Handled::Cleared;
        }
        if m.count > self.limits.max_items {
            out.push(ack(
                from,
                MavMissionResult::MAV_MISSION_NO_SPACE,
                mission,
                0,
            ));
            return Handled::Handled;
        }
        let mut up = Upload {
            peer: from,
            count: m.count,
            items: Vec::with_capacity(usize::from(m.count)),
            legacy: false,
            deadline_s: now_s,
            progress_s: now_s,
        };
        request_next(now_s, &mut up, out);
        self.upload = Some(up);
        Handled::Handled
    }

    fn on_item(
        &mut self,
        now_s: f64,
        from: Address,
        item: MissionItem,
        legacy: bool,
        ctx: &MissionContext,
        out: &mut Vec<Outgoing>,
    ) -> Handled {
        let Some(up) = self.upload.as_mut().filter(|u| u.peer == from) else {
            // No upload from this peer: a repeat of the last item of a finished upload means
            // our ACK was lost; anything else is stale.
            if let Some(f) = &self.finished
                && f.peer == from
                && f.last_seq == item.seq
            {
                out.push(f.ack.clone());
            }
            return Handled::Handled;
        };
        // Keep asking the way that was answered; a legacy item asks for legacy requests.
        up.legacy |= legacy;
        let expected = up.expected();
        if item.seq < expected {
            // A duplicate of an item already received: the request for the next is on its way.
            return Handled::Handled;
        }
        if item.seq > expected {
            request_next(now_s, up, out);
            return Handled::Handled;
        }
        up.items.push(item);
        up.progress_s = now_s;
        if up.expected() < up.count {
            request_next(now_s, up, out);
            return Handled::Handled;
        }
        let Some(up) = self.upload.take() else {
            return Handled::Handled;
        };
        let mission_type = MavMissionType::MAV_MISSION_TYPE_MISSION;
        let checked = Mission::validate_with(up.items, &self.limits).and_then(|mission| {
            mission
                .check_distance(&ctx.home, ctx.max_distance_m)
                .map(|()| mission)
        });
        let (reply_ack, handled) = match checked {
            Ok(mission) => (
                ack(
                    from,
                    MavMissionResult::MAV_MISSION_ACCEPTED,
                    mission_type,
                    // The id of what a download will give (item 0 = home).
                    mission.with_home(&ctx.home).opaque_id(),
                ),
                Handled::Replaced(mission),
            ),
            Err(rejection) => {
                // Chunked when long; the transfer keeps no text counter of its own, so its
                // refusals carry id 1.
                for text in crate::telemetry::statustexts(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    &format!("Mission {}", rejection.message),
                    1,
                ) {
                    out.push(reply(from, text));
                }
                (
                    ack(from, rejection.result, mission_type, 0),
                    Handled::Handled,
                )
            }
        };
        self.finished = Some(Finished {
            peer: from,
            last_seq: up.count - 1,
            ack: reply_ack.clone(),
        });
        out.push(reply_ack);
        handled
    }
}

/// Item `seq` of the mission as downloaded: item 0 is home (see [`Mission::with_home`]).
fn downloaded_item(stored: &Mission, ctx: &MissionContext, seq: u16) -> Option<MissionItem> {
    if seq == 0 {
        Some(Mission::home_item(&ctx.home))
    } else {
        stored.get(seq).copied()
    }
}

/// Asks the uploading peer for the next item and sets the timeout for it.
fn request_next(now_s: f64, up: &mut Upload, out: &mut Vec<Outgoing>) {
    let seq = up.expected();
    let (target_system, target_component) = (up.peer.system_id, up.peer.component_id);
    let mission_type = MavMissionType::MAV_MISSION_TYPE_MISSION;
    let message = if up.legacy {
        MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
            seq,
            target_system,
            target_component,
            mission_type,
        })
    } else {
        MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system,
            target_component,
            mission_type,
        })
    };
    out.push(reply(up.peer, message));
    up.deadline_s = now_s
        + if seq == 0 {
            FIRST_ITEM_TIMEOUT_S
        } else {
            ITEM_TIMEOUT_S
        };
}

fn reply(to: Address, message: MavMessage) -> Outgoing {
    Outgoing {
        destination: Destination::To(to),
        message,
    }
}

fn ack(
    to: Address,
    result: MavMissionResult,
    mission_type: MavMissionType,
    opaque_id: u32,
) -> Outgoing {
    reply(
        to,
        MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: to.system_id,
            target_component: to.component_id,
            mavtype: result,
            mission_type,
            opaque_id,
        }),
    )
}

fn sequence_error(to: Address) -> Outgoing {
    ack(
        to,
        MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
        MavMissionType::MAV_MISSION_TYPE_MISSION,
        0,
    )
}
