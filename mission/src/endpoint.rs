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

use crate::link::{Address, Destination, Outgoing};
use crate::tlog::Tlog;
use mavlink::dialects::common::MavMessage;
use mavlink::{MAVLinkMessageRaw, MavHeader, MavlinkReader, Message};
use std::collections::HashSet;
use std::io;
use std::net::{SocketAddr, ToSocketAddrs};
use std::time::{Duration, Instant};
use tokio::net::UdpSocket;
use tokio::sync::mpsc;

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

/// Parses `udp:HOST:PORT` (the only transport).
pub fn parse_udp(text: &str) -> Result<SocketAddr, String> {
    let rest = text
        .strip_prefix("udp:")
        .ok_or_else(|| format!("{text:?}: expected udp:HOST:PORT"))?;
    rest.to_socket_addrs()
        .map_err(|e| format!("{text:?}: {e}"))?
        .next()
        .ok_or_else(|| format!("{text:?}: no address"))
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
}

/// The sockets, the peers and the optional tlog.
pub struct Links {
    /// Send handles of the endpoint sockets (non-blocking).
    sockets: Vec<std::net::UdpSocket>,
    peers: Peers,
    rx: mpsc::UnboundedReceiver<Datagram>,
    sequence: u8,
    header: (u8, u8),
    tlog: Option<Tlog>,
    stats: LinkStats,
}

impl Links {
    /// Binds every endpoint and starts receiving; messages go out as `system_id`/`component_id`.
    pub async fn open(
        specs: &[EndpointSpec],
        system_id: u8,
        component_id: u8,
        tlog: Option<Tlog>,
    ) -> io::Result<Self> {
        let (tx, rx) = mpsc::unbounded_channel();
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
                            if tx.send(d).is_err() {
                                break;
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
            sequence: 0,
            header: (system_id, component_id),
            tlog,
            stats: LinkStats::default(),
        })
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
        self.stats
    }

    /// The messages of one datagram with their senders; frames that do not decode (bad CRC,
    /// unknown id) are skipped, our own frames (looped back) ignored. Notes the peer.
    pub fn decode(&mut self, d: &Datagram) -> Vec<(Address, MavMessage)> {
        let mut messages = Vec::new();
        let mut reader = MavlinkReader::new(&d.bytes[..]);
        let mut sender = None;
        while let Ok(raw) = reader.read_any_raw_message::<MavMessage>() {
            if let Some(log) = &mut self.tlog {
                let _ = log.frame(raw_bytes(&raw));
            }
            self.stats.frames_in += 1;
            let from = Address {
                system_id: raw.system_id() as u8,
                component_id: raw.component_id(),
            };
            if (from.system_id, from.component_id) == self.header {
                continue;
            }
            sender = Some(from);
            if let Ok(msg) = MavMessage::parse(raw.version(), raw.message_id(), raw.payload()) {
                messages.push((from, msg));
            }
        }
        self.peers.heard(d.socket, d.peer, sender, d.at);
        messages
    }

    /// Sends every message (MAVLink 2) to its destination's peers, logging each frame once.
    pub fn send(&mut self, out: &[Outgoing]) {
        for o in out {
            let header = MavHeader {
                system_id: u32::from(self.header.0),
                component_id: self.header.1,
                sequence: self.sequence,
            };
            self.sequence = self.sequence.wrapping_add(1);
            let mut frame = Vec::with_capacity(280);
            if mavlink::write_v2_msg(&mut frame, header, &o.message).is_err() {
                self.stats.send_failures += 1;
                continue;
            }
            if let Some(log) = &mut self.tlog {
                let _ = log.frame(&frame);
            }
            self.stats.frames_out += 1;
            for (socket, addr) in self.peers.targets(o.destination) {
                if self.sockets[socket].send_to(&frame, addr).is_err() {
                    self.stats.send_failures += 1;
                }
            }
        }
    }

    /// Forgets silent peers and flushes the tlog.
    pub fn housekeeping(&mut self, now: Instant) -> io::Result<()> {
        self.peers.expire(now);
        match &mut self.tlog {
            Some(log) => log.flush(),
            None => Ok(()),
        }
    }
}

fn raw_bytes(raw: &MAVLinkMessageRaw) -> &[u8] {
    match raw {
        MAVLinkMessageRaw::V1(m) => m.raw_bytes(),
        MAVLinkMessageRaw::V2(m) => m.raw_bytes(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{HEARTBEAT_DATA, SYSTEM_TIME_DATA};

    const GCS1: Address = Address {
        system_id: 255,
        component_id: 190,
    };
    const GCS2: Address = Address {
        system_id: 254,
        component_id: 1,
    };

    #[test]
    fn parses_udp_endpoints_and_refuses_others() {
        assert_eq!(
            parse_udp("udp:127.0.0.1:14550"),
            Ok("127.0.0.1:14550".parse().unwrap())
        );
        assert!(parse_udp("tcp:127.0.0.1:5760").is_err());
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

    #[tokio::test]
    async fn round_trip_over_loopback_v1_in_v2_out() {
        let mut links = Links::open(
            &[EndpointSpec::Listen("127.0.0.1:0".parse().unwrap())],
            1,
            1,
            None,
        )
        .await
        .unwrap();
        let vehicle_addr = links.local_addrs()[0];
        let gcs = UdpSocket::bind("127.0.0.1:0").await.unwrap();
        // a MAVLink 1 heartbeat and a MAVLink 2 system time in one datagram
        let mut bytes = Vec::new();
        let header = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 0,
        };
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
}
