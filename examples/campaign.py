#!/usr/bin/env python3
"""Run a campaign file against a running fleet from Python, with only `eclipse-zenoh` and `msgpack`.

    pip install eclipse-zenoh==1.10.2 msgpack
    python3 examples/campaign.py --file fleet/campaigns/koutzi-sample.toml --connect tcp/127.0.0.1:7447

The same campaign as `stingerctl campaign` (docs/fleet.md), one site at a time: for each site a
deployment robot grips the Stinger (`grip`; a braced Stinger is released into the grip first),
lifts it (`lift`) and places it (`place {site}`: the planner's plan, or a refusal with its
reason: the site is skipped); the Stinger braces with the plan's side angles and thrust capacity
(the hand-over between the two robots runs by itself) and drills. A Stinger that faults is reset
and released into the deployer's grip, its site failed. Prints a row per site; exit code 0 when
every site was drilled or skipped with a reason, 1 otherwise.
"""

import argparse
import json
import sys
import time
import tomllib
from pathlib import Path

import msgpack
import zenoh

MSGPACK = zenoh.Encoding("application/msgpack")


def open_session(args):
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(args.mode))
    if args.connect:
        conf.insert_json5("connect/endpoints", json.dumps(args.connect))
        conf.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(conf)


class Failed(Exception):
    """A step of a site did not go as it must."""


class Skipped(Exception):
    """The planner refused the site."""


class Fleet:
    def __init__(self, session, namespace, timeout_s):
        self.session = session
        self.ns = namespace
        self.timeout_s = timeout_s

    def ask(self, key, body=None):
        payload = msgpack.packb(body if body is not None else {})
        for reply in self.session.get(key, payload=payload, encoding=MSGPACK, timeout=10.0):
            if reply.ok is not None:
                return True, msgpack.unpackb(reply.ok.payload.to_bytes())
            return False, msgpack.unpackb(reply.err.payload.to_bytes())
        raise Failed(f"no reply on {key}: is the robot up?")

    def wait_for(self, role, rid, timeout_s=20.0):
        key = f"{self.ns}/{role}/{rid}"
        deadline = time.time() + timeout_s
        while time.time() < deadline:
            if any(r.ok is not None for r in self.session.liveliness().get(key, timeout=1.0)):
                return
            time.sleep(0.1)
        raise RuntimeError(f"{key} did not appear in {timeout_s} s")

    def status(self, role, rid):
        ok, report = self.ask(f"{self.ns}/{role}/{rid}/status")
        if not ok:
            raise Failed(f"{role} {rid} status refused: {report}")
        return report

    def goal(self, role, rid, verb, body=None):
        """Sends a verb and follows its goal on `status` to the end; returns the final goal."""
        ok, reply = self.ask(f"{self.ns}/{role}/{rid}/cmd/{verb}", body)
        if not ok or reply.get("result") != "accepted":
            raise Failed(f"{rid} {verb} refused: {reply.get('code')}: {reply.get('reason')}")
        goal_id = reply["goal_id"]
        if goal_id is None:
            return None
        deadline = time.time() + self.timeout_s
        while time.time() < deadline:
            goal = self.status(role, rid).get("goal")
            if goal and goal["goal_id"] == goal_id and goal["state"] != "active":
                return goal
            time.sleep(0.1)
        raise Failed(f"{rid} {verb}: goal {goal_id} still running after {self.timeout_s} s")

    def command(self, role, rid, verb):
        ok, reply = self.ask(f"{self.ns}/{role}/{rid}/cmd/{verb}", {})
        if not ok or reply.get("result") != "accepted":
            raise Failed(f"{rid} {verb} refused: {reply.get('code')}: {reply.get('reason')}")


