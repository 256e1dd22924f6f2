//! MAVLink 2 message signing of the links: the secret key, the per-link policy for unsigned
//! traffic, verification of incoming frames with replay protection, signing of outgoing
//! frames, the local signing timestamp, counters and rate-limited log lines, and the persisted
//! state (`signing.json` in the state directory). Sans-IO but for reading and writing that
//! file: the caller passes frames, the wall clock and the link time in.
//!
//! A frame is signed as the MAVLink 2 signing spec says: incompatibility flag 0x01 and 13
//! trailing bytes (link id, 48-bit timestamp in units of 10 µs since 2015-01-01 00:00 UTC, the
//! first 6 bytes of SHA-256 over key, frame and the two fields before the signature). The
//! SHA-256 of the frame is the mavlink crate's ([`MAVLinkV2MessageRaw::calculate_signature`]);
//! the crate's own `SigningData` is not used because it keeps its stream timestamps private
//! and so cannot persist them.
//!
//! With no key everything is accepted and nothing is signed. With a key every link signs what
//! it sends (link id = the endpoint's index) and
//! - a signed frame is accepted when its signature is that of the key and its timestamp is
//!   newer than the last one accepted of its stream (system, component, link id), or, for a
//!   stream not seen before, no more than [`NEW_STREAM_WINDOW`] behind the local timestamp;
//!   forged and replayed frames are dropped on every link;
//! - an unsigned frame (MAVLink 1 or 2) is dropped on a [`LinkPolicy::Required`] link and
//!   accepted on a [`LinkPolicy::AllowUnsigned`] one.
//!
//! Only a *trusted* frame may change the key (SETUP_SIGNING): one signed with the current key,
//! or, while no key is set, any frame on a link marked [`LinkConfig::trusted`]. An all-zero key
//! in SETUP_SIGNING turns signing off.
//!
//! The local timestamp is the greatest of the wall clock, the last timestamp sent + 1 and the
//! last one accepted; it never goes backwards. It is saved with the key and the stream
//! timestamps every [`SAVE_INTERVAL`] while it changes and at the end of a run, and a restart
//! continues from the saved value (or the wall clock when that is later), so frames captured
//! before a restart stay refused. A key given on the command line overrides the stored one
//! without replacing it in the file (as command-line parameters do).

use crate::dialect::SETUP_SIGNING_DATA;
use crate::persist::write_atomic_private;
use mavlink::{MAVLinkMessageRaw, MAVLinkV2MessageRaw};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// File of the signing state inside the state directory.
pub const SIGNING_FILE: &str = "signing.json";
/// Signing timestamp units per second (one unit is 10 µs).
pub const TICKS_PER_S: u64 = 100_000;
/// Unix time of the signing epoch, 2015-01-01 00:00 UTC (s).
pub const EPOCH_UNIX_S: u64 = 1_420_070_400;
/// How far behind the local timestamp the first frame of a new stream may be (10 µs units:
/// 60 s).
pub const NEW_STREAM_WINDOW: u64 = 60 * TICKS_PER_S;
/// The largest timestamp a frame can carry (48 bits, the year 2104).
pub const MAX_TIMESTAMP: u64 = (1 << 48) - 1;
/// The state is saved at most this often while it changes (link time).
pub const SAVE_INTERVAL: Duration = Duration::from_secs(10);
/// One log line per kind of dropped frame at most this often (link time).
pub const LOG_INTERVAL: Duration = Duration::from_secs(10);

const IFLAG_SIGNED: u8 = 0x01;
const KEY_BYTES: usize = 32;
const FILE_VERSION: u32 = 1;

/// The 32-byte secret key (never printed).
#[derive(Clone, PartialEq, Eq)]
pub struct Key([u8; KEY_BYTES]);

impl fmt::Debug for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Key(..)")
    }
}

impl Key {
    /// The key of a passphrase: its SHA-256 (UTF-8), as MAVProxy's `signing setup` derives it.
    pub fn from_passphrase(passphrase: &str) -> Self {
        Self(Sha256::digest(passphrase.as_bytes()).into())
    }

    /// The key of a key file's contents: exactly 32 bytes are the key itself; otherwise 64
    /// hexadecimal digits, surrounding white space allowed.
    pub fn from_file_bytes(bytes: &[u8]) -> Result<Self, ContentError> {
        if let Ok(raw) = <[u8; KEY_BYTES]>::try_from(bytes) {
            return Ok(Self(raw));
        }
        std::str::from_utf8(bytes)
            .ok()
            .and_then(|text| parse_hex(text.trim()))
            .map(Self)
            .ok_or(ContentError::KeyBytes(bytes.len()))
    }

