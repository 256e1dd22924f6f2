"""Fixtures of the end-to-end tests: start the real compound-sitl binary on free loopback
ports and a scratch state directory, and talk to it with pymavlink as a ground station.

The binary is $COMPOUND_SITL_BIN or target/debug/compound-sitl (`cargo test` builds it for the
integration tests).
"""

import os
import socket
import subprocess
import time
from pathlib import Path

os.environ["MAVLINK20"] = "1"  # before pymavlink is imported: speak MAVLink 2

import pytest
from pymavlink import mavutil

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("COMPOUND_SITL_BIN", REPO / "target" / "debug" / "compound-sitl"))

#: Simulation speed over wall time in the tests.
SPEEDUP = float(os.environ.get("E2E_SPEEDUP", "30"))

mavlink = mavutil.mavlink


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Sitl:
    """One running vehicle: its process, listen port and state directory; `env` adds to its
    environment (e.g. XDG_CACHE_HOME)."""

    def __init__(self, state_dir, instance, extra=(), env=None):
        self.state_dir = Path(state_dir)
        self.instance = instance
        self.port = free_udp_port()
        self.extra = list(extra)
        self.env = dict(env or {})
        self.proc = None
        self.log = self.state_dir / "stderr.log"

    def start(self):
        self.state_dir.mkdir(parents=True, exist_ok=True)
        args = [
            str(BIN), "sitl",
            "--instance", str(self.instance),
            "--listen", f"udp:127.0.0.1:{self.port}",
            "--state-dir", str(self.state_dir),
            *self.extra,
        ]
        if "--speedup" not in self.extra:
            args += ["--speedup", str(SPEEDUP)]
        if "--sysid" not in self.extra:
            # Instances keep system id 1 unless told (as sim_vehicle.py): the tests tell each
            # its own, 1 + instance.
            args += ["--auto-sysid"]
        self.proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=open(self.log, "ab"),
                                     env={**os.environ, **self.env})
        return self

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode if self.proc else None

    @property
    def system_id(self):
        return 1 + self.instance

    def stderr(self):
        return self.log.read_text(errors="replace") if self.log.exists() else ""

    def connect(self, source_system=255, source_component=190, signing_key=None, port=None):
        return Gcs(self, source_system, source_component, signing_key, port)


class Gcs:
    """A pymavlink ground station talking to the vehicle's listen port (or `port`), signing
    with `signing_key` (32 bytes) when given."""

    def __init__(self, sitl, source_system, source_component, signing_key=None, port=None):
        self.sitl = sitl
        self.conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{port or sitl.port}",
            source_system=source_system,
            source_component=source_component,
            dialect="ardupilotmega",
        )
        self.mav = self.conn.mav
        if signing_key is not None:
            self.conn.setup_signing(signing_key, sign_outgoing=True)
        deadline = time.monotonic() + 20
        hb = None
        while hb is None:
            exited = sitl.proc is not None and sitl.proc.poll() is not None
            assert not exited, f"the vehicle exited: {sitl.stderr()}"
            assert time.monotonic() < deadline, "no HEARTBEAT from the vehicle"
            self.heartbeat()
            hb = self.conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        self.conn.target_system = hb.get_srcSystem()
        self.conn.target_component = hb.get_srcComponent()
        self.first_heartbeat = hb

    def heartbeat(self):
        self.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def recv(self, types, timeout=5.0, condition=None):
        """The next message of one of `types` (matching `condition`), or None."""
        deadline = time.monotonic() + timeout
        last_hb = 0.0
        while True:
            now = time.monotonic()
            if now > deadline:
                return None
            if now - last_hb > 1.0:
                self.heartbeat()
                last_hb = now
            m = self.conn.recv_match(type=types, blocking=True, timeout=min(0.2, deadline - now))
            if m is not None and (condition is None or condition(m)):
                return m

    def command(self, cmd, *params, timeout=5.0, use_int=False, frame=0, x=0, y=0):
        """Sends a command (COMMAND_LONG or COMMAND_INT); returns the ACK's result."""
        p = list(params) + [0.0] * (7 - len(params))
        ts, tc = self.conn.target_system, self.conn.target_component
        if use_int:
            self.mav.command_int_send(ts, tc, frame, cmd, 0, 0, p[0], p[1], p[2], p[3], x, y, p[6])
        else:
            self.mav.command_long_send(ts, tc, cmd, 0, *p)
        ack = self.recv("COMMAND_ACK", timeout, lambda m: m.command == cmd)
        assert ack is not None, f"no COMMAND_ACK for {cmd}"
        return ack.result

    def set_mode(self, name):
        number = self.conn.mode_mapping()[name]
        return self.command(mavlink.MAV_CMD_DO_SET_MODE, 1, number)

    def arm(self):
        return self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)

    def wait_heartbeat(self, condition, timeout):
        return self.recv("HEARTBEAT", timeout, condition)

    def _param_exchange(self, send, name, timeout):
        """Sends a parameter request and waits for its PARAM_VALUE, resending once a second as
        ground stations do: on a busy machine a datagram of either way can be lost (a starved
        test process lets its socket's buffer overflow with telemetry). None at the timeout."""
        deadline = time.monotonic() + timeout
        while True:
            send()
            left = deadline - time.monotonic()
            m = self.recv("PARAM_VALUE", min(1.0, max(left, 0.0)), lambda m: m.param_id == name)
            if m is not None or time.monotonic() >= deadline:
                return m

    def param_set(self, name, value, timeout=5.0):
        return self._param_exchange(
            lambda: self.mav.param_set_send(self.conn.target_system, self.conn.target_component,
                                            name.encode(), value,
                                            mavlink.MAV_PARAM_TYPE_REAL32),
            name, timeout)

    def param_get(self, name, timeout=5.0):
        return self._param_exchange(
            lambda: self.mav.param_request_read_send(self.conn.target_system,
                                                     self.conn.target_component,
                                                     name.encode(), -1),
            name, timeout)

    def close(self):
        self.conn.close()