def load(path):
    campaign = tomllib.loads(Path(path).read_text())
    mine_path = (Path(path).parent / campaign["mine"]).resolve()
    mine = tomllib.loads(mine_path.read_text())
    sites = {s["id"]: s for s in mine.get("sites", [])}
    chosen = campaign.get("sites", "all")
    order = [s["id"] for s in mine.get("sites", [])] if chosen == "all" else list(chosen)
    for sid in order:
        if sid not in sites:
            raise SystemExit(f"campaign: site {sid} is not in the mine ({', '.join(sites)})")
    drill = campaign.get("drill", {})
    for sid in order:
        s = sites[sid]
        s.setdefault("depth_m", 0.1)
        s.setdefault("thrust_n", 300.0)
        if "depth_mm" in drill:
            s["depth_m"] = drill["depth_mm"] / 1000.0
        if "thrust_n" in drill:
            s["thrust_n"] = drill["thrust_n"]
    return campaign, mine, [sites[sid] for sid in order]


def next_pairs(campaign, mine, sites):
    """Yields (stinger, site) in campaign order: explicit owners, or the nearest free Stinger."""
    robots = campaign["robots"]
    assign = campaign.get("rules", {}).get("assign", "auto")
    where = {s: mine.get("depot_station_m", 0.0) for s in robots["stingers"]}
    pending = list(sites)
    while pending:
        if assign == "auto":
            # The Stinger and site closest together, ties in campaign order.
            stinger, site = min(
                ((st, si) for si in pending for st in where),
                key=lambda p: abs(p[1]["station_m"] - where[p[0]]),
            )
        else:
            site = pending[0]
            owners = [st for st, own in assign.items() if site["id"] in own]
            stinger = owners[0]
        pending.remove(site)
        yield stinger, site
        where[stinger] = site["station_m"]


def run_site(fleet, deployer, stinger, site, held):
    """One site; returns the row. `held[stinger]` is None, "gripped" or "lifted"."""
    row = {"site": site["id"], "stinger": stinger, "outcome": "failed", "reason": "", "depth_mm": 0.0}
    start = time.time()
    if held.get(stinger) is None:
        g = fleet.goal("deployer", deployer, "grip", {"stinger": stinger})
        if g["state"] != "succeeded":
            raise Failed(f"grip: {g['message']}")
        held[stinger] = "gripped"
        if fleet.status("stinger", stinger)["phase"] != "stowed":
            g = fleet.goal("stinger", stinger, "release")
            if g["state"] != "succeeded":
                raise Failed(f"release: {g['message']}")
    if held[stinger] == "gripped":
        g = fleet.goal("deployer", deployer, "lift")
        if g["state"] != "succeeded":
            raise Failed(f"lift: {g['message']}")
        held[stinger] = "lifted"
    # The hole the campaign drills is the hole the planner judges.
    place = {"site": site["id"], "depth_m": site["depth_m"], "thrust_n": site["thrust_n"]}
    g = fleet.goal("deployer", deployer, "place", place)
    outcome = g.get("outcome") or {}
    if g["state"] != "succeeded":
        if outcome.get("plan_refused") is not None:
            raise Skipped(outcome.get("reason", g["message"]))
        raise Failed(f"place: {g['message']}")
    held[stinger] = "gripped"
    plan = outcome["plan"]
    row["pose"] = plan["pose"]
    row["capacity_n"] = plan["thrust_capacity_n"]
    brace_with(fleet, stinger, plan)
    held[stinger] = None
    row["brace_n"] = fleet.status("stinger", stinger)["forces"]["leg_force_n"]
    thrust = min(site["thrust_n"], plan["thrust_capacity_n"])
    g = fleet.goal("stinger", stinger, "drill", {"depth_m": site["depth_m"], "thrust_n": thrust})
    row["depth_mm"] = fleet.status("stinger", stinger)["drill_depth_m"] * 1000.0
    if g["state"] not in ("succeeded", "halted"):
        raise Failed(f"drill: {g['message']}")
    # The goal's own word: succeeded (drilled to depth) or halted (stopped safely short).
    row["outcome"] = g["state"]
    row["reason"] = "" if g["state"] == "succeeded" else g["message"]
    row["time_s"] = time.time() - start
    return row


