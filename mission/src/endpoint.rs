//! The UDP side of the vehicle: one tokio socket per endpoint, many peers per socket. It only
//! moves bytes: MAVLink 1 and 2 frames in (several per datagram allowed), MAVLink 2 out, and
//! the routing of [`Outgoing`] messages.
//!
//! Endpoints are `--listen udp:HOST:PORT` (bound there; peers are whoever sends to it) and
//! `--out udp:HOST:PORT` (bound to an ephemeral port on the same interface, always sending to
//! that address; replies to it come back on the same socket). A peer that sends is learned
//! with the system/component addresses it sent as; a [`Destination::To`] reply goes to the
//! peers that used that address (to every peer when none did), a broadcast to every peer.
//! Learned peers silent for [`PEER_EXPIRY`] are forgotten; `--out` targets never are.
//!
//! MAVLink 2 signing ([`Signing`]) sits between the bytes and the vehicle: each frame in is
//! checked before it is decoded ([`inbound`], sans-IO) (a dropped one never reaches the vehicle and, on a link that
//! requires signing, teaches no peer), each frame out is signed per endpoint (link id = the
//! endpoint's index), and SETUP_SIGNING addressed to us is handled here, not by the vehicle.

use crate::dialect::MavMessage;
use crate::inbound::{self, SigningChange};
use crate::link::{Address, Destination, Outgoing};
use crate::signing::{Setup, Signing, SigningCounters, timestamp_of};
use crate::tlog::Tlog;
use mavlink::{MAVLinkV2MessageRaw, MavHeader};
use std::collections::HashSet;
use std::io;
use std::net::{SocketAddr, ToSocketAddrs};
use std::time::{Duration, Instant, SystemTime};
use tokio::net::UdpSocket;
use tokio::sync::mpsc;

/// Received datagrams waiting for the loop, at most: a peer flooding faster than the loop
/// drains them loses the excess (counted) instead of growing memory without bound (at most
/// 64 MB of 64 kB datagrams).
pub const INBOUND_QUEUE: usize = 1024;

/// Learned peers are dropped after this long without a datagram.
pub const PEER_EXPIRY: Duration = Duration::from_secs(30);

/// One endpoint of the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndpointSpec {
    /// Bind here and answer whoever sends.
    Listen(SocketAddr),
    /// Send to this address (from an ephemeral port).
    Out(SocketAddr),
}

/// Why an endpoint's text is not an address.
#[derive(Debug, thiserror::Error)]
pub enum EndpointError {
    #[error("{0:?}: expected udp:HOST:PORT")]
    NotUdp(String),
    #[error("{text:?}: {error}")]
    Resolve { text: String, error: io::Error },
    #[error("{0:?}: no address")]
    NoAddress(String),
}

/// Parses `udp:HOST:PORT` (the only transport).
pub fn parse_udp(text: &str) -> Result<SocketAddr, EndpointError> {
    let rest = text
        .strip_prefix("udp:")
        .ok_or_else(|| EndpointError::NotUdp(text.to_string()))?;
    rest.to_socket_addrs()
        .map_err(|error| EndpointError::Resolve {
            text: text.to_string(),
            error,
        })?
        .next()
        .ok_or_else(|| EndpointError::NoAddress(text.to_string()))
}

/// A peer: where datagrams came from (or go to, for `--out`).
#[derive(Debug, Clone)]
struct Peer {
    socket: usize,
    addr: SocketAddr,
    fixed: bool,
    last_seen: Instant,
    senders: HashSet<Address>,
}

/// The peer table (sans-IO: the routing of outgoing messages).
#[derive(Debug, Clone, Default)]
pub struct Peers {
    peers: Vec<Peer>,
}

impl Peers {
    /// A fixed target (an `--out` endpoint) on `socket`.
    pub fn add_fixed(&mut self, socket: usize, addr: SocketAddr, now: Instant) {
        self.peers.push(Peer {
            socket,
            addr,
            fixed: true,
            last_seen: now,
            senders: HashSet::new(),
        });
    }

