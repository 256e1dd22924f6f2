"""End-to-end: the real binary over UDP with pymavlink — identity, commands and their ACKs,
GUIDED take-off and landing, stream rates, parameters, two ground stations."""

import time

from conftest import SPEEDUP, Sitl, free_udp_port, mavlink, mavutil

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
DENIED = mavlink.MAV_RESULT_DENIED
UNSUPPORTED = mavlink.MAV_RESULT_UNSUPPORTED
NAN = float("nan")


def test_identity_heartbeat_and_version(sitl, gcs):
    hb = gcs.first_heartbeat
    assert hb.type == mavlink.MAV_TYPE_HELICOPTER
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb.get_srcSystem() == sitl.system_id and hb.get_srcComponent() == 1
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.system_status == mavlink.MAV_STATE_STANDBY
    assert gcs.conn.mavlink20()
    assert gcs.command(mavlink.MAV_CMD_REQUEST_MESSAGE, 148) == ACCEPTED
    v = gcs.recv("AUTOPILOT_VERSION")
    assert v is not None
    assert v.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    assert v.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    assert not v.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
    assert bytes(v.flight_custom_version) == b"cmpdsitl"


def test_startup_text_reaches_an_out_endpoint(tmp_path):
    port = free_udp_port()
    listener = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="ardupilotmega")
    s = Sitl(tmp_path / "state", 3, ["--out", f"udp:127.0.0.1:{port}"]).start()
    try:
        text = listener.recv_match(type="STATUSTEXT", blocking=True, timeout=20)
        assert text is not None and "compound-sitl" in text.text and "not ArduPilot" in text.text
        home = listener.recv_match(type="HOME_POSITION", blocking=True, timeout=5)
        assert home is not None
    finally:
        s.stop()
        listener.close()


def settled_relative_alt_mm(gcs, target_m, timeout):
    """The relative altitude (mm) once it has reached 0.95 of `target_m` (ArduPilot-docs
    scripts wait for that) and stayed within 0.2 m for 3 s of GLOBAL_POSITION_INT; None if
    it does not within `timeout` s."""
    deadline = time.monotonic() + timeout
    window = []
    while time.monotonic() < deadline:
        m = gcs.recv("GLOBAL_POSITION_INT", 1)
        if m is None or m.relative_alt < 950 * target_m:
            window = []
            continue
        window.append(m.relative_alt)
        if len(window) >= 30 and max(window[-30:]) - min(window[-30:]) < 200:
            return window[-1]
    return None


def test_guided_takeoff_land_and_auto_disarm(gcs):
    # On the ground at the default home, CMAC: home, relative altitude and local z read 0.
    assert gcs.command(mavlink.MAV_CMD_GET_HOME_POSITION) == ACCEPTED
    home = gcs.recv("HOME_POSITION", 5)
    assert home is not None
    assert (home.latitude, home.longitude, home.altitude) == (-353632610, 1491652300, 584000)
    assert abs(home.z) < 1e-3
    ground = gcs.recv("GLOBAL_POSITION_INT", 5)
    assert ground is not None and abs(ground.relative_alt) < 100, ground
    local = gcs.recv("LOCAL_POSITION_NED", 5)
    assert local is not None and abs(local.z) < 0.1, local
    assert gcs.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, 10) == DENIED
    assert gcs.set_mode("GUIDED") == ACCEPTED
    assert gcs.arm() == ACCEPTED
    assert gcs.wait_heartbeat(lambda m: m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, 5)
    assert gcs.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, 10) == ACCEPTED
    # a retry is accepted and changes nothing
    assert gcs.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, 10) == ACCEPTED
    assert gcs.recv("STATUSTEXT", 90, lambda m: "Takeoff complete" in m.text)
    up = gcs.recv("GLOBAL_POSITION_INT", 5)
    assert up is not None and 9000 < up.relative_alt < 11000, "not at 10 m"
    # It settles at the commanded height (ArduPilot's does; before, 9.3 m).
    settled = settled_relative_alt_mm(gcs, 10, 60)
    assert settled is not None and 9500 <= settled <= 10500, settled
    local = gcs.recv("LOCAL_POSITION_NED", 5)
    assert local is not None and abs(local.z + settled / 1000) < 0.3, (local, settled)
    assert gcs.command(mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, NAN, NAN, NAN, NAN) == ACCEPTED
    down = gcs.wait_heartbeat(lambda m: not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, 180)
    assert down is not None, "did not land and disarm"
    assert down.custom_mode == 9, "LAND"
    landed = gcs.recv("GLOBAL_POSITION_INT", 5)
    assert landed is not None and abs(landed.relative_alt) < 100, landed
    pos = gcs.recv("GLOBAL_POSITION_INT", 5)
    assert pos.relative_alt < 1500
    state = gcs.recv("EXTENDED_SYS_STATE", 5)
    assert state.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND


