"""Ground truth from SUMO's exact output (fcd.xml): per-vehicle centre positions on the scenario's roads,
crossing visits with the turn direction SUMO's network gives each connection, and overtakes (one car's
centre passing another's along the same road and direction; beside = within BESIDE_M)."""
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
            if edge in net.edge_road:
                road = net.edge_road[edge][0]
                ux, uy = net.roads[road]["u"]
                forward = hx * ux + hy * uy > 0
                s = net.project(road, x, y)[0]
            states.setdefault(el.get("id"), []).append(
                {"t": t, "x": x, "y": y, "heading": (hx, hy), "speed": float(el.get("speed")), "edge": edge,
                 "road": road, "forward": forward, "s": s, "crossing": net.crossing_at(x, y)})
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
        e_in = next((st[k]["edge"] for k in range(i - 1, -1, -1) if st[k]["edge"]), None)
        e_out = next((st[k]["edge"] for k in range(j, n) if st[k]["edge"]), None)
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


def ground_truth(states, net):
    events = []
    for vid, st in states.items():
        events += crossing_events(vid, st, net)
    events += overtakes(states)
    events.sort(key=lambda e: e.get("t", e.get("t_start")))
    return events
