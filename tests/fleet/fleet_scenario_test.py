#!/usr/bin/env python3
"""Issue 18's fleet-bus figure: ten vehicle processes (`kestrel mission run --mqtt`) on one real
mosquitto broker, watched by `kestrel fleet watch` with a persistent session; the broker is killed
(SIGKILL) mid-flight and restarted. Checks that every chart transition (QoS 2, exactly once) of every
vehicle arrives exactly once — those published while the broker was down and after it restarted
included — that every vehicle reconnected and published after the restart, and that the flights did
not notice: each vehicle's trace, telemetry and summary are byte-identical to a run without a broker.

Mid-flight is made certain, not hoped for: each vehicle is frozen (SIGSTOP) as soon as its first
message arrives (with ten flights on two cores, waiting for a later one can let a flight finish before
it is seen), the broker is killed once all ten are frozen, and they are thawed (SIGCONT) while it is
down; it comes back 0.5 s later. test_fleet_lockstep.py does the same with the time under the test's
control.

usage: fleet_scenario_test.py KESTREL
"""
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

KESTREL = sys.argv[1]
MOSQUITTO = "/usr/sbin/mosquitto"
AREA = "58.3950,15.5780,58.3960,15.5795"
N = 10
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, file=sys.stderr)
    return cond


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def wait_for(cond, seconds, what):
    until = time.monotonic() + seconds
    while time.monotonic() < until:
        if cond():
            return True
        time.sleep(0.02)
    return check(cond(), what)


def port_open(port):
    try:
        socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
        return True
    except OSError:
        return False


