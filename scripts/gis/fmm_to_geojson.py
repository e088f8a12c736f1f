#!/usr/bin/env python3
"""FMM example data -> Kestrel inputs (no GDAL needed: reads the ESRI shapefile and dBASE directly).

  fmm_to_geojson.py network EDGES.shp OUT.geojson   # each directed edge -> a one-way road, id = fid
  fmm_to_geojson.py trips TRIPS.csv OUT.csv [DT_S]  # id;LINESTRING(...) -> t,track_id,lat,lon

FMM's Stockholm network is an OSMnx directed graph: a two-way street is two edges with opposite
geometry, so every edge becomes a one-way road ("oneway": true = the geometry's direction). The
trips have no times; points get t = index * DT_S (default 30 s).
"""
import json
import struct
import sys


def read_dbf(path):
    f = open(path, "rb").read()
    n = struct.unpack("<I", f[4:8])[0]
    hl, rl = struct.unpack("<HH", f[8:12])
    fields, i = [], 32
    while f[i] != 0x0D:
        name = f[i:i + 11].split(b"\0")[0].decode()
        fields.append((name, chr(f[i + 11]), f[i + 16]))
        i += 32
    rows = []
    for r in range(n):
        rec = f[hl + r * rl: hl + (r + 1) * rl]
        pos, row = 1, {}
        for name, typ, ln in fields:
            row[name] = rec[pos:pos + ln].decode("utf-8", "replace").strip()
            pos += ln
        rows.append(row)
    return rows


def read_shp_polylines(path):
    f = open(path, "rb").read()
    pos, shapes = 100, []
    while pos + 8 <= len(f):
        _, clen = struct.unpack(">ii", f[pos:pos + 8])
        c = f[pos + 8: pos + 8 + 2 * clen]
        pos += 8 + 2 * clen
        st = struct.unpack("<i", c[:4])[0]
        if st == 0:
            shapes.append([])
            continue
        if st not in (3, 13, 23):
            raise SystemExit(f"{path}: shape type {st} is not a polyline")
        nparts, npts = struct.unpack("<ii", c[36:44])
        pts_off = 44 + 4 * nparts
        pts = [struct.unpack("<dd", c[pts_off + 16 * k: pts_off + 16 * k + 16]) for k in range(npts)]
        shapes.append(pts)
    return shapes


def network(shp, out):
    rows = read_dbf(shp[:-4] + ".dbf")
    shapes = read_shp_polylines(shp)
    feats = []
    for row, pts in zip(rows, shapes):
        if len(pts) < 2:
            continue
        props = {"id": row["fid"], "oneway": True, "name": row.get("name", ""),
                 "class": (row.get("highway", "") or "road").strip("[]'").split("'")[0] or "road"}
        lanes = row.get("lanes", "").strip("[]'").split("'")[0]
        if lanes.isdigit():
            props["lanes"] = int(lanes)
        ms = row.get("maxspeed", "").strip("[]'").split("'")[0]
        if ms.isdigit():
            props["maxspeed_kmh"] = int(ms)
        feats.append({"type": "Feature", "properties": props,
                      "geometry": {"type": "LineString", "coordinates": [list(p) for p in pts]}})
    json.dump({"type": "FeatureCollection", "features": feats}, open(out, "w"))
    print(f"{out}: {len(feats)} roads")


def trips(path, out, dt):
    with open(path) as f, open(out, "w") as o:
        o.write("t,track_id,lat,lon\n")
        next(f)
        for line in f:
            tid, wkt = line.strip().split(";", 1)
            coords = wkt[wkt.index("(") + 1: wkt.rindex(")")].split(",")
            for k, c in enumerate(coords):
                lon, lat = map(float, c.split())
                o.write(f"{k * dt:.1f},{tid},{lat:.9f},{lon:.9f}\n")


if __name__ == "__main__":
    if len(sys.argv) >= 4 and sys.argv[1] == "network":
        network(sys.argv[2], sys.argv[3])
    elif len(sys.argv) >= 4 and sys.argv[1] == "trips":
        trips(sys.argv[2], sys.argv[3], float(sys.argv[4]) if len(sys.argv) > 4 else 30.0)
    else:
        sys.exit(__doc__)
