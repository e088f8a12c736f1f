#!/usr/bin/env python3
"""SUMO FCD (with --fcd-output.geo) -> noisy tracks.csv + truth.csv.

Noise per track: a constant bias vector of length uniform in [0, bias_m] (exactly bias_m with
--bias-fixed) and random direction,
plus Gaussian noise with sigma_m per axis (east, north) per sample: independent from sample to
sample, or with --corr-s TAU a first-order Gauss-Markov process (correlation exp(-dt/TAU) between
samples dt apart, the same sigma_m), as attitude and mount vibration errors are. The truth of a row
is the OSM way id and direction of the SUMO edge the vehicle is on ("123#4" -> way 123 forward,
"-123#4" -> way 123 backward); rows inside junctions (":...") keep the way of the last normal edge
and are flagged junction=1. true_heading_deg is SUMO's vehicle angle (clockwise from north).
"""
import argparse
import math
import random
import xml.etree.ElementTree as ET


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("fcd")
    ap.add_argument("tracks")
    ap.add_argument("truth")
    ap.add_argument("--bias-m", type=float, default=3.0)
    ap.add_argument("--sigma-m", type=float, default=5.0)
    ap.add_argument("--seed", type=int, default=42)
    ap.add_argument("--bias-fixed", action="store_true", help="every track's bias is exactly --bias-m long")
    ap.add_argument("--corr-s", type=float, default=0.0, help="noise correlation time (0: independent)")
    a = ap.parse_args()
    rnd = random.Random(a.seed)
    bias = {}
    noise = {}  # vehicle -> (t, de, dn) of its last sample (--corr-s)
    last_edge = {}
    with open(a.tracks, "w") as tr, open(a.truth, "w") as tt:
        tr.write("t,track_id,lat,lon\n")
        tt.write("t,track_id,road_id,direction,junction,true_lat,true_lon,true_heading_deg\n")
        t = 0.0
        for ev, el in ET.iterparse(a.fcd, events=("start", "end")):
            if ev == "start" and el.tag == "timestep":
                t = float(el.get("time"))
            elif ev == "end" and el.tag == "vehicle":
                vid = el.get("id")
                lon, lat = float(el.get("x")), float(el.get("y"))
                lane = el.get("lane") or ""
                edge = lane.rsplit("_", 1)[0]
                junction = edge.startswith(":")
                if not junction:
                    last_edge[vid] = edge
                e = last_edge.get(vid, "")
                if not e:
                    el.clear()
                    continue
                way = e.lstrip("-").split("#")[0]
                direction = "backward" if e.startswith("-") else "forward"
                if vid not in bias:
                    r, ang = rnd.uniform(0, a.bias_m), rnd.uniform(0, 2 * math.pi)
                    if a.bias_fixed:
                        r = a.bias_m
                    bias[vid] = (r * math.cos(ang), r * math.sin(ang))
                be, bn = bias[vid]
                ne, nn = rnd.gauss(0, a.sigma_m), rnd.gauss(0, a.sigma_m)
                if a.corr_s > 0 and vid in noise:
                    t0, pe, pn = noise[vid]
                    k = math.exp(-(t - t0) / a.corr_s)
                    q = math.sqrt(max(0.0, 1 - k * k))
                    ne, nn = k * pe + q * ne, k * pn + q * nn
                noise[vid] = (t, ne, nn)
                de = be + ne
                dn = bn + nn
                nlat = lat + dn / 111320.0
                nlon = lon + de / (111320.0 * math.cos(math.radians(lat)))
                ts = f"{t:.3f}".rstrip("0")  # 3.0, 3.05 (SUMO steps below 0.1 s)
                ts += "0" if ts.endswith(".") else ""
                tr.write(f"{ts},{vid},{nlat:.8f},{nlon:.8f}\n")
                tt.write(f"{ts},{vid},{way},{direction},{int(junction)},{lat:.8f},{lon:.8f},"
                         f"{float(el.get('angle', 'nan')):.2f}\n")
                el.clear()
            elif ev == "end" and el.tag == "timestep":
                el.clear()


if __name__ == "__main__":
    main()
