"""End-to-end: what an ArduPilot ground station or script reads and sends, with pymavlink in the
ardupilotmega dialect — the EKF and other ArduPilot streams, integer parameter types, the
parameter file over MAVLink FTP (pymavlink's own MAVFTP client), and the idioms of ArduPilot's
"Copter Commands in Guided Mode" page: SET_MODE, arm and take-off by COMMAND_LONG,
SET_POSITION_TARGET_LOCAL_NED / _GLOBAL_INT, CONDITION_YAW, DO_SET_ROI_LOCATION."""

import math
import time

from pymavlink import mavftp

from conftest import mavlink

NAN = float("nan")
ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
DENIED = mavlink.MAV_RESULT_DENIED
UNSUPPORTED = mavlink.MAV_RESULT_UNSUPPORTED

#: The EKF_STATUS_REPORT flags of a healthy ArduPilot EKF (attitude, velocities, relative and
#: absolute horizontal position, absolute vertical position, predicted horizontal positions),
#: plus the height above ground the simulation knows exactly.
HEALTHY_EKF = (mavlink.EKF_ATTITUDE | mavlink.EKF_VELOCITY_HORIZ | mavlink.EKF_VELOCITY_VERT
               | mavlink.EKF_POS_HORIZ_REL | mavlink.EKF_POS_HORIZ_ABS | mavlink.EKF_POS_VERT_ABS
               | mavlink.EKF_POS_VERT_AGL | mavlink.EKF_PRED_POS_HORIZ_REL
               | mavlink.EKF_PRED_POS_HORIZ_ABS)


def take_off(gcs, height):
    assert gcs.set_mode("GUIDED") == ACCEPTED
    assert gcs.arm() == ACCEPTED
    assert gcs.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, height) == ACCEPTED
    assert gcs.recv("STATUSTEXT", 90, lambda m: "Takeoff complete" in m.text)


def heading_deg(gcs):
    m = gcs.recv("ATTITUDE", 5)
    assert m is not None
    return math.degrees(m.yaw) % 360.0


def wait_heading(gcs, target_deg, timeout):
    """The first heading within 3° of the target, or None."""
    def close(m):
        return abs((math.degrees(m.yaw) - target_deg + 180.0) % 360.0 - 180.0) < 3.0
    return gcs.recv("ATTITUDE", timeout, close)


def test_ekf_home_supply_and_version_as_an_ardupilot_gcs_reads_them(gcs):
    ekf = gcs.recv("EKF_STATUS_REPORT", 5)
    assert ekf is not None, "no EKF_STATUS_REPORT (ardupilotmega 193)"
    assert ekf.flags == HEALTHY_EKF
    assert not ekf.flags & mavlink.EKF_CONST_POS_MODE
    for m in ("AHRS", "VIBRATION", "RC_CHANNELS", "SYSTEM_TIME"):
        assert gcs.recv(m, 5) is not None, f"no {m}"
    rc = gcs.recv("RC_CHANNELS", 5)
    assert rc.chancount == 0 and rc.chan1_raw == 65535
    # HOME_POSITION comes without being asked for, about once a second
    first = gcs.recv("HOME_POSITION", 3)
    second = gcs.recv("HOME_POSITION", 3)
    assert first is not None and second is not None, "HOME_POSITION is not streamed"
    status = gcs.recv("SYS_STATUS", 5)
    assert status.voltage_battery == 28000 and status.current_battery == -1
    assert not status.onboard_control_sensors_present & mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
    assert gcs.command(mavlink.MAV_CMD_REQUEST_MESSAGE, 148) == ACCEPTED
    v = gcs.recv("AUTOPILOT_VERSION", 5)
    for field in (v.flight_custom_version, v.middleware_custom_version, v.os_custom_version):
        assert 0 not in field, f"NUL in {field}"
    # GET_MESSAGE_INTERVAL: a stream's interval, −1 when stopped, 0 when not available
    for msg_id, expected in ((30, 100000), (242, 1000000), (147, 0)):
        assert gcs.command(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, msg_id) == ACCEPTED
        mi = gcs.recv("MESSAGE_INTERVAL", 3, lambda m, i=msg_id: m.message_id == i)
        assert mi is not None and mi.interval_us == expected, (msg_id, mi)
    assert gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 30, -1) == ACCEPTED
    assert gcs.command(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, 30) == ACCEPTED
    assert gcs.recv("MESSAGE_INTERVAL", 3, lambda m: m.message_id == 30).interval_us == -1


