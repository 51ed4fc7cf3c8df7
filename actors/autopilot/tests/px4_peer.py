#!/usr/bin/env python3
"""An independent PX4 stand-in for the autopilot bridge's tests, written with pymavlink.

It speaks MAVLink 2 over UDP to the bridge (which listens with `udpin:`), with its boot
clock running a known offset from CLOCK_MONOTONIC, and flies a known trajectory:

    t = PX4 seconds since the start of the trajectory
    fleet ENU position = (10 + 2 t, -5 + t, 15)            metres, about the fleet datum
    attitude (NED/FRD, ZYX Euler) = roll 0.1, pitch 0.05, yaw 0.2 t   radians

Geodetic fixes come from that ENU position by the local tangent-plane formulas with WGS84
radii of curvature (millimetre-exact within a few hundred metres), independent of the
bridge's own conversion crate. PX4's local NED origin sits at fleet ENU (5, 5, 0).

The downward range sensor reads the slant distance along the tilted body axis (the height
over cos(roll) cos(pitch)); GPS_RAW_INT reports a 3D fix. With --lag-ms N every sample is
sent N ms after the instant it describes (stamped with that instant), as telemetry lags the
companion's camera.

It answers TIMESYNC (unless --no-timesync), COMMAND_LONG (DO_SET_MODE to OFFBOARD or
AUTO.MISSION, ARM) and PARAM_REQUEST_READ, records SET_POSITION_TARGET_LOCAL_NED, takes a
mission upload (MISSION_COUNT, then a MISSION_REQUEST_INT per item in order, asking again
for an item that did not come, MISSION_ACK once all are in), reports MISSION_CURRENT 0 once
it has a mission, and at the end prints one JSON line with what it saw: each mission item
as received, with its position brought back to fleet ENU by the inverse of the formulas
below. With --decoys, a ground station (system 255) and another vehicle's
PX4 (system 7) heartbeat on the same link, first and then every second.

stdout: `OFFSET_US <px4 − monotonic, µs>` first, then the JSON summary.
"""
import argparse
import json
import math
import os
import sys
import time

if os.environ.get("MAVLINK20") != "1":
    sys.exit("px4_peer.py: MAVLINK20=1 must be set, or pymavlink speaks MAVLink 1")

from pymavlink import mavutil  # noqa: E402  (after the MAVLINK20 check, on purpose)

A = 6378137.0
E2 = 6.69437999014e-3
ORIGIN_ENU = (5.0, 5.0, 0.0)
OFFBOARD = 6
AUTO, AUTO_MISSION = 4, 4


def enu_at(t):
    return (10.0 + 2.0 * t, -5.0 + 1.0 * t, 15.0)


def euler_at(t):
    return (0.1, 0.05, 0.2 * t)


def quat(roll, pitch, yaw):
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy]


def geodetic(datum, enu):
    lat0, lon0, alt0 = datum
    phi = math.radians(lat0)
    w = math.sqrt(1 - E2 * math.sin(phi) ** 2)
    r_n = A / w
    r_m = A * (1 - E2) / w ** 3
    e, n, u = enu
    lat = lat0 + math.degrees(n / r_m)
    lon = lon0 + math.degrees(e / (r_n * math.cos(phi)))
    # The tangent plane falls below the ellipsoid by d²/2R: keep the point on the plane.
    alt = alt0 + u + (e * e + n * n) / (2 * r_n)
    return lat, lon, alt


