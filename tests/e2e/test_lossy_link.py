"""End-to-end over hostile links: mission upload and download through a loopback proxy that
drops, duplicates and reorders datagrams; a ground station that vanishes mid-upload; a peer
flooding the vehicle while another keeps its telemetry and the simulation keeps its pace."""

import random
import socket
import threading
import time

import pytest

from conftest import SPEEDUP, mavlink, mavutil

from test_mission import home_of, small_mission

import fly_profile

#: Datagram fates of the proxy, per direction.
LOSS, DUPLICATE, REORDER = 0.30, 0.10, 0.10


class LossyProxy:
    """Forwards UDP between one ground station and the vehicle, dropping, duplicating and
    reordering datagrams with seeded probabilities (both directions)."""

    def __init__(self, vehicle_port, seed):
        self.rng = random.Random(seed)
        self.vehicle = ("127.0.0.1", vehicle_port)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        for s in (self.front, self.back):
            s.settimeout(0.05)
        self.port = self.front.getsockname()[1]
        self.gcs = None
        self.held = {"up": None, "down": None}
        self.counts = {"forwarded": 0, "dropped": 0, "duplicated": 0, "reordered": 0}
        self.lock = threading.Lock()
        self.running = True
        self.threads = [threading.Thread(target=self._pump, args=(d,), daemon=True)
                        for d in ("up", "down")]
        for t in self.threads:
            t.start()

    def _send(self, direction, data):
        if direction == "up":
            self.back.sendto(data, self.vehicle)
        elif self.gcs is not None:
            self.front.sendto(data, self.gcs)

    def _pump(self, direction):
        sock = self.front if direction == "up" else self.back
        while self.running:
            try:
                data, addr = sock.recvfrom(65536)
            except socket.timeout:
                with self.lock:
                    held, self.held[direction] = self.held[direction], None
                if held is not None:
                    self._send(direction, held)
                continue
            except OSError:
                return
            if direction == "up":
                self.gcs = addr
            with self.lock:
                r = self.rng.random()
                if r < LOSS:
                    self.counts["dropped"] += 1
                    continue
                copies = 2 if self.rng.random() < DUPLICATE else 1
                reorder = self.rng.random() < REORDER
                self.counts["forwarded"] += 1
                self.counts["duplicated"] += copies - 1
                held, self.held[direction] = self.held[direction], None
                if reorder and held is None:
                    # Hold this one back: it goes out after the next datagram.
                    self.counts["reordered"] += 1
                    self.held[direction] = data
                    continue
            for _ in range(copies):
                self._send(direction, data)
            if held is not None:
                self._send(direction, held)

    def close(self):
        self.running = False
        for t in self.threads:
            t.join(timeout=2)
        self.front.close()
        self.back.close()


def connect_via(port):
    conn = fly_profile.connect(f"udpout:127.0.0.1:{port}", 30.0)
    assert conn is not None, "no heartbeat through the proxy"
    return conn


#: Seconds of silence from the vehicle mid-upload after which the ground station starts again.
RESTART_AFTER_S = 5.0


def robust_upload(conn, items, stall_s=20.0):
    """A ground station's side of an upload on a lossy link: MISSION_COUNT is repeated until
    the first request comes, and the last item until the MISSION_ACK comes (the vehicle drives
    the rest with its own retries); when the vehicle falls silent mid-transfer (it gave up
    after its own retries) the upload starts again. Gives up only after `stall_s` seconds
    without a new item requested, so that a busy machine slows it down without failing it.
    Returns the ACK's result."""
    ts, tc = conn.target_system, conn.target_component

    def send_count():
        conn.mav.mission_count_send(ts, tc, len(items), mavlink.MAV_MISSION_TYPE_MISSION)

    send_count()
    requested = False
    last_sent = None
    furthest = -1
    last_activity = last_heard = time.monotonic()
    deadline = time.monotonic() + stall_s
    while time.monotonic() < deadline:
        m = conn.recv_match(type=["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"],
                            blocking=True, timeout=0.3)
        now = time.monotonic()
        if m is None:
            if requested and now - last_heard > RESTART_AFTER_S:
                requested = False  # the vehicle gave up: start again from the count
            if now - last_activity > 1.0:
                last_activity = now
                if not requested:
                    send_count()
                elif last_sent == len(items) - 1:
                    send_item(conn, items, last_sent)
            continue
        last_activity = last_heard = now
        if m.get_type() == "MISSION_ACK":
            if last_sent == len(items) - 1 or not requested:
                return m.type
            continue  # a stale ACK of an earlier attempt
        requested = True
        if m.seq < len(items):
            send_item(conn, items, m.seq)
            last_sent = m.seq
            if m.seq > furthest:
                furthest = m.seq
                deadline = now + stall_s
    return None


def send_item(conn, items, seq):
    s, frame, command, p, x, y, z = items[seq]
    conn.mav.mission_item_int_send(conn.target_system, conn.target_component, s, frame, command,
                                   0, 1, p[0], p[1], p[2], p[3], x, y, z,
                                   mavlink.MAV_MISSION_TYPE_MISSION)