def test_integer_parameters_have_their_types_and_arming_check_is_meaningful(gcs):
    types = {}
    gcs.mav.param_request_list_send(gcs.conn.target_system, gcs.conn.target_component)
    first = gcs.recv("PARAM_VALUE", 5)
    types[first.param_id] = first.param_type
    while len(types) < first.param_count:
        m = gcs.recv("PARAM_VALUE", 5)
        assert m is not None
        types[m.param_id] = m.param_type
    assert types["SYSID_THISMAV"] == mavlink.MAV_PARAM_TYPE_INT16
    assert types["FS_GCS_ENABLE"] == mavlink.MAV_PARAM_TYPE_INT8
    assert types["ARMING_CHECK"] == mavlink.MAV_PARAM_TYPE_INT32
    assert types["CRUISE_SPEED"] == mavlink.MAV_PARAM_TYPE_REAL32
    # a PARAM_SET naming another type is read by the parameter's own (as ArduPilot does)
    ts, tc = gcs.conn.target_system, gcs.conn.target_component
    gcs.mav.param_set_send(ts, tc, b"CRUISE_SPEED", 25.0, mavlink.MAV_PARAM_TYPE_INT32)
    v = gcs.recv("PARAM_VALUE", 5, lambda m: m.param_id == "CRUISE_SPEED")
    assert v.param_value == 25.0 and v.param_type == mavlink.MAV_PARAM_TYPE_REAL32
    # an integer parameter refuses a fraction, and keeps its value
    gcs.mav.param_set_send(ts, tc, b"FS_GCS_ENABLE", 0.5, mavlink.MAV_PARAM_TYPE_INT8)
    v = gcs.recv("PARAM_VALUE", 5, lambda m: m.param_id == "FS_GCS_ENABLE")
    assert v.param_value == 0 and v.param_type == mavlink.MAV_PARAM_TYPE_INT8
    assert gcs.recv("STATUSTEXT", 3, lambda m: "whole number" in m.text) is not None
    v = gcs.param_set("ARMING_CHECK", 0)
    assert v.param_value == 0 and v.param_type == mavlink.MAV_PARAM_TYPE_INT32


def test_parameters_download_over_mavftp_as_mavproxy_fetches_them(gcs):
    # the table over PARAM_REQUEST_LIST, to compare with
    gcs.mav.param_request_list_send(gcs.conn.target_system, gcs.conn.target_component)
    first = gcs.recv("PARAM_VALUE", 5)
    table = {first.param_id: first.param_value}
    while len(table) < first.param_count:
        m = gcs.recv("PARAM_VALUE", 5)
        table[m.param_id] = m.param_value
    gcs.param_set("CRUISE_SPEED", 31.0)
    table["CRUISE_SPEED"] = 31.0
    files = []
    start = time.monotonic()
    ftp = mavftp.MAVFTP(gcs.conn, gcs.conn.target_system, gcs.conn.target_component)
    ret = ftp.cmd_get(["@PARAM/param.pck?withdefaults=1"],
                      callback=lambda fh: files.append(fh.read()))
    assert ret.error_code == mavftp.FtpError.Success
    ret = ftp.process_ftp_reply("OpenFileRO", timeout=20)
    elapsed = time.monotonic() - start
    assert ret.error_code == mavftp.FtpError.Success, ret.error_code
    assert files, "no file"
    print(f"param.pck: {len(files[0])} bytes in {elapsed:.2f} s")
    assert elapsed < 5.0, f"the parameter file took {elapsed:.1f} s"
    pdata = mavftp.MAVFTP.ftp_param_decode(files[0])
    assert pdata is not None
    got = {name.decode(): value for name, value, _ in pdata.params}
    assert set(got) == set(table)
    for name, value in table.items():
        assert math.isclose(got[name], value, rel_tol=1e-6, abs_tol=1e-6), name
    defaults = {name.decode(): value for name, value, _ in pdata.defaults}
    assert defaults["CRUISE_SPEED"] == 20.0


def test_other_ftp_operations_are_refused_at_once(gcs):
    ftp = mavftp.MAVFTP(gcs.conn, gcs.conn.target_system, gcs.conn.target_component)
    start = time.monotonic()
    ftp.cmd_get(["@SYS/threads.txt"], callback=lambda fh: None)
    ret = ftp.process_ftp_reply("OpenFileRO", timeout=10)
    assert ret.error_code == mavftp.FtpError.FileNotFound
    # at once: MAVProxy gave up on the silence after 11 s
    assert time.monotonic() - start < 5.0
    assert ftp.cmd_rm(["@PARAM/param.pck"]).error_code == mavftp.FtpError.FileProtected


