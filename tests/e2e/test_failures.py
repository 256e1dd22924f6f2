"""End-to-end: a total power loss injected over MAVLink (SIM_ENG_FAIL = 1) at 60 m/s in AUTO.
The vehicle announces it, enters AUTOROTATE (ArduCopter mode 26) in EMERGENCY, keeps the
rotor speed up (ROTOR_RPM), lands and disarms; the injection is not persisted."""

import json
import sys

from conftest import REPO, mavlink

sys.path.insert(0, str(REPO / "tools"))
import fly_profile  # noqa: E402

#: The lowest rotor speed allowed in autorotation: 85 % of the 318 rpm reference at low speed.
ROTOR_RPM_MIN = 0.85 * 318.0


def test_engine_failure_at_60_m_s_in_auto_autorotates_lands_and_disarms(gcs, sitl):
    assert gcs.command(mavlink.MAV_CMD_GET_HOME_POSITION) == mavlink.MAV_RESULT_ACCEPTED
    h = gcs.recv("HOME_POSITION", 5)
    lat, lon, alt = h.latitude * 1e-7, h.longitude * 1e-7, h.altitude * 1e-3
    far = fly_profile.offset(lat, lon, 8000.0, 0.0)
    nav = mavlink.MAV_FRAME_MISSION
    items = [
        fly_profile.item(0, mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_FRAME_GLOBAL_INT,
                         lat=lat, lon=lon, alt=alt),
        fly_profile.item(1, mavlink.MAV_CMD_NAV_TAKEOFF, lat=lat, lon=lon, alt=150),
        fly_profile.item(2, mavlink.MAV_CMD_DO_CHANGE_SPEED, nav, params=(1, 60, -1, 0)),
        fly_profile.item(3, mavlink.MAV_CMD_NAV_WAYPOINT, lat=far[0], lon=far[1], alt=150),
        fly_profile.item(4, mavlink.MAV_CMD_NAV_LAND, lat=far[0], lon=far[1], alt=0),
    ]
    assert fly_profile.upload(gcs.conn, items) == mavlink.MAV_MISSION_ACCEPTED
    assert gcs.set_mode("GUIDED") == mavlink.MAV_RESULT_ACCEPTED
    assert gcs.arm() == mavlink.MAV_RESULT_ACCEPTED
    assert gcs.set_mode("AUTO") == mavlink.MAV_RESULT_ACCEPTED
    # At cruise: 60 m/s (within 1 m/s) at 150 m.
    hud = gcs.recv("VFR_HUD", 240, lambda m: m.groundspeed > 59.0 and m.alt > 140.0)
    assert hud is not None, "never reached 60 m/s at 150 m"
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
    rpm_min = float("inf")
    height_m = 150.0
    disarmed = None
    while disarmed is None:
        m = gcs.recv(["NAMED_VALUE_FLOAT", "HEARTBEAT", "GLOBAL_POSITION_INT"], 120)
        assert m is not None, "not down within 120 s"
        if m.get_type() == "GLOBAL_POSITION_INT":
            height_m = m.relative_alt * 1e-3
        elif m.get_type() == "NAMED_VALUE_FLOAT" and m.name == "ROTOR_RPM" and height_m > 2.0:
            rpm_min = min(rpm_min, m.value)
        elif m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1:
            if not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
                disarmed = m
    assert rpm_min >= ROTOR_RPM_MIN, f"rotor speed fell to {rpm_min} rpm"
    pos = gcs.recv("GLOBAL_POSITION_INT", 5)
    assert abs(pos.relative_alt) < 1000, f"disarmed at {pos.relative_alt * 1e-3} m"
    # Not persisted: the state directory's parameters do not hold the injection.
    stored = json.loads((sitl.state_dir / "params.json").read_text())
    assert "SIM_ENG_FAIL" not in stored, stored
