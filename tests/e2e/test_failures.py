"""End-to-end: failures injected over MAVLink in AUTO at speed.

- A total power loss (SIM_ENG_FAIL = 1) at 60 m/s: the vehicle announces it, enters
  AUTOROTATE (ArduCopter mode 26) in EMERGENCY, keeps the rotor speed up (ROTOR_RPM), lands
  and disarms; the injection is not persisted.
- A jammed Pd actuator (SIM_ACT_JAM = 3) at 40 m/s: the servo monitor reports it, the SCAS
  re-allocates (yaw by the rudder; STATUSTEXT), SYS_STATUS shows the motor outputs unhealthy,
  the vehicle lands (LAND, running on at speed) and disarms."""

import json
import sys
import time
import tomllib

from conftest import REPO, mavlink

sys.path.insert(0, str(REPO / "tools"))
import fly_profile  # noqa: E402

#: The lowest rotor speed allowed in autorotation, as a fraction of its reference at the
#: airspeed flown (the issue's 85 %).
ROTOR_SPEED_MIN_FRACTION = 0.85


#: The governor's speed schedule of the default aircraft file: airspeeds (m/s), speeds (rpm).
_DRIVETRAIN = tomllib.loads((REPO / "sim" / "aircraft" / "x3.toml").read_text())["drivetrain"]
SCHEDULE = (_DRIVETRAIN["schedule_airspeed_m_s"], _DRIVETRAIN["schedule_rotor_speed_rpm"])


def rotor_reference_rpm(airspeed_m_s):
    """The governor's speed reference at an airspeed (linear between the schedule's
    breakpoints, held beyond them)."""
    v, rpm = SCHEDULE
    a = min(max(airspeed_m_s, v[0]), v[-1])
    for k in range(len(v) - 1):
        if a <= v[k + 1]:
            return rpm[k] + (rpm[k + 1] - rpm[k]) * (a - v[k]) / (v[k + 1] - v[k])
    return rpm[-1]


def cruise_in_auto(gcs, speed_m_s):
    """Uploads take-off to 150 m, a speed change and a waypoint 8 km north, arms, flies it in
    AUTO and returns once at `speed_m_s` (within 1 m/s) at 150 m."""
    assert gcs.command(mavlink.MAV_CMD_GET_HOME_POSITION) == mavlink.MAV_RESULT_ACCEPTED
    h = gcs.recv("HOME_POSITION", 5)
    lat, lon, alt = h.latitude * 1e-7, h.longitude * 1e-7, h.altitude * 1e-3
    far = fly_profile.offset(lat, lon, 8000.0, 0.0)
    nav = mavlink.MAV_FRAME_MISSION
    items = [
        fly_profile.item(0, mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_FRAME_GLOBAL_INT,
                         lat=lat, lon=lon, alt=alt),
        fly_profile.item(1, mavlink.MAV_CMD_NAV_TAKEOFF, lat=lat, lon=lon, alt=150),
        fly_profile.item(2, mavlink.MAV_CMD_DO_CHANGE_SPEED, nav, params=(1, speed_m_s, -1, 0)),
        fly_profile.item(3, mavlink.MAV_CMD_NAV_WAYPOINT, lat=far[0], lon=far[1], alt=150),
        fly_profile.item(4, mavlink.MAV_CMD_NAV_LAND, lat=far[0], lon=far[1], alt=0),
    ]
    assert fly_profile.upload(gcs.conn, items) == mavlink.MAV_MISSION_ACCEPTED
    assert gcs.set_mode("GUIDED") == mavlink.MAV_RESULT_ACCEPTED
    assert gcs.arm() == mavlink.MAV_RESULT_ACCEPTED
    assert gcs.set_mode("AUTO") == mavlink.MAV_RESULT_ACCEPTED
    hud = gcs.recv("VFR_HUD", 240,
                   lambda m: m.groundspeed > speed_m_s - 1.0 and m.alt > 140.0)
    assert hud is not None, f"never reached {speed_m_s} m/s at 150 m"


def wait_disarmed(gcs, timeout_s, on_message=lambda m: None):
    """Reads telemetry until the autopilot's HEARTBEAT says disarmed; `on_message` sees every
    NAMED_VALUE_FLOAT, GLOBAL_POSITION_INT and VFR_HUD on the way."""
    while True:
        m = gcs.recv(["NAMED_VALUE_FLOAT", "HEARTBEAT", "GLOBAL_POSITION_INT", "VFR_HUD"],
                     timeout_s)
        assert m is not None, f"not down within {timeout_s} s"
        if m.get_type() == "HEARTBEAT":
            if m.get_srcComponent() == 1 and not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
                return m
        else:
            on_message(m)