# Instances handed to the tests' vehicles: 20..89 (the vehicle accepts 0..=99; 3 and 4 and
# 90..98 are taken by tests that choose their own), split between the parallel workers
# (pytest-xdist names them gw0, gw1, ...) so that no two running vehicles share an instance's
# ports, starting where this process's id puts it so that two test sessions on one machine are
# unlikely to share ports, and wrapping round (a worker starts more vehicles than its share
# only if tests are added: they then reuse instances of vehicles long stopped).
def _worker_instances(first=20, end=90):
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    worker = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw"))
    share = (end - first) // workers
    return range(first + worker * share, first + (worker + 1) * share)


_INSTANCES = _worker_instances()
_instance_count = [os.getpid()]


def next_instance():
    """The instance for the next vehicle a test starts."""
    _instance_count[0] += 1
    return _INSTANCES[_instance_count[0] % len(_INSTANCES)]


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        "alone: measures the vehicle's pace or rates against wall time, so it runs after the "
        "parallel tests, with the machine to itself (tools/test.sh)")


@pytest.fixture(scope="session")
def lpv_cache_home(tmp_path_factory):
    """An XDG_CACHE_HOME of the test session holding the default LPV model: built once by a
    vehicle started on the LPV plant (ready when the model file appears: it is written
    atomically), so that the tests flying `--plant lpv` start at once."""
    home = tmp_path_factory.mktemp("xdg-cache")
    cache = home / "compound-sitl"
    s = Sitl(tmp_path_factory.mktemp("lpv-prebuild"), 99, ["--plant", "lpv", "--no-tlog"],
             env={"XDG_CACHE_HOME": str(home)}).start()
    try:
        deadline = time.monotonic() + 900
        while not list(cache.glob("lpv-*.json")):
            assert s.proc.poll() is None, f"the vehicle exited: {s.stderr()}"
            assert time.monotonic() < deadline, "the LPV model was not built"
            time.sleep(0.2)
    finally:
        s.stop()
    return str(home)


@pytest.fixture
def sitl(tmp_path):
    """A started vehicle; stopped (SIGTERM) at the end of the test."""
    s = Sitl(tmp_path / "state", next_instance()).start()
    yield s
    s.stop()


@pytest.fixture
def gcs(sitl):
    g = sitl.connect()
    yield g
    g.close()