def robust_download(conn, stall_s=20.0):
    """The stored mission over a lossy link: every request repeated until its answer comes,
    duplicates and strays ignored; gives up after `stall_s` seconds without a new item."""
    ts, tc = conn.target_system, conn.target_component
    deadline = time.monotonic() + stall_s
    count = None
    while count is None and time.monotonic() < deadline:
        conn.mav.mission_request_list_send(ts, tc, mavlink.MAV_MISSION_TYPE_MISSION)
        count = conn.recv_match(type="MISSION_COUNT", blocking=True, timeout=0.5)
    assert count is not None, "no MISSION_COUNT"
    items = []
    for seq in range(count.count):
        got = None
        while got is None and time.monotonic() < deadline:
            conn.mav.mission_request_int_send(ts, tc, seq, mavlink.MAV_MISSION_TYPE_MISSION)
            t_end = time.monotonic() + 0.5
            while time.monotonic() < t_end:
                m = conn.recv_match(type="MISSION_ITEM_INT", blocking=True, timeout=0.1)
                if m is not None and m.seq == seq:
                    got = m
                    break
        assert got is not None, f"item {seq} never arrived"
        items.append(got)
        deadline = time.monotonic() + stall_s
    conn.mav.mission_ack_send(ts, tc, mavlink.MAV_MISSION_ACCEPTED,
                              mavlink.MAV_MISSION_TYPE_MISSION)
    return items


def longer_mission(home):
    """Home, take-off, ten waypoints on a square, land: 13 items."""
    lat, lon, alt = home
    items = small_mission(home)[:2]
    for k in range(10):
        north, east = 100.0 * (k % 4), 80.0 * (k // 4)
        p = fly_profile.offset(lat, lon, north, east)
        items.append(fly_profile.item(len(items), mavlink.MAV_CMD_NAV_WAYPOINT,
                                      lat=p[0], lon=p[1], alt=20 + k))
    items.append(fly_profile.item(len(items), mavlink.MAV_CMD_NAV_LAND, lat=lat, lon=lon, alt=0))
    return items


def test_upload_and_download_complete_through_loss_duplication_and_reordering(sitl, gcs):
    home = home_of(gcs)
    items = longer_mission(home)
    for seed in (1, 2):
        proxy = LossyProxy(sitl.port, seed)
        try:
            conn = connect_via(proxy.port)
            assert robust_upload(conn, items) == mavlink.MAV_MISSION_ACCEPTED
            back = robust_download(conn)
            conn.close()
        finally:
            proxy.close()
        assert len(back) == len(items)
        for sent, got in zip(items[1:], back[1:]):
            assert got.command == sent[2]
            assert abs(got.x - sent[4]) <= 1 and abs(got.y - sent[5]) <= 1
            assert abs(got.z - sent[6]) < 1e-3
        c = proxy.counts
        assert c["dropped"] > 0 and c["duplicated"] > 0 and c["reordered"] > 0, c
        print(f"seed {seed}: {c}")


def test_a_ground_station_vanishing_mid_upload_leaves_the_mission_untouched(gcs):
    home = home_of(gcs)
    items = small_mission(home)
    assert fly_profile.upload(gcs.conn, items) == mavlink.MAV_MISSION_ACCEPTED
    # A new, longer upload: answer the first two requests, then go silent.
    new = longer_mission(home)
    ts, tc = gcs.conn.target_system, gcs.conn.target_component
    gcs.conn.mav.mission_count_send(ts, tc, len(new), mavlink.MAV_MISSION_TYPE_MISSION)
    answered = 0
    while answered < 2:
        m = gcs.conn.recv_match(type=["MISSION_REQUEST", "MISSION_REQUEST_INT"], blocking=True,
                                timeout=5)
        assert m is not None
        send_item(gcs.conn, new, m.seq)
        answered += 1
    # The vehicle gives up (6 s without a new item) and says so.
    ack = gcs.recv("MISSION_ACK", 10)
    assert ack is not None and ack.type != mavlink.MAV_MISSION_ACCEPTED
    back = fly_profile.download(gcs.conn)
    assert back is not None and len(back) == len(items)


def rate_and_pace(gcs, seconds):
    """ATTITUDE messages per second at this GCS and simulated seconds per wall second."""
    first = gcs.recv("ATTITUDE", 5)
    assert first is not None
    n = 0
    last = first
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        m = gcs.recv("ATTITUDE", 1)
        if m is not None:
            n += 1
            last = m
    wall = time.monotonic() - t0
    return n / wall, (last.time_boot_ms - first.time_boot_ms) * 1e-3 / wall


# Compares the vehicle's pace under a flood with its quiet pace: a vehicle of another test
# running beside it would take the cores the flood needs and fail it for no fault of its own.
@pytest.mark.alone
def test_a_flooding_peer_starves_neither_the_physics_nor_other_peers(sitl, gcs):
    quiet_rate, quiet_pace = rate_and_pace(gcs, 3.0)
    stop = threading.Event()
    sent = [0]

    def flood():
        conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{sitl.port}", source_system=200,
                                          source_component=190, dialect="ardupilotmega")
        while not stop.is_set():
            for _ in range(200):
                conn.mav.param_request_read_send(sitl.system_id, 1, b"SPEED_MAX", -1)
                sent[0] += 1
        conn.close()

    flooder = threading.Thread(target=flood, daemon=True)
    flooder.start()
    try:
        time.sleep(0.5)
        flood_rate, flood_pace = rate_and_pace(gcs, 4.0)
    finally:
        stop.set()
        flooder.join(timeout=5)
    print(f"quiet: {quiet_rate:.1f}/s, pace {quiet_pace:.1f}; flood of {sent[0]} frames: "
          f"{flood_rate:.1f}/s, pace {flood_pace:.1f} (speed-up {SPEEDUP})")
    assert sent[0] > 10_000, "the flood was too weak to mean anything"
    assert flood_rate > 0.5 * quiet_rate
    assert flood_pace > 0.5 * quiet_pace
