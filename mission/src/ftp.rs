//! MAVLink FTP (`FILE_TRANSFER_PROTOCOL`), the server side, sans-IO and read-only: it serves
//! ArduPilot's packed parameter file `@PARAM/param.pck` ([`Params::packed`]), which MAVProxy,
//! Mission Planner and QGroundControl fetch before falling back to `PARAM_REQUEST_LIST`.
//!
//! The payload (251 bytes) is the FTP header — sequence number (u16), session, opcode, size,
//! request opcode, burst-complete flag, padding, offset (u32), little-endian — and up to 239
//! bytes of data. A reply carries the request's sequence number + 1, its session and opcode
//! (as `req_opcode`), and ACK (128) or NAK (129) with an error code in data[0].
//!
//! | opcode | answer |
//! |---|---|
//! | `TerminateSession` (1) | ACK; NAK `InvalidSession` for a session not open |
//! | `ResetSessions` (2) | ACK, every session of the sender closed |
//! | `ListDirectory` (3) | the root holds `@PARAM`, which holds `param.pck` (`D`/`F` entries from the offset-th on, NUL-separated); NAK `EOF` past the last, `FileNotFound` elsewhere |
//! | `OpenFileRO` (4) | `@PARAM/param.pck`, with ArduPilot's query `?withdefaults=1`, `start=N`, `count=N` (`&`-separated): the file is built at open (a snapshot of the table), ACK with its size (u32), in the session the request names (as ArduPilot: the client picks it; reopening replaces the file); NAK `FileNotFound` for any other path, `NoSessionsAvailable` for another sender's session or past [`MAX_SESSIONS`] |
//! | `ReadFile` (5) | up to `size` (≤ 239) bytes at the offset; NAK `EOF` at or past the end |
//! | `BurstReadFile` (15) | 239-byte chunks from the offset to the end of the file, at most [`BURST_CHUNKS`] of them, the last with `burst_complete` = 1; NAK `EOF` (burst complete) at or past the end |
//! | writes (`CreateFile` 6, `WriteFile` 7, `RemoveFile` 8, `CreateDirectory` 9, `RemoveDirectory` 10, `OpenFileWO` 11, `TruncateFile` 12, `Rename` 13) | NAK `FileProtected`: the file system is read-only |
//! | anything else (`CalcFileCRC32` 14, ...) | NAK `UnknownCommand` |
//!
//! A request repeated with the same sequence number (its reply was lost) gets the same reply
//! again without acting twice, as ArduPilot's server does. Sessions belong to the sender.

use crate::dialect::{FILE_TRANSFER_PROTOCOL_DATA, MavMessage};
use crate::link::{Address, Destination, Outgoing};
use crate::params::Params;

/// Bytes of data in one FTP payload.
pub const DATA_MAX: usize = 239;
/// Bytes of the FTP header before the data.
const HEADER_LEN: usize = 12;
/// Sessions open at once (all senders together).
pub const MAX_SESSIONS: usize = 4;
/// Chunks in one burst of `BurstReadFile` (the client asks for the next burst).
pub const BURST_CHUNKS: usize = 64;
/// Senders whose last reply is kept for a repeated request.
const MAX_SENDERS: usize = 16;
/// The parameter file's path.
pub const PARAM_FILE: &str = "@PARAM/param.pck";

/// FTP opcodes.
pub mod op {
    pub const NONE: u8 = 0;
    pub const TERMINATE_SESSION: u8 = 1;
    pub const RESET_SESSIONS: u8 = 2;
    pub const LIST_DIRECTORY: u8 = 3;
    pub const OPEN_FILE_RO: u8 = 4;
    pub const READ_FILE: u8 = 5;
    pub const CREATE_FILE: u8 = 6;
    pub const WRITE_FILE: u8 = 7;
    pub const REMOVE_FILE: u8 = 8;
    pub const CREATE_DIRECTORY: u8 = 9;
    pub const REMOVE_DIRECTORY: u8 = 10;
    pub const OPEN_FILE_WO: u8 = 11;
    pub const TRUNCATE_FILE: u8 = 12;
    pub const RENAME: u8 = 13;
    pub const CALC_FILE_CRC32: u8 = 14;
    pub const BURST_READ_FILE: u8 = 15;
    pub const ACK: u8 = 128;
    pub const NAK: u8 = 129;
}