    /// Reads a key file ([`Key::from_file_bytes`]).
    pub fn read(path: &Path) -> Result<Self, FileError> {
        let bytes = std::fs::read(path).map_err(|error| FileError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Self::from_file_bytes(&bytes).map_err(|error| FileError::Content {
            path: path.to_path_buf(),
            error,
        })
    }

    /// The key bytes.
    pub fn bytes(&self) -> &[u8; KEY_BYTES] {
        &self.0
    }

    fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }
}

fn parse_hex(text: &str) -> Option<[u8; KEY_BYTES]> {
    if text.len() != 2 * KEY_BYTES || !text.is_ascii() {
        return None;
    }
    let mut key = [0u8; KEY_BYTES];
    for (i, byte) in key.iter_mut().enumerate() {
        *byte = u8::from_str_radix(&text[2 * i..2 * i + 2], 16).ok()?;
    }
    Some(key)
}

/// The signing timestamp of a wall-clock time (10 µs units since 2015-01-01 00:00 UTC; 0
/// before that).
pub fn timestamp_of(time: SystemTime) -> u64 {
    let unix_us = time
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64);
    unix_us.saturating_sub(EPOCH_UNIX_S * 1_000_000) / 10
}

/// Why a key file or the signing state file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{}: {error}", path.display())]
    Content { path: PathBuf, error: ContentError },
}

/// What is wrong with the contents of a key file or of the signing state file.
#[derive(Debug, thiserror::Error)]
pub enum ContentError {
    /// A key file of this many bytes, neither the 32-byte key nor its 64 hexadecimal digits.
    #[error("expected 32 raw bytes or 64 hexadecimal digits, found {0} bytes")]
    KeyBytes(usize),
    #[error("{0}")]
    Json(serde_json::Error),
    /// A state file version other than the one written.
    #[error("unknown version {0} (this vehicle writes {FILE_VERSION})")]
    Version(u32),
    #[error("key: expected 64 hexadecimal digits")]
    StoredKey,
}

/// What a link does with unsigned frames while a key is set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinkPolicy {
    /// Unsigned frames are dropped.
    #[default]
    Required,
    /// Unsigned frames are accepted too (for clients that cannot sign, e.g. MAVSDK); they are
    /// never trusted.
    AllowUnsigned,
}

/// The signing settings of one link (endpoint).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LinkConfig {
    pub policy: LinkPolicy,
    /// While no key is set, SETUP_SIGNING is accepted from this link unsigned.
    pub trusted: bool,
}

/// Frame counters of the signing layer.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SigningCounters {
    /// Signed frames whose signature and timestamp were accepted.
    pub accepted_signed: u64,
    /// Unsigned frames accepted on an allow-unsigned link while a key is set.
    pub unsigned_allowed: u64,
    /// Unsigned frames dropped on a link that requires signing.
    pub unsigned_dropped: u64,
    /// Signed frames dropped for a signature that is not the key's.
    pub bad_signature_dropped: u64,
    /// Signed frames dropped for a timestamp not newer than their stream's (replays), or a new
    /// stream's too far in the past.
    pub replayed_dropped: u64,
    /// SETUP_SIGNING messages applied.
    pub setup_accepted: u64,
    /// SETUP_SIGNING messages refused (not from a trusted link).
    pub setup_refused: u64,
}

/// Why a frame, or the SETUP_SIGNING it carried, was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// Unsigned on a link that requires signing.
    Unsigned,
    /// Signed, but not with the key.
    BadSignature,
    /// Not newer than its stream's last frame, or a new stream's first frame too old.
    Replayed,
    /// A SETUP_SIGNING not from a trusted link.
    SetupRefused,
}

impl Refusal {
    const ALL: [Refusal; 4] = [
        Refusal::Unsigned,
        Refusal::BadSignature,
        Refusal::Replayed,
        Refusal::SetupRefused,
    ];

    fn index(self) -> usize {
        self as usize
    }

    fn describe(self) -> &'static str {
        match self {
            Refusal::Unsigned => "unsigned frame(s) dropped on a link that requires signing",
            Refusal::BadSignature => "frame(s) with a bad signature dropped",
            Refusal::Replayed => "replayed or stale signed frame(s) dropped",
            Refusal::SetupRefused => "SETUP_SIGNING refused (not from a trusted link)",
        }
    }
}

/// What to do with a received frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Hand it on; `trusted` when it may change the key.
    Accept { trusted: bool },
    /// Drop it (counted and logged).
    Drop(Refusal),
}

/// What a SETUP_SIGNING did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setup {
    /// A new key is in effect.
    KeySet,
    /// Signing is off (all-zero key).
    Disabled,
    /// Not from a trusted link: nothing changed.
    Refused,
}

/// A stream: (system id, component id, link id) of the sender.
type Stream = (u32, u8, u8);

/// Per kind of drop: how many since the last line, the last sender, when the last line went.
#[derive(Debug, Clone, Default)]
struct LogSlot {
    pending: u64,
    last_from: Option<(u32, u8, usize)>,
    last_line: Option<Instant>,
}

