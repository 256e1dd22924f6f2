#!/usr/bin/env python3
"""Link benchmark of the MAVLink vehicle: COMMAND_ACK round trip on loopback (p50, p99) and
telemetry to 8 peers at 50 Hz with the loss counted, plus the vehicle's resident memory.

Starts the binary itself (`--bin`, default target/release/compound-sitl) on a free port with a
scratch state directory, and prints one JSON object.

    tools/mav_bench.py --bin target/release/compound-sitl
"""

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Peer:
    """A raw UDP ground station: encodes with pymavlink, decodes every datagram."""

    def __init__(self, vehicle, sysid):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.5)
        self.vehicle = vehicle
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=190)
        self.mav.robust_parsing = True

    def send(self, msg):
        self.sock.sendto(msg.pack(self.mav), self.vehicle)

    def heartbeat(self):
        self.send(mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS,
                                                    mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))

    def messages(self, timeout):
        """Decoded messages of the next datagram ([] on timeout)."""
        self.sock.settimeout(timeout)
        try:
            data, _ = self.sock.recvfrom(65536)
        except (socket.timeout, BlockingIOError):
            return []
        return self.mav.parse_buffer(data) or []


def ack_round_trip(peer, target, n):
    """Round-trip times (ms) of n SET_MESSAGE_INTERVAL(HEARTBEAT, 1 s) commands."""
    times = []
    for _ in range(n):
        cmd = mavlink.MAVLink_command_long_message(
            target, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, 0, 1e6, 0, 0, 0, 0, 0)
        t0 = time.perf_counter()
        peer.send(cmd)
        while True:
            msgs = peer.messages(2.0)
            if any(m.get_type() == "COMMAND_ACK" for m in msgs):
                times.append((time.perf_counter() - t0) * 1e3)
                break
            if time.perf_counter() - t0 > 2.0:
                break
    return times


def percentile(values, p):
    s = sorted(values)
    return s[min(len(s) - 1, int(round(p / 100.0 * (len(s) - 1))))] if s else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default=str(REPO / "target" / "release" / "compound-sitl"))
    ap.add_argument("--commands", type=int, default=1000)
    ap.add_argument("--peers", type=int, default=8)
    ap.add_argument("--rate-hz", type=float, default=50.0)
    ap.add_argument("--seconds", type=float, default=10.0)
    args = ap.parse_args()

    port = free_port()
    state = tempfile.mkdtemp(prefix="mav-bench-")
    proc = subprocess.Popen([args.bin, "sitl", "--instance", "40", "--listen",
                             f"udp:127.0.0.1:{port}", "--state-dir", state, "--no-tlog",
                             "--speedup", "1"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        vehicle = ("127.0.0.1", port)
        peers = [Peer(vehicle, 200 + i) for i in range(args.peers)]
        target = None
        deadline = time.monotonic() + 30
        while target is None and time.monotonic() < deadline:
            peers[0].heartbeat()
            for m in peers[0].messages(0.5):
                if m.get_type() == "HEARTBEAT":
                    target = m.get_srcSystem()
        if target is None:
            sys.exit("no heartbeat from the vehicle")
        rtt = ack_round_trip(peers[0], target, args.commands)

        for p in peers:
            p.heartbeat()
        interval_us = 1e6 / args.rate_hz
        peers[0].send(mavlink.MAVLink_command_long_message(
            target, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
            mavlink.MAVLINK_MSG_ID_ATTITUDE, interval_us, 0, 0, 0, 0, 0))
        time.sleep(0.5)
        for p in peers:  # drain
            while p.messages(0.001):
                pass
        counts = [0] * len(peers)
        first = [None] * len(peers)
        last = [None] * len(peers)
        end = time.monotonic() + args.seconds
        last_hb = 0.0
        while time.monotonic() < end:
            if time.monotonic() - last_hb > 1.0:
                for p in peers:
                    p.heartbeat()
                last_hb = time.monotonic()
            for i, p in enumerate(peers):
                for m in p.messages(0.001):
                    if m.get_type() == "ATTITUDE":
                        counts[i] += 1
                        first[i] = m.time_boot_ms if first[i] is None else first[i]
                        last[i] = m.time_boot_ms
        # sent by the vehicle over the window, from its own time stamps (1× speed-up)
        sent = [round((l - f) * 1e-3 * args.rate_hz) + 1 if f is not None else 0
                for f, l in zip(first, last)]
        lost = sum(max(0, s - c) for s, c in zip(sent, counts))
        rss_kb = None
        try:
            for line in Path(f"/proc/{proc.pid}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    rss_kb = int(line.split()[1])
        except OSError:
            pass
        print(json.dumps({
            "command_ack_round_trip_ms": {"n": len(rtt), "p50": percentile(rtt, 50),
                                          "p99": percentile(rtt, 99), "max": max(rtt)},
            "telemetry": {"peers": len(peers), "rate_hz": args.rate_hz,
                          "seconds": args.seconds, "received_per_peer": counts,
                          "expected_per_peer": sent, "lost": lost},
            "vehicle_rss_kib": rss_kb,
        }, indent=2))
    finally:
        proc.terminate()
        proc.wait(timeout=10)


if __name__ == "__main__":
    main()
