#!/usr/bin/env python3
"""The fleet-bus figure with time under the test's control: ten `kestrel sim serve --lockstep --mqtt`
vehicles, each flown through the flight command protocol (take off, go to a point, come back, land),
on one real mosquitto broker watched by `kestrel fleet watch`. Between the go-to and the return the
broker is killed (SIGKILL); the return is flown while it is down — every lockstep step completes (the
flight loop never waits for the network) — and the broker restarts (and every vehicle reconnects)
before the landing. Checks: each
vehicle's chart trace is byte-identical to the same script flown without a broker; every transition
arrives exactly once (those of the outage and after the restart included); and an eleventh vehicle
killed with SIGKILL leaves its last will, status offline, retained on the broker.

usage: fleet_lockstep_test.py KESTREL SOURCE_DIR
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

KESTREL, SRC = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(SRC, "scripts", "kernel"))
from fleet_harness import (finish, Broker, Watch, check, check_transitions, failures, fleet_stats,  # noqa: E402
                           transitions_of, wait_for)
from flight_client import FlightClient  # noqa: E402

N = 10
HOME = (58.3950, 15.5780)


def serve(tmp, name, broker=None):
    args = [KESTREL, "sim", "serve", "--lockstep", "--token", "t0k", "--trace", os.path.join(tmp, f"{name}.jsonl")]
    if broker:
        args += ["--mqtt", broker.address(), "--fleet", "lock", "--name", name]
    err = os.path.join(tmp, f"{name}.err")
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=open(err, "w"), text=True)
    port = json.loads(p.stdout.readline())["port"]
    return p, FlightClient(port, "t0k"), err


def fly(c, i, seconds):
    check(c.wait(c.send({"cmd": "step", "seconds": seconds}), timeout=60) == "done", f"step {seconds} s of vehicle {i}")


def outbound(c, i):
    c.send({"cmd": "takeoff", "alt_m": 15})
    fly(c, i, 25)
    c.send({"cmd": "goto", "lat": HOME[0] + 0.0004, "lon": HOME[1], "alt_m": 20, "speed_mps": 6})
    fly(c, i, 15)


def back(c, i):
    c.send({"cmd": "goto", "lat": HOME[0], "lon": HOME[1], "alt_m": 20, "speed_mps": 6})
    fly(c, i, 20)


def land(c, i):
    c.send({"cmd": "land"})
    fly(c, i, 40)


def stop(p, what):
    p.send_signal(signal.SIGTERM)
    p.wait(timeout=30)
    check(p.returncode == 0, f"{what}: exit status {p.returncode}")


def main():
    tmp = tempfile.mkdtemp(prefix="kestrel-fleet-lockstep-")
    broker = Broker(tmp)
    procs, watch = {}, None
    try:
        p, c, _ = serve(tmp, "ref")
        for phase in (outbound, back, land):
            phase(c, "ref")
        stop(p, "reference vehicle")
        expected = transitions_of(os.path.join(tmp, "ref.jsonl"))
        check(len(expected) >= 5, f"the reference flight has {len(expected)} transitions")

        watch = Watch(KESTREL, broker, "lock", tmp)
        broker.wait_saved()
        clients, errs = {}, {}
        for i in range(N):
            v = f"s{i}"
            procs[v], clients[v], errs[v] = serve(tmp, v, broker)
        for v, c in clients.items():
            outbound(c, v)
        time.sleep(0.5)  # whatever the broker had, it has delivered
        broker.kill()
        for v, c in clients.items():  # flown while the broker is down: every step completes
            back(c, v)
        broker.start()
        # Every vehicle back on the broker (its second status online) before the landing is flown, so
        # the landing's transitions are published after the restart in the strictest sense.
        # Distinct seqs: the watcher's own reconnection brings the retained copy of the first one again.
        wait_for(lambda: all(len({m["seq"] for m in watch.of(v, "status") if m["data"].get("online")}) >= 2 for v in procs),
                 30, "every vehicle reconnected")
        for v, c in clients.items():
            land(c, v)
        for v, p in procs.items():
            stop(p, v)
        wait_for(lambda: watch.offline(procs), 30, "every vehicle said offline")

        # The last will: a vehicle that dies without a word is reported offline by the broker.
        p, c, _ = serve(tmp, "doomed", broker)
        wait_for(lambda: any(m["data"].get("online") for m in watch.of("doomed", "status")), 10, "doomed is online")
        p.kill()
        p.wait()
        wait_for(lambda: any(m["data"].get("will") for m in watch.of("doomed", "status")), 20,
                 "the broker published doomed's last will")
        figures = watch.stop()

        after = 0
        for v in procs:
            check(open(os.path.join(tmp, f"{v}.jsonl"), "rb").read() == open(os.path.join(tmp, "ref.jsonl"), "rb").read(),
                  f"{v}: its chart trace differs from the flight without a broker")
            after += check_transitions(v, watch.of(v, "transition"), expected, fleet_stats(errs[v]))
            tele = watch.of(v, "telemetry")
            check(len(tele) > 100 and all(m["data"]["mode"] for m in tele), f"{v}: {len(tele)} telemetry messages")
        print(f"fleet lockstep: {N} vehicles, {len(expected)} transitions each, {after} published after the restart, "
              f"all arrived once; last will seen; watch {figures}")
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
        if watch:
            watch.kill()
        broker.kill()
    return finish(tmp)


if __name__ == "__main__":
    sys.exit(main())