/// NAK error codes (data[0] of a NAK).
pub mod err {
    pub const FAIL: u8 = 1;
    pub const INVALID_DATA_SIZE: u8 = 3;
    pub const INVALID_SESSION: u8 = 4;
    pub const NO_SESSIONS_AVAILABLE: u8 = 5;
    pub const EOF: u8 = 6;
    pub const UNKNOWN_COMMAND: u8 = 7;
    pub const FILE_PROTECTED: u8 = 9;
    pub const FILE_NOT_FOUND: u8 = 10;
}

/// One FTP payload, decoded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Payload {
    pub seq: u16,
    pub session: u8,
    pub opcode: u8,
    pub req_opcode: u8,
    pub burst_complete: bool,
    pub offset: u32,
    /// `size` bytes of data.
    pub data: Vec<u8>,
}

impl Payload {
    /// Decodes the 251 payload bytes; `size` beyond the data area is clamped.
    pub fn decode(bytes: &[u8]) -> Self {
        let b = |i: usize| bytes.get(i).copied().unwrap_or(0);
        let size = usize::from(b(4)).min(DATA_MAX);
        let data = (0..size).map(|i| b(HEADER_LEN + i)).collect();
        Self {
            seq: u16::from_le_bytes([b(0), b(1)]),
            session: b(2),
            opcode: b(3),
            req_opcode: b(5),
            burst_complete: b(6) != 0,
            offset: u32::from_le_bytes([b(8), b(9), b(10), b(11)]),
            data,
        }
    }

    /// The 251 payload bytes.
    pub fn encode(&self) -> [u8; 251] {
        let mut out = [0u8; 251];
        out[0..2].copy_from_slice(&self.seq.to_le_bytes());
        out[2] = self.session;
        out[3] = self.opcode;
        let n = self.data.len().min(DATA_MAX);
        out[4] = n as u8;
        out[5] = self.req_opcode;
        out[6] = u8::from(self.burst_complete);
        out[8..12].copy_from_slice(&self.offset.to_le_bytes());
        out[HEADER_LEN..HEADER_LEN + n].copy_from_slice(&self.data[..n]);
        out
    }
}

#[derive(Debug, Clone)]
struct Session {
    id: u8,
    owner: Address,
    file: Vec<u8>,
}

/// The FTP server (see the module documentation).
#[derive(Debug, Default)]
pub struct FtpServer {
    sessions: Vec<Session>,
    /// Per sender: the last request's sequence number and opcode, and the replies sent.
    last: Vec<(Address, u16, u8, Vec<Payload>)>,
}

impl FtpServer {
    pub fn new() -> Self {
        Self::default()
    }

    /// Sessions open now.
    pub fn open_sessions(&self) -> usize {
        self.sessions.len()
    }

