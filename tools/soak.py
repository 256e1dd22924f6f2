#!/usr/bin/env python3
"""Soak test of the compound-sitl vehicle: a long run at high speed-up with several ground
stations, the envelope mission flown in a loop, and the vehicle's memory and open file
handles printed at the start and the end (they must stay flat).

Starts the binary itself (release build by default) on a scratch state directory, connects
`--gcs` pymavlink ground stations (one flies the missions, the others request parameters and
missions and count their telemetry), and runs until `--hours` of simulated time have passed.
Prints one line per mission flown and a final summary; exits 1 if a mission fails or memory
grows by more than `--max-growth-mb`.

    tools/soak.py --hours 24 --speedup 200
"""

import argparse
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import fly_profile  # noqa: E402

mavlink = mavutil.mavlink
REPO = Path(__file__).resolve().parents[1]


def rss_mb(pid):
    """Resident memory of a process (MB), from /proc."""
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def open_files(pid):
    return len(os.listdir(f"/proc/{pid}/fd"))


def bystander(url, stop, counts, index):
    """A ground station that only watches: heartbeats, telemetry, a parameter list and a
    mission download now and then."""
    conn = fly_profile.connect(url, 30.0)
    if conn is None:
        counts[index] = -1
        return
    last = 0.0
    while not stop.is_set():
        now = time.monotonic()
        if now - last > 5.0:
            last = now
            conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            conn.mav.param_request_list_send(conn.target_system, conn.target_component)
            conn.mav.mission_request_list_send(conn.target_system, conn.target_component,
                                               mavlink.MAV_MISSION_TYPE_MISSION)
        if conn.recv_match(blocking=True, timeout=0.5) is not None:
            counts[index] += 1
    conn.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--hours", type=float, default=24.0, help="simulated hours to run")
    ap.add_argument("--speedup", type=float, default=200.0, help="simulation over wall time")
    ap.add_argument("--gcs", type=int, default=3, help="ground stations (≥ 1)")
    ap.add_argument("--binary", default=str(REPO / "target" / "release" / "compound-sitl"))
    ap.add_argument("--plant", default="nonlinear", choices=["nonlinear", "lpv"])
    ap.add_argument("--max-growth-mb", type=float, default=20.0)
    args = ap.parse_args()

    state = tempfile.mkdtemp(prefix="compound-sitl-soak-")
    port = 14555 + 10 * 9
    proc = subprocess.Popen(
        [args.binary, "sitl", "--instance", "9", "--listen", f"udp:127.0.0.1:{port}",
         "--state-dir", state, "--speedup", str(args.speedup), "--plant", args.plant,
         "--no-tlog"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"udpout:127.0.0.1:{port}"
    pilot = fly_profile.connect(url, 60.0)
    if pilot is None:
        proc.terminate()
        sys.exit("no heartbeat from the vehicle")
    stop = threading.Event()
    counts = [0] * (args.gcs - 1)
    watchers = [threading.Thread(target=bystander, args=(url, stop, counts, i), daemon=True)
                for i in range(args.gcs - 1)]
    for w in watchers:
        w.start()
    time.sleep(2.0)
    start = (rss_mb(proc.pid), open_files(proc.pid))
    print(f"start: RSS {start[0]:.1f} MB, {start[1]} open files")
    flight = argparse.Namespace(cruise=68.0, distance=4000.0, height=40.0, approach=15.0,
                                timeout=3600.0, quiet=True)
    simulated_s = 0.0
    flights = failures = 0
    wall0 = time.monotonic()
    while simulated_s < args.hours * 3600.0:
        _, summary = fly_profile.fly(pilot, flight)
        # Telemetry rates are in wall time, so at a high speed-up the short cruise at 68 m/s
        # may fall between two VFR_HUD samples: a soak mission counts as flown when every item
        # was reached and the vehicle landed and disarmed near home.
        landed = summary.get("landed_distance_m")
        ok = (landed is not None and landed < 50.0
              and len(summary.get("reached", [])) >= 8)  # items 1–8 of the envelope mission
        flights += 1
        failures += not ok
        simulated_s += summary.get("sim_time_s", 0.0)
        why = "" if ok else (f"FAILED {summary.get('error', '')} (reached {summary.get('reached')}, "
                             f"peak {summary.get('max_ground_speed_m_s', 0):.1f} m/s, landed "
                             f"{summary.get('landed_distance_m')} m from home)")
        print(f"mission {flights}: {'ok' if ok else why}, "
              f"{summary.get('sim_time_s', 0.0):.0f} s simulated, total {simulated_s / 3600:.2f} h, "
              f"RSS {rss_mb(proc.pid):.1f} MB, {open_files(proc.pid)} files", flush=True)
    end = (rss_mb(proc.pid), open_files(proc.pid))
    stop.set()
    for w in watchers:
        w.join(timeout=5)
    pilot.close()
    proc.terminate()
    proc.wait(timeout=10)
    wall = time.monotonic() - wall0
    print(f"end: RSS {end[0]:.1f} MB, {end[1]} open files; {flights} missions, {failures} failed, "
          f"{simulated_s / 3600:.2f} h simulated in {wall / 60:.1f} min; bystanders received "
          f"{counts} messages")
    growth = end[0] - start[0]
    if failures or growth > args.max_growth_mb or end[1] > start[1]:
        sys.exit(1)


if __name__ == "__main__":
    main()