def enu_of(datum, lat, lon):
    """The inverse of `geodetic` on the tangent plane: east, north in metres."""
    lat0, lon0, _ = datum
    phi = math.radians(lat0)
    w = math.sqrt(1 - E2 * math.sin(phi) ** 2)
    r_n = A / w
    r_m = A * (1 - E2) / w ** 3
    return (math.radians(lon - lon0) * r_n * math.cos(phi), math.radians(lat - lat0) * r_m)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--duration", type=float, default=6.0)
    ap.add_argument("--key-hex", default=None)
    ap.add_argument("--datum", default="32.8801,-117.2340,100.0")
    ap.add_argument("--no-timesync", action="store_true")
    ap.add_argument("--decoys", action="store_true")
    ap.add_argument("--lag-ms", type=int, default=0)
    args = ap.parse_args()
    datum = tuple(float(x) for x in args.datum.split(","))

    mav = mavutil.mavlink_connection(f"udpout:127.0.0.1:{args.port}", source_system=1,
                                     source_component=1, dialect="common")
    if args.key_hex:
        mav.setup_signing(bytes.fromhex(args.key_hex), sign_outgoing=True)

    decoys = []
    if args.decoys:
        for system, component, kind, autopilot in [
                (255, 190, mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID),
                (7, 1, mavutil.mavlink.MAV_TYPE_QUADROTOR, mavutil.mavlink.MAV_AUTOPILOT_PX4)]:
            conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{args.port}", source_system=system,
                                              source_component=component, dialect="common")
            decoys.append((conn, kind, autopilot))

    def decoy_heartbeats():
        for conn, kind, autopilot in decoys:
            conn.mav.heartbeat_send(kind, autopilot, 0, 0, mavutil.mavlink.MAV_STATE_ACTIVE)

    decoy_heartbeats()
    start_ns = time.monotonic_ns()
    # PX4 "booted" 10 s before the trajectory starts, at an arbitrary instant.
    offset_ns = 10_000_000_000 - start_ns
    print(f"OFFSET_US {offset_ns // 1000}", flush=True)

    def px4_ns():
        return time.monotonic_ns() + offset_ns

    armed, mode = False, "posctl"
    setpoints, timesyncs, commands = [], 0, []
    mission, expecting, mission_acked = [], None, False
    next_fast, next_hb = 0.0, 0.0
    end = time.monotonic() + args.duration
    while time.monotonic() < end:
        now = time.monotonic()
        if now >= next_hb:
            next_hb = now + 1.0
            decoy_heartbeats()
            base = mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            if armed:
                base |= mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED
            custom = {"offboard": OFFBOARD << 16, "mission": (AUTO << 16) | (AUTO_MISSION << 24)}.get(mode, 3 << 16)
            mav.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_QUADROTOR, mavutil.mavlink.MAV_AUTOPILOT_PX4,
                                   base, custom, mavutil.mavlink.MAV_STATE_ACTIVE)
            if mission_acked:
                mav.mav.mission_current_send(0, len(mission), 2, 1)
        if now >= next_fast:
            next_fast = now + 0.02
            boot_ms = px4_ns() // 1_000_000 - args.lag_ms
            t = boot_ms / 1000.0 - 10.0
            e, n, u = enu_at(t)
            lat, lon, alt = geodetic(datum, (e, n, u))
            roll, pitch, yaw = euler_at(t)
            q = quat(roll, pitch, yaw)
            mav.mav.attitude_quaternion_send(boot_ms, q[0], q[1], q[2], q[3], 0.0, 0.0, 0.2)
            # Velocity NED (cm/s): north 1, east 2.
            mav.mav.global_position_int_send(boot_ms, round(lat * 1e7), round(lon * 1e7), round(alt * 1000),
                                             round(u * 1000), 100, 200, 0, 65535)
            le, ln, lu = e - ORIGIN_ENU[0], n - ORIGIN_ENU[1], u - ORIGIN_ENU[2]
            mav.mav.local_position_ned_send(boot_ms, ln, le, -lu, 1.0, 2.0, 0.0)
            slant = u / (math.cos(roll) * math.cos(pitch))
            mav.mav.distance_sensor_send(boot_ms, 10, 4000, round(slant * 100), 0, 0, 25, 0)
            # A 3D fix, 12 satellites, eph/epv 0.8 m.
            mav.mav.gps_raw_int_send(boot_ms * 1000, 3, round(lat * 1e7), round(lon * 1e7), round(alt * 1000),
                                     80, 80, 224, 0, 12)
        msg = mav.recv_match(blocking=False)
        if msg is None:
            time.sleep(0.001)
            continue
        kind = msg.get_type()
        if kind == "TIMESYNC" and msg.tc1 == 0 and not args.no_timesync:
            mav.mav.timesync_send(px4_ns(), msg.ts1)
            timesyncs += 1
        elif kind == "SET_POSITION_TARGET_LOCAL_NED":
            # Back to fleet ENU for the test: ENU = (y, x, -z) + origin.
            setpoints.append([time.monotonic(), msg.y + ORIGIN_ENU[0], msg.x + ORIGIN_ENU[1],
                              -msg.z + ORIGIN_ENU[2]])
        elif kind == "COMMAND_LONG":
            commands.append(msg.command)
            if msg.command == mavutil.mavlink.MAV_CMD_DO_SET_MODE:
                if int(msg.param2) == OFFBOARD and setpoints:
                    mode = "offboard"
                elif (int(msg.param2), int(msg.param3)) == (AUTO, AUTO_MISSION) and mission_acked:
                    mode = "mission"
                else:
                    mode = "posctl"
            elif msg.command == mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
                armed = msg.param1 > 0.5
            mav.mav.command_ack_send(msg.command, mavutil.mavlink.MAV_RESULT_ACCEPTED)
        elif kind == "MISSION_COUNT":
            mission, expecting, mission_acked = [], msg.count, False
            mav.mav.mission_request_int_send(msg.get_srcSystem(), msg.get_srcComponent(), 0)
        elif kind == "MISSION_ITEM_INT" and expecting is not None:
            if msg.seq == len(mission):
                e, n = enu_of(datum, msg.x * 1e-7, msg.y * 1e-7)
                mission.append({"seq": msg.seq, "command": msg.command, "frame": msg.frame, "x": msg.x,
                                "y": msg.y, "z": msg.z, "param2": msg.param2, "enu": [e, n]})
            if len(mission) == expecting:
                mav.mav.mission_ack_send(msg.get_srcSystem(), msg.get_srcComponent(),
                                         mavutil.mavlink.MAV_MISSION_ACCEPTED)
                expecting, mission_acked = None, True
            else:
                mav.mav.mission_request_int_send(msg.get_srcSystem(), msg.get_srcComponent(), len(mission))
        elif kind == "PARAM_REQUEST_READ":
            name = msg.param_id
            if name == "COM_OF_LOSS_T":
                mav.mav.param_value_send(b"COM_OF_LOSS_T", 1.0, mavutil.mavlink.MAV_PARAM_TYPE_REAL32, 2, 0)

    print(json.dumps({"setpoints": setpoints, "timesyncs": timesyncs, "commands": commands,
                      "armed": armed, "offboard": mode == "offboard", "mode": mode, "mission": mission,
                      "mission_acked": mission_acked}), flush=True)


if __name__ == "__main__":
    main()
