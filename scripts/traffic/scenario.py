#!/usr/bin/env python3
"""Generate a SUMO traffic scenario for Kestrel's stream reasoning and its ground truth.

  scenario.py KIND OUT_DIR [--duration S] [--seed N] [--period S] [--inner-trips] [--track-bias-m M]
              [--bias-model uav|track] [--bias-scale F] [--noise-scale F] [--degrade-only]

KIND: rural    two-lane rural road (one lane per direction) with one crossing; cars overtake slow trucks
               on the opposite lane (SUMO opposite-direction overtaking);
      arterial road with two lanes per direction and three crossings (lane-change overtakes, turns);
      grid     city grid, 5 x 5 junctions 150 m apart, one lane per direction, 100 m roads attached around
               it on which every trip enters and leaves (turns); --inner-trips: trips also on inner streets.

Writes to OUT_DIR: the SUMO network and routes, fcd.xml (SUMO's exact output), roads.geojson (the network
for Kestrel per the GIS GeoJSON contract, crossings as explicit polygons), tracks.csv (degraded tracks
t,track_id,lat,lon grouped by track), tracks_map.csv (track_id,vehicle — for the scorer only),
matched_oracle.csv (positions projected on the true road: isolates reasoning from map matching) and
truth.jsonl (ground-truth events: overtake, turn, enter_crossing, leave_crossing, reckless_overtake,
stop_at_crossing, speeding).
"""
import argparse
import json
import math
import os
import random
import subprocess
import sys
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import geo  # noqa: E402
import degrade  # noqa: E402
import truth  # noqa: E402

ORIGIN = (58.4108, 15.6214)  # Linköping
LANE_W = 3.2


def write(path, text):
    with open(path, "w") as f:
        f.write(text)


def plain_network(out, nodes, edges):
    """nodes: {id: (x, y)}; edges: [(from, to, lanes_ab, lanes_ba, speed_mps)] (two-way when lanes_ba)."""
    nx = ['<nodes>']
    for nid, (x, y) in nodes.items():
        nx.append(f'  <node id="{nid}" x="{x}" y="{y}" type="priority"/>')
    nx.append('</nodes>')
    ex = ['<edges>']
    for a, b, lab, lba, v in edges:
        ex.append(f'  <edge id="{a}{b}" from="{a}" to="{b}" numLanes="{lab}" speed="{v}" priority="{10 if lab > 1 or v > 20 else 5}"/>')
        if lba:
            ex.append(f'  <edge id="{b}{a}" from="{b}" to="{a}" numLanes="{lba}" speed="{v}" priority="{10 if lba > 1 or v > 20 else 5}"/>')
    ex.append('</edges>')
    write(os.path.join(out, "net.nod.xml"), "\n".join(nx) + "\n")
    write(os.path.join(out, "net.edg.xml"), "\n".join(ex) + "\n")
    subprocess.run(["netconvert", "-n", "net.nod.xml", "-e", "net.edg.xml", "-o", "net.net.xml",
                    "--opposites.guess", "true", "--no-turnarounds", "true", "--offset.disable-normalization",
                    "true", "--no-warnings", "true"], cwd=out, check=True)


def grid_network(out, fringe_only=False):
    attach = ["--grid.attach-length", "100"] if fringe_only else []
    subprocess.run(["netgenerate", "--grid", "--grid.number", "5", "--grid.length", "150"] + attach + [
                    "--default.lanenumber", "1", "--default.speed", "13.89", "--no-turnarounds", "true",
                    "--offset.disable-normalization", "true", "--default-junction-type", "priority",
                    "-o", "net.net.xml", "--no-warnings", "true"], cwd=out, check=True)


def vtypes():
    return ('  <vType id="car" vClass="passenger" length="4.5" maxSpeed="36" speedFactor="normc(1.1,0.12,0.8,1.5)" '
            'lcOpposite="1.0" lcStrategic="1.0" lcSpeedGain="2.0"/>\n'
            '  <vType id="truck" vClass="truck" length="12" maxSpeed="20" speedFactor="normc(0.85,0.05,0.7,1.0)" '
            'lcOpposite="0"/>\n')


