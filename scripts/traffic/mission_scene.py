#!/usr/bin/env python3
"""Generate a small SUMO scene for `kestrel mission traffic` (issue 16): a four-way crossing with a
2+2-lane main road (lane-change overtakes of slow cars) and 1+1-lane side roads (turns), 300 m legs.

  mission_scene.py OUT_DIR [--seed N] [--duration S] [--area-half-m M]

Writes to OUT_DIR: roads.geojson (the GIS contract, the crossing as an explicit polygon), fcd.xml (SUMO's
--fcd-output with --fcd-output.geo true: x = longitude, y = latitude), area.geojson (a square Polygon of
side 2 * area-half-m around the crossing), truth.jsonl (scripts/traffic/truth.py's events, from a second,
identical SUMO run in network coordinates) and vehicles.json (the vehicle ids and the truth's car centres
are SUMO's; the front-bumper offset is the vType length, 4.5 m for every type here).
Deterministic from --seed (SUMO is run with it)."""
import argparse
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import geo  # noqa: E402
import scenario  # noqa: E402
import truth  # noqa: E402

ORIGIN = scenario.ORIGIN
LEG_M = 300.0
CAR_LENGTH_M = 4.5


def network(out, frame):
    nodes = {"C": (0.0, 0.0), "W": (-LEG_M, 0.0), "E": (LEG_M, 0.0), "N": (0.0, LEG_M), "S": (0.0, -LEG_M)}
    edges = [("W", "C", 2, 19.44), ("C", "E", 2, 19.44), ("N", "C", 1, 13.89), ("C", "S", 1, 13.89)]
    nx = ["<nodes>"]
    for nid, (x, y) in nodes.items():
        lat, lon = frame.to_geodetic(x, y)
        nx.append(f'  <node id="{nid}" x="{lon:.9f}" y="{lat:.9f}" type="priority"/>')
    nx.append("</nodes>")
    ex = ["<edges>"]
    for a, b, lanes, v in edges:
        prio = 10 if lanes > 1 else 5
        ex.append(f'  <edge id="{a}{b}" from="{a}" to="{b}" numLanes="{lanes}" speed="{v}" priority="{prio}"/>')
        ex.append(f'  <edge id="{b}{a}" from="{b}" to="{a}" numLanes="{lanes}" speed="{v}" priority="{prio}"/>')
    ex.append("</edges>")
    scenario.write(os.path.join(out, "net.nod.xml"), "\n".join(nx) + "\n")
    scenario.write(os.path.join(out, "net.edg.xml"), "\n".join(ex) + "\n")
    proj = f"+proj=tmerc +lat_0={ORIGIN[0]} +lon_0={ORIGIN[1]} +k=1 +x_0=0 +y_0=0 +ellps=WGS84 +units=m +no_defs"
    subprocess.run(["netconvert", "-n", "net.nod.xml", "-e", "net.edg.xml", "-o", "net.net.xml", "--proj", proj,
                    "--no-turnarounds", "true", "--offset.disable-normalization", "true", "--no-warnings", "true"],
                   cwd=out, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def routes(out, duration, seed):
    vt = ('  <vType id="car" vClass="passenger" length="4.5" maxSpeed="36" speedFactor="normc(1.15,0.1,0.9,1.5)" '
          'lcSpeedGain="3.0"/>\n'
          '  <vType id="slow" vClass="passenger" length="4.5" maxSpeed="11" speedFactor="normc(1.0,0.05,0.9,1.1)"/>\n')
    specs = [("WC", "CE", "slow", 160), ("WC", "CE", "car", 420), ("EC", "CW", "slow", 120), ("EC", "CW", "car", 320),
             ("WC", "CS", "car", 60), ("NC", "CE", "car", 60), ("SC", "CW", "car", 60), ("EC", "CN", "car", 60),
             ("NC", "CS", "car", 40), ("SC", "CE", "car", 40)]
    lines = ["<routes>", vt]
    for i, (fe, te, t, vph) in enumerate(specs):
        lines.append(f'  <flow id="f{i}_{t}" type="{t}" from="{fe}" to="{te}" begin="0" end="{duration}" '
                     f'probability="{vph / 3600.0:.4f}" departLane="best" departSpeed="max"/>')
    lines.append("</routes>")
    scenario.write(os.path.join(out, "routes.rou.xml"), "\n".join(lines) + "\n")


def sumo(out, duration, seed, fcd, geo_output):
    cmd = ["sumo", "-n", "net.net.xml", "-r", "routes.rou.xml", "--fcd-output", fcd, "--step-length", "0.1",
           "--end", str(duration), "--seed", str(seed), "--no-step-log", "true", "--no-warnings", "true",
           "--collision.action", "none", "--time-to-teleport", "-1"]
    if geo_output:
        cmd += ["--fcd-output.geo", "true", "--precision.geo", "8"]
    subprocess.run(cmd, cwd=out, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def area(out, frame, half):
    ring = [frame.to_geodetic(x, y) for x, y in ((-half, -half), (half, -half), (half, half), (-half, half), (-half, -half))]
    feat = {"type": "Feature", "properties": {"name": "watched area"},
            "geometry": {"type": "Polygon", "coordinates": [[[lon, lat] for lat, lon in ring]]}}
    with open(os.path.join(out, "area.geojson"), "w") as f:
        json.dump({"type": "FeatureCollection", "features": [feat]}, f, indent=1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--duration", type=float, default=120)
    ap.add_argument("--area-half-m", type=float, default=120)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    frame = geo.LocalFrame(*ORIGIN)
    network(args.out, frame)
    routes(args.out, args.duration, args.seed)
    sumo(args.out, args.duration, args.seed, "fcd.xml", True)
    sumo(args.out, args.duration, args.seed, "fcd_xy.xml", False)
    net = scenario.Net(os.path.join(args.out, "net.net.xml"))
    scenario.write_geojson(net, frame, os.path.join(args.out, "roads.geojson"))
    area(args.out, frame, args.area_half_m)
    states = truth.read_fcd(os.path.join(args.out, "fcd_xy.xml"), os.path.join(args.out, "routes.rou.xml"), net)
    events = truth.ground_truth(states, net)
    with open(os.path.join(args.out, "truth.jsonl"), "w") as f:
        for e in events:
            f.write(json.dumps(e) + "\n")
    os.remove(os.path.join(args.out, "fcd_xy.xml"))
    counts = {}
    for e in events:
        counts[e["type"]] = counts.get(e["type"], 0) + 1
    print(json.dumps({"vehicles": len(states), "truth": counts}))


if __name__ == "__main__":
    main()
