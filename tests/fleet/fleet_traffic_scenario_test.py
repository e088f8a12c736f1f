#!/usr/bin/env python3
"""The traffic loop across processes on the fleet bus (issue 18 with issue 16): `kestrel mission traffic
--mqtt` (two UAVs over a crossing of a small SUMO scene made at test time, as cli.mission_traffic makes
it) publishes; `kestrel traffic --from-mqtt` in another process reasons on its `track` messages online;
`kestrel fleet watch` sees everything. Both subscribers have persistent sessions. The mission is frozen
(SIGSTOP) at its first tracked position, the broker killed (SIGKILL) once it has saved its sessions,
the mission thawed while the broker is down (it tracks on, its publisher queues) and the broker back
0.5 s later.

0. Bad fleet options exit 2 before anything is written.
1. The mission's outputs are byte-identical without --mqtt, with it (broker killed and restarted) and
   with --mqtt to a port where no broker listens.
2. Every tracked position arrives at the watcher exactly once, in tracks.csv order and value, some of
   them published after the restart; the chart's transitions as the trace has them, once each; every
   traffic event of events.jsonl once, a crossing's at the crossing's centre as offline; each UAV's
   telemetry, state and status.
3. The online reasoning got every position (none late) and wrote exactly the events `kestrel traffic
   --tracks DIR/tracks.csv` writes offline, byte for byte; and the same events (types, cars, times,
   order, and place: both put an event where traffic::event_place says) as the mission's own
   events.jsonl, whose lines the bus carries unchanged. It stopped by itself (--until-offline) after the mission said offline.

usage: fleet_traffic_scenario_test.py KESTREL_BINARY SOURCE_DIR   (exit 77 without SUMO)
"""
import csv
import filecmp
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fleet_harness import (Broker, Watch, check, check_transitions, finish, fleet_stats, free_port,  # noqa: E402
                           transitions_of, wait_for)

FLEET = "roads"
OUTPUTS = ["tracks.csv", "positions.csv", "events.jsonl", "event_latency.csv", "telemetry.jsonl", "trace.jsonl",
           "tracks_map.csv", "summary.json", "scene.png", "events.geojson"]


def no_where(e):
    return {k: v for k, v in e.items() if k not in ("lat", "lon")}


