"""End-to-end: MAVLink 2 signing of the real binary's links with pymavlink — a signing ground
station is served and what it gets verifies; unsigned, wrong-key and replayed frames are not
acted on; an allow-unsigned link serves an unsigned client; SETUP_SIGNING only from a trusted
link; replays from before a restart stay refused."""

import hashlib
import os
import socket
import stat
import time

import conftest
from conftest import Sitl, free_udp_port, mavlink

PASSPHRASE = "compound-sitl e2e signing"
KEY = hashlib.sha256(PASSPHRASE.encode("utf-8")).digest()  # as MAVProxy derives it
WRONG_KEY = hashlib.sha256(b"not the passphrase").digest()
EPOCH_UNIX_S = 1420070400
REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
PARAM = "CRUISE_SPEED"  # default 20 m/s, 1..68


def start_signed(tmp_path, *extra):
    """A vehicle signing with the passphrase."""
    s = Sitl(tmp_path / "state", conftest.next_instance(), ["--signing-passphrase", PASSPHRASE, *extra])
    return s.start()


def signature_verifies(msgbuf, key):
    """Whether a frame carries a valid signature of `key` (computed here with hashlib)."""
    frame = bytes(msgbuf)
    return frame[2] & 0x01 == 0x01 and hashlib.sha256(key + frame[:-6]).digest()[:6] == frame[-6:]