def test_every_command_is_acknowledged_honestly(gcs):
    M = mavlink
    cases = [
        (M.MAV_CMD_DO_SET_MODE, (1, 1), UNSUPPORTED),          # ACRO is not flown
        (M.MAV_CMD_DO_SET_MODE, (1, 6), DENIED),               # RTL on the ground
        (M.MAV_CMD_DO_SET_MODE, (1, 4), ACCEPTED),             # GUIDED
        (M.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, NAN, NAN, NAN, 10), DENIED),  # disarmed
        (M.MAV_CMD_NAV_LAND, (), DENIED),                      # disarmed
        (M.MAV_CMD_NAV_RETURN_TO_LAUNCH, (), DENIED),
        (M.MAV_CMD_DO_CHANGE_SPEED, (1, 80, -1), DENIED),      # above the 68 m/s envelope
        (M.MAV_CMD_DO_CHANGE_SPEED, (1, 40, -1), ACCEPTED),
        (M.MAV_CMD_DO_CHANGE_SPEED, (1, NAN, -1), ACCEPTED),   # NaN: keep
        (M.MAV_CMD_DO_REPOSITION, (-1, 1, 0, NAN, NAN, NAN, 50), DENIED),  # on the ground
        (M.MAV_CMD_DO_SET_HOME, (1,), ACCEPTED),
        (M.MAV_CMD_GET_HOME_POSITION, (), ACCEPTED),
        (M.MAV_CMD_SET_MESSAGE_INTERVAL, (33, 100000), ACCEPTED),
        (M.MAV_CMD_SET_MESSAGE_INTERVAL, (147, 100000), UNSUPPORTED),
        (M.MAV_CMD_REQUEST_MESSAGE, (242,), ACCEPTED),
        (M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, (1,), ACCEPTED),
        (M.MAV_CMD_COMPONENT_ARM_DISARM, (1,), ACCEPTED),
        (M.MAV_CMD_COMPONENT_ARM_DISARM, (1,), ACCEPTED),      # retry: idempotent
        (M.MAV_CMD_COMPONENT_ARM_DISARM, (0,), ACCEPTED),      # on the ground
        (M.MAV_CMD_DO_FLIGHTTERMINATION, (1,), UNSUPPORTED),
    ]
    for cmd, params, expected in cases:
        assert gcs.command(cmd, *params) == expected, (cmd, params)
    # COMMAND_INT as well
    assert gcs.command(M.MAV_CMD_DO_SET_MODE, 1, 5, use_int=True) == ACCEPTED
    hb = gcs.wait_heartbeat(lambda m: m.custom_mode == 5, 5)
    assert hb is not None, "LOITER not shown"


def test_set_message_interval_changes_the_rate(gcs):
    def rate(seconds):
        """ATTITUDE messages per second of the vehicle's clock (its time_boot_ms): streams run
        on simulation time, so at a speed-up a wall second holds more of them."""
        first = gcs.recv("ATTITUDE", 2)
        if first is None:
            return 0
        end_ms = first.time_boot_ms + seconds * 1000
        n = 1
        while True:
            m = gcs.recv("ATTITUDE", 2)
            if m is None or m.time_boot_ms >= end_ms:
                return n / seconds
            n += 1

    assert gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 30, 20000) == ACCEPTED
    gcs.recv("ATTITUDE", 1)
    assert 40 <= rate(2.0) <= 60
    assert gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 30, -1) == ACCEPTED
    time.sleep(0.3)
    while gcs.conn.recv_match(type="ATTITUDE", blocking=False):
        pass
    assert rate(1.0) == 0
    gcs.mav.request_data_stream_send(gcs.conn.target_system, 1, 10, 4, 1)
    gcs.recv("ATTITUDE", 2)
    assert 3 <= rate(2.0) <= 5


def test_params_set_get_refuse_and_persist(sitl, gcs):
    v = gcs.param_set("CRUISE_SPEED", 33.0)
    assert v is not None and abs(v.param_value - 33.0) < 1e-4
    refused = gcs.param_set("CRUISE_SPEED", 99.0)
    assert refused is not None and abs(refused.param_value - 33.0) < 1e-4
    gcs.mav.param_request_list_send(gcs.conn.target_system, gcs.conn.target_component)
    first = gcs.recv("PARAM_VALUE", 5)
    names = {first.param_id}
    while len(names) < first.param_count:
        m = gcs.recv("PARAM_VALUE", 5)
        assert m is not None, f"only {len(names)} of {first.param_count} parameters"
        names.add(m.param_id)
    assert {"CRUISE_SPEED", "SIM_SPEEDUP", "SPEED_MAX"} <= names
    gcs.close()
    sitl.stop()
    sitl.start()
    again = sitl.connect()
    try:
        v = again.param_get("CRUISE_SPEED")
        assert v is not None and abs(v.param_value - 33.0) < 1e-4
    finally:
        again.close()


