"""A `kestrel kernel run` process for the CLI tests, with its JSON status lines read on a thread."""
import json
import queue
import subprocess
import threading
import time


class KernelRun:
    """Starts `KESTREL kernel run --config CONFIG`; `wait_for` reads its lines into `seen`."""

    def __init__(self, kestrel, config):
        self.proc = subprocess.Popen([kestrel, "kernel", "run", "--config", config], stdout=subprocess.PIPE, text=True)
        self.lines = queue.Queue()
        self.seen = []
        threading.Thread(target=lambda: [self.lines.put(json.loads(l)) for l in self.proc.stdout], daemon=True).start()

    def wait_for(self, pred, timeout):
        """The first line from now on for which pred holds, or None after `timeout` seconds."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                m = self.lines.get(timeout=0.1)
            except queue.Empty:
                continue
            self.seen.append(m)
            if pred(m):
                return m
        return None

    def drain(self):
        """Every line read but not yet seen (after the process ended)."""
        while not self.lines.empty():
            self.seen.append(self.lines.get())