def start_broker(conf, port):
    p = subprocess.Popen([MOSQUITTO, "-c", conf], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    if not wait_for(lambda: port_open(port), 10, "mosquitto listens"):
        sys.exit(1)
    return p


def transitions_of(trace):
    out = []
    with open(trace) as f:
        for line in f:
            r = json.loads(line)
            if r.get("entered") or r.get("exited"):
                out.append(r)
    return out


def fleet_stats(stderr_file):
    with open(stderr_file) as f:
        for line in f:
            if line.startswith("kestrel fleet: {"):
                return json.loads(line[len("kestrel fleet: "):])
    return None


def main():
    if not os.access(MOSQUITTO, os.X_OK):
        print("FAIL: /usr/sbin/mosquitto is missing (scripts/setup.sh installs it)", file=sys.stderr)
        return 1
    tmp = tempfile.mkdtemp(prefix="kestrel-fleet-scenario-")
    port = free_port()
    conf = os.path.join(tmp, "mosquitto.conf")
    with open(conf, "w") as f:
        # user root: started as root, mosquitto would otherwise switch to user mosquitto, who cannot write
        # the session file here (as any other user, the line has no effect).
        f.write(f"listener {port} 127.0.0.1\nallow_anonymous true\nuser root\npersistence true\n"
                f"persistence_location {tmp}/\nautosave_interval 1\nmax_queued_messages 100000\n"
                f"log_dest file {tmp}/mosquitto.log\n")
    broker = start_broker(conf, port)
    procs = {}
    watch = None
    try:
        # The flight without a broker: what every vehicle must reproduce byte for byte.
        ref = os.path.join(tmp, "ref")
        r = subprocess.run([KESTREL, "mission", "run", "--area", AREA, "--out", ref], capture_output=True, text=True)
        check(r.returncode == 0, f"reference flight: {r.returncode} {r.stderr}")
        expected = transitions_of(os.path.join(ref, "trace.jsonl"))
        check(len(expected) >= 5, f"the reference flight has {len(expected)} transitions")

        watch_err = os.path.join(tmp, "watch.err")
        watch = subprocess.Popen([KESTREL, "fleet", "watch", "--broker", f"127.0.0.1:{port}", "--fleet", "scen",
                                  "--client-id", "scenario-watch"],
                                 stdout=subprocess.PIPE, stderr=open(watch_err, "w"), text=True)
        lines, lock, frozen = [], threading.Lock(), set()

        def reader():
            for line in watch.stdout:
                m = json.loads(line)
                with lock:
                    lines.append(m)
                v = m["vehicle"]
                if v in procs and v not in frozen:
                    os.kill(procs[v].pid, signal.SIGSTOP)
                    frozen.add(v)

        t = threading.Thread(target=reader, daemon=True)
        t.start()
        wait_for(lambda: "connected to" in open(watch_err).read(), 10, "fleet watch connects")
        # The watcher's persistent session must be in the broker's file (autosave every second) before
        # the broker dies, or the restarted broker drops what is published before the watcher is back.
        db = os.path.join(tmp, "mosquitto.db")
        wait_for(lambda: os.path.exists(db), 10, "the broker saved its sessions")
        time.sleep(1.5)

        errs = {}
        for i in range(N):
            v = f"v{i}"
            errs[v] = os.path.join(tmp, f"{v}.err")
            procs[v] = subprocess.Popen([KESTREL, "mission", "run", "--area", AREA, "--out", os.path.join(tmp, v),
                                         "--mqtt", f"127.0.0.1:{port}", "--fleet", "scen", "--vehicle", v],
                                        stdout=subprocess.DEVNULL, stderr=open(errs[v], "w"))
        wait_for(lambda: len(frozen) == N, 180, "every vehicle published")
        done = {v: open(errs[v]).read()[-300:] for v, p in procs.items() if p.poll() is not None}
        check(not done, f"every vehicle is still flying when the broker dies (ended: {done})")
        time.sleep(0.3)  # whatever the broker had, it has delivered
        broker.kill()
        broker.wait()
        for p in procs.values():
            if p.poll() is None:
                os.kill(p.pid, signal.SIGCONT)
        time.sleep(0.5)
        broker = start_broker(conf, port)
        for v, p in procs.items():
            try:
                p.wait(timeout=300)
            except subprocess.TimeoutExpired:
                p.kill()
            check(p.returncode == 0, f"{v} exit status {p.returncode}: {open(errs[v]).read()[-500:]}")

        def offline_all():
            with lock:
                off = {m["vehicle"] for m in lines if m["kind"] == "status" and m["data"].get("online") is False}
            return len(off) == N

        wait_for(offline_all, 30, "every vehicle said offline")
        time.sleep(0.3)
        watch.send_signal(signal.SIGTERM)
        watch.wait(timeout=20)
        check(watch.returncode == 0, f"fleet watch exit status {watch.returncode}")
        t.join(timeout=5)

        total_after = 0
        for v in procs:
            out = os.path.join(tmp, v)
            for f in ("trace.jsonl", "telemetry.csv", "summary.json"):
                check(open(os.path.join(out, f), "rb").read() == open(os.path.join(ref, f), "rb").read(),
                      f"{v}: {f} differs from the flight without a broker")
            st = fleet_stats(errs[v])
            if not check(st is not None, f"{v}: no 'kestrel fleet:' figures on stderr"):
                continue
            check(st["connects"] >= 2 and len(st["first_seq"]) >= 2, f"{v}: reconnected after the restart: {st}")
            check(st["refused"] == 0 and st["unsent"] == 0, f"{v}: nothing refused or left unsent: {st}")
            got = [m for m in lines if m["vehicle"] == v and m["kind"] == "transition"]
            seqs = [m["seq"] for m in got]
            check(len(seqs) == len(set(seqs)), f"{v}: a transition arrived twice: {sorted(seqs)}")
            got.sort(key=lambda m: m["seq"])
            check([m["t_s"] for m in got] == [e["t"] for e in expected],
                  f"{v}: transitions at {[m['t_s'] for m in got]}, expected {[e['t'] for e in expected]}")
            check([m["data"]["entered"] for m in got] == [e.get("entered", []) for e in expected],
                  f"{v}: the transitions' entered states differ from the trace")
            after = [m for m in got if len(st["first_seq"]) >= 2 and st["first_seq"][1] and m["seq"] >= st["first_seq"][1]]
            check(len(after) >= 1, f"{v}: no transition was published after the restart")
            total_after += len(after)
            states = [m for m in lines if m["vehicle"] == v and m["kind"] == "state"]
            check(len(states) >= 10, f"{v}: {len(states)} state messages")
        figures = open(watch_err).read().strip().splitlines()[-1]
        print(f"fleet scenario: {N} vehicles, {len(expected)} transitions each, {total_after} published after the "
              f"restart, all arrived once; watch {figures}")

        # A late subscriber gets each vehicle's retained last state and its offline status at once.
        r = subprocess.run([KESTREL, "fleet", "watch", "--broker", f"127.0.0.1:{port}", "--fleet", "scen",
                            "--count", str(2 * N)], capture_output=True, text=True, timeout=30)
        late = [json.loads(line) for line in r.stdout.splitlines()]
        check(len(late) == 2 * N and all(m["retained"] for m in late), f"late watch: {len(late)} retained lines")
        check({m["vehicle"] for m in late if m["kind"] == "state"} == set(procs), "every vehicle's state is retained")
    finally:
        for p in procs.values():
            if p.poll() is None:
                os.kill(p.pid, signal.SIGCONT)
                p.kill()
        if watch and watch.poll() is None:
            watch.kill()
        broker.kill()
        broker.wait()
    if failures:
        print(f"{len(failures)} failure(s); files in {tmp}", file=sys.stderr)
        return 1
    subprocess.run(["rm", "-rf", tmp])
    return 0


if __name__ == "__main__":
    sys.exit(main())
