#!/usr/bin/env python3
"""Brace and drill a Stinger over Zenoh from Python, with only `eclipse-zenoh` and `msgpack`.

    pip install eclipse-zenoh==1.10.2 msgpack
    python3 examples/mission.py --connect tcp/127.0.0.1:7447 --id s1
    python3 examples/mission.py --zenoh-config certs/mission-ops/zenoh.json5 --id s1   # secure

Payloads are MessagePack maps with named fields (wire contract v1). A command's reply says
accepted (with a goal id) or rejected (an error reply with a code and a reason); the goal's
progress comes on `events` and `status`. Exit code: 0 when the mission ended well.
"""

import argparse
import json
import os
import sys
import time

try:
    import msgpack
    import zenoh
except ImportError as e:  # say how to install, rather than a bare traceback
    sys.exit(f"error: {e}. Install the two packages: pip install eclipse-zenoh==1.10.2 msgpack")

MSGPACK = zenoh.Encoding("application/msgpack")


def open_session(args):
    # Secure mode (docs/security.md): the subject's configuration from `stingerctl certs`
    # (QUIC with its certificate, its password, the access-control policy).
    conf = zenoh.Config.from_file(args.zenoh_config) if args.zenoh_config else zenoh.Config()
    if args.mode or not args.zenoh_config:
        conf.insert_json5("mode", json.dumps(args.mode or "peer"))
    if args.connect:
        conf.insert_json5("connect/endpoints", json.dumps(args.connect))
        conf.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(conf)


def ask(session, key, body=None, timeout_s=5.0):
    """One query; returns (ok, decoded reply)."""
    payload = msgpack.packb(body if body is not None else {})
    for reply in session.get(key, payload=payload, encoding=MSGPACK, timeout=timeout_s):
        if reply.ok is not None:
            return True, msgpack.unpackb(reply.ok.payload.to_bytes())
        return False, msgpack.unpackb(reply.err.payload.to_bytes())
    raise RuntimeError(f"no reply on {key}: is the robot up?")


def wait_for_robot(session, base, timeout_s):
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        if any(r.ok is not None for r in session.liveliness().get(base, timeout=1.0)):
            return
        time.sleep(0.1)
    raise RuntimeError(f"robot {base} did not appear in {timeout_s} s")


def status(session, base):
    ok, report = ask(session, f"{base}/status")
    if not ok:
        raise RuntimeError(f"status refused: {report}")
    return report


def command(session, base, verb, body=None):
    ok, reply = ask(session, f"{base}/cmd/{verb}", body)
    if not ok or reply.get("result") != "accepted":
        raise RuntimeError(f"{verb} rejected: {reply.get('code')}: {reply.get('reason')}")
    return reply["goal_id"]


def wait_goal(session, base, goal_id, timeout_s):
    """Follows the goal on `status` until it ends; returns its final goal status."""
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        goal = status(session, base).get("goal")
        if goal and goal["goal_id"] == goal_id and goal["state"] != "active":
            return goal
        time.sleep(0.2)
    raise RuntimeError(f"goal {goal_id} still running after {timeout_s} s")


def mission(session, args):
    """Brace and drill; True when both ended well."""
    base = f"{args.namespace}/stinger/{args.id}"

    def on_event(sample):
        try:
            event = msgpack.unpackb(sample.payload.to_bytes())
            body = event["event"]
        except Exception:  # a sample that does not decode is skipped, never the end of the run
            return
        if body.get("kind") == "phase_changed":
            print(f"[{event['time_s']:8.2f} s] {body['from']} -> {body['to']}", flush=True)

    events = session.declare_subscriber(f"{base}/events", on_event)
    try:
        wait_for_robot(session, base, 10.0)
        print(f"{args.id} is {status(session, base)['phase']}", flush=True)
        ok = True
        for n, (verb, body) in enumerate([
            ("brace", {}),
            ("drill", {"depth_m": args.depth_mm / 1000.0, "thrust_n": args.thrust_n}),
        ]):
            # A request id of our own: sent again after a lost reply, it is the same request.
            body = dict(body, request_id=f"mission.py-{os.getpid()}-{time.time_ns()}-{n}")
            goal_id = command(session, base, verb, body)
            goal = wait_goal(session, base, goal_id, args.timeout_s)
            print(f"{verb}: goal {goal_id} {goal['state']} ({goal['message']})", flush=True)
            ok = ok and goal["state"] in ("succeeded", "halted")
            if not ok:
                break
        s = status(session, base)
        c, l, r = s["forces"]["leg_force_n"]
        print(
            f"result: phase {s['phase']}, depth {s['drill_depth_m'] * 1000:.1f} mm, "
            f"legs C {c:.0f} L {l:.0f} R {r:.0f} N, bit {s['forces']['bit_force_n']:.0f} N",
            flush=True,
        )
        return ok
    finally:
        events.undeclare()


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--id", default="s1")
    p.add_argument("--namespace", default="fleet")
    p.add_argument("--mode", default=None, choices=["peer", "client"],
                   help="peer by default, or the --zenoh-config's mode")
    p.add_argument("--zenoh-config", help="a Zenoh json5 configuration (secure mode)")
    p.add_argument("--connect", action="append", default=[])
    p.add_argument("--depth-mm", type=float, default=50.0)
    p.add_argument("--thrust-n", type=float, default=1200.0)
    p.add_argument("--timeout-s", type=float, default=300.0)
    args = p.parse_args()

    session = open_session(args)
    try:
        ok = mission(session, args)
    except RuntimeError as e:
        # Every error ends the script: the session is closed on the way out (an open Zenoh
        # session would keep the interpreter alive).
        print(f"error: {e}", file=sys.stderr, flush=True)
        ok = False
    finally:
        session.close()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