    /// One FILE_TRANSFER_PROTOCOL from `from` (already checked to be addressed to us): the
    /// replies, addressed to the sender.
    pub fn handle(
        &mut self,
        from: Address,
        msg: &FILE_TRANSFER_PROTOCOL_DATA,
        params: &Params,
    ) -> Vec<Outgoing> {
        let req = Payload::decode(&msg.payload);
        let replies = match self.last.iter().find(|(a, ..)| *a == from) {
            Some((_, seq, opcode, replies)) if *seq == req.seq && *opcode == req.opcode => {
                replies.clone()
            }
            _ => {
                let replies = self.serve(from, &req, params);
                self.last.retain(|(a, ..)| *a != from);
                if self.last.len() >= MAX_SENDERS {
                    self.last.remove(0);
                }
                self.last.push((from, req.seq, req.opcode, replies.clone()));
                replies
            }
        };
        replies
            .into_iter()
            .map(|p| Outgoing {
                destination: Destination::To(from),
                message: MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
                    target_network: 0,
                    target_system: from.system_id,
                    target_component: from.component_id,
                    payload: p.encode(),
                }),
            })
            .collect()
    }

    fn serve(&mut self, from: Address, req: &Payload, params: &Params) -> Vec<Payload> {
        let ack = |data: Vec<u8>, offset: u32| Payload {
            seq: req.seq.wrapping_add(1),
            session: req.session,
            opcode: op::ACK,
            req_opcode: req.opcode,
            burst_complete: false,
            offset,
            data,
        };
        let nak = |code: u8| Payload {
            seq: req.seq.wrapping_add(1),
            session: req.session,
            opcode: op::NAK,
            req_opcode: req.opcode,
            burst_complete: req.opcode == op::BURST_READ_FILE,
            offset: req.offset,
            data: vec![code],
        };
        match req.opcode {
            op::TERMINATE_SESSION => {
                let before = self.sessions.len();
                self.sessions
                    .retain(|s| !(s.id == req.session && s.owner == from));
                if self.sessions.len() < before {
                    vec![ack(Vec::new(), 0)]
                } else {
                    vec![nak(err::INVALID_SESSION)]
                }
            }
            op::RESET_SESSIONS => {
                self.sessions.retain(|s| s.owner != from);
                vec![ack(Vec::new(), 0)]
            }
            op::LIST_DIRECTORY => {
                let path = path_of(&req.data);
                let entries: Vec<String> = match path.trim_matches('/') {
                    "" => vec!["D@PARAM".to_string()],
                    "@PARAM" => {
                        let size = params.packed(false, 0, usize::MAX, DATA_MAX).len();
                        vec![format!("Fparam.pck\t{size}")]
                    }
                    _ => return vec![nak(err::FILE_NOT_FOUND)],
                };
                let first = req.offset as usize;
                if first >= entries.len() {
                    return vec![nak(err::EOF)];
                }
                let mut data = Vec::new();
                for e in &entries[first..] {
                    if data.len() + e.len() + 1 > DATA_MAX {
                        break;
                    }
                    data.extend_from_slice(e.as_bytes());
                    data.push(0);
                }
                vec![ack(data, req.offset)]
            }
            op::OPEN_FILE_RO => {
                let Some(file) = open(&path_of(&req.data), params) else {
                    return vec![nak(err::FILE_NOT_FOUND)];
                };
                // The session is the number the client put in the request, as ArduPilot
                // keeps it (MAVProxy sends 255 and ignores a reply with another): reopening
                // one's own session replaces its file; another sender's is not available.
                let id = req.session;
                if let Some(i) = self.sessions.iter().position(|s| s.id == id) {
                    if self.sessions[i].owner != from {
                        return vec![nak(err::NO_SESSIONS_AVAILABLE)];
                    }
                    self.sessions.remove(i);
                }
                if self.sessions.len() >= MAX_SESSIONS {
                    return vec![nak(err::NO_SESSIONS_AVAILABLE)];
                }
                let size = file.len() as u32;
                self.sessions.push(Session {
                    id,
                    owner: from,
                    file,
                });
                let mut reply = ack(size.to_le_bytes().to_vec(), 0);
                reply.session = id;
                vec![reply]
            }
            op::READ_FILE | op::BURST_READ_FILE => {
                let Some(s) = self
                    .sessions
                    .iter()
                    .find(|s| s.id == req.session && s.owner == from)
                else {
                    return vec![nak(err::INVALID_SESSION)];
                };
                let start = req.offset as usize;
                if start >= s.file.len() {
                    return vec![nak(err::EOF)];
                }
                // The size asked for (ReadFile) or of each chunk (BurstReadFile; 0: the most).
                let asked = match requested_size(req) {
                    0 => DATA_MAX,
                    n => n,
                };
                if req.opcode == op::READ_FILE {
                    let n = asked.min(s.file.len() - start);
                    return vec![ack(s.file[start..start + n].to_vec(), req.offset)];
                }
                let mut out = Vec::new();
                let mut at = start;
                let mut seq = req.seq;
                while at < s.file.len() && out.len() < BURST_CHUNKS {
                    let n = asked.min(s.file.len() - at);
                    seq = seq.wrapping_add(1);
                    out.push(Payload {
                        seq,
                        session: req.session,
                        opcode: op::ACK,
                        req_opcode: req.opcode,
                        burst_complete: false,
                        offset: at as u32,
                        data: s.file[at..at + n].to_vec(),
                    });
                    at += n;
                }
                if let Some(last) = out.last_mut() {
                    last.burst_complete = true;
                }
                out
            }
            op::CREATE_FILE
            | op::WRITE_FILE
            | op::REMOVE_FILE
            | op::CREATE_DIRECTORY
            | op::REMOVE_DIRECTORY
            | op::OPEN_FILE_WO
            | op::TRUNCATE_FILE
            | op::RENAME => vec![nak(err::FILE_PROTECTED)],
            _ => vec![nak(err::UNKNOWN_COMMAND)],
        }
    }
}