def flows(out, duration, period, seed, specs):
    """specs: [(from_edge, to_edge, vtype, vehicles_per_hour)]."""
    rnd = random.Random(seed)
    lines = ['<routes>', vtypes()]
    for i, (fe, te, vt, vph) in enumerate(specs):
        lines.append(f'  <flow id="f{i}_{vt}" type="{vt}" from="{fe}" to="{te}" begin="0" end="{duration}" '
                     f'probability="{min(1.0, vph / 3600.0 * period):.4f}" departLane="best" departSpeed="max"/>')
    lines.append('</routes>')
    write(os.path.join(out, "routes.rou.xml"), "\n".join(lines) + "\n")
    return rnd


def grid_routes(out, duration, period, seed, fringe_only=False):
    tools = os.path.join(os.environ.get("SUMO_HOME", "/usr/share/sumo"), "tools")
    subprocess.run([sys.executable, os.path.join(tools, "randomTrips.py"), "-n", "net.net.xml", "-e", str(duration),
                    "-p", str(period), "--seed", str(seed), "--fringe-factor", "max" if fringe_only else "10", "--min-distance", "300",
                    "-o", "trips.trips.xml", "--trip-attributes", 'departLane="best" departSpeed="max"'],
                   cwd=out, check=True, stdout=subprocess.DEVNULL)
    subprocess.run(["duarouter", "-n", "net.net.xml", "-r", "trips.trips.xml", "-o", "routes.rou.xml",
                    "--ignore-errors", "true", "--no-warnings", "true", "--seed", str(seed), "--no-step-log", "true"],
                   cwd=out, check=True, stdout=subprocess.DEVNULL)


def run_sumo(out, duration, seed):
    subprocess.run(["sumo", "-n", "net.net.xml", "-r", "routes.rou.xml", "--fcd-output", "fcd.xml",
                    "--step-length", "0.1", "--end", str(duration), "--seed", str(seed), "--no-step-log", "true",
                    "--no-warnings", "true", "--collision.action", "none", "--time-to-teleport", "-1"],
                   cwd=out, check=True, stdout=subprocess.DEVNULL)


class Net:
    """Roads (pairs of opposite SUMO edges), crossings (junctions where >= 3 roads meet), connections."""

    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.junctions = {}
        for j in root.findall("junction"):
            if j.get("type") == "internal":
                continue
            shape = [tuple(map(float, p.split(","))) for p in j.get("shape", "").split()] if j.get("shape") else []
            self.junctions[j.get("id")] = {"xy": (float(j.get("x")), float(j.get("y"))), "shape": shape}
        self.edges = {}
        for e in root.findall("edge"):
            if e.get("function") == "internal":
                continue
            lanes = e.findall("lane")
            self.edges[e.get("id")] = {"from": e.get("from"), "to": e.get("to"), "lanes": len(lanes),
                                       "speed": float(lanes[0].get("speed"))}
        self.conn_dir = {}
        for c in root.findall("connection"):
            if c.get("from", "").startswith(":"):
                continue
            self.conn_dir[(c.get("from"), c.get("to"))] = c.get("dir")
        # Roads: one per unordered junction pair; geometry from junction centre to junction centre.
        self.roads = {}
        self.edge_road = {}
        for eid, e in self.edges.items():
            a, b = e["from"], e["to"]
            key = tuple(sorted((a, b)))
            rid = f"{key[0]}-{key[1]}"
            road = self.roads.setdefault(rid, {"a": key[0], "b": key[1], "fw": 0, "bw": 0, "speed": e["speed"]})
            forward = a == key[0]
            road["fw" if forward else "bw"] = e["lanes"]
            road["speed"] = max(road["speed"], e["speed"])
            self.edge_road[eid] = (rid, forward)
        self.road_edge = {v: k for k, v in self.edge_road.items()}  # (road, forward) -> edge
        degree = {}
        for r in self.roads.values():
            degree[r["a"]] = degree.get(r["a"], 0) + 1
            degree[r["b"]] = degree.get(r["b"], 0) + 1
        self.crossings = {j: self.junctions[j]["shape"] for j, d in degree.items() if d >= 3}
        for r in self.roads.values():
            ax, ay = self.junctions[r["a"]]["xy"]
            bx, by = self.junctions[r["b"]]["xy"]
            r["xy"] = [(ax, ay), (bx, by)]
            r["len"] = math.hypot(bx - ax, by - ay)
            r["u"] = ((bx - ax) / r["len"], (by - ay) / r["len"])

    def project(self, rid, x, y):
        """(s, lateral offset positive right of the road's forward direction)."""
        r = self.roads[rid]
        (ax, ay), (ux, uy) = r["xy"][0], r["u"]
        dx, dy = x - ax, y - ay
        return dx * ux + dy * uy, dx * uy - dy * ux

    def crossing_at(self, x, y):
        for cid, poly in self.crossings.items():
            if point_in_polygon(x, y, poly):
                return cid
        return None