/// The signing state of the links.
#[derive(Debug, Clone, Default)]
pub struct Signing {
    /// The key in effect (`None`: signing off).
    key: Option<Key>,
    /// The key of the file (differs from `key` while a command-line key overrides it).
    stored_key: Option<Key>,
    /// Settings per link, by endpoint index (missing: the default).
    links: Vec<LinkConfig>,
    /// The local timestamp: last sent or accepted (10 µs units since 2015).
    timestamp: u64,
    /// Last accepted timestamp of every stream (10 µs units since 2015).
    streams: HashMap<Stream, u64>,
    counters: SigningCounters,
    log: [LogSlot; 4],
    /// Where the state is saved (`None`: not persisted).
    file: Option<PathBuf>,
    /// Whether the state changed since it was last saved.
    dirty: bool,
    last_save: Option<Instant>,
}

/// `signing.json`.
#[derive(Debug, Serialize, Deserialize)]
struct StoredState {
    version: u32,
    /// 64 hexadecimal digits, or null when signing is off.
    key: Option<String>,
    /// The local timestamp (10 µs units since 2015-01-01 00:00 UTC).
    timestamp: u64,
    streams: Vec<StoredStream>,
}

#[derive(Debug, Serialize, Deserialize)]
struct StoredStream {
    system: u32,
    component: u8,
    link: u8,
    /// Last accepted timestamp (10 µs units since 2015-01-01 00:00 UTC).
    timestamp: u64,
}

impl Signing {
    /// Signing off (no key) with these link settings, not persisted.
    pub fn new(links: Vec<LinkConfig>) -> Self {
        Self {
            links,
            ..Self::default()
        }
    }

    /// The state stored in `dir` (signing off when there is none), persisted there from now
    /// on. An unreadable or malformed file is an error: the replay protection would be lost.
    pub fn load(dir: &Path, links: Vec<LinkConfig>) -> Result<Self, FileError> {
        let path = dir.join(SIGNING_FILE);
        let mut s = match std::fs::read(&path) {
            Ok(bytes) => match Self::from_json(&bytes, links) {
                Ok(s) => s,
                Err(error) => return Err(FileError::Content { path, error }),
            },
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Self::new(links),
            Err(error) => return Err(FileError::Io { path, error }),
        };
        s.file = Some(path);
        Ok(s)
    }

    fn from_json(bytes: &[u8], links: Vec<LinkConfig>) -> Result<Self, ContentError> {
        let stored: StoredState = serde_json::from_slice(bytes).map_err(ContentError::Json)?;
        if stored.version != FILE_VERSION {
            return Err(ContentError::Version(stored.version));
        }
        let key = match &stored.key {
            Some(hex) => Some(Key(parse_hex(hex).ok_or(ContentError::StoredKey)?)),
            None => None,
        };
        Ok(Self {
            stored_key: key.clone(),
            key,
            links,
            timestamp: stored.timestamp.min(MAX_TIMESTAMP),
            streams: stored
                .streams
                .iter()
                .map(|s| ((s.system, s.component, s.link), s.timestamp))
                .collect(),
            ..Self::default()
        })
    }

    fn to_json(&self) -> Vec<u8> {
        let mut streams: Vec<StoredStream> = self
            .streams
            .iter()
            .map(|(&(system, component, link), &timestamp)| StoredStream {
                system,
                component,
                link,
                timestamp,
            })
            .collect();
        streams.sort_by_key(|s| (s.system, s.component, s.link));
        let stored = StoredState {
            version: FILE_VERSION,
            key: self.stored_key.as_ref().map(Key::to_hex),
            timestamp: self.timestamp,
            streams,
        };
        let mut bytes = serde_json::to_vec_pretty(&stored).expect("plain data serialises");
        bytes.push(b'\n');
        bytes
    }

    /// Uses `key` (from the command line) instead of the stored one, without storing it.
    pub fn override_key(&mut self, key: Key) {
        self.key = Some(key);
    }

    /// Whether a key is set (outgoing frames are signed, incoming ones checked).
    pub fn is_on(&self) -> bool {
        self.key.is_some()
    }

    /// The settings of link `link`.
    pub fn link(&self, link: usize) -> LinkConfig {
        self.links.get(link).copied().unwrap_or_default()
    }

    /// Whether link `link` drops unsigned frames now.
    pub fn requires_signature(&self, link: usize) -> bool {
        self.is_on() && self.link(link).policy == LinkPolicy::Required
    }

    /// Counters so far.
    pub fn counters(&self) -> SigningCounters {
        self.counters
    }

    /// The local timestamp (10 µs units since 2015-01-01 00:00 UTC).
    pub fn timestamp(&self) -> u64 {
        self.timestamp
    }

    fn advance_clock(&mut self, wall: u64) {
        if wall > self.timestamp {
            self.timestamp = wall;
            self.dirty = true;
        }
    }

