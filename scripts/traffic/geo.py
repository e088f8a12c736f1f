"""Exact WGS84 conversions between a local East-North-Up frame and latitude/longitude (via ECEF).

Used only by the scenario scripts to put SUMO's Cartesian networks on the globe (Kestrel's own geodesy
is in gis/, through GeographicLib)."""
import math

A = 6378137.0
F = 1 / 298.257223563
E2 = F * (2 - F)


def _ecef(lat, lon, h):
    la, lo = math.radians(lat), math.radians(lon)
    n = A / math.sqrt(1 - E2 * math.sin(la) ** 2)
    return ((n + h) * math.cos(la) * math.cos(lo), (n + h) * math.cos(la) * math.sin(lo),
            (n * (1 - E2) + h) * math.sin(la))


def _geodetic(x, y, z):
    lon = math.atan2(y, x)
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1 - E2))
    for _ in range(8):
        n = A / math.sqrt(1 - E2 * math.sin(lat) ** 2)
        h = p / math.cos(lat) - n
        lat = math.atan2(z, p * (1 - E2 * n / (n + h)))
    return math.degrees(lat), math.degrees(lon)


class LocalFrame:
    def __init__(self, lat0, lon0):
        self.lat0, self.lon0 = lat0, lon0
        self.o = _ecef(lat0, lon0, 0)
        la, lo = math.radians(lat0), math.radians(lon0)
        self.east = (-math.sin(lo), math.cos(lo), 0.0)
        self.north = (-math.sin(la) * math.cos(lo), -math.sin(la) * math.sin(lo), math.cos(la))
        self.up = (math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la))

    def to_geodetic(self, e, n, u=0.0):
        x = self.o[0] + e * self.east[0] + n * self.north[0] + u * self.up[0]
        y = self.o[1] + e * self.east[1] + n * self.north[1] + u * self.up[1]
        z = self.o[2] + e * self.east[2] + n * self.north[2] + u * self.up[2]
        return _geodetic(x, y, z)
