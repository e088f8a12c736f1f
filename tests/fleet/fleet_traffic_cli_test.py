#!/usr/bin/env python3
"""`kestrel traffic --from-mqtt`: the traffic reasoning subscribed to the fleet bus, on a real mosquitto
(fleet_harness.py), with the tracks of tests/traffic/data/overtake_tracks.csv published by a plain MQTT
client as a bus can deliver them: out of order (each position displaced by up to 0.6 s, within the
1 s hold), some delivered twice (same session and seq: the bus's duplicates), ten sent again by
another session while still held (repeats), malformed messages among them, and one position older than the hold.

1. The events written equal, byte for byte, those of `kestrel traffic --tracks` on the same file; every
   duplicate, repeat, late and malformed message is counted (malformed ones reported on stderr naming
   the topic); the run stops by itself (--until-offline) once both publishing sessions said offline.
2. With --mqtt the events are published back (vehicle --name): a `fleet watch` gets each once, equal
   to the written ones.
3. --count N stops after N tracks; SIGTERM stops cleanly (exit 0, the events file complete, the held
   positions reasoned on); --idle S stops S seconds after the last track.
4. Bad options exit 2 before anything is subscribed.

usage: fleet_traffic_cli_test.py KESTREL_BINARY SOURCE_DIR
"""
import csv
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fleet_harness import Broker, Watch, check, envelope, finish, raw_publish, wait_for  # noqa: E402

FLEET = "roads"


def track_messages(rows, vehicle, session, first_seq=1):
    out = []
    for i, r in enumerate(rows):
        data = {"t": float(r["t"]), "track_id": r["track_id"], "lat": float(r["lat"]), "lon": float(r["lon"])}
        out.append((f"kestrel/v1/{FLEET}/{vehicle}/track",
                    envelope("track", FLEET, vehicle, session, first_seq + i, data["t"], data)))
    return out


def offline(vehicle, session, seq):
    return (f"kestrel/v1/{FLEET}/{vehicle}/status", envelope("status", FLEET, vehicle, session, seq, 0.0, {"online": False}))


def subscriber(kestrel, roads, broker, tmp, name, *extra):
    err = os.path.join(tmp, name + ".err")
    events = os.path.join(tmp, name + ".jsonl")
    proc = subprocess.Popen([kestrel, "traffic", "--roads", roads, "--from-mqtt", broker.address(), "--fleet", FLEET,
                             "--events", events, *extra], stdout=subprocess.DEVNULL, stderr=open(err, "w"))
    wait_for(lambda: "connected to" in open(err).read(), 10, f"{name}: kestrel traffic --from-mqtt connects")
    return proc, err, events


def summary(err):
    lines = [x for x in open(err).read().splitlines() if x.startswith("kestrel traffic: {")]
    return json.loads(lines[-1][len("kestrel traffic: "):]) if lines else {}