    /// Checks a frame received on link `link`; `wall` is the wall clock's signing
    /// timestamp ([`timestamp_of`]).
    pub fn verify(&mut self, link: usize, frame: &MAVLinkMessageRaw, wall: u64) -> Verdict {
        let Some(key) = &self.key else {
            return Verdict::Accept {
                trusted: self.link(link).trusted,
            };
        };
        let from = (frame.system_id(), frame.component_id(), link);
        let signed = match frame {
            MAVLinkMessageRaw::V2(raw) if raw.incompatibility_flags() & IFLAG_SIGNED != 0 => raw,
            _ if self.link(link).policy == LinkPolicy::AllowUnsigned => {
                self.counters.unsigned_allowed += 1;
                return Verdict::Accept { trusted: false };
            }
            _ => return self.refuse(Refusal::Unsigned, from),
        };
        let mut expected = [0u8; 6];
        signed.calculate_signature(key.bytes(), &mut expected);
        // Compared in constant time: no early exit that would time the first wrong byte.
        let difference = expected
            .iter()
            .zip(signed.signature_value())
            .fold(0u8, |d, (a, b)| d | (a ^ b));
        if difference != 0 {
            return self.refuse(Refusal::BadSignature, from);
        }
        self.advance_clock(wall);
        let stream = (
            signed.system_id(),
            signed.component_id(),
            signed.signature_link_id(),
        );
        let stamp = signed.signature_timestamp();
        let fresh = match self.streams.get(&stream) {
            Some(&last) => stamp > last,
            None => stamp + NEW_STREAM_WINDOW >= self.timestamp,
        };
        if !fresh {
            return self.refuse(Refusal::Replayed, from);
        }
        self.streams.insert(stream, stamp);
        self.timestamp = self.timestamp.max(stamp);
        self.dirty = true;
        self.counters.accepted_signed += 1;
        Verdict::Accept { trusted: true }
    }

    fn refuse(&mut self, why: Refusal, from: (u32, u8, usize)) -> Verdict {
        let c = &mut self.counters;
        match why {
            Refusal::Unsigned => c.unsigned_dropped += 1,
            Refusal::BadSignature => c.bad_signature_dropped += 1,
            Refusal::Replayed => c.replayed_dropped += 1,
            Refusal::SetupRefused => c.setup_refused += 1,
        }
        let slot = &mut self.log[why.index()];
        slot.pending += 1;
        slot.last_from = Some(from);
        Verdict::Drop(why)
    }

    /// Signs `frame` (serialised for signing, flag set) for link `link`, at the local
    /// timestamp, which then moves on by one. Does nothing while signing is off.
    pub fn sign(&mut self, frame: &mut MAVLinkV2MessageRaw, link: u8, wall: u64) {
        let Some(key) = &self.key else {
            return;
        };
        let stamp = self.timestamp.max(wall).min(MAX_TIMESTAMP);
        *frame.signature_link_id_mut() = link;
        frame
            .signature_timestamp_bytes_mut()
            .copy_from_slice(&stamp.to_le_bytes()[..6]);
        let mut signature = [0u8; 6];
        frame.calculate_signature(key.bytes(), &mut signature);
        frame.signature_value_mut().copy_from_slice(&signature);
        self.timestamp = (stamp + 1).min(MAX_TIMESTAMP);
        self.dirty = true;
    }

    /// Applies a SETUP_SIGNING received in a frame that [`Signing::verify`] found `trusted`:
    /// the new key (all zeros: signing off) is in effect and stored, the local timestamp is at
    /// least the message's. The caller saves the state ([`Signing::save`]).
    pub fn setup(
        &mut self,
        trusted: bool,
        from: (u32, u8, usize),
        setup: &SETUP_SIGNING_DATA,
        wall: u64,
    ) -> Setup {
        if !trusted {
            self.refuse(Refusal::SetupRefused, from);
            return Setup::Refused;
        }
        self.counters.setup_accepted += 1;
        self.advance_clock(wall.max(setup.initial_timestamp).min(MAX_TIMESTAMP));
        self.dirty = true;
        if setup.secret_key == [0; KEY_BYTES] {
            self.key = None;
            self.stored_key = None;
            Setup::Disabled
        } else {
            self.key = Some(Key(setup.secret_key));
            self.stored_key = self.key.clone();
            Setup::KeySet
        }
    }