def point_in_polygon(x, y, poly):
    inside = False
    n = len(poly)
    for i in range(n):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % n]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def write_geojson(net, frame, path):
    feats = []
    for rid, r in sorted(net.roads.items()):
        coords = [list(reversed(frame.to_geodetic(x, y))) for x, y in r["xy"]]
        feats.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": coords},
                      "properties": {"id": rid, "lanes": r["fw"] + r["bw"], "lanes_forward": r["fw"],
                                     "lanes_backward": r["bw"], "oneway": r["bw"] == 0 or r["fw"] == 0,
                                     "maxspeed_kmh": round(r["speed"] * 3.6, 1),
                                     "width_m": LANE_W * (r["fw"] + r["bw"]), "name": rid}})
    for cid, poly in sorted(net.crossings.items()):
        ring = [list(reversed(frame.to_geodetic(x, y))) for x, y in poly]
        if ring[0] != ring[-1]:
            ring.append(ring[0])
        feats.append({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring]},
                      "properties": {"id": cid, "kind": "crossing"}})
    with open(path, "w") as f:
        json.dump({"type": "FeatureCollection", "features": feats}, f, indent=1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("kind", choices=["rural", "arterial", "grid"])
    ap.add_argument("out")
    ap.add_argument("--duration", type=float, default=600)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--period", type=float, default=None, help="mean seconds between departures (grid)")
    ap.add_argument("--no-degrade", action="store_true", help="tracks without noise or losses")
    ap.add_argument("--inner-trips", action="store_true",
                    help="grid: trips may also start and end on inner streets (no roads attached around the "
                         "grid). SUMO then removes a vehicle at the end of an inner street and inserts another "
                         "a few metres on, which to a tracker (and to any estimator) is one car lost and found "
                         "again; the default grid has 100 m roads attached around it and every trip entering "
                         "and leaving on them")
    ap.add_argument("--fringe-only", action="store_true", help="grid: the default (kept for old command lines)")
    ap.add_argument("--bias-model", choices=["uav", "track"], default="uav",
                    help="uav (default): the observing system's bias, shared by the tracks seen at the same "
                         "time, plus each track's own smaller part (the thesis' error budget); track: an "
                         "independent bias of about 2 m per track (the stress case). See degrade.py")
    ap.add_argument("--track-bias-m", type=float, default=None,
                    help="uav bias model: mean magnitude of each track's own part of the bias (default %.1f m)"
                         % degrade.TRACK_PART_M)
    ap.add_argument("--bias-scale", type=float, default=1.0,
                    help="multiply every track's constant bias (0: white spread only); default 1")
    ap.add_argument("--noise-scale", type=float, default=1.0,
                    help="multiply every fix's white spread (0: constant per-track bias only); default 1. "
                         "The random draws do not depend on the scales: rates, losses, outliers, bias "
                         "directions and noise samples are those of the standard run with the same seed")
    ap.add_argument("--degrade-only", action="store_true",
                    help="reuse the network and fcd.xml already in OUT_DIR (the same KIND and --seed) and only "
                         "rewrite truth and the degraded tracks, e.g. with other --bias-scale / --noise-scale")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    out = args.out
    if args.degrade_only:
        pass
    elif args.kind == "rural":
        plain_network(out, {"W": (0, 0), "C": (1500, 0), "E": (3000, 40), "N": (1500, 700), "S": (1480, -700)},
                      [("W", "C", 1, 1, 25.0), ("C", "E", 1, 1, 25.0), ("N", "C", 1, 1, 13.89), ("C", "S", 1, 1, 13.89)])
        flows(out, args.duration, 1.0, args.seed, [
            ("WC", "CE", "truck", 90), ("WC", "CE", "car", 320), ("EC", "CW", "truck", 60), ("EC", "CW", "car", 160),
            ("WC", "CS", "car", 60), ("NC", "CE", "car", 60), ("SC", "CW", "car", 50), ("EC", "CN", "car", 50),
            ("NC", "CS", "car", 30)])
    elif args.kind == "arterial":
        nodes = {f"A{i}": (800.0 * i, 0.0) for i in range(5)}
        edges = [(f"A{i}", f"A{i + 1}", 2, 2, 19.44) for i in range(4)]
        for i in (1, 2, 3):
            nodes[f"N{i}"] = (800.0 * i, 500.0)
            nodes[f"S{i}"] = (800.0 * i + 20, -500.0)
            edges += [(f"N{i}", f"A{i}", 1, 1, 13.89), (f"A{i}", f"S{i}", 1, 1, 13.89)]
        plain_network(out, nodes, edges)
        specs = [("A0A1", "A3A4", "car", 700), ("A0A1", "A3A4", "truck", 120), ("A4A3", "A1A0", "car", 500),
                 ("A4A3", "A1A0", "truck", 80)]
        for i in (1, 2, 3):
            specs += [(f"N{i}A{i}", "A3A4", "car", 40), (f"S{i}A{i}", "A1A0", "car", 40),
                      ("A0A1", f"A{i}S{i}", "car", 40), ("A4A3", f"A{i}N{i}", "car", 40),
                      (f"N{i}A{i}", f"A{i}S{i}", "car", 20)]
        flows(out, args.duration, 1.0, args.seed, specs)
    else:
        grid_network(out, not args.inner_trips)
        grid_routes(out, args.duration, args.period or 2.0, args.seed, not args.inner_trips)
    if not args.degrade_only:
        run_sumo(out, args.duration, args.seed)
    net = Net(os.path.join(out, "net.net.xml"))
    frame = geo.LocalFrame(*ORIGIN)
    write_geojson(net, frame, os.path.join(out, "roads.geojson"))
    states = truth.read_fcd(os.path.join(out, "fcd.xml"), os.path.join(out, "routes.rou.xml"), net)
    events = truth.ground_truth(states, net)
    with open(os.path.join(out, "truth.jsonl"), "w") as f:
        for e in events:
            f.write(json.dumps(e) + "\n")
    degrade.write_tracks(states, net, frame, out, random.Random(args.seed * 7919 + 1), clean=args.no_degrade,
                         bias_scale=args.bias_scale, noise_scale=args.noise_scale, bias_model=args.bias_model,
                         system_seed=args.seed * 104729 + 3, track_part_m=args.track_bias_m)
    counts = {}
    for e in events:
        counts[e["type"]] = counts.get(e["type"], 0) + 1
    print(json.dumps({"scenario": args.kind, "vehicles": len(states), "truth": counts}))


if __name__ == "__main__":
    main()