def test_guided_mode_commands_from_the_ardupilot_docs(gcs):
    ts, tc = gcs.conn.target_system, gcs.conn.target_component
    # mode by the SET_MODE message, arm and take off by COMMAND_LONG
    gcs.mav.set_mode_send(ts, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)
    assert gcs.wait_heartbeat(lambda m: m.custom_mode == 4, 5) is not None
    assert gcs.arm() == ACCEPTED
    assert gcs.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 12) == ACCEPTED
    assert gcs.recv("STATUSTEXT", 90, lambda m: "Takeoff complete" in m.text)
    # position target, local NED: 30 m north of the origin, 15 m up
    position_only = 0b110111111000
    gcs.mav.set_position_target_local_ned_send(0, ts, tc, mavlink.MAV_FRAME_LOCAL_NED,
                                               position_only, 30, 0, -15, 0, 0, 0,
                                               0, 0, 0, 0, 0)
    there = gcs.recv("LOCAL_POSITION_NED", 60, lambda m: abs(m.x - 30) < 2 and abs(m.y) < 2)
    assert there is not None, "did not fly the local position target"
    # CONDITION_YAW: absolute 90° (east) at 10°/s, then relative 45° anticlockwise
    assert gcs.command(mavlink.MAV_CMD_CONDITION_YAW, 90, 10, 1, 0) == ACCEPTED
    assert wait_heading(gcs, 90, 40) is not None, f"heading {heading_deg(gcs):.0f}"
    assert gcs.command(mavlink.MAV_CMD_CONDITION_YAW, 45, 0, -1, 1) == ACCEPTED
    assert wait_heading(gcs, 45, 30) is not None, f"heading {heading_deg(gcs):.0f}"
    assert gcs.command(mavlink.MAV_CMD_CONDITION_YAW, 400, 0, 0, 0) == DENIED
    # ROI: a point due west of the aircraft: the nose turns to it (270°)
    pos = gcs.recv("GLOBAL_POSITION_INT", 5)
    lat, lon = pos.lat * 1e-7, pos.lon * 1e-7
    roi_lon = lon - 200.0 / (111320.0 * math.cos(math.radians(lat)))
    assert gcs.command(mavlink.MAV_CMD_DO_SET_ROI_LOCATION, 0, 0, 0, 0, lat, roi_lon,
                       pos.alt * 1e-3) == ACCEPTED
    assert wait_heading(gcs, 270, 40) is not None, f"heading {heading_deg(gcs):.0f}"
    assert gcs.command(mavlink.MAV_CMD_DO_SET_ROI_NONE) == ACCEPTED
    # position target, global: 40 m east at 20 m above home
    target_lon = lon + 40.0 / (111320.0 * math.cos(math.radians(lat)))
    gcs.mav.set_position_target_global_int_send(
        0, ts, tc, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, position_only,
        int(lat * 1e7), int(target_lon * 1e7), 20, 0, 0, 0, 0, 0, 0, 0, 0)
    arrived = gcs.recv("GLOBAL_POSITION_INT", 60,
                       lambda m: abs(m.lon * 1e-7 - target_lon) * 111320.0 * math.cos(
                           math.radians(lat)) < 2.0)
    assert arrived is not None, "did not fly the global position target"
    # no servos or fence to command: refused with the reason
    assert gcs.command(mavlink.MAV_CMD_DO_SET_SERVO, 9, 1500) == DENIED
    assert gcs.recv("STATUSTEXT", 3, lambda m: "SET_SERVO" in m.text) is not None
    assert gcs.command(mavlink.MAV_CMD_DO_FENCE_ENABLE, 1) == UNSUPPORTED
    assert gcs.recv("STATUSTEXT", 3, lambda m: "geofence" in m.text) is not None
    # mode by MAV_CMD_DO_SET_MODE, then NAV_LOITER_UNLIM switches to LOITER
    assert gcs.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 16) == ACCEPTED
    assert gcs.command(mavlink.MAV_CMD_NAV_LOITER_UNLIM) == ACCEPTED
    assert gcs.wait_heartbeat(lambda m: m.custom_mode == 5, 5) is not None


def test_refused_setpoints_at_20_hz_are_reported_a_few_times_not_20_a_second(gcs):
    take_off(gcs, 10)
    assert gcs.set_mode("LOITER") == ACCEPTED
    ts, tc = gcs.conn.target_system, gcs.conn.target_component
    velocity_only = 0b110111000111
    # 20 Hz of the vehicle's clock: one setpoint per ATTITUDE, streamed at 20 Hz, for 3 s of
    # its time_boot_ms (the repeat limit counts simulation time)
    assert gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 30, 50_000) == ACCEPTED
    texts = []
    first = gcs.recv("ATTITUDE", 3)
    m = first
    sent = 0
    while m.time_boot_ms < first.time_boot_ms + 3000:
        gcs.mav.set_position_target_local_ned_send(0, ts, tc, mavlink.MAV_FRAME_LOCAL_NED,
                                                   velocity_only, 0, 0, 0, 2, 0, 0,
                                                   0, 0, 0, 0, 0)
        sent += 1
        m = gcs.recv(["ATTITUDE", "STATUSTEXT"], 3)
        assert m is not None, "ATTITUDE stopped"
        while m.get_type() == "STATUSTEXT":
            if "setpoint ignored" in m.text:
                texts.append(m.text)
            m = gcs.recv(["ATTITUDE", "STATUSTEXT"], 3)
            assert m is not None, "ATTITUDE stopped"
    assert gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 30, 0) == ACCEPTED
    assert sent >= 50, sent
    assert 1 <= len(texts) <= 2, texts
