"""Degrade SUMO's exact trajectories like the original system's geolocation: per track a constant bias
of about 2 m, white spread of 2.5 m standard deviation in each of east and north (Rudol 2011, ch. 2: "a
spread of approximately 2.5 meters in both east and north directions"; 3.5 m RMS radial), 10-25 Hz,
occasional outliers (15-40 m), and tracker losses that restart the car under a new track id after a short
gap.

Two models of the bias (`bias_model`):
  uav    (default) the thesis' error budget: the bias "is the sum of errors in GPS measurement, accuracy
         of the camera platform mounting, PTU measurement and camera calibration" — errors of the one
         observing system, so every object seen at the same time shares most of it. Each track's bias is
         the system's bias at the track's start (about 2 m, N(2, 0.5) in a random direction, drifting
         slowly like a GPS error: Gauss-Markov, 0.5 m per axis, tau 300 s) plus the track's own part
         (about 0.7 m in a random direction: calibration and PTU errors differ over the image).
  track  every track an independent bias of about 2 m in a random direction: two cars side by side can
         be seen up to 4 m apart from where they are. Harsher than the thesis' system; kept as the stress
         case (docs/REASONING.md).
The random draws of the main generator are the same for both models (the system's bias has its own
generator), so both models have the same rates, losses, outliers, noise samples and track ids."""
import math
import random

BIAS_M = (2.0, 0.5)        # mean, sd of the bias magnitude
SPREAD_M = 2.5             # standard deviation per axis (east and north)
OUTLIER_P = 0.005
OUTLIER_M = (15.0, 40.0)
TRACK_LIFE_S = 45.0        # mean time between tracker losses
GAP_S = (0.5, 2.5)
RATE_HZ = (10.0, 25.0)
UAV_DRIFT_M = 0.5          # per axis, stationary standard deviation of the system bias' drift
UAV_DRIFT_TAU_S = 300.0
TRACK_PART_M = 0.7         # mean magnitude of a track's own part of the bias (uav model)


class SystemBias:
    """The observing system's bias over time: a constant vector plus a Gauss-Markov drift, sampled every
    second and interpolated."""

    def __init__(self, rnd, t_end):
        mag = max(0.0, rnd.gauss(*BIAS_M))
        ang = rnd.uniform(0, 2 * math.pi)
        self.base = (mag * math.cos(ang), mag * math.sin(ang))
        a = math.exp(-1.0 / UAV_DRIFT_TAU_S)
        q = UAV_DRIFT_M * math.sqrt(1 - a * a)
        d = [rnd.gauss(0, UAV_DRIFT_M), rnd.gauss(0, UAV_DRIFT_M)]
        self.drift = []
        for _ in range(int(t_end) + 2):
            self.drift.append(tuple(d))
            d = [a * d[0] + rnd.gauss(0, q), a * d[1] + rnd.gauss(0, q)]

    def at(self, t):
        k = min(max(0, int(t)), len(self.drift) - 2)
        f = min(max(0.0, t - k), 1.0)
        (x0, y0), (x1, y1) = self.drift[k], self.drift[k + 1]
        return self.base[0] + x0 + f * (x1 - x0), self.base[1] + y0 + f * (y1 - y0)


def _interp(st, k, t):
    """Centre at time t between states k and k+1 (0.1 s apart)."""
    a = st[k]
    if k + 1 >= len(st):
        return a["x"], a["y"]
    b = st[k + 1]
    f = (t - a["t"]) / max(1e-9, b["t"] - a["t"])
    return a["x"] + f * (b["x"] - a["x"]), a["y"] + f * (b["y"] - a["y"])


