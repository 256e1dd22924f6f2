//! The inbound path, sans-IO: the bytes of one datagram become the vehicle's messages with
//! their senders. Frames are read (several per datagram, MAVLink 1 and 2), our own looped-back
//! frames ignored, each checked by the signing layer before it is decoded (a dropped one never
//! reaches the vehicle), and a SETUP_SIGNING for us applied to the signing state at once (the
//! frames after it in the same datagram are checked with the new key).
//!
//! No socket and no clock: the link, the signing timestamp of the wall clock and the signing
//! state come in; what the caller does with the side effects (log the frames to the tlog, learn
//! the peer, log and save a signing change) comes out. The endpoint ([`crate::endpoint`]) runs
//! it on every datagram; the fuzz targets run it on arbitrary bytes.

use crate::dialect::{MavMessage, SETUP_SIGNING_DATA};
use crate::link::Address;
use crate::signing::{Setup, Signing, Verdict};
use mavlink::{MAVLinkMessageRaw, MavlinkReader, Message};

/// A SETUP_SIGNING for us that changed the key, and who sent it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SigningChange {
    pub setup: Setup,
    /// Sender's system id, component id and the link it came on.
    pub from: (u32, u8, usize),
}

/// What one datagram held.
#[derive(Debug, Default)]
pub struct Decoded {
    /// The messages for the vehicle, with their senders, in order.
    pub messages: Vec<(Address, MavMessage)>,
    /// The sender of the last frame the signing layer accepted (`None`: none was).
    pub sender: Option<Address>,
    /// Frames read (including ours and those the signing layer dropped).
    pub frames: u64,
    /// Key changes by SETUP_SIGNING, in order: to be logged and saved.
    pub signing_changes: Vec<SigningChange>,
}

/// Decodes `bytes`, received on link `link`, for the vehicle `own` (system id, component id);
/// `wall` is the wall clock's signing timestamp ([`crate::signing::timestamp_of`]).
/// `on_frame` sees every frame read, as received. Frames that do not decode (bad CRC, unknown
/// id) are skipped; reading stops at the first bytes that are not a frame's end.
pub fn decode(
    bytes: &[u8],
    link: usize,
    own: (u8, u8),
    signing: &mut Signing,
    wall: u64,
    mut on_frame: impl FnMut(&[u8]),
) -> Decoded {
    let mut decoded = Decoded::default();
    let mut reader = MavlinkReader::new(bytes);
    while let Ok(raw) = reader.read_any_raw_message::<MavMessage>() {
        on_frame(raw_bytes(&raw));
        decoded.frames += 1;
        let from = Address {
            system_id: raw.system_id() as u8,
            component_id: raw.component_id(),
        };
        if (from.system_id, from.component_id) == own {
            continue;
        }
        let Verdict::Accept { trusted } = signing.verify(link, &raw, wall) else {
            continue;
        };
        decoded.sender = Some(from);
        match MavMessage::parse(raw.version(), raw.message_id(), raw.payload()) {
            Ok(MavMessage::SETUP_SIGNING(setup)) => {
                let sender = (raw.system_id(), raw.component_id(), link);
                if let Some(change) = setup_signing(&setup, own, trusted, sender, signing, wall) {
                    decoded.signing_changes.push(change);
                }
            }
            Ok(msg) => decoded.messages.push((from, msg)),
            Err(_) => {}
        }
    }
    decoded
}

/// A SETUP_SIGNING from `from` (system, component, link): for us, it sets or clears the key
/// when `trusted`.
fn setup_signing(
    setup: &SETUP_SIGNING_DATA,
    own: (u8, u8),
    trusted: bool,
    from: (u32, u8, usize),
    signing: &mut Signing,
    wall: u64,
) -> Option<SigningChange> {
    let (system_id, component_id) = own;
    if setup.target_system != system_id
        || (setup.target_component != 0 && setup.target_component != component_id)
    {
        return None;
    }
    match signing.setup(trusted, from, setup, wall) {
        Setup::Refused => None,
        setup => Some(SigningChange { setup, from }),
    }
}

fn raw_bytes(raw: &MAVLinkMessageRaw) -> &[u8] {
    match raw {
        MAVLinkMessageRaw::V1(m) => m.raw_bytes(),
        MAVLinkMessageRaw::V2(m) => m.raw_bytes(),
    }
}