    /// A datagram from `addr` on `socket`, sent as `sender` (if it decoded).
    pub fn heard(
        &mut self,
        socket: usize,
        addr: SocketAddr,
        sender: Option<Address>,
        now: Instant,
    ) {
        let i = match self
            .peers
            .iter()
            .position(|p| p.socket == socket && p.addr == addr)
        {
            Some(i) => i,
            None => {
                self.peers.push(Peer {
                    socket,
                    addr,
                    fixed: false,
                    last_seen: now,
                    senders: HashSet::new(),
                });
                self.peers.len() - 1
            }
        };
        let p = &mut self.peers[i];
        p.last_seen = now;
        if let Some(s) = sender {
            p.senders.insert(s);
        }
    }

    /// Forgets learned peers silent since `now − PEER_EXPIRY`.
    pub fn expire(&mut self, now: Instant) {
        self.peers
            .retain(|p| p.fixed || now.duration_since(p.last_seen) < PEER_EXPIRY);
    }

    /// Number of peers.
    pub fn len(&self) -> usize {
        self.peers.len()
    }

    /// Whether there is no peer.
    pub fn is_empty(&self) -> bool {
        self.peers.is_empty()
    }

    /// The (socket, address) pairs a message for `destination` goes to. A reply to an
    /// address goes to the peers that sent as it (component 0 matches any component of the
    /// system); when none did, to every peer.
    pub fn targets(&self, destination: Destination) -> Vec<(usize, SocketAddr)> {
        let all = || self.peers.iter().map(|p| (p.socket, p.addr)).collect();
        match destination {
            Destination::Broadcast => all(),
            Destination::To(a) => {
                let matching: Vec<_> = self
                    .peers
                    .iter()
                    .filter(|p| {
                        p.senders.iter().any(|s| {
                            s.system_id == a.system_id
                                && (a.component_id == 0 || s.component_id == a.component_id)
                        })
                    })
                    .map(|p| (p.socket, p.addr))
                    .collect();
                if matching.is_empty() { all() } else { matching }
            }
        }
    }
}

/// A received datagram.
#[derive(Debug)]
pub struct Datagram {
    socket: usize,
    peer: SocketAddr,
    bytes: Vec<u8>,
    pub at: Instant,
}

/// Counters of the links.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    pub frames_in: u64,
    pub frames_out: u64,
    /// Datagrams that could not be sent (socket buffer full or a send error).
    pub send_failures: u64,
    /// Accepted and dropped frames of the signing layer.
    pub signing: SigningCounters,
    /// Datagrams dropped on arrival because [`INBOUND_QUEUE`] was full.
    pub inbound_dropped: u64,
}

/// The sockets, the peers and the optional tlog.
pub struct Links {
    /// Send handles of the endpoint sockets (non-blocking).
    sockets: Vec<std::net::UdpSocket>,
    peers: Peers,
    rx: mpsc::Receiver<Datagram>,
    /// Datagrams the receiving tasks dropped on a full queue.
    inbound_dropped: std::sync::Arc<std::sync::atomic::AtomicU64>,
    sequence: u8,
    header: (u8, u8),
    tlog: Option<Tlog>,
    stats: LinkStats,
    signing: Signing,
}