    /// Log lines due at `at`: per kind of drop, one line when there were drops and the last
    /// line of that kind is [`LOG_INTERVAL`] old (or there was none), with the count since.
    pub fn log_lines(&mut self, at: Instant) -> Vec<String> {
        let mut lines = Vec::new();
        for why in Refusal::ALL {
            let slot = &mut self.log[why.index()];
            let due = slot
                .last_line
                .is_none_or(|t| at.saturating_duration_since(t) >= LOG_INTERVAL);
            if slot.pending == 0 || !due {
                continue;
            }
            let from = slot
                .last_from
                .map(|(s, c, l)| format!(", the last from {s}/{c} on link {l}"))
                .unwrap_or_default();
            let since = match slot.last_line {
                Some(t) => format!(" in {:.0} s", at.saturating_duration_since(t).as_secs_f64()),
                None => String::new(),
            };
            lines.push(format!(
                "signing: {} {}{since}{from}",
                slot.pending,
                why.describe()
            ));
            slot.pending = 0;
            slot.last_line = Some(at);
        }
        lines
    }

    /// Whether the state is persisted and changed since it was last saved.
    pub fn unsaved(&self) -> bool {
        self.file.is_some() && self.dirty
    }

    /// Whether the state should be saved now: [`Signing::unsaved`] and last saved
    /// [`SAVE_INTERVAL`] ago (or never).
    pub fn save_due(&self, at: Instant) -> bool {
        self.unsaved()
            && self
                .last_save
                .is_none_or(|t| at.saturating_duration_since(t) >= SAVE_INTERVAL)
    }

    /// Saves the state atomically (mode 0600: it holds the key) when it is persisted,
    /// forgetting streams whose last timestamp is beyond the new-stream window (a replay of
    /// them is refused as a stale new stream anyway).
    pub fn save(&mut self, at: Instant) -> std::io::Result<()> {
        let Some(path) = self.file.clone() else {
            return Ok(());
        };
        let now = self.timestamp;
        self.streams
            .retain(|_, &mut last| last.saturating_add(NEW_STREAM_WINDOW) >= now);
        write_atomic_private(&path, &self.to_json())?;
        self.dirty = false;
        self.last_save = Some(at);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dialect::{HEARTBEAT_DATA, MavMessage};
    use mavlink::{MavHeader, MavlinkReader, Message};

    /// A fixed wall clock in 2027 (10 µs units since 2015).
    const WALL: u64 = 38_000_000_000_000;

    fn key() -> Key {
        Key::from_passphrase("compound-sitl test")
    }

    fn header(system_id: u32, component_id: u8) -> MavHeader {
        MavHeader {
            system_id,
            component_id,
            sequence: 7,
        }
    }

    /// A HEARTBEAT from `system`/190 signed by `signing` on link `link`.
    fn signed_frame(signing: &mut Signing, system: u32, link: u8, wall: u64) -> Vec<u8> {
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message_for_signing(
            header(system, 190),
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA::DEFAULT),
        );
        signing.sign(&mut raw, link, wall);
        raw.raw_bytes().to_vec()
    }