def main():
    kestrel, src = sys.argv[1], sys.argv[2]
    data = os.path.join(src, "tests/traffic/data")
    roads, tracks = os.path.join(data, "road.geojson"), os.path.join(data, "overtake_tracks.csv")
    tmp = tempfile.mkdtemp(prefix="kestrel-fleet-traffic-")
    want = subprocess.run([kestrel, "traffic", "--roads", roads, "--tracks", tracks], capture_output=True, text=True,
                          timeout=120)
    check(want.returncode == 0 and want.stdout.count("\n") >= 2, f"offline kestrel traffic: {want.stderr}")
    rows = list(csv.DictReader(open(tracks)))
    broker = Broker(tmp)
    try:
        # 1 + 2: the whole file, as a bus can deliver it.
        watch = Watch(kestrel, broker, FLEET, tmp)
        proc, err, events = subscriber(kestrel, roads, broker, tmp, "online", "--until-offline", "--mqtt", broker.address(),
                                       "--name", "reasoner")
        rng = random.Random(7)
        msgs = track_messages(rows, "cam-a", "s1")
        order = sorted(range(len(msgs)), key=lambda i: float(rows[i]["t"]) + rng.uniform(0, 0.6))
        sent, duplicates = [], 0
        for k, i in enumerate(order):
            sent.append(msgs[i])
            if k % 17 == 3:  # the bus delivering it again: same session and seq
                sent.append(msgs[i])
                duplicates += 1
            if k == 100:
                sent += [(f"kestrel/v1/{FLEET}/cam-a/track", b"{not json"),
                         (f"kestrel/v1/{FLEET}/cam-a/track",
                          envelope("track", FLEET, "cam-a", "s1", 10_000, 1.0, {"t": 1.0, "track_id": "9", "lat": 200, "lon": 15})),
                         (f"kestrel/v1/{FLEET}/cam-a/track",
                          envelope("track", FLEET, "cam-a", "s1", 10_001, 1.0, {"t": 1.0, "lat": 58.4, "lon": 15.6}))]
        # Another session sending again the 10 newest positions of the first 300 sent (still held):
        # not the bus's duplicates (another session) but a repeat of the same fix.
        newest = sorted({m for m in sent[:300] if m in msgs}, key=lambda m: -json.loads(m[1])["t_s"])[:10]
        repeats = track_messages([rows[msgs.index(m)] for m in newest], "cam-b", "s2")
        late = track_messages([{"t": "0.05", "track_id": "late-1", "lat": rows[0]["lat"], "lon": rows[0]["lon"]}],
                              "cam-b", "s2", 100)
        raw_publish(broker, sent[:300] + repeats + sent[300:] + late + [offline("cam-a", "s1", 20_000),
                                                                         offline("cam-b", "s2", 200)])
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            check(False, "--until-offline: kestrel traffic did not stop after both sessions said offline")
        check(proc.returncode == 0, f"kestrel traffic --from-mqtt exit status {proc.returncode}: {open(err).read()[-2000:]}")
        got = open(events).read() if os.path.exists(events) else ""
        check(got == want.stdout, f"online events differ from offline:\n{got}\nvs\n{want.stdout}")
        check(not os.path.exists(events + ".partial"), "events.partial left behind")
        s = summary(err)
        check(s.get("positions") == len(rows), f"every position went into the pipeline once: {s}")
        check(s.get("duplicates") == duplicates, f"the bus's duplicates counted ({duplicates}): {s}")
        check(s.get("repeats") == 10 and s.get("bus_late") == 1 and s.get("late") == 0, f"repeats, late: {s}")
        check(s.get("malformed") == 3, f"three malformed messages counted: {s}")
        text = open(err).read()
        check(text.count("kestrel traffic: malformed: kestrel/v1/roads/cam-a/track") == 3,
              f"each malformed message reported with its topic: {text}")
        check("late position of track late-1" in text, "the late position reported")
        wanted = [json.loads(x) for x in want.stdout.splitlines()]
        wait_for(lambda: len(watch.of("reasoner", "event")) == len(wanted), 10, "the events published back arrive")
        check([m["data"] for m in watch.of("reasoner", "event")] == wanted, "published events equal the written ones")
        watch.stop()

        # 3: --count, and SIGTERM.
        proc, err, events = subscriber(kestrel, roads, broker, tmp, "count", "--count", "50")
        raw_publish(broker, track_messages(rows[:80], "cam-c", "s3"))
        proc.wait(timeout=30)
        check(proc.returncode == 0 and summary(err).get("tracks_received") == 50, f"--count 50: {summary(err)}")
        proc, err, events = subscriber(kestrel, roads, broker, tmp, "term")
        raw_publish(broker, track_messages(rows[:40], "cam-d", "s4"))
        time.sleep(0.5)  # let them arrive
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
        check(proc.returncode == 0 and os.path.exists(events), f"SIGTERM: exit {proc.returncode}, events file written")
        check(summary(err).get("positions") == 40, f"SIGTERM: the held positions released: {summary(err)}")
        proc, err, events = subscriber(kestrel, roads, broker, tmp, "idle", "--idle", "1")
        raw_publish(broker, track_messages(rows[:20], "cam-e", "s5"))
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            check(False, "--idle 1: still running 30 s after the last track")
        check(proc.returncode == 0 and summary(err).get("positions") == 20, f"--idle 1: {summary(err)}")

        # 4: bad options.
        for bad in (["--from-mqtt", "nohost"], ["--from-mqtt", broker.address(), "--hold", "-1"],
                    ["--from-mqtt", broker.address(), "--tracks", tracks], ["--tracks", tracks, "--count", "3"],
                    ["--from-mqtt", broker.address(), "--name", "x"]):
            r = subprocess.run([kestrel, "traffic", "--roads", roads, *bad], capture_output=True, text=True, timeout=30)
            check(r.returncode == 2 and r.stderr.strip(), f"{bad}: exit {r.returncode} {r.stderr}")
    finally:
        broker.kill()
    return finish(tmp)


if __name__ == "__main__":
    sys.exit(main())