impl Links {
    /// Binds every endpoint and starts receiving; messages go out as `system_id`/`component_id`.
    pub async fn open(
        specs: &[EndpointSpec],
        system_id: u8,
        component_id: u8,
        tlog: Option<Tlog>,
    ) -> io::Result<Self> {
        let (tx, rx) = mpsc::channel(INBOUND_QUEUE);
        let inbound_dropped = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
        let mut sockets = Vec::new();
        let mut peers = Peers::default();
        let now = Instant::now();
        for (i, spec) in specs.iter().enumerate() {
            let socket = match *spec {
                EndpointSpec::Listen(addr) => std::net::UdpSocket::bind(addr).map_err(|e| {
                    io::Error::new(e.kind(), format!("cannot listen on udp:{addr}: {e}"))
                })?,
                EndpointSpec::Out(addr) => {
                    let local: SocketAddr = if addr.is_ipv4() {
                        if addr.ip().is_loopback() {
                            ([127, 0, 0, 1], 0).into()
                        } else {
                            ([0, 0, 0, 0], 0).into()
                        }
                    } else {
                        (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
                    };
                    peers.add_fixed(i, addr, now);
                    std::net::UdpSocket::bind(local)?
                }
            };
            // Sends go through a non-blocking std handle of the same socket: immediate, with
            // no readiness to wait for (tokio's try_send_to refuses until it has polled the
            // socket); receives through tokio.
            socket.set_nonblocking(true)?;
            sockets.push(socket.try_clone()?);
            let socket = UdpSocket::from_std(socket)?;
            let tx = tx.clone();
            let dropped = inbound_dropped.clone();
            tokio::spawn(async move {
                let mut buf = vec![0u8; 65_536];
                loop {
                    match socket.recv_from(&mut buf).await {
                        Ok((n, peer)) => {
                            let d = Datagram {
                                socket: i,
                                peer,
                                bytes: buf[..n].to_vec(),
                                at: Instant::now(),
                            };
                            match tx.try_send(d) {
                                Ok(()) => {}
                                Err(mpsc::error::TrySendError::Full(_)) => {
                                    dropped.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                                }
                                Err(mpsc::error::TrySendError::Closed(_)) => break,
                            }
                        }
                        // ICMP errors from a vanished peer surface here on some systems.
                        Err(_) => tokio::task::yield_now().await,
                    }
                }
            });
        }
        Ok(Self {
            sockets,
            peers,
            rx,
            inbound_dropped,
            sequence: 0,
            header: (system_id, component_id),
            tlog,
            stats: LinkStats::default(),
            signing: Signing::default(),
        })
    }

    /// Signs and checks frames with `signing` (by default signing is off).
    pub fn with_signing(mut self, signing: Signing) -> Self {
        self.signing = signing;
        self
    }

    /// The local address of each endpoint's socket, in the order given.
    pub fn local_addrs(&self) -> Vec<SocketAddr> {
        self.sockets
            .iter()
            .filter_map(|s| s.local_addr().ok())
            .collect()
    }

    /// The next received datagram (`None` once every socket task has ended).
    pub async fn recv(&mut self) -> Option<Datagram> {
        self.rx.recv().await
    }

    /// Counters so far.
    pub fn stats(&self) -> LinkStats {
        LinkStats {
            signing: self.signing.counters(),
            inbound_dropped: self
                .inbound_dropped
                .load(std::sync::atomic::Ordering::Relaxed),
            ..self.stats
        }
    }

    /// Whether frames are signed and checked (a key is set).
    pub fn signing_on(&self) -> bool {
        self.signing.is_on()
    }

    /// The messages of one datagram with their senders; frames that do not decode (bad CRC,
    /// unknown id) are skipped, our own frames (looped back) ignored, frames the signing
    /// layer drops counted and logged. Notes the peer, on a link that requires signing only
    /// when a frame was accepted.
    pub fn decode(&mut self, d: &Datagram) -> Vec<(Address, MavMessage)> {
        let wall = timestamp_of(SystemTime::now());
        let required = self.signing.requires_signature(d.socket);
        let tlog = &mut self.tlog;
        let decoded = inbound::decode(
            &d.bytes,
            d.socket,
            self.header,
            &mut self.signing,
            wall,
            |frame| {
                if let Some(log) = tlog {
                    let _ = log.frame(frame);
                }
            },
        );
        self.stats.frames_in += decoded.frames;
        for SigningChange {
            setup,
            from: (system, component, link),
        } in decoded.signing_changes
        {
            let what = match setup {
                Setup::Disabled => "signing turned off",
                _ => "new signing key",
            };
            eprintln!("signing: {what} by SETUP_SIGNING from {system}/{component} on link {link}");
            if let Err(e) = self.signing.save(d.at) {
                eprintln!("signing: cannot save the signing state: {e}");
            }
        }
        if decoded.sender.is_some() || !required {
            self.peers.heard(d.socket, d.peer, decoded.sender, d.at);
        }
        for line in self.signing.log_lines(d.at) {
            eprintln!("{line}");
        }
        decoded.messages
    }

    /// Sends every message (MAVLink 2) to its destination's peers, logging each frame once.
    /// With signing on, the frame is signed once per endpoint it goes out on (link id = the
    /// endpoint's index).
    pub fn send(&mut self, out: &[Outgoing]) {
        let wall = timestamp_of(SystemTime::now());
        for o in out {
            let header = MavHeader {
                system_id: u32::from(self.header.0),
                component_id: self.header.1,
                sequence: self.sequence,
            };
            self.sequence = self.sequence.wrapping_add(1);
            self.stats.frames_out += 1;
            let targets = self.peers.targets(o.destination);
            if !self.signing.is_on() {
                let mut frame = MAVLinkV2MessageRaw::new();
                frame.serialize_message(header, &o.message);
                self.transmit(frame.raw_bytes(), &targets);
                continue;
            }
            let mut sockets: Vec<usize> = targets.iter().map(|&(socket, _)| socket).collect();
            sockets.sort_unstable();
            sockets.dedup();
            for socket in sockets {
                let mut frame = MAVLinkV2MessageRaw::new();
                frame.serialize_message_for_signing(header, &o.message);
                let link_id = u8::try_from(socket).unwrap_or(u8::MAX);
                self.signing.sign(&mut frame, link_id, wall);
                let on_socket: Vec<_> = targets.iter().filter(|t| t.0 == socket).copied().collect();
                self.transmit(frame.raw_bytes(), &on_socket);
            }
        }
    }

    /// Logs one frame and sends it to `targets`.
    fn transmit(&mut self, frame: &[u8], targets: &[(usize, SocketAddr)]) {
        if let Some(log) = &mut self.tlog {
            let _ = log.frame(frame);
        }
        for &(socket, addr) in targets {
            if self.sockets[socket].send_to(frame, addr).is_err() {
                self.stats.send_failures += 1;
            }
        }
    }

    /// Forgets silent peers, flushes the tlog, logs the signing layer's drops and saves its
    /// state when due (a failed save is reported and retried later: the run goes on).
    pub fn housekeeping(&mut self, now: Instant) -> io::Result<()> {
        self.peers.expire(now);
        for line in self.signing.log_lines(now) {
            eprintln!("{line}");
        }
        if self.signing.save_due(now)
            && let Err(e) = self.signing.save(now)
        {
            eprintln!("signing: cannot save the signing state: {e}");
        }
        match &mut self.tlog {
            Some(log) => log.flush(),
            None => Ok(()),
        }
    }

    /// The end of a run: housekeeping, then the signing state saved if it changed.
    pub fn finish(&mut self, now: Instant) -> io::Result<()> {
        self.housekeeping(now)?;
        if self.signing.unsaved() {
            self.signing.save(now)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dialect::{HEARTBEAT_DATA, SYSTEM_TIME_DATA};
    use crate::signing::Verdict;
    use mavlink::{MAVLinkMessageRaw, MavlinkReader};

    use crate::testing::GCS as GCS1;
    const GCS2: Address = Address {
        system_id: 254,
        component_id: 1,
    };

    #[test]
    fn parses_udp_endpoints_and_refuses_others() {
        assert_eq!(
            parse_udp("udp:127.0.0.1:14550").unwrap(),
            "127.0.0.1:14550".parse().unwrap()
        );
        assert_eq!(
            parse_udp("tcp:127.0.0.1:5760").unwrap_err().to_string(),
            "\"tcp:127.0.0.1:5760\": expected udp:HOST:PORT"
        );
        assert!(parse_udp("udp:127.0.0.1").is_err());
    }

    #[test]
    fn replies_go_to_the_requesters_peers_and_broadcasts_to_all() {
        let now = Instant::now();
        let mut peers = Peers::default();
        let out: SocketAddr = "127.0.0.1:14550".parse().unwrap();
        let a: SocketAddr = "127.0.0.1:40001".parse().unwrap();
        let b: SocketAddr = "127.0.0.1:40002".parse().unwrap();
        peers.add_fixed(0, out, now);
        peers.heard(1, a, Some(GCS1), now);
        peers.heard(1, b, Some(GCS2), now);
        assert_eq!(peers.targets(Destination::Broadcast).len(), 3);
        assert_eq!(peers.targets(Destination::To(GCS1)), vec![(1, a)]);
        assert_eq!(
            peers.targets(Destination::To(Address {
                system_id: 254,
                component_id: 0
            })),
            vec![(1, b)]
        );
        // an unknown requester: everybody
        let unknown = Address {
            system_id: 9,
            component_id: 9,
        };
        assert_eq!(peers.targets(Destination::To(unknown)).len(), 3);
        // silence expires learned peers only
        peers.heard(1, a, Some(GCS1), now + PEER_EXPIRY);
        peers.expire(now + PEER_EXPIRY + Duration::from_secs(1));
        assert_eq!(
            peers.targets(Destination::Broadcast),
            vec![(0, out), (1, a)]
        );
    }

    /// The links of one unsigned `--listen` endpoint on a free loopback port, and its address.
    async fn one_loopback_link() -> (Links, SocketAddr) {
        let links = Links::open(
            &[EndpointSpec::Listen("127.0.0.1:0".parse().unwrap())],
            1,
            1,
            None,
        )
        .await
        .unwrap();
        let addr = links.local_addrs()[0];
        (links, addr)
    }

    #[tokio::test]
    async fn round_trip_over_loopback_v1_in_v2_out() {
        let (mut links, vehicle_addr) = one_loopback_link().await;
        let gcs = UdpSocket::bind("127.0.0.1:0").await.unwrap();
        // a MAVLink 1 heartbeat and a MAVLink 2 system time in one datagram
        let mut bytes = Vec::new();
        let header = crate::testing::gcs_header(0);
        mavlink::write_v1_msg(
            &mut bytes,
            header,
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA::DEFAULT),
        )
        .unwrap();
        mavlink::write_v2_msg(
            &mut bytes,
            header,
            &MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA::DEFAULT),
        )
        .unwrap();
        gcs.send_to(&bytes, vehicle_addr).await.unwrap();
        let d = links.recv().await.unwrap();
        let msgs = links.decode(&d);
        assert_eq!(msgs.len(), 2);
        assert_eq!(msgs[0].0, GCS1);
        assert!(matches!(msgs[0].1, MavMessage::HEARTBEAT(_)));
        assert!(matches!(msgs[1].1, MavMessage::SYSTEM_TIME(_)));
        // the reply reaches the GCS as MAVLink 2 from 1/1
        links.send(&[Outgoing {
            destination: Destination::To(GCS1),
            message: MavMessage::HEARTBEAT(HEARTBEAT_DATA::DEFAULT),
        }]);
        let mut buf = [0u8; 300];
        let (n, _) = gcs.recv_from(&mut buf).await.unwrap();
        assert_eq!(buf[0], 0xFD, "MAVLink 2");
        let (h, msg) = MavlinkReader::new(&buf[..n])
            .read_any_message::<MavMessage>()
            .unwrap();
        assert_eq!((h.system_id, h.component_id), (1, 1));
        assert!(matches!(msg, MavMessage::HEARTBEAT(_)));
        assert_eq!(links.stats().frames_in, 2);
        assert_eq!(links.stats().frames_out, 1);
    }

    #[tokio::test]
    async fn signed_links_drop_unsigned_frames_and_sign_what_they_send() {
        use crate::dialect::SETUP_SIGNING_DATA;
        use crate::signing::{Key, LinkConfig, LinkPolicy};
        let key = Key::from_passphrase("endpoint test");
        let mut signing = Signing::new(vec![
            LinkConfig::default(),
            LinkConfig {
                policy: LinkPolicy::AllowUnsigned,
                trusted: true,
            },
        ]);
        signing.override_key(key.clone());
        let any: SocketAddr = "127.0.0.1:0".parse().unwrap();
        let mut links = Links::open(
            &[EndpointSpec::Listen(any), EndpointSpec::Listen(any)],
            1,
            1,
            None,
        )
        .await
        .unwrap()
        .with_signing(signing);
        let (required, lenient) = (links.local_addrs()[0], links.local_addrs()[1]);
        let gcs = UdpSocket::bind("127.0.0.1:0").await.unwrap();
        let header = crate::testing::gcs_header(0);
        let heartbeat = MavMessage::HEARTBEAT(HEARTBEAT_DATA::DEFAULT);
        let mut unsigned = Vec::new();
        mavlink::write_v2_msg(&mut unsigned, header, &heartbeat).unwrap();
        // unsigned on the required link: nothing, and no peer learned
        gcs.send_to(&unsigned, required).await.unwrap();
        let d = links.recv().await.unwrap();
        assert!(links.decode(&d).is_empty());
        assert!(links.peers.is_empty());
        // unsigned on the allow-unsigned link: delivered; its SETUP_SIGNING is not trusted
        let setup = MavMessage::SETUP_SIGNING(SETUP_SIGNING_DATA {
            initial_timestamp: 0,
            target_system: 1,
            target_component: 1,
            secret_key: [0; 32],
        });
        let mut bytes = unsigned.clone();
        mavlink::write_v2_msg(&mut bytes, header, &setup).unwrap();
        gcs.send_to(&bytes, lenient).await.unwrap();
        let d = links.recv().await.unwrap();
        let msgs = links.decode(&d);
        assert_eq!(
            msgs.len(),
            1,
            "the heartbeat only: SETUP_SIGNING stays here"
        );
        assert!(
            links.signing_on(),
            "an untrusted SETUP_SIGNING changes nothing"
        );
        // signed with the key on the required link: delivered, the peer learned
        let mut gcs_signing = Signing::new(vec![]);
        gcs_signing.override_key(key.clone());
        let mut frame = MAVLinkV2MessageRaw::new();
        frame.serialize_message_for_signing(header, &heartbeat);
        gcs_signing.sign(&mut frame, 0, timestamp_of(SystemTime::now()));
        gcs.send_to(frame.raw_bytes(), required).await.unwrap();
        let d = links.recv().await.unwrap();
        assert_eq!(links.decode(&d).len(), 1);
        // the same bytes again: a replay
        gcs.send_to(frame.raw_bytes(), required).await.unwrap();
        let d = links.recv().await.unwrap();
        assert!(links.decode(&d).is_empty());
        let c = links.stats().signing;
        assert_eq!(
            (c.accepted_signed, c.unsigned_allowed, c.unsigned_dropped),
            (1, 2, 1)
        );
        assert_eq!((c.replayed_dropped, c.setup_refused), (1, 1));
        // what goes out is signed with the key, link id = the endpoint's index
        links.send(&[Outgoing {
            destination: Destination::To(GCS1),
            message: heartbeat,
        }]);
        let mut checker = Signing::new(vec![]);
        checker.override_key(key);
        let mut link_ids = Vec::new();
        for _ in 0..2 {
            let mut buf = [0u8; 300];
            let (n, _) = gcs.recv_from(&mut buf).await.unwrap();
            let raw = MavlinkReader::new(&buf[..n])
                .read_any_raw_message::<MavMessage>()
                .unwrap();
            let wall = timestamp_of(SystemTime::now());
            assert_eq!(
                checker.verify(0, &raw, wall),
                Verdict::Accept { trusted: true }
            );
            let MAVLinkMessageRaw::V2(v2) = raw else {
                panic!("MAVLink 2")
            };
            link_ids.push(v2.signature_link_id());
        }
        link_ids.sort_unstable();
        assert_eq!(link_ids, vec![0, 1], "one frame per endpoint");
    }

    #[tokio::test]
    async fn a_flood_fills_the_bounded_inbound_queue_and_the_excess_is_counted() {
        let (mut links, vehicle_addr) = one_loopback_link().await;
        let flooder = UdpSocket::bind("127.0.0.1:0").await.unwrap();
        let sent = 3 * INBOUND_QUEUE;
        for _ in 0..sent {
            flooder.send_to(&[0xfd, 0, 0], vehicle_addr).await.unwrap();
            // Let the receiving task run; nothing drains the queue meanwhile.
            tokio::task::yield_now().await;
        }
        tokio::time::sleep(std::time::Duration::from_millis(200)).await;
        let mut queued = 0;
        while let Ok(d) = links.rx.try_recv() {
            assert_eq!(d.bytes, [0xfd, 0, 0]);
            queued += 1;
        }
        let dropped = links.stats().inbound_dropped as usize;
        assert_eq!(queued, INBOUND_QUEUE, "the queue holds its bound");
        assert!(
            dropped > 0 && queued + dropped <= sent,
            "{queued} + {dropped} of {sent}"
        );
    }
}