def test_two_ground_stations_at_once(sitl, gcs):
    other = sitl.connect(source_system=254, source_component=1)
    try:
        assert other.recv("HEARTBEAT", 3) is not None
        assert gcs.recv("HEARTBEAT", 3) is not None
        # each one's command is answered to it, not to the other
        assert other.command(mavlink.MAV_CMD_REQUEST_MESSAGE, 148) == ACCEPTED
        assert other.recv("AUTOPILOT_VERSION", 3) is not None
        assert gcs.recv("COMMAND_ACK", 1) is None
        assert gcs.set_mode("GUIDED") == ACCEPTED
        assert other.recv("HEARTBEAT", 3, lambda m: m.custom_mode == 4) is not None
    finally:
        other.close()


def test_sigterm_stops_cleanly_and_the_tlog_has_both_directions(sitl, gcs):
    assert gcs.command(mavlink.MAV_CMD_REQUEST_MESSAGE, 148) == ACCEPTED
    gcs.close()
    assert sitl.stop() == 0
    log = mavutil.mavlink_connection(str(sitl.state_dir / "flight.tlog"), dialect="ardupilotmega")
    sent = received = 0
    commands = 0
    while True:
        m = log.recv_match()
        if m is None:
            break
        if m.get_srcSystem() == 255:
            received += 1
            commands += m.get_type() == "COMMAND_LONG"
        elif m.get_srcSystem() == sitl.system_id:
            sent += 1
    assert commands >= 1 and received > commands, "frames in"
    assert sent > 10, "frames out"


def test_velocity_setpoints_fly_and_time_out_to_a_hold(gcs):
    assert gcs.set_mode("GUIDED") == ACCEPTED
    assert gcs.arm() == ACCEPTED
    assert gcs.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, 15) == ACCEPTED
    assert gcs.recv("STATUSTEXT", 90, lambda m: "Takeoff complete" in m.text)
    velocity_only = 0b110111000111  # position, acceleration, yaw and yaw rate ignored
    ts, tc = gcs.conn.target_system, gcs.conn.target_component

    def send(vx):
        gcs.mav.set_position_target_local_ned_send(0, ts, tc, mavlink.MAV_FRAME_LOCAL_NED,
                                                   velocity_only, 0, 0, 0, vx, 0, 0,
                                                   0, 0, 0, 0, 0)

    # out of the envelope: refused, said in a STATUSTEXT
    send(80.0)
    assert gcs.recv("STATUSTEXT", 3, lambda m: "refused" in m.text) is not None
    # a setpoint per LOCAL_POSITION_NED (10 Hz of the vehicle's clock) for 30 s of it, as a
    # ground station streams them at 1x
    send(8.0)
    first = gcs.recv("LOCAL_POSITION_NED", 3)
    assert first is not None
    fast = None
    m = first
    while m.time_boot_ms < first.time_boot_ms + 30_000:
        send(8.0)
        m = gcs.recv("LOCAL_POSITION_NED", 3)
        assert m is not None, "LOCAL_POSITION_NED stopped"
        if m.vx > 6.0:
            fast = m
    assert fast is not None, "did not fly the 8 m/s velocity setpoint north"
    # no more setpoints: after SETPT_TIMEOUT (3 s of simulation time) the vehicle holds
    assert gcs.recv("STATUSTEXT", 6, lambda m: "holding position" in m.text) is not None


def test_sigterm_stops_the_vehicle_running_flat_out(tmp_path):
    # at 1000x the loop is always behind the wall clock: it must still see the signal
    s = Sitl(tmp_path / "state", 4, ["--no-tlog", "--speedup", "1000"]).start()
    try:
        time.sleep(3)
        s.proc.terminate()
        assert s.proc.wait(timeout=5) == 0
    finally:
        s.stop()


def test_guided_takeoff_and_land_on_the_lpv_plant(tmp_path, lpv_cache_home):
    """The same vehicle flies the LPV plant (`--plant lpv`): take-off to 10 m and land. Its
    model comes from the session's cache (built once), so the vehicle answers at once."""
    s = Sitl(tmp_path / "lpv", 90 + time.monotonic_ns() % 9, extra=["--plant", "lpv"],
             env={"XDG_CACHE_HOME": lpv_cache_home}).start()
    try:
        g = s.connect()
        assert "building the LPV model" not in s.stderr(), s.stderr()
        assert g.set_mode("GUIDED") == ACCEPTED
        assert g.arm() == ACCEPTED
        assert g.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, 10) == ACCEPTED
        assert g.recv("STATUSTEXT", 90, lambda m: "Takeoff complete" in m.text)
        up = g.recv("GLOBAL_POSITION_INT", 5)
        assert up is not None and 9000 < up.relative_alt < 11000, "not at 10 m"
        assert g.command(mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, NAN, NAN, NAN, NAN) == ACCEPTED
        down = g.wait_heartbeat(lambda m: not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, 180)
        assert down is not None, "did not land and disarm"
        g.close()
    finally:
        s.stop()