def recv_long_text(gcs, needle, timeout_s):
    """The first STATUSTEXT (its chunks joined by id, as MAVLink chunks a text longer than
    50 characters) whose text contains `needle`, with its severity; None on timeout."""
    parts = {}
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = gcs.recv("STATUSTEXT", max(0.1, deadline - time.monotonic()))
        if m is None:
            return None
        if m.id == 0:
            whole = m.text
        else:
            parts.setdefault(m.id, {})[m.chunk_seq] = m.text
            if len(m.text) == 50:
                continue
            chunks = parts.pop(m.id)
            whole = "".join(chunks[k] for k in sorted(chunks))
        if needle in whole:
            return whole, m.severity
    return None


def test_engine_failure_at_60_m_s_in_auto_autorotates_lands_and_disarms(gcs, sitl):
    cruise_in_auto(gcs, 60)
    # AUTOROTATE cannot be asked for while the engines run.
    assert gcs.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 26) == mavlink.MAV_RESULT_DENIED
    value = gcs.param_set("SIM_ENG_FAIL", 1)
    assert value is not None and value.param_value == 1
    text = gcs.recv("STATUSTEXT", 10, lambda m: "total power loss" in m.text)
    assert text is not None and text.severity == mavlink.MAV_SEVERITY_CRITICAL
    hb = gcs.wait_heartbeat(lambda m: m.get_srcComponent() == 1 and m.custom_mode == 26, 10)
    assert hb is not None, "no AUTOROTATE"
    assert hb.system_status == mavlink.MAV_STATE_EMERGENCY
    sys_status = gcs.recv("SYS_STATUS", 10)
    propulsion = mavlink.MAV_SYS_STATUS_SENSOR_PROPULSION
    assert sys_status.onboard_control_sensors_present & propulsion
    assert not sys_status.onboard_control_sensors_health & propulsion
    # Down and disarmed, the rotor speed kept up all the way down (on the ground, with no
    # engine and the collective flat, it runs down).
    # The rotor speed over its reference at the airspeed flown (VFR_HUD), while airborne.
    seen = {"fraction_min": float("inf"), "height_m": 150.0, "airspeed_m_s": 60.0}

    def watch(m):
        if m.get_type() == "GLOBAL_POSITION_INT":
            seen["height_m"] = m.relative_alt * 1e-3
        elif m.get_type() == "VFR_HUD":
            seen["airspeed_m_s"] = m.airspeed
        elif m.name == "ROTOR_RPM" and seen["height_m"] > 2.0:
            fraction = m.value / rotor_reference_rpm(seen["airspeed_m_s"])
            seen["fraction_min"] = min(seen["fraction_min"], fraction)

    wait_disarmed(gcs, 120, watch)
    lowest = seen["fraction_min"]
    assert lowest >= ROTOR_SPEED_MIN_FRACTION, f"rotor speed fell to {lowest:.3f} of reference"
    pos = gcs.recv("GLOBAL_POSITION_INT", 5)
    assert abs(pos.relative_alt) < 1000, f"disarmed at {pos.relative_alt * 1e-3} m"
    # Not persisted: the state directory's parameters do not hold the injection.
    stored = json.loads((sitl.state_dir / "params.json").read_text())
    assert "SIM_ENG_FAIL" not in stored, stored


def test_a_jammed_pd_at_40_m_s_is_reported_reallocated_and_landed(gcs, sitl):
    cruise_in_auto(gcs, 40)
    value = gcs.param_set("SIM_ACT_JAM", 3)
    assert value is not None and value.param_value == 3
    # Seen once the command moves away from where Pd stuck (guidance turns, gusts, the
    # landing): announced with what the re-allocated SCAS can no longer do.
    found = recv_long_text(gcs, "pd not following", 120)
    assert found is not None, "the jam was not announced"
    text, severity = found
    assert severity == mavlink.MAV_SEVERITY_CRITICAL
    assert "re-allocated" in text and "rudder only" in text, text
    hb = gcs.wait_heartbeat(lambda m: m.get_srcComponent() == 1 and m.custom_mode == 9, 10)
    assert hb is not None, "no LAND after the jam"
    sys_status = gcs.recv("SYS_STATUS", 10)
    outputs = mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    assert not sys_status.onboard_control_sensors_health & outputs
    lowest = {"height_m": 150.0}

    def watch(m):
        if m.get_type() == "GLOBAL_POSITION_INT":
            lowest["height_m"] = min(lowest["height_m"], m.relative_alt * 1e-3)

    wait_disarmed(gcs, 240, watch)
    assert lowest["height_m"] < 1.0, f"disarmed at {lowest['height_m']} m"
