"""Ground truth from SUMO's exact output (fcd.xml): per-vehicle centre positions on the scenario's roads,
crossing visits with the turn direction SUMO's network gives each connection, overtakes (one car's
centre passing another's along the same road and direction; beside = within BESIDE_M), and the derived
events with Kestrel's definitions and thresholds: reckless overtakes, stops at crossings, speeding."""
import math
import xml.etree.ElementTree as ET

BESIDE_M = 3.0  # the same border as Kestrel's relation layer (TrafficConfig::beside_m)
PAIR_RANGE_M = 100.0
TURN = {"s": "straight", "l": "left", "L": "left", "r": "right", "R": "right", "t": "u_turn"}


def vtype_lengths(routes_path):
    lengths = {"DEFAULT_VEHTYPE": 5.0}
    try:
        for vt in ET.parse(routes_path).getroot().iter("vType"):
            lengths[vt.get("id")] = float(vt.get("length", 5.0))
    except (ET.ParseError, OSError):
        pass
    return lengths


def read_fcd(fcd_path, routes_path, net):
    """{vehicle: [state...]} with state = dict(t, x, y, heading, speed, edge, road, forward, s, crossing)."""
    lengths = vtype_lengths(routes_path)
    states = {}
    t = 0.0
    for ev, el in ET.iterparse(fcd_path, events=("start", "end")):
        if ev == "start" and el.tag == "timestep":
            t = round(float(el.get("time")), 3)
        elif ev == "end" and el.tag == "vehicle":
            a = math.radians(float(el.get("angle")))
            hx, hy = math.sin(a), math.cos(a)
            half = lengths.get(el.get("type"), 5.0) / 2
            x, y = float(el.get("x")) - half * hx, float(el.get("y")) - half * hy
            lane = el.get("lane", "")
            edge = None if lane.startswith(":") else lane.rsplit("_", 1)[0]
            road = forward = s = None
            travel_edge = edge
            if edge in net.edge_road:
                road = net.edge_road[edge][0]
                ux, uy = net.roads[road]["u"]
                forward = hx * ux + hy * uy > 0
                s = net.project(road, x, y)[0]
                # overtaking on the opposite lane: SUMO puts the vehicle on the other direction's edge,
                # but it travels (and comes into a junction) on its own direction's edge
                travel_edge = net.road_edge.get((road, forward), edge)
            states.setdefault(el.get("id"), []).append(
                {"t": t, "x": x, "y": y, "heading": (hx, hy), "speed": float(el.get("speed")), "edge": edge,
                 "travel_edge": travel_edge, "road": road, "forward": forward, "s": s,
                 "crossing": net.crossing_at(x, y)})
            el.clear()
        elif ev == "end" and el.tag == "timestep":
            el.clear()
    return states


def crossing_events(vid, st, net):
    out = []
    i, n = 0, len(st)
    while i < n:
        c = st[i]["crossing"]
        if c is None or i == 0:
            i += 1
            continue
        j = i
        while j < n and st[j]["crossing"] == c:
            j += 1
        t1 = st[i]["t"]
        out.append({"type": "enter_crossing", "t": t1, "car": vid, "crossing": c})
        if j >= n:
            break
        t2 = st[j]["t"]
        out.append({"type": "leave_crossing", "t": t2, "car": vid, "crossing": c})
        e_in = next((st[k]["travel_edge"] for k in range(i - 1, -1, -1) if st[k]["travel_edge"]), None)
        e_out = next((st[k]["travel_edge"] for k in range(j, n) if st[k]["travel_edge"]), None)
        d = net.conn_dir.get((e_in, e_out))
        if d is None and e_in and e_out and e_in in net.edge_road and e_out in net.edge_road:
            if net.edge_road[e_in][0] == net.edge_road[e_out][0]:
                d = "s" if net.edge_road[e_in][1] == net.edge_road[e_out][1] else "t"
        if d in TURN:
            out.append({"type": "turn", "t_start": t1, "t_end": t2, "car": vid, "crossing": c, "direction": TURN[d]})
        i = j
    return out


def overtakes(states):
    by_t = {}
    for vid, st in states.items():
        for s in st:
            if s["road"] is not None:
                u = s["s"] if s["forward"] else -s["s"]
                by_t.setdefault(s["t"], []).append((s["road"], s["forward"], vid, u))
    pairs = {}  # (a, b) -> [road, last_t, last_minus, last_plus]
    out = []
    prev_t = None
    for t in sorted(by_t):
        groups = {}
        for road, fw, vid, u in by_t[t]:
            groups.setdefault((road, fw), []).append((u, vid))
        seen = set()
        for (road, fw), members in groups.items():
            members.sort()
            for i in range(len(members)):
                for j in range(i + 1, len(members)):
                    if members[j][0] - members[i][0] > PAIR_RANGE_M:
                        break
                    a, b = sorted((members[i][1], members[j][1]))
                    ua = members[i][0] if members[i][1] == a else members[j][0]
                    ub = members[j][0] if members[i][1] == a else members[i][0]
                    d = ua - ub
                    rel = -1 if d < -BESIDE_M else (1 if d > BESIDE_M else 0)
                    key = (a, b)
                    seen.add(key)
                    p = pairs.get(key)
                    if p is None or p[0] != road or p[1] != prev_t:
                        p = [road, t, None, None]
                        pairs[key] = p
                    p[1] = t
                    if rel == 1:
                        if p[2] is not None and (p[3] is None or p[3] < p[2]):
                            out.append({"type": "overtake", "t_start": p[2], "t_end": t, "overtaker": a,
                                        "overtaken": b, "road": road})
                        p[3] = t
                    elif rel == -1:
                        if p[3] is not None and (p[2] is None or p[2] < p[3]):
                            out.append({"type": "overtake", "t_start": p[3], "t_end": t, "overtaker": b,
                                        "overtaken": a, "road": road})
                        p[2] = t
        for key in [k for k in pairs if k not in seen]:
            del pairs[key]
        prev_t = t
    return out