/// The `size` a read asks for: the header's size field, which [`Payload::decode`] turned
/// into that many data bytes (at most [`DATA_MAX`]).
fn requested_size(req: &Payload) -> usize {
    req.data.len()
}

/// A path from request data: up to the first NUL, as UTF-8 (lossy).
fn path_of(data: &[u8]) -> String {
    let end = data.iter().position(|&b| b == 0).unwrap_or(data.len());
    String::from_utf8_lossy(&data[..end]).into_owned()
}

/// The contents of a file by path (with ArduPilot's query string for the parameter file).
fn open(path: &str, params: &Params) -> Option<Vec<u8>> {
    let (file, query) = path.split_once('?').unwrap_or((path, ""));
    if file.trim_start_matches('/') != PARAM_FILE {
        return None;
    }
    let mut with_defaults = false;
    let mut start = 0usize;
    let mut count = usize::MAX;
    for pair in query.split('&').filter(|p| !p.is_empty()) {
        let (key, value) = pair.split_once('=').unwrap_or((pair, ""));
        match key {
            "withdefaults" => with_defaults = value == "1",
            "start" => start = value.parse().ok()?,
            "count" => count = value.parse().ok()?,
            _ => {}
        }
    }
    Some(params.packed(with_defaults, start, count, DATA_MAX))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::FlightSystem;
    use crate::params::{ParamKind, names};
    use crate::testing::PointMass;

    use crate::testing::GCS;

    fn request(
        opcode: u8,
        seq: u16,
        session: u8,
        offset: u32,
        data: &[u8],
    ) -> FILE_TRANSFER_PROTOCOL_DATA {
        FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload: Payload {
                seq,
                session,
                opcode,
                req_opcode: 0,
                burst_complete: false,
                offset,
                data: data.to_vec(),
            }
            .encode(),
        }
    }

    fn replies(out: &[Outgoing]) -> Vec<Payload> {
        out.iter()
            .map(|o| {
                assert_eq!(o.destination, Destination::To(GCS));
                match &o.message {
                    MavMessage::FILE_TRANSFER_PROTOCOL(f) => {
                        assert_eq!((f.target_system, f.target_component), (255, 190));
                        Payload::decode(&f.payload)
                    }
                    other => panic!("not an FTP reply: {other:?}"),
                }
            })
            .collect()
    }

    /// The parameters of a packed file (name, ArduPilot type, value, default if present) and
    /// the header's two counts.
    type Unpacked = (Vec<(String, u8, f64, Option<f64>)>, u16, u16);

    /// An independent reader of ArduPilot's packed format, written from its description:
    /// (name, ArduPilot type, value, default if present), the header's two counts.
    fn unpack(file: &[u8]) -> Unpacked {
        let magic = u16::from_le_bytes([file[0], file[1]]);
        assert!(magic == 0x671b || magic == 0x671c, "magic {magic:#x}");
        let num = u16::from_le_bytes([file[2], file[3]]);
        let total = u16::from_le_bytes([file[4], file[5]]);
        let mut at = 6;
        let mut last = String::new();
        let mut out = Vec::new();
        let value = |kind: u8, b: &[u8]| -> (f64, usize) {
            match kind {
                1 => (f64::from(b[0] as i8), 1),
                2 => (f64::from(i16::from_le_bytes([b[0], b[1]])), 2),
                3 => (f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])), 4),
                4 => (f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])), 4),
                _ => panic!("type {kind}"),
            }
        };
        while out.len() < usize::from(num) {
            while file[at] == 0 {
                at += 1;
            }
            let kind = file[at] & 0x0f;
            let has_default = file[at] >> 4 & 1 == 1;
            let common = usize::from(file[at + 1] & 0x0f);
            let len = usize::from(file[at + 1] >> 4) + 1;
            at += 2;
            let name = format!(
                "{}{}",
                &last[..common],
                std::str::from_utf8(&file[at..at + len]).unwrap()
            );
            at += len;
            let (v, n) = value(kind, &file[at..]);
            at += n;
            let default = has_default.then(|| {
                let (d, n) = value(kind, &file[at..]);
                at += n;
                d
            });
            out.push((name.clone(), kind, v, default));
            last = name;
        }
        assert_eq!(at, file.len(), "bytes after the last entry");
        (out, num, total)
    }

    fn read_all(ftp: &mut FtpServer, params: &Params, path: &str) -> Vec<u8> {
        let open = replies(&ftp.handle(
            GCS,
            &request(op::OPEN_FILE_RO, 1, 0, 0, path.as_bytes()),
            params,
        ));
        assert_eq!(open[0].opcode, op::ACK, "{open:?}");
        let session = open[0].session;
        let size = u32::from_le_bytes(open[0].data[..4].try_into().unwrap()) as usize;
        let burst = replies(&ftp.handle(
            GCS,
            &request(op::BURST_READ_FILE, 2, session, 0, &[]),
            params,
        ));
        let mut file = Vec::new();
        for (i, p) in burst.iter().enumerate() {
            assert_eq!(p.opcode, op::ACK);
            assert_eq!(p.seq, 3 + i as u16);
            assert_eq!(p.offset as usize, file.len());
            assert_eq!(p.burst_complete, i + 1 == burst.len());
            file.extend_from_slice(&p.data);
        }
        assert_eq!(file.len(), size);
        let end = replies(&ftp.handle(
            GCS,
            &request(op::TERMINATE_SESSION, 10, session, 0, &[]),
            params,
        ));
        assert_eq!(end[0].opcode, op::ACK);
        file
    }

    #[test]
    fn param_pck_decodes_to_the_parameter_table() {
        let mut f = PointMass::new();
        let mut params = Params::new(f.tunables(), None);
        params.set(names::CRUISE_SPEED, 33.5, &mut f).unwrap();
        params.set(names::SYSID_THISMAV, 7.0, &mut f).unwrap();
        let mut ftp = FtpServer::new();
        let (entries, num, total) = unpack(&read_all(&mut ftp, &params, PARAM_FILE));
        assert_eq!(usize::from(num), params.len());
        assert_eq!(usize::from(total), params.len());
        let table: Vec<_> = params.entries().collect();
        assert_eq!(entries.len(), table.len());
        for ((name, kind, value, default), (t_name, t_kind, t_value, _)) in
            entries.iter().zip(&table)
        {
            assert_eq!(name, t_name);
            assert_eq!(*kind, t_kind.ap_type());
            assert_eq!(*value, f64::from(*t_value as f32), "{name}");
            assert_eq!(*default, None);
        }
        let sysid = entries
            .iter()
            .find(|e| e.0 == names::SYSID_THISMAV)
            .unwrap();
        assert_eq!((sysid.1, sysid.2), (ParamKind::Int16.ap_type(), 7.0));
        // with defaults: only the changed parameters carry theirs
        let (entries, ..) = unpack(&read_all(
            &mut ftp,
            &params,
            "@PARAM/param.pck?withdefaults=1",
        ));
        let with: Vec<_> = entries
            .iter()
            .filter_map(|e| e.3.map(|d| (e.0.as_str(), e.2, d)))
            .collect();
        assert_eq!(
            with,
            vec![
                (names::CRUISE_SPEED, 33.5, 20.0),
                (names::SYSID_THISMAV, 7.0, 1.0)
            ]
        );
        // start and count select a window; the header still counts every parameter
        let (entries, num, total) = unpack(&read_all(
            &mut ftp,
            &params,
            "@PARAM/param.pck?start=2&count=3",
        ));
        assert_eq!((num, usize::from(total)), (3, params.len()));
        assert_eq!(entries[0].0, table[2].0);
        assert_eq!(ftp.open_sessions(), 0);
    }

    #[test]
    fn no_entry_straddles_a_block() {
        let f = PointMass::new();
        let params = Params::new(f.tunables(), None);
        for block in [20, 37, DATA_MAX] {
            let file = params.packed(true, 0, usize::MAX, block);
            // walk the entries, checking each lies inside one block
            let mut at = 6;
            while at < file.len() {
                while file[at] == 0 {
                    at += 1;
                }
                let kind = file[at] & 0x0f;
                let len = 2
                    + usize::from(file[at + 1] >> 4)
                    + 1
                    + if kind == 1 {
                        1
                    } else if kind == 2 {
                        2
                    } else {
                        4
                    };
                assert_eq!(
                    at / block,
                    (at + len - 1) / block,
                    "entry at {at}, block {block}"
                );
                at += len;
            }
        }
    }

    #[test]
    fn reads_eof_repeats_and_refusals() {
        let f = PointMass::new();
        let params = Params::new(f.tunables(), None);
        let mut ftp = FtpServer::new();
        let open = replies(&ftp.handle(
            GCS,
            &request(op::OPEN_FILE_RO, 5, 0, 0, b"@PARAM/param.pck\0"),
            &params,
        ));
        let session = open[0].session;
        let size = u32::from_le_bytes(open[0].data[..4].try_into().unwrap());
        // ReadFile of 10 bytes at 3
        let r = replies(&ftp.handle(
            GCS,
            &request(op::READ_FILE, 6, session, 3, &[0; 10]),
            &params,
        ));
        assert_eq!(
            (r[0].opcode, r[0].seq, r[0].offset, r[0].data.len()),
            (op::ACK, 7, 3, 10)
        );
        let file = params.packed(false, 0, usize::MAX, DATA_MAX);
        assert_eq!(r[0].data, file[3..13]);
        // the same request again (its reply lost): the same reply
        let again = replies(&ftp.handle(
            GCS,
            &request(op::READ_FILE, 6, session, 3, &[0; 10]),
            &params,
        ));
        assert_eq!(again, r);
        // at the end: EOF; a burst there is complete at once
        let eof = replies(&ftp.handle(
            GCS,
            &request(op::READ_FILE, 8, session, size, &[0; 10]),
            &params,
        ));
        assert_eq!((eof[0].opcode, eof[0].data[0]), (op::NAK, err::EOF));
        let eof = replies(&ftp.handle(
            GCS,
            &request(op::BURST_READ_FILE, 9, session, size, &[]),
            &params,
        ));
        assert_eq!(
            (eof[0].opcode, eof[0].data[0], eof[0].burst_complete),
            (op::NAK, err::EOF, true)
        );
        // another sender cannot read or close the session
        let other = Address {
            system_id: 254,
            component_id: 1,
        };
        let r = ftp.handle(
            other,
            &request(op::READ_FILE, 1, session, 0, &[0; 4]),
            &params,
        );
        match &r[0].message {
            MavMessage::FILE_TRANSFER_PROTOCOL(p) => {
                let p = Payload::decode(&p.payload);
                assert_eq!((p.opcode, p.data[0]), (op::NAK, err::INVALID_SESSION));
            }
            m => panic!("{m:?}"),
        }
        // unknown files and directories, writes, other opcodes
        let nak = |ftp: &mut FtpServer, opcode: u8, seq: u16, data: &[u8]| {
            let r = replies(&ftp.handle(GCS, &request(opcode, seq, 0, 0, data), &params));
            assert_eq!(
                (r.len(), r[0].opcode, r[0].req_opcode, r[0].seq),
                (1, op::NAK, opcode, seq + 1)
            );
            r[0].data[0]
        };
        assert_eq!(
            nak(&mut ftp, op::OPEN_FILE_RO, 20, b"@SYS/threads.txt"),
            err::FILE_NOT_FOUND
        );
        assert_eq!(
            nak(&mut ftp, op::LIST_DIRECTORY, 21, b"@MISSION"),
            err::FILE_NOT_FOUND
        );
        for (i, opcode) in [
            op::CREATE_FILE,
            op::WRITE_FILE,
            op::REMOVE_FILE,
            op::OPEN_FILE_WO,
            op::RENAME,
        ]
        .into_iter()
        .enumerate()
        {
            assert_eq!(
                nak(&mut ftp, opcode, 30 + i as u16, b"@PARAM/param.pck"),
                err::FILE_PROTECTED
            );
        }
        assert_eq!(
            nak(&mut ftp, op::CALC_FILE_CRC32, 40, b"@PARAM/param.pck"),
            err::UNKNOWN_COMMAND
        );
        assert_eq!(nak(&mut ftp, 99, 41, b""), err::UNKNOWN_COMMAND);
        // listing
        let list = replies(&ftp.handle(
            GCS,
            &request(op::LIST_DIRECTORY, 50, 0, 0, b"@PARAM"),
            &params,
        ));
        assert_eq!(list[0].data, format!("Fparam.pck\t{size}\0").into_bytes());
        let root = replies(&ftp.handle(GCS, &request(op::LIST_DIRECTORY, 51, 0, 0, b"/"), &params));
        assert_eq!(root[0].data, b"D@PARAM\0");
        let past = replies(&ftp.handle(
            GCS,
            &request(op::LIST_DIRECTORY, 52, 0, 1, b"@PARAM"),
            &params,
        ));
        assert_eq!((past[0].opcode, past[0].data[0]), (op::NAK, err::EOF));
        // the session is the one asked for (MAVProxy's 255); another sender cannot take it
        let open = replies(&ftp.handle(
            GCS,
            &request(op::OPEN_FILE_RO, 59, 255, 0, PARAM_FILE.as_bytes()),
            &params,
        ));
        assert_eq!((open[0].opcode, open[0].session), (op::ACK, 255));
        let taken = ftp.handle(
            other,
            &request(op::OPEN_FILE_RO, 2, 255, 0, PARAM_FILE.as_bytes()),
            &params,
        );
        match &taken[0].message {
            MavMessage::FILE_TRANSFER_PROTOCOL(p) => {
                let p = Payload::decode(&p.payload);
                assert_eq!((p.opcode, p.data[0]), (op::NAK, err::NO_SESSIONS_AVAILABLE));
            }
            m => panic!("{m:?}"),
        }
        // sessions run out, and a reset frees the sender's
        for i in 0..MAX_SESSIONS as u16 - 2 {
            let r = replies(&ftp.handle(
                GCS,
                &request(
                    op::OPEN_FILE_RO,
                    60 + i,
                    1 + i as u8,
                    0,
                    PARAM_FILE.as_bytes(),
                ),
                &params,
            ));
            assert_eq!(r[0].opcode, op::ACK);
        }
        let r = replies(&ftp.handle(
            GCS,
            &request(op::OPEN_FILE_RO, 70, 9, 0, PARAM_FILE.as_bytes()),
            &params,
        ));
        assert_eq!(
            (r[0].opcode, r[0].data[0]),
            (op::NAK, err::NO_SESSIONS_AVAILABLE)
        );
        let reset = replies(&ftp.handle(GCS, &request(op::RESET_SESSIONS, 71, 0, 0, &[]), &params));
        assert_eq!(reset[0].opcode, op::ACK);
        assert_eq!(ftp.open_sessions(), 0);
        assert_eq!(
            nak(&mut ftp, op::TERMINATE_SESSION, 72, &[]),
            err::INVALID_SESSION
        );
    }
}