    fn unsigned_frame() -> Vec<u8> {
        let mut bytes = Vec::new();
        mavlink::write_v2_msg(
            &mut bytes,
            header(255, 190),
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA::DEFAULT),
        )
        .unwrap();
        bytes
    }

    fn parse(bytes: &[u8]) -> MAVLinkMessageRaw {
        MavlinkReader::new(bytes)
            .read_any_raw_message::<MavMessage>()
            .unwrap()
    }

    fn on(links: Vec<LinkConfig>) -> Signing {
        let mut s = Signing::new(links);
        s.override_key(key());
        s
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("signing-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn passphrase_key_is_the_sha256_of_the_text() {
        // SHA-256("compound-sitl test"), computed independently (Python hashlib)
        assert_eq!(
            key().to_hex(),
            "691175294d3401562e35c182af1aacb5a07d6fa0fae2984689cabc9d8021d5e6"
        );
    }

    #[test]
    fn key_files_hold_raw_bytes_or_hex() {
        let raw = *key().bytes();
        assert_eq!(Key::from_file_bytes(&raw).unwrap(), key());
        let hex = format!("{}\n", key().to_hex());
        assert_eq!(Key::from_file_bytes(hex.as_bytes()).unwrap(), key());
        assert!(Key::from_file_bytes(b"too short").is_err());
        assert!(Key::from_file_bytes(&[b'g'; 64]).is_err());
        assert_eq!(format!("{:?}", key()), "Key(..)");
    }

    #[test]
    fn signed_frames_verify_and_replays_are_refused() {
        let mut gcs = on(vec![]);
        let mut vehicle = on(vec![]);
        let first = signed_frame(&mut gcs, 255, 0, WALL);
        let second = signed_frame(&mut gcs, 255, 0, WALL);
        assert_eq!(first[2] & IFLAG_SIGNED, IFLAG_SIGNED);
        assert_eq!(
            vehicle.verify(0, &parse(&first), WALL),
            Verdict::Accept { trusted: true }
        );
        assert_eq!(
            vehicle.verify(0, &parse(&second), WALL),
            Verdict::Accept { trusted: true }
        );
        // the same bytes again, and the older frame after the newer one
        assert_eq!(
            vehicle.verify(0, &parse(&second), WALL),
            Verdict::Drop(Refusal::Replayed)
        );
        assert_eq!(
            vehicle.verify(0, &parse(&first), WALL),
            Verdict::Drop(Refusal::Replayed)
        );
        let c = vehicle.counters();
        assert_eq!((c.accepted_signed, c.replayed_dropped), (2, 2));
        assert!(vehicle.timestamp() > WALL, "the local timestamp follows");
    }

    #[test]
    fn a_wrong_key_or_a_changed_byte_is_refused() {
        let mut stranger = Signing::new(vec![]);
        stranger.override_key(Key::from_passphrase("wrong"));
        let mut vehicle = on(vec![]);
        let forged = signed_frame(&mut stranger, 255, 0, WALL);
        assert_eq!(
            vehicle.verify(0, &parse(&forged), WALL),
            Verdict::Drop(Refusal::BadSignature)
        );
        // a valid frame with its timestamp moved on (replay protection bypass) is forged too
        let mut gcs = on(vec![]);
        let mut bumped = signed_frame(&mut gcs, 255, 0, WALL);
        let ts_at = bumped.len() - 12;
        bumped[ts_at] = bumped[ts_at].wrapping_add(1);
        assert_eq!(
            vehicle.verify(0, &parse(&bumped), WALL),
            Verdict::Drop(Refusal::BadSignature)
        );
        assert_eq!(vehicle.counters().bad_signature_dropped, 2);
        assert_eq!(vehicle.counters().accepted_signed, 0);
    }

    #[test]
    fn new_streams_older_than_a_minute_are_refused_and_link_ids_separate_streams() {
        let mut gcs = on(vec![]);
        let mut vehicle = on(vec![]);
        let old = signed_frame(&mut gcs, 255, 0, WALL - NEW_STREAM_WINDOW - 1);
        assert_eq!(
            vehicle.verify(0, &parse(&old), WALL),
            Verdict::Drop(Refusal::Replayed)
        );
        let mut gcs = on(vec![]);
        let recent = signed_frame(&mut gcs, 255, 0, WALL - NEW_STREAM_WINDOW + 100);
        assert_eq!(
            vehicle.verify(0, &parse(&recent), WALL),
            Verdict::Accept { trusted: true }
        );
        // link 1 of the same system is another stream: an older timestamp is still new there
        let mut gcs = on(vec![]);
        let other_link = signed_frame(&mut gcs, 255, 1, WALL - NEW_STREAM_WINDOW + 50);
        assert_eq!(
            vehicle.verify(0, &parse(&other_link), WALL),
            Verdict::Accept { trusted: true }
        );
        // and so is another system on link 0
        let mut gcs = on(vec![]);
        let other_system = signed_frame(&mut gcs, 254, 0, WALL - NEW_STREAM_WINDOW + 50);
        assert_eq!(
            vehicle.verify(0, &parse(&other_system), WALL),
            Verdict::Accept { trusted: true }
        );
    }

    #[test]
    fn a_frame_signed_by_pymavlink_verifies() {
        // pymavlink 2.4.50: MAVLink(srcSystem=255, srcComponent=190), seq 7, signing key
        // sha256(b"compound-sitl test"), link id 3, timestamp 38000000000000;
        // param_set_encode(1, 1, b"CRUISE_SPEED", 21.0, 9).pack(mav)
        let hex = "fd17010007ffbe1700000000a84101014352554953455f5350454544000000000\
                   95ab403006080908f22d0244c4d5ab7";
        let bytes: Vec<u8> = (0..hex.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
            .collect();
        let mut vehicle = on(vec![]);
        let raw = parse(&bytes);
        assert_eq!(
            vehicle.verify(0, &raw, WALL),
            Verdict::Accept { trusted: true }
        );
        let MAVLinkMessageRaw::V2(v2) = &raw else {
            panic!("MAVLink 2")
        };
        assert_eq!(v2.signature_link_id(), 3);
        assert_eq!(v2.signature_timestamp(), 38_000_000_000_000);
        let msg = MavMessage::parse(raw.version(), raw.message_id(), raw.payload()).unwrap();
        let MavMessage::PARAM_SET(p) = msg else {
            panic!("{msg:?}")
        };
        assert_eq!(p.param_value, 21.0);
        // our signing of the same message at the same timestamp gives the same bytes
        let mut ours = on(vec![]);
        let mut frame = MAVLinkV2MessageRaw::new();
        frame.serialize_message_for_signing(
            crate::testing::gcs_header(7),
            &MavMessage::PARAM_SET(p),
        );
        ours.sign(&mut frame, 3, v2.signature_timestamp());
        assert_eq!(frame.raw_bytes(), &bytes[..]);
    }

    #[test]
    fn unsigned_frames_follow_the_link_policy() {
        let links = vec![
            LinkConfig::default(),
            LinkConfig {
                policy: LinkPolicy::AllowUnsigned,
                trusted: false,
            },
        ];
        let mut vehicle = on(links.clone());
        let frame = parse(&unsigned_frame());
        assert_eq!(
            vehicle.verify(0, &frame, WALL),
            Verdict::Drop(Refusal::Unsigned)
        );
        assert_eq!(
            vehicle.verify(1, &frame, WALL),
            Verdict::Accept { trusted: false }
        );
        assert!(vehicle.requires_signature(0) && !vehicle.requires_signature(1));
        let c = vehicle.counters();
        assert_eq!((c.unsigned_dropped, c.unsigned_allowed), (1, 1));
        // with no key everything passes, trusted only on a trusted link
        let mut off = Signing::new(vec![
            LinkConfig::default(),
            LinkConfig {
                policy: LinkPolicy::Required,
                trusted: true,
            },
        ]);
        assert!(!off.requires_signature(0));
        assert_eq!(
            off.verify(0, &frame, WALL),
            Verdict::Accept { trusted: false }
        );
        assert_eq!(
            off.verify(1, &frame, WALL),
            Verdict::Accept { trusted: true }
        );
    }

    fn setup_data(key: [u8; 32], initial_timestamp: u64) -> SETUP_SIGNING_DATA {
        SETUP_SIGNING_DATA {
            initial_timestamp,
            target_system: 1,
            target_component: 1,
            secret_key: key,
        }
    }

    #[test]
    fn setup_signing_only_from_a_trusted_link() {
        let from = (255, 190, 0);
        // no key and an untrusted link: refused, nothing changes
        let mut s = Signing::new(vec![]);
        let frame = parse(&unsigned_frame());
        let Verdict::Accept { trusted } = s.verify(0, &frame, WALL) else {
            panic!()
        };
        assert_eq!(
            s.setup(trusted, from, &setup_data(*key().bytes(), 0), WALL),
            Setup::Refused
        );
        assert!(!s.is_on());
        assert_eq!(s.counters().setup_refused, 1);
        // with a key, an unsigned frame on an allow-unsigned link is not trusted either
        let mut s = on(vec![LinkConfig {
            policy: LinkPolicy::AllowUnsigned,
            trusted: true,
        }]);
        let Verdict::Accept { trusted } = s.verify(0, &frame, WALL) else {
            panic!()
        };
        assert!(!trusted);
        assert_eq!(
            s.setup(trusted, from, &setup_data([0; 32], 0), WALL),
            Setup::Refused
        );
        assert!(s.is_on());
        // a frame signed with the current key is: a new key, then all zeros turns signing off
        let mut gcs = on(vec![]);
        let Verdict::Accept { trusted } =
            s.verify(0, &parse(&signed_frame(&mut gcs, 255, 0, WALL)), WALL)
        else {
            panic!()
        };
        let new_key = Key::from_passphrase("new");
        assert_eq!(
            s.setup(
                trusted,
                from,
                &setup_data(*new_key.bytes(), WALL + 500),
                WALL
            ),
            Setup::KeySet
        );
        assert!(s.timestamp() >= WALL + 500, "initial timestamp taken");
        let mut gcs = on(vec![]);
        assert_eq!(
            s.verify(0, &parse(&signed_frame(&mut gcs, 255, 0, WALL + 600)), WALL),
            Verdict::Drop(Refusal::BadSignature),
            "the old key no longer verifies"
        );
        assert_eq!(
            s.setup(true, from, &setup_data([0; 32], 0), WALL),
            Setup::Disabled
        );
        assert!(!s.is_on());
        // a no-key trusted link may set the first key
        let mut s = Signing::new(vec![LinkConfig {
            policy: LinkPolicy::Required,
            trusted: true,
        }]);
        let Verdict::Accept { trusted } = s.verify(0, &frame, WALL) else {
            panic!()
        };
        assert_eq!(
            s.setup(trusted, from, &setup_data(*key().bytes(), 0), WALL),
            Setup::KeySet
        );
        assert!(s.is_on());
    }

    #[test]
    fn log_lines_are_rate_limited_with_counts() {
        let mut s = on(vec![]);
        let t0 = Instant::now();
        let frame = parse(&unsigned_frame());
        s.verify(0, &frame, WALL);
        let lines = s.log_lines(t0);
        assert_eq!(lines.len(), 1);
        assert!(
            lines[0].contains("1 unsigned") && lines[0].contains("255/190"),
            "{lines:?}"
        );
        for _ in 0..5 {
            s.verify(0, &frame, WALL);
        }
        assert!(s.log_lines(t0 + Duration::from_secs(5)).is_empty());
        let lines = s.log_lines(t0 + LOG_INTERVAL);
        assert_eq!(lines.len(), 1);
        assert!(lines[0].contains("5 unsigned"), "{lines:?}");
        assert!(s.log_lines(t0 + 3 * LOG_INTERVAL).is_empty(), "nothing new");
    }

    #[test]
    fn state_round_trips_and_a_restart_refuses_earlier_frames() {
        let dir = scratch("persist");
        let t0 = Instant::now();
        let mut s = Signing::load(&dir, vec![]).unwrap();
        assert!(!s.is_on() && !s.save_due(t0), "nothing to save yet");
        let mut gcs = on(vec![]);
        let early = signed_frame(&mut gcs, 255, 0, WALL);
        let late = signed_frame(&mut gcs, 255, 0, WALL);
        assert_eq!(
            s.setup(true, (255, 190, 0), &setup_data(*key().bytes(), 0), WALL),
            Setup::KeySet
        );
        s.save(t0).unwrap();
        assert_eq!(
            s.verify(0, &parse(&late), WALL),
            Verdict::Accept { trusted: true }
        );
        assert!(!s.save_due(t0 + Duration::from_secs(1)), "saved 1 s ago");
        assert!(s.save_due(t0 + SAVE_INTERVAL));
        s.save(t0 + SAVE_INTERVAL).unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(dir.join(SIGNING_FILE))
                .unwrap()
                .permissions()
                .mode();
            assert_eq!(mode & 0o777, 0o600);
        }
        // the restart: same key, same timestamp, and the earlier frame is still refused
        let mut again = Signing::load(&dir, vec![]).unwrap();
        assert!(again.is_on());
        assert_eq!(again.timestamp(), s.timestamp());
        assert_eq!(
            again.verify(0, &parse(&early), WALL),
            Verdict::Drop(Refusal::Replayed)
        );
        // a command-line key is used but not stored
        let mut cli = Signing::load(&dir, vec![]).unwrap();
        cli.override_key(Key::from_passphrase("cli"));
        cli.save(t0).unwrap();
        let stored = Signing::load(&dir, vec![]).unwrap();
        assert_eq!(stored.key, Some(key()));
        // a broken file is an error, not a silent reset
        std::fs::write(dir.join(SIGNING_FILE), b"{").unwrap();
        assert!(Signing::load(&dir, vec![]).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn saving_forgets_streams_a_minute_old_which_stay_refused() {
        let dir = scratch("prune");
        let t0 = Instant::now();
        let mut s = Signing::load(&dir, vec![]).unwrap();
        s.override_key(key());
        let mut gcs = on(vec![]);
        let old = signed_frame(&mut gcs, 255, 0, WALL);
        assert_eq!(
            s.verify(0, &parse(&old), WALL),
            Verdict::Accept { trusted: true }
        );
        // a minute and more later the stream is dropped from the file
        let later = WALL + NEW_STREAM_WINDOW + 1;
        let mut frame = MAVLinkV2MessageRaw::new();
        frame.serialize_message_for_signing(
            header(1, 1),
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA::DEFAULT),
        );
        s.sign(&mut frame, 0, later);
        s.save(t0).unwrap();
        let mut again = Signing::load(&dir, vec![]).unwrap();
        again.override_key(key());
        assert!(again.streams.is_empty());
        assert_eq!(
            again.verify(0, &parse(&old), later),
            Verdict::Drop(Refusal::Replayed),
            "refused as a stale new stream"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn timestamps_stay_within_48_bits() {
        let mut s = on(vec![]);
        assert_eq!(
            s.setup(
                true,
                (255, 190, 0),
                &setup_data(*key().bytes(), u64::MAX),
                WALL
            ),
            Setup::KeySet
        );
        let mut frame = MAVLinkV2MessageRaw::new();
        frame.serialize_message_for_signing(
            header(1, 1),
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA::DEFAULT),
        );
        s.sign(&mut frame, 0, WALL);
        assert_eq!(frame.signature_timestamp(), MAX_TIMESTAMP);
        assert_eq!(s.timestamp(), MAX_TIMESTAMP);
    }

    #[test]
    fn the_local_timestamp_never_goes_backwards() {
        let mut s = on(vec![]);
        let mut frame = MAVLinkV2MessageRaw::new();
        let msg = MavMessage::HEARTBEAT(HEARTBEAT_DATA::DEFAULT);
        frame.serialize_message_for_signing(header(1, 1), &msg);
        s.sign(&mut frame, 0, WALL);
        assert_eq!(frame.signature_timestamp(), WALL);
        // a burst within one wall-clock tick, then a clock that steps back
        s.sign(&mut frame, 0, WALL);
        assert_eq!(frame.signature_timestamp(), WALL + 1);
        s.sign(&mut frame, 0, WALL - 1000);
        assert_eq!(frame.signature_timestamp(), WALL + 2);
        assert_eq!(timestamp_of(UNIX_EPOCH), 0);
        assert_eq!(
            timestamp_of(UNIX_EPOCH + Duration::from_secs(EPOCH_UNIX_S + 1)),
            TICKS_PER_S
        );
    }
}