# Kestrel's thresholds for the derived events (TrafficConfig and the standard chronicles): the same
# definitions applied to SUMO's exact speeds and positions.
STOPPED_MPS, MOVING_MPS = 1.0, 2.0      # stopped below, moving again above
OVER_LIMIT_MPS, OVER_LIMIT_END_MPS = 2.0, 1.0  # over the limit by more than this; ends below limit + 1
SPEEDING_S = 5.0                        # speeding: over the limit this long
NEAR_CROSSING_M = 25.0                  # near a crossing: within this of its area (centre distance - radius)
ONCOMING_M = 150.0                      # an approaching car in the other direction within this


def _crossing_geometry(net):
    geo = {}
    for cid, poly in net.crossings.items():
        cx, cy = net.junctions[cid]["xy"]
        geo[cid] = (cx, cy, max((math.hypot(x - cx, y - cy) for x, y in poly), default=0.0))
    return geo


def _near(s, geo, cid):
    cx, cy, r = geo[cid]
    return math.hypot(s["x"] - cx, s["y"] - cy) - r <= NEAR_CROSSING_M


def speeding(vid, st, net):
    """Over the road's limit + 2 m/s for at least 5 s on one road (ends below limit + 1 m/s or on another
    road; time in a junction keeps the episode)."""
    out, start, road = [], None, None
    for s in st:
        r = s["road"] if s["road"] is not None else road
        if r is None:
            continue
        lim = net.roads[r]["speed"]
        if start is not None and (r != road or s["speed"] < lim + OVER_LIMIT_END_MPS):
            if s["t"] - start >= SPEEDING_S:
                out.append({"type": "speeding", "t_start": start, "car": vid, "road": road})
            start = None
        if start is None and s["speed"] > lim + OVER_LIMIT_MPS:
            start = s["t"]
        road = r
    if start is not None and st[-1]["t"] - start >= SPEEDING_S:
        out.append({"type": "speeding", "t_start": start, "car": vid, "road": road})
    return out


def stops_at_crossings(vid, st, net, geo, visits):
    """A stop (speed below 1 m/s, moving again above 2 m/s) near a crossing, then entering it while near:
    t_start the last stop before entering, t_end the entry."""
    out, stopped, last_stop = [], False, None
    enter = {e["t"]: e["crossing"] for e in visits if e["type"] == "enter_crossing"}
    for s in st:
        if not stopped and s["speed"] < STOPPED_MPS:
            stopped, last_stop = True, s
        elif stopped and s["speed"] > MOVING_MPS:
            stopped = False
        c = enter.get(s["t"])
        if c is not None and last_stop is not None:
            near = [x for x in st if last_stop["t"] <= x["t"] <= s["t"]]
            if s["t"] - last_stop["t"] <= 300 and all(_near(x, geo, c) for x in near):
                out.append({"type": "stop_at_crossing", "t_start": last_stop["t"], "t_end": s["t"], "car": vid,
                            "crossing": c})
            last_stop = None if not stopped else last_stop
    return out


def reckless_overtakes(events, states, net, geo):
    """Overtakes that end near a crossing (the overtaker within 25 m of its area), or on a road with one lane
    per direction while a car in the other direction approaches within 150 m during the overtake."""
    at = {vid: {s["t"]: s for s in st} for vid, st in states.items()}
    out = []
    for e in events:
        if e["type"] != "overtake":
            continue
        end = at[e["overtaker"]].get(e["t_end"])
        if end is not None and any(_near(end, geo, c) for c in geo):
            out.append(dict(e, type="reckless_overtake", reason="near_crossing"))
        r = net.roads[e["road"]]
        if r["fw"] != 1 or r["bw"] != 1:
            continue
        found = False
        t = e["t_start"]
        while t <= e["t_end"] + 1e-9 and not found:
            me = at[e["overtaker"]].get(round(t, 3))
            if me is not None and me["road"] == e["road"]:
                u = me["s"] if me["forward"] else -me["s"]
                for vid, by_t in at.items():
                    o = by_t.get(round(t, 3))
                    if o is None or o["road"] != e["road"] or o["forward"] == me["forward"]:
                        continue
                    gap = (o["s"] if me["forward"] else -o["s"]) - u
                    if 0 < gap < ONCOMING_M:
                        found = True
                        break
            t += 0.1
        if found:
            out.append(dict(e, type="reckless_overtake", reason="oncoming"))
    return out


def ground_truth(states, net):
    events = []
    geo = _crossing_geometry(net)
    for vid, st in states.items():
        visits = crossing_events(vid, st, net)
        events += visits
        events += speeding(vid, st, net)
        events += stops_at_crossings(vid, st, net, geo, visits)
    ov = overtakes(states)
    events += ov
    events += reckless_overtakes(ov, states, net, geo)
    events.sort(key=lambda e: e.get("t", e.get("t_start")))
    return events
