#!/usr/bin/env python3
"""Issue 18's fleet-bus figure with whole missions: ten vehicle processes (`kestrel mission run
--mqtt`) on one real mosquitto broker, watched by `kestrel fleet watch` with a persistent session;
the broker is killed (SIGKILL) mid-flight and restarted. Checks that every chart transition (QoS 1,
exactly once) of every vehicle arrives exactly once — those published while the broker was down and
after it restarted included — that every vehicle reconnected and published after the restart, and
that the flights did not notice: each vehicle's trace, telemetry and summary are byte-identical to a
run without a broker. A late subscriber then gets every vehicle's retained state and offline status.

Mid-flight is made certain, not hoped for: each vehicle is frozen (SIGSTOP) as soon as its first
message arrives (with ten flights on two cores, waiting for a later one can let a flight finish before
it is seen), and the broker is killed once all ten are frozen. Half of them are thawed (SIGCONT) while
it is down: they fly on and queue what they publish (a quick one may even finish its flight before the
broker is back, so for these "published after the restart" is not required). The broker comes back
0.5 s later, and only then is the other half thawed: their connections died while they were frozen,
so they reconnect and publish nearly all of their flight after the restart - certainly, whatever the
machine's load. fleet_lockstep_test.py does the same with time under the test's control.

usage: fleet_scenario_test.py KESTREL
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fleet_harness import (finish, Broker, Watch, check, check_transitions, failures, fleet_stats,  # noqa: E402
                           transitions_of, wait_for)

KESTREL = sys.argv[1]
AREA = "58.3950,15.5780,58.3960,15.5795"
N = 10


def main():
    tmp = tempfile.mkdtemp(prefix="kestrel-fleet-scenario-")
    broker = Broker(tmp)
    procs, frozen, watch = {}, set(), None
    try:
        # The flight without a broker: what every vehicle must reproduce byte for byte.
        ref = os.path.join(tmp, "ref")
        r = subprocess.run([KESTREL, "mission", "run", "--area", AREA, "--out", ref], capture_output=True, text=True)
        check(r.returncode == 0, f"reference flight: {r.returncode} {r.stderr}")
        expected = transitions_of(os.path.join(ref, "trace.jsonl"))
        check(len(expected) >= 5, f"the reference flight has {len(expected)} transitions")

        def freeze(m):
            v = m["vehicle"]
            if v in procs and v not in frozen:
                os.kill(procs[v].pid, signal.SIGSTOP)
                frozen.add(v)

        watch = Watch(KESTREL, broker, "scen", tmp, on_line=freeze)
        broker.wait_saved()  # else the restarted broker drops what comes before the watcher is back
        errs = {}
        for i in range(N):
            v = f"v{i}"
            errs[v] = os.path.join(tmp, f"{v}.err")
            procs[v] = subprocess.Popen([KESTREL, "mission", "run", "--area", AREA, "--out", os.path.join(tmp, v),
                                         "--mqtt", broker.address(), "--fleet", "scen", "--name", v],
                                        stdout=subprocess.DEVNULL, stderr=open(errs[v], "w"))
        wait_for(lambda: len(frozen) == N, 180, "every vehicle published")
        done = {v: open(errs[v]).read()[-300:] for v, p in procs.items() if p.poll() is not None}
        check(not done, f"every vehicle is still flying when the broker dies (ended: {done})")
        time.sleep(0.3)  # whatever the broker had, it has delivered
        broker.kill()
        while_down = {f"v{i}" for i in range(N // 2)}
        for v in while_down:
            os.kill(procs[v].pid, signal.SIGCONT)
        time.sleep(0.5)
        broker.start()
        for v, p in procs.items():
            if v not in while_down:
                os.kill(p.pid, signal.SIGCONT)
        for v, p in procs.items():
            try:
                p.wait(timeout=300)
            except subprocess.TimeoutExpired:
                p.kill()
            check(p.returncode == 0, f"{v} exit status {p.returncode}: {open(errs[v]).read()[-500:]}")
        wait_for(lambda: watch.offline(procs), 30, "every vehicle said offline")
        time.sleep(0.3)
        figures = watch.stop()

        after = 0
        for v in procs:
            out = os.path.join(tmp, v)
            for f in ("trace.jsonl", "telemetry.csv", "summary.json"):
                check(open(os.path.join(out, f), "rb").read() == open(os.path.join(ref, f), "rb").read(),
                      f"{v}: {f} differs from the flight without a broker")
            after += check_transitions(v, watch.of(v, "transition"), expected, fleet_stats(errs[v]),
                                       require_after=v not in while_down)
            check(len(watch.of(v, "state")) >= 10, f"{v}: {len(watch.of(v, 'state'))} state messages")
        print(f"fleet scenario: {N} missions, {len(expected)} transitions each, {after} published after the "
              f"restart, all arrived once; watch {figures}")

        # A late subscriber gets each vehicle's retained last state and its offline status at once.
        r = subprocess.run([KESTREL, "fleet", "watch", "--broker", broker.address(), "--fleet", "scen",
                            "--count", str(2 * N)], capture_output=True, text=True, timeout=30)
        late = [json.loads(line) for line in r.stdout.splitlines()]
        check(len(late) == 2 * N and all(m["retained"] for m in late), f"late watch: {len(late)} retained lines")
        check({m["vehicle"] for m in late if m["kind"] == "state"} == set(procs), "every vehicle's state is retained")
    finally:
        for p in procs.values():
            if p.poll() is None:
                os.kill(p.pid, signal.SIGCONT)
                p.kill()
        if watch:
            watch.kill()
        broker.kill()
    return finish(tmp)


if __name__ == "__main__":
    sys.exit(main())