class RawGcs:
    """A bare UDP ground station: pymavlink's encoder only (signing with `key` if given), and
    every datagram that comes back, so that silence is observed whatever its signature."""

    def __init__(self, port, key=None):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.addr = ("127.0.0.1", port)
        self.mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        if key is not None:
            self.mav.signing.secret_key = key
            self.mav.signing.link_id = 7
            self.mav.signing.timestamp = int((time.time() - EPOCH_UNIX_S) * 100_000)
            self.mav.signing.sign_outgoing = True

    def send(self, msg):
        self.sock.sendto(msg.pack(self.mav), self.addr)

    def pester(self, system_id, seconds):
        """Sends a heartbeat, a PARAM_SET and an arm command every 0.2 s; returns how many
        datagrams came back."""
        received = 0
        deadline = time.monotonic() + seconds
        self.sock.settimeout(0.2)
        while time.monotonic() < deadline:
            self.send(self.mav.heartbeat_encode(mavlink.MAV_TYPE_GCS,
                                                mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0))
            self.send(self.mav.param_set_encode(system_id, 1, PARAM.encode(), 33.0, REAL32))
            self.send(self.mav.command_long_encode(
                system_id, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
            try:
                while True:
                    self.sock.recvfrom(4096)
                    received += 1
            except socket.timeout:
                pass
        return received

    def close(self):
        self.sock.close()


def param_value(gcs, name=PARAM):
    m = gcs.param_get(name)
    assert m is not None, f"no PARAM_VALUE for {name}"
    return m.param_value


def sent_and_captured(gcs, value, then):
    """A signed PARAM_SET of PARAM to `value`, sent once and seen acted on, then PARAM set to
    `then`; the first frame, to replay."""
    ts, tc = gcs.conn.target_system, gcs.conn.target_component
    frame = gcs.mav.param_set_encode(ts, tc, PARAM.encode(), value, REAL32).pack(gcs.mav)
    gcs.conn.write(frame)
    assert gcs.recv("PARAM_VALUE", 5, lambda m: m.param_value == value) is not None
    assert gcs.param_set(PARAM, then).param_value == then
    return frame


def stop_and_log(sitl):
    sitl.stop()
    return sitl.log.read_text()


def test_a_signing_gcs_is_served_and_its_replies_verify(tmp_path):
    sitl = start_signed(tmp_path)
    try:
        gcs = sitl.connect(signing_key=KEY)
        hb = gcs.recv("HEARTBEAT", 5, lambda m: m.get_srcComponent() == 1)
        assert hb is not None and hb.get_signed(), "a HEARTBEAT signed with the key"
        assert signature_verifies(hb.get_msgbuf(), KEY)
        assert not signature_verifies(hb.get_msgbuf(), WRONG_KEY)
        assert gcs.mav.signing.goodsig_count > 0 and gcs.mav.signing.badsig_count == 0
        v = gcs.param_set(PARAM, 23.0)
        assert v is not None and v.param_value == 23.0 and v.get_signed()
        assert gcs.command(mavlink.MAV_CMD_REQUEST_MESSAGE, 148) == mavlink.MAV_RESULT_ACCEPTED
        gcs.close()
    finally:
        log = stop_and_log(sitl)
    assert "signing on" in log
    assert "signed accepted" in log and "0 unsigned dropped" in log


def test_unsigned_and_wrong_key_gcs_get_nothing_and_change_nothing(tmp_path):
    sitl = start_signed(tmp_path)
    try:
        unsigned = RawGcs(sitl.port)
        forger = RawGcs(sitl.port, WRONG_KEY)
        assert unsigned.pester(sitl.system_id, 1.5) == 0, "answered an unsigned GCS"
        assert forger.pester(sitl.system_id, 1.5) == 0, "answered a GCS with the wrong key"
        unsigned.close()
        forger.close()
        gcs = sitl.connect(signing_key=KEY)
        assert param_value(gcs) == 20.0, "the parameter changed"
        hb = gcs.recv("HEARTBEAT", 5, lambda m: m.get_srcComponent() == 1)
        assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, "armed"
        gcs.close()
    finally:
        log = stop_and_log(sitl)
    assert "unsigned frame(s) dropped on a link that requires signing" in log
    assert "frame(s) with a bad signature dropped" in log
    assert " 0 unsigned dropped" not in log and " 0 bad signature dropped" not in log


def replay_is_not_acted_on(gcs, captured, replayed, current):
    """Sends the captured PARAM_SET (of `replayed`) again: no PARAM_VALUE of it comes back
    and the parameter keeps `current`."""
    gcs.conn.write(captured)
    assert gcs.recv("PARAM_VALUE", 1.5, lambda m: m.param_value == replayed) is None
    assert param_value(gcs) == current, "the replay was acted on"


def test_a_replayed_frame_is_not_acted_on_twice(tmp_path):
    sitl = start_signed(tmp_path)
    try:
        gcs = sitl.connect(signing_key=KEY)
        captured = sent_and_captured(gcs, 21.0, then=22.0)
        replay_is_not_acted_on(gcs, captured, 21.0, 22.0)
        gcs.close()
    finally:
        log = stop_and_log(sitl)
    assert "replayed or stale signed frame(s) dropped" in log


def test_an_allow_unsigned_link_serves_an_unsigned_gcs(tmp_path):
    lenient = free_udp_port()
    sitl = start_signed(tmp_path, "--listen", f"udp:127.0.0.1:{lenient}",
                        "--signing-allow-unsigned", f"udp:127.0.0.1:{lenient}")
    try:
        # the required link still refuses it
        unsigned = RawGcs(sitl.port)
        assert unsigned.pester(sitl.system_id, 1.0) == 0
        unsigned.close()
        gcs = sitl.connect(port=lenient)  # MAVSDK-like: cannot sign
        hb = gcs.first_heartbeat
        assert signature_verifies(hb.get_msgbuf(), KEY), "what it gets is signed all the same"
        assert gcs.param_set(PARAM, 24.0).param_value == 24.0
        assert gcs.command(mavlink.MAV_CMD_REQUEST_MESSAGE, 148) == mavlink.MAV_RESULT_ACCEPTED
        gcs.close()
    finally:
        log = stop_and_log(sitl)
    assert "unsigned allowed" in log and " 0 unsigned allowed" not in log


def test_setup_signing_only_from_a_trusted_link(tmp_path):
    # no key at the start; the fixture's port is trusted, the second one is not
    untrusted = free_udp_port()
    sitl = Sitl(tmp_path / "state", conftest.next_instance(), ["--listen", f"udp:127.0.0.1:{untrusted}"])
    sitl.extra += ["--signing-trusted", f"udp:127.0.0.1:{sitl.port}"]
    sitl.start()
    try:
        outsider = sitl.connect(port=untrusted)
        outsider.mav.setup_signing_send(sitl.system_id, 1, list(KEY), 0)
        time.sleep(0.5)
        assert outsider.param_set(PARAM, 25.0).param_value == 25.0, "signing went on"
        outsider.close()
        insider = sitl.connect()
        insider.mav.setup_signing_send(sitl.system_id, 1, list(KEY), 0)
        time.sleep(0.5)
        insider.close()
        # signing is on: the untrusted link (signing required) ignores unsigned frames now
        late = RawGcs(untrusted)
        assert late.pester(sitl.system_id, 1.0) == 0, "answered an unsigned GCS"
        late.close()
        gcs = sitl.connect(signing_key=KEY)
        assert param_value(gcs) == 25.0, "an unsigned PARAM_SET was applied"
        gcs.close()
    finally:
        log = stop_and_log(sitl)
    assert "new signing key by SETUP_SIGNING" in log
    assert "SETUP_SIGNING refused" in log
    stored = tmp_path / "state" / "signing.json"
    if os.name == "posix":
        assert stat.S_IMODE(stored.stat().st_mode) == 0o600
    assert KEY.hex() in stored.read_text()


def test_a_replay_from_before_a_restart_is_refused(tmp_path):
    sitl = start_signed(tmp_path)
    try:
        gcs = sitl.connect(signing_key=KEY)
        captured = sent_and_captured(gcs, 27.0, then=28.0)
        gcs.close()
    finally:
        sitl.stop()
    assert (tmp_path / "state" / "signing.json").exists()
    sitl.start()
    try:
        gcs = sitl.connect(signing_key=KEY)
        assert param_value(gcs) == 28.0
        replay_is_not_acted_on(gcs, captured, 27.0, 28.0)
        gcs.close()
    finally:
        log = stop_and_log(sitl)
    assert "replayed or stale signed frame(s) dropped" in log
