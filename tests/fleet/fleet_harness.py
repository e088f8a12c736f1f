"""What the fleet-bus process tests share: a real mosquitto broker on a loopback port found free at
run time (configuration and session file in the test's temporary folder; killed with SIGKILL and
restarted on the same port), `kestrel fleet watch` read line by line on a thread, and the checks'
plumbing."""
import json
import os
import socket
import subprocess
import sys
import threading
import time

MOSQUITTO = "/usr/sbin/mosquitto"
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, file=sys.stderr)
    return cond


def wait_for(cond, seconds, what):
    until = time.monotonic() + seconds
    while time.monotonic() < until:
        if cond():
            return True
        time.sleep(0.02)
    return check(cond(), what)


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def port_open(port):
    try:
        socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
        return True
    except OSError:
        return False


class Broker:
    """mosquitto with persistence: a subscriber's persistent session survives a crash once saved."""

    def __init__(self, tmp):
        if not os.access(MOSQUITTO, os.X_OK):
            print("FAIL: /usr/sbin/mosquitto is missing (scripts/setup.sh installs it)", file=sys.stderr)
            sys.exit(1)
        self.port = free_port()
        self.conf = os.path.join(tmp, "mosquitto.conf")
        self.db = os.path.join(tmp, "mosquitto.db")
        # user root: started as root, mosquitto would otherwise switch to user mosquitto, who cannot
        # write the session file here (as any other user, the line has no effect).
        with open(self.conf, "w") as f:
            f.write(f"listener {self.port} 127.0.0.1\nallow_anonymous true\nuser root\npersistence true\n"
                    f"persistence_location {tmp}/\nautosave_interval 1\nmax_queued_messages 100000\nset_tcp_nodelay true\n")
        self.proc = None
        self.start()

    def start(self):
        self.proc = subprocess.Popen([MOSQUITTO, "-c", self.conf], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if not wait_for(lambda: port_open(self.port), 10, "mosquitto listens"):
            sys.exit(1)

    def kill(self):
        if self.proc and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()

    def address(self):
        return f"127.0.0.1:{self.port}"

    def wait_saved(self):
        """Until the broker's session file holds what it knew a moment ago (autosave every second)."""
        wait_for(lambda: os.path.exists(self.db), 10, "the broker saved its sessions")
        time.sleep(1.5)


class Watch:
    """`kestrel fleet watch` with a persistent session; every JSON line it prints, in order."""

    def __init__(self, kestrel, broker, fleet, tmp, on_line=None):
        self.err = os.path.join(tmp, "watch.err")
        self.lines, self.lock = [], threading.Lock()
        self.proc = subprocess.Popen([kestrel, "fleet", "watch", "--broker", broker.address(), "--fleet", fleet,
                                      "--client-id", "test-watch"],
                                     stdout=subprocess.PIPE, stderr=open(self.err, "w"), text=True)
        self.on_line = on_line
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()
        wait_for(lambda: "connected to" in open(self.err).read(), 10, "fleet watch connects")

    def _read(self):
        for line in self.proc.stdout:
            m = json.loads(line)
            with self.lock:
                self.lines.append(m)
            if self.on_line:
                self.on_line(m)

    def of(self, vehicle, kind):
        with self.lock:
            return [m for m in self.lines if m["vehicle"] == vehicle and m["kind"] == kind]

    def offline(self, vehicles):
        return all(any(m["data"].get("online") is False for m in self.of(v, "status")) for v in vehicles)

    def stop(self):
        self.proc.send_signal(15)
        self.proc.wait(timeout=20)
        check(self.proc.returncode == 0, f"fleet watch exit status {self.proc.returncode}")
        self.thread.join(timeout=5)
        return open(self.err).read().strip().splitlines()[-1]

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()


def _mqtt_packet(kind, body):
    n, size = len(body), b""
    while True:
        n, digit = n >> 7, n & 0x7F
        size += bytes([digit | (0x80 if n else 0)])
        if not n:
            return bytes([kind]) + size + body


def _mqtt_string(b):
    return len(b).to_bytes(2, "big") + b


def raw_publish(broker, messages, client_id="test-raw"):
    """A plain MQTT 3.1.1 client (no fleet code): publishes each (topic, payload) at QoS 0, in order, on
    one connection, then disconnects: arbitrary payloads, duplicates, disorder, as a test needs them."""
    s = socket.create_connection(("127.0.0.1", broker.port), timeout=10)
    s.sendall(_mqtt_packet(0x10, _mqtt_string(b"MQTT") + bytes([4, 0x02, 0, 30]) + _mqtt_string(client_id.encode())))
    ack = s.recv(4)
    check(len(ack) == 4 and ack[0] == 0x20 and ack[3] == 0, f"raw MQTT client connected: {ack!r}")
    for topic, payload in messages:
        body = payload if isinstance(payload, bytes) else payload.encode()
        s.sendall(_mqtt_packet(0x30, _mqtt_string(topic.encode()) + body))
    s.sendall(_mqtt_packet(0xE0, b""))
    s.close()


def envelope(kind, fleet, vehicle, session, seq, t_s, data):
    """A fleet payload as fleet::encode writes it (docs/FLEET.md, "Payloads")."""
    return json.dumps({"schema": 1, "kind": kind, "fleet": fleet, "vehicle": vehicle, "session": session,
                       "seq": seq, "t_s": t_s, "data": data})


def transitions_of(trace):
    """The macrosteps of a chart trace that exited or entered states: what goes on the transition topic."""
    out = []
    with open(trace) as f:
        for line in f:
            r = json.loads(line)
            if r.get("entered") or r.get("exited"):
                out.append(r)
    return out


def fleet_stats(stderr_file):
    """The publisher's figures a publishing command prints on stderr (`kestrel fleet: {...}`)."""
    with open(stderr_file) as f:
        for line in f:
            if line.startswith("kestrel fleet: {"):
                return json.loads(line[len("kestrel fleet: "):])
    return None


def check_transitions(name, got, expected, stats, require_after=True):
    """Every expected transition arrived exactly once, as the trace has it; returns how many of them
    were published after the broker's restart (seq >= the first seq sent on the second connection).
    With require_after, at least one must have been (the caller made sure the vehicle was still
    flying then)."""
    seqs = [m["seq"] for m in got]
    check(len(seqs) == len(set(seqs)), f"{name}: a transition arrived twice: {sorted(seqs)}")
    got = sorted(got, key=lambda m: m["seq"])
    check([m["t_s"] for m in got] == [e["t"] for e in expected],
          f"{name}: transitions at {[m['t_s'] for m in got]}, expected {[e['t'] for e in expected]}")
    check([m["data"]["entered"] for m in got] == [e.get("entered", []) for e in expected],
          f"{name}: the transitions' entered states differ from the trace")
    if not check(stats is not None, f"{name}: no 'kestrel fleet:' figures on stderr"):
        return 0
    check(stats["connects"] >= 2 and len(stats["first_seq"]) >= 2, f"{name}: reconnected after the restart: {stats}")
    check(stats["refused"] == 0 and stats["unsent"] == 0, f"{name}: nothing refused or left unsent: {stats}")
    first = stats["first_seq"][1] if len(stats["first_seq"]) >= 2 else 0
    after = [m for m in got if first and m["seq"] >= first]
    if require_after:
        check(len(after) >= 1, f"{name}: no transition was published after the restart")
    return len(after)


def finish(tmp):
    """The exit status of a scenario: 1 with the failures reported (its files kept), else 0 (removed)."""
    if failures:
        print(f"{len(failures)} failure(s); files in {tmp}", file=sys.stderr)
        return 1
    subprocess.run(["rm", "-rf", tmp])
    return 0
