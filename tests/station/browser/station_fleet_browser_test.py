"""The station on the fleet bus in a real browser: a mosquitto on a free loopback port
(tests/fleet/fleet_harness.py, the fleet tests' broker), then station_fleet_browser_test.mjs (node,
puppeteer-core, Debian's chromium) against it: kestrel mission run --mqtt and kestrel traffic --mqtt
publish, the station's page shows them.
usage: station_fleet_browser_test.py NODE KESTREL SCREENSHOT_DIR WORK_DIR SOURCE_DIR"""
import os
import subprocess
import sys
import tempfile

node, kestrel, shots, work, source = sys.argv[1:6]
sys.path.insert(0, os.path.join(source, "tests", "fleet"))
import fleet_harness as h  # noqa: E402

tmp = tempfile.mkdtemp(prefix="kestrel-station-fleet-")
broker = h.Broker(tmp)
try:
    r = subprocess.run([node, os.path.join(os.path.dirname(os.path.abspath(__file__)), "station_fleet_browser_test.mjs"),
                        kestrel, shots, work, broker.address(), os.path.join(source, "tests", "traffic", "data")],
                       cwd=os.path.dirname(os.path.abspath(__file__)), timeout=280)
    h.check(r.returncode == 0, f"station_fleet_browser_test.mjs exit status {r.returncode}")
finally:
    broker.kill()
sys.exit(h.finish(tmp))