def brace_with(fleet, stinger, plan):
    g = fleet.goal(
        "stinger",
        stinger,
        "brace",
        {"side_angle_target_rad": plan["side_angles_rad"], "thrust_capacity_n": plan["thrust_capacity_n"]},
    )
    if g["state"] != "succeeded":
        raise Failed(f"brace: {g['message']}")


def park(fleet, deployer, stinger, site_id, held):
    """A Stinger left on the deployer: placed and braced again at a site it braced at, so the
    deployer can take another."""
    g = fleet.goal("deployer", deployer, "place", {"site": site_id})
    if g["state"] != "succeeded":
        raise Failed(f"park {stinger} at {site_id}: {g['message']}")
    held[stinger] = "gripped"
    brace_with(fleet, stinger, g["outcome"]["plan"])
    held[stinger] = None


def recover(fleet, deployer, stinger, held):
    """A faulted Stinger: gripped (if not held), reset, released into the grip."""
    s = fleet.status("stinger", stinger)
    if s["phase"] == "stowed":
        return
    if held.get(stinger) is None:
        fleet.goal("deployer", deployer, "grip", {"stinger": stinger})
        held[stinger] = "gripped"
    if s["phase"] in ("fault", "e_stop"):
        fleet.command("stinger", stinger, "reset")
    g = fleet.goal("stinger", stinger, "release")
    if g["state"] != "succeeded":
        raise Failed(f"release: {g['message']}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--file", required=True, help="the campaign file (TOML)")
    p.add_argument("--mode", default="peer", choices=["peer", "client"])
    p.add_argument("--connect", action="append", default=[])
    p.add_argument("--timeout-s", type=float, default=300.0, help="longest one goal may take")
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = p.parse_args()

    campaign, mine, sites = load(args.file)
    robots = campaign["robots"]
    ns = campaign.get("namespace", "fleet")
    session = open_session(args)
    fleet = Fleet(session, ns, args.timeout_s)
    for s in robots["stingers"]:
        fleet.wait_for("stinger", s)
    for d in robots["deployers"]:
        fleet.wait_for("deployer", d)
    deployer = robots["deployers"][0]

    rows, held, braced_at = [], {}, {}
    for stinger, site in next_pairs(campaign, mine, sites):
        print(f"{stinger} -> site {site['id']} ({site['station_m']:.1f} m)", flush=True)
        for other, how in list(held.items()):
            if other != stinger and how is not None and other in braced_at:
                park(fleet, deployer, other, braced_at[other], held)
        try:
            row = run_site(fleet, deployer, stinger, site, held)
        except Skipped as e:
            row = {"site": site["id"], "stinger": stinger, "outcome": "skipped", "reason": str(e), "depth_mm": 0.0}
        except Failed as e:
            row = {"site": site["id"], "stinger": stinger, "outcome": "failed", "reason": str(e), "depth_mm": 0.0}
            try:
                recover(fleet, deployer, stinger, held)
            except Failed as why:
                row["reason"] += f"; not recovered: {why}"
        if row["outcome"] in ("succeeded", "halted"):
            braced_at[stinger] = site["id"]
        print(f"site {row['site']}: {row['outcome']} {row['reason']}".rstrip(), flush=True)
        rows.append(row)

    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        print(f"{'site':<16} {'stinger':<8} {'depth':>8}  outcome")
        for r in rows:
            why = f": {r['reason']}" if r["reason"] else ""
            print(f"{r['site']:<16} {r['stinger']:<8} {r['depth_mm']:>6.1f}mm  {r['outcome']}{why}")
    ok = all(r["outcome"] == "succeeded" or (r["outcome"] in ("halted", "skipped") and r["reason"]) for r in rows)
    print(f"campaign: {'succeeded' if ok else 'a site failed'}", flush=True)
    session.close()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