def write_tracks(states, net, frame, out, rnd, clean=False, bias_scale=1.0, noise_scale=1.0,
                 bias_model="uav", system_seed=0, track_part_m=None):
    """bias_model: "uav" or "track" (module doc). bias_scale / noise_scale multiply every track's bias and every fix's white spread (1, 1: the
    standard degradation). The random draws are the same whatever the scales, so runs with bias 0 (noise
    only) or noise 0 (bias only) have the same rates, losses, outliers and the same bias directions /
    noise samples as the standard run: they isolate one error source on the same scenario."""
    rows = []     # (track, t, lat, lon, oracle fields)
    mapping = []
    biases = []   # (track, bias east, bias north) as applied: for analysis only, like tracks_map.csv
    next_id = [100000]
    if bias_model not in ("uav", "track"):
        raise ValueError(f"unknown bias model {bias_model!r} (expected uav or track)")
    own_m = TRACK_PART_M if track_part_m is None else max(0.0, track_part_m)
    system = SystemBias(random.Random(system_seed), max(s[-1]["t"] for s in states.values()) if states else 0.0)

    def new_track(vid, t):
        next_id[0] += rnd.randint(1, 97)
        tid = str(next_id[0])
        mapping.append((tid, vid))
        if clean:
            return tid, (0.0, 0.0), 10.0
        mag = max(0.0, rnd.gauss(*BIAS_M))
        ang = rnd.uniform(0, 2 * math.pi)
        if bias_model == "uav":  # the system's bias now plus the track's own part (same draws, scaled)
            sx, sy = system.at(t)
            own = mag * own_m / BIAS_M[0]
            bias = (bias_scale * (sx + own * math.cos(ang)), bias_scale * (sy + own * math.sin(ang)))
        else:
            bias = (bias_scale * mag * math.cos(ang), bias_scale * mag * math.sin(ang))
        biases.append((tid, bias[0], bias[1]))
        return tid, bias, rnd.uniform(*RATE_HZ)

    sigma = SPREAD_M
    for vid in sorted(states):
        st = states[vid]
        t0, t_end = st[0]["t"], st[-1]["t"]
        t = t0
        k = 0
        last_road = None
        while t <= t_end:
            tid, bias, hz = new_track(vid, t)
            life_end = t_end + 1 if clean else t + rnd.expovariate(1.0 / TRACK_LIFE_S)
            while t <= min(t_end, life_end):
                while k + 1 < len(st) and st[k + 1]["t"] <= t:
                    k += 1
                x, y = _interp(st, k, t)
                if not clean:
                    x += bias[0] + noise_scale * rnd.gauss(0, sigma)
                    y += bias[1] + noise_scale * rnd.gauss(0, sigma)
                    if rnd.random() < OUTLIER_P:
                        r, a = rnd.uniform(*OUTLIER_M), rnd.uniform(0, 2 * math.pi)
                        x += r * math.cos(a)
                        y += r * math.sin(a)
                lat, lon = frame.to_geodetic(x, y)
                s_state = st[k]
                if s_state["road"] is not None:
                    last_road = (s_state["road"], s_state["forward"])
                oracle = ""
                crossing = net.crossing_at(x, y)
                if last_road is not None:
                    road, fw = last_road
                    s, off = net.project(road, x, y)
                    off = off if fw else -off
                    r = net.roads[road]
                    n_lanes = r["fw"] if fw else r["bw"]
                    lane = min(max(0, n_lanes - 1 - int(math.floor(off / 3.2))), max(0, n_lanes - 1)) if n_lanes else -1
                    oracle = (f"{road},{'forward' if fw else 'backward'},{s:.2f},{off:.2f},{lane},"
                              f"{1 if crossing else 0},1.0,{crossing or ''}")
                else:
                    oracle = f",,,,-1,{1 if crossing else 0},0,{crossing or ''}"
                rows.append((tid, t, lat, lon, oracle))
                t = round(t + 1.0 / hz, 4)
            if not clean:
                t = round(t + rnd.uniform(*GAP_S), 4)
    rows.sort(key=lambda r: (int(r[0]), r[1]))  # grouped by track: valid input, and not globally time-sorted
    with open(f"{out}/tracks.csv", "w") as f:
        f.write("t,track_id,lat,lon\n")
        for tid, t, lat, lon, _ in rows:
            f.write(f"{t:.3f},{tid},{lat:.8f},{lon:.8f}\n")
    with open(f"{out}/matched_oracle.csv", "w") as f:
        f.write("t,track_id,road_id,direction,s_m,offset_m,lane,in_crossing,p,crossing_id,lat,lon\n")
        for tid, t, lat, lon, oracle in rows:
            f.write(f"{t:.3f},{tid},{oracle},{lat:.8f},{lon:.8f}\n")
    with open(f"{out}/tracks_map.csv", "w") as f:
        f.write("track_id,vehicle\n")
        for tid, vid in mapping:
            f.write(f"{tid},{vid}\n")
    with open(f"{out}/tracks_bias.csv", "w") as f:
        f.write("track_id,bias_east_m,bias_north_m\n")
        for tid, bx, by in biases:
            f.write(f"{tid},{bx:.3f},{by:.3f}\n")