def main():
    kestrel, src = sys.argv[1], sys.argv[2]
    if not shutil.which("sumo") or not shutil.which("netconvert"):
        print("SKIP: SUMO (Debian package sumo) is not installed")
        return 77
    tmp = tempfile.mkdtemp(prefix="kestrel-fleet-traffic-scenario-")
    scene = os.path.join(tmp, "scene")
    r = subprocess.run(["/usr/bin/python3", os.path.join(src, "scripts/traffic/mission_scene.py"), scene, "--seed", "11",
                        "--duration", "40", "--area-half-m", "60"], capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        print("FAIL: mission_scene.py:", r.stderr)
        return 1
    roads = os.path.join(scene, "roads.geojson")
    mission = [kestrel, "mission", "traffic", "--roads", roads, "--fcd", os.path.join(scene, "fcd.xml"), "--area",
               os.path.join(scene, "area.geojson")]

    def fly(name, *extra):
        out = os.path.join(tmp, name)
        return out, subprocess.Popen(mission + ["--out", out, *extra], stdout=subprocess.DEVNULL,
                                     stderr=open(out + ".err", "w"))

    for bad, what in ((["--mqtt", "nope"], "HOST:PORT"), (["--fleet", FLEET], "--fleet goes with --mqtt"),
                      (["--mqtt", "127.0.0.1:1", "--name", "a/b"], "--name expects")):
        out = os.path.join(tmp, "bad")
        r = subprocess.run(mission + ["--out", out, *bad], capture_output=True, text=True, timeout=120)
        check(r.returncode == 2 and what in r.stderr and not os.path.exists(out),
              f"mission traffic {bad}: exit {r.returncode} {r.stderr!r}, nothing written")
    base, p = fly("base")
    p.wait(timeout=300)
    check(p.returncode == 0, f"mission without --mqtt: exit {p.returncode}")

    broker = Broker(tmp)
    frozen = threading.Event()
    flight = {}

    def on_line(m):  # on the watcher's thread: freeze the mission at its first tracked position
        if m["kind"] == "track" and not frozen.is_set() and "proc" in flight:
            flight["proc"].send_signal(signal.SIGSTOP)
            frozen.set()

    watch = Watch(kestrel, broker, FLEET, tmp, on_line)
    online_err, online_events = os.path.join(tmp, "online.err"), os.path.join(tmp, "online.jsonl")
    online = subprocess.Popen([kestrel, "traffic", "--roads", roads, "--from-mqtt", broker.address(), "--fleet", FLEET,
                               "--client-id", "test-traffic", "--until-offline", "--events", online_events],
                              stdout=subprocess.DEVNULL, stderr=open(online_err, "w"))
    try:
        wait_for(lambda: "connected to" in open(online_err).read(), 10, "kestrel traffic --from-mqtt connects")
        live, p = fly("live", "--mqtt", broker.address(), "--fleet", FLEET, "--name", "uav")
        flight["proc"] = p
        if wait_for(frozen.is_set, 120, "the mission published a tracked position"):
            broker.wait_saved()
            broker.kill()
            p.send_signal(signal.SIGCONT)
            time.sleep(0.5)
            broker.start()
        p.wait(timeout=300)
        check(p.returncode == 0, f"mission with --mqtt: exit {p.returncode}")
        try:
            online.wait(timeout=60)
        except subprocess.TimeoutExpired:
            check(False, "kestrel traffic --until-offline did not stop after the mission said offline")
            online.kill()
            online.wait()
        check(online.returncode == 0, f"kestrel traffic --from-mqtt: exit {online.returncode}")
        wait_for(lambda: watch.offline(["uav-0", "uav-1"]), 20, "both UAVs said offline")
        watch_figures = watch.stop()
    finally:
        watch.kill()
        if online.poll() is None:
            online.kill()
        broker.kill()

    down, p = fly("down", "--mqtt", f"127.0.0.1:{free_port()}", "--fleet", FLEET, "--name", "uav")
    p.wait(timeout=300)
    check(p.returncode == 0, f"mission with --mqtt and no broker: exit {p.returncode}")

    # 1. The flight's outputs do not depend on the bus.
    for f in OUTPUTS:
        for other in (live, down):
            check(filecmp.cmp(os.path.join(base, f), os.path.join(other, f), shallow=False),
                  f"{f} differs between {os.path.basename(base)} and {os.path.basename(other)}")

    # 2. What the watcher saw.
    rows = list(csv.DictReader(open(os.path.join(live, "tracks.csv"))))
    stats = fleet_stats(live + ".err")
    tracks = watch.of("uav-0", "track")
    seqs = [m["seq"] for m in tracks]
    check(len(seqs) == len(set(seqs)), "a track message arrived twice")
    tracks.sort(key=lambda m: m["seq"])
    got = [(m["data"]["t"], m["data"]["track_id"], m["data"]["lat"], m["data"]["lon"]) for m in tracks]
    want = [(float(r["t"]), r["track_id"], float(r["lat"]), float(r["lon"])) for r in rows]
    check(got == want, f"track messages ({len(got)}) differ from tracks.csv ({len(want)} rows)")
    check(all(len(m["data"].get("cov_ne_m2", [])) == 3 for m in tracks), "every track message carries its covariance")
    check(not watch.of("uav-1", "track"), "tracks come from uav-0 only (the mission's one tracker)")
    if stats and len(stats["first_seq"]) >= 2:
        check(any(s >= stats["first_seq"][1] for s in seqs), "no track was published after the broker's restart")
    # The chart may make no transition after its start (it follows only a reckless overtake): none is
    # required after the restart, the tracks are.
    check_transitions("uav-0", watch.of("uav-0", "transition"), transitions_of(os.path.join(live, "trace.jsonl")), stats,
                      require_after=False)
    check(not watch.of("uav-1", "transition"), "the chart's transitions come from uav-0 only (the mission's one chart)")
    mission_events = [json.loads(x) for x in open(os.path.join(live, "events.jsonl"))]
    bus_events = sorted(watch.of("uav-0", "event"), key=lambda m: m["seq"])
    check([m["data"] for m in bus_events] == mission_events, "the bus's events differ from events.jsonl")
    check(all("lat" in e and "lon" in e for e in mission_events), "every event of events.jsonl says where it happened")
    check(all("lat" in m["data"] for m in bus_events if "crossing" in m["data"]), "every crossing event says where")
    for v in ("uav-0", "uav-1"):
        check(len(watch.of(v, "telemetry")) > 100 and watch.of(v, "state"), f"{v}: telemetry and state")
        check(any(m["data"]["online"] for m in watch.of(v, "status")), f"{v}: status online")
    print("fleet watch:", watch_figures)

    # 3. The online reasoning against the offline one and the mission's own.
    offline = subprocess.run([kestrel, "traffic", "--roads", roads, "--tracks", os.path.join(live, "tracks.csv")],
                             capture_output=True, text=True, timeout=300)
    check(offline.returncode == 0 and offline.stdout, "offline kestrel traffic")
    got = open(online_events).read() if os.path.exists(online_events) else ""
    check(got == offline.stdout, f"online events differ from offline ones:\n{got}\nvs\n{offline.stdout}")
    check([no_where(json.loads(x)) for x in got.splitlines()] == [no_where(e) for e in mission_events],
          "online events differ from the mission's events.jsonl (lat/lon aside)")
    # Where: one rule (traffic::event_place) for the mission, the bus and the offline run - a crossing's
    # events at its centre, the others where the first car was observed at the event's end.
    for m, x in zip(bus_events, got.splitlines()):
        e = json.loads(x)
        check((m["data"].get("lat"), m["data"].get("lon")) == (e.get("lat"), e.get("lon")),
              f"{e['type']} at t={e.get('t', e.get('t_end'))}: at the same place on the bus as offline")
    summary = [x for x in open(online_err).read().splitlines() if x.startswith("kestrel traffic: {")]
    s = json.loads(summary[-1][len("kestrel traffic: "):]) if summary else {}
    check(s.get("positions") == len(rows) and s.get("tracks_received") == len(rows), f"every position reasoned on once: {s}")
    check(s.get("bus_late") == 0 and s.get("late") == 0 and s.get("malformed") == 0, f"none late or malformed: {s}")
    check(s.get("connects", 0) >= 2, f"the online reasoning reconnected after the restart: {s}")
    print(f"{len(rows)} tracked positions, {len(mission_events)} events; online: {s}")
    return finish(tmp)


if __name__ == "__main__":
    sys.exit(main())
