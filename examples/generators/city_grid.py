#!/usr/bin/env python3
"""Writes examples/city-grid.json: a UAV fleet crossing a generated city, in [lon, lat].

The city is a grid of COLS x ROWS cells of PITCH metres centred on ORIGIN (Zurich, Bahnhofstrasse).
Each cell holds one building footprint: a rectangle of jittered size and position that stays at
least MIN_STREET / 2 inside its cell, so every street between two footprints is at least
MIN_STREET wide and the free space is connected. About a fifth of the footprints are L-shaped
(a corner cut away) and about a sixth have a courtyard (a hole). Each building has a buffer of
1 or 2 m. Two no-fly zones come as an EUROCAE ED-269 document: a Polygon (a pentagon around a
hospital block) and a Circle (around a street crossing by a stadium).

Starts and targets are drawn uniformly over the city, in the streets: never inside a footprint
(courtyards included, as they are enclosed) and at least buffer + radius + CLEARANCE from it,
outside each zone by radius + CLEARANCE, starts (and targets) at least SPACING apart, and each
target at least CROSSING metres from its start. CLEARANCE leaves room at every start and target
for a planner that keeps 3 m more than the buffer, as inflated ORCA does. The check runs in local metres with the script's
own geometry, then again on the [lon, lat] written, projected back.

Positions are converted with an equirectangular projection around ORIGIN using the WGS84 radii
of curvature there: over this +-500 m city it differs from a local tangent plane by centimetres,
well inside CLEARANCE. Deterministic: the same seed gives the same bytes (python3 standard
library only, random.Random is specified to be reproducible across platforms).

Regenerate: python3 examples/generators/city_grid.py --seed 7 --uavs 240 > examples/city-grid.json
"""
import argparse
import json
import math
import random
import sys

ORIGIN = (8.5417, 47.3769)  # lon, lat
COLS, ROWS, PITCH = 12, 10, 60.0  # cells, m
MIN_STREET = 16.0  # m, least gap between two footprints
SIZE = (26.0, PITCH - MIN_STREET)  # footprint side range, m
RADIUS, SIGMA, V_MAX, TAU = 0.5, 1.0, 3.0, 0.5
CLEARANCE = 4.0  # m, beyond buffer + radius, for starts and targets
SPACING = 5.0  # m, least start-start and target-target distance
CROSSING = 400.0  # m, least start-target distance
WGS84_A, WGS84_F = 6378137.0, 1.0 / 298.257223563


def radii(lat_deg):
    """Meridional and prime-vertical radii of curvature of WGS84 at a latitude, m."""
    e2 = WGS84_F * (2.0 - WGS84_F)
    s = math.sin(math.radians(lat_deg))
    w = math.sqrt(1.0 - e2 * s * s)
    return WGS84_A * (1.0 - e2) / w ** 3, WGS84_A / w


M_RADIUS, N_RADIUS = radii(ORIGIN[1])
COS_LAT = math.cos(math.radians(ORIGIN[1]))


def to_lonlat(p):
    x, y = p
    lon = ORIGIN[0] + math.degrees(x / (N_RADIUS * COS_LAT))
    lat = ORIGIN[1] + math.degrees(y / M_RADIUS)
    return [round(lon, 8), round(lat, 8)]


def to_local(q):
    lon, lat = q
    return (math.radians(lon - ORIGIN[0]) * N_RADIUS * COS_LAT, math.radians(lat - ORIGIN[1]) * M_RADIUS)


def inside(p, ring):
    """Point in polygon (even-odd)."""
    x, y = p
    c = False
    n = len(ring)
    for i in range(n):
        (x1, y1), (x2, y2) = ring[i], ring[(i + 1) % n]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            c = not c
    return c


def seg_dist(p, a, b):
    ax, ay = b[0] - a[0], b[1] - a[1]
    L = ax * ax + ay * ay
    t = 0.0 if L == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * ax + (p[1] - a[1]) * ay) / L))
    return math.hypot(p[0] - a[0] - t * ax, p[1] - a[1] - t * ay)


def ring_dist(p, ring):
    """Distance from p to the region bounded by ring (0 inside)."""
    if inside(p, ring):
        return 0.0
    return min(seg_dist(p, ring[i], ring[(i + 1) % len(ring)]) for i in range(len(ring)))


def footprint(rng, x0, y0, x1, y1):
    """One building in the box [x0, x1] x [y0, y1]: outer ring (counterclockwise) and holes."""
    w, h = rng.uniform(*SIZE), rng.uniform(*SIZE)
    bx = rng.uniform(x0, x1 - w)
    by = rng.uniform(y0, y1 - h)
    kind = rng.random()
    box = [(bx, by), (bx + w, by), (bx + w, by + h), (bx, by + h)]
    if kind < 0.2:  # L-shaped: cut one corner away
        cw, ch = w * rng.uniform(0.35, 0.55), h * rng.uniform(0.35, 0.55)
        corner = rng.randrange(4)
        X0, X1, Y0, Y1 = bx, bx + w, by, by + h
        rings = {
            0: [(X0 + cw, Y0), (X1, Y0), (X1, Y1), (X0, Y1), (X0, Y0 + ch), (X0 + cw, Y0 + ch)],
            1: [(X0, Y0), (X1 - cw, Y0), (X1 - cw, Y0 + ch), (X1, Y0 + ch), (X1, Y1), (X0, Y1)],
            2: [(X0, Y0), (X1, Y0), (X1, Y1 - ch), (X1 - cw, Y1 - ch), (X1 - cw, Y1), (X0, Y1)],
            3: [(X0, Y0), (X1, Y0), (X1, Y1), (X0 + cw, Y1), (X0 + cw, Y1 - ch), (X0, Y1 - ch)],
        }
        return "L", rings[corner], []
    if kind < 0.37:  # courtyard: a hole with walls at least 6 m thick
        hw, hh = w * rng.uniform(0.3, 0.5), h * rng.uniform(0.3, 0.5)
        hx = rng.uniform(bx + 6.0, bx + w - 6.0 - hw)
        hy = rng.uniform(by + 6.0, by + h - 6.0 - hh)
        hole = [(hx, hy), (hx, hy + hh), (hx + hw, hy + hh), (hx + hw, hy)]  # clockwise
        return "C", box, [hole]
    return "R", box, []


def city(rng):
    buildings = []
    for r in range(ROWS):
        for c in range(COLS):
            x0 = -COLS * PITCH / 2 + c * PITCH + MIN_STREET / 2
            y0 = -ROWS * PITCH / 2 + r * PITCH + MIN_STREET / 2
            kind, outer, holes = footprint(rng, x0, y0, x0 + PITCH - MIN_STREET, y0 + PITCH - MIN_STREET)
            buildings.append({"name": f"{chr(ord('A') + r)}{c + 1:02d}-{kind}", "outer": outer, "holes": holes,
                              "buffer": float(rng.choice((1, 2)))})
    return buildings


def zones():
    """Two ED-269 zones in local metres: a pentagon around a block and a circle on a crossing."""
    cx, cy = -3 * PITCH + PITCH / 2, 2 * PITCH + PITCH / 2  # a cell centre, north-west of the origin
    pentagon = [(cx + 40.0 * math.cos(math.radians(90 + 72 * k)), cy + 40.0 * math.sin(math.radians(90 + 72 * k)))
                for k in range(5)]
    circle = ((2 * PITCH, -1 * PITCH), 35.0)  # a street crossing south-east of the origin
    return pentagon, circle


def free(p, buildings, pentagon, circle):
    for b in buildings:
        if ring_dist(p, b["outer"]) < b["buffer"] + RADIUS + CLEARANCE:
            return False
    if ring_dist(p, pentagon) < RADIUS + CLEARANCE:
        return False
    return math.hypot(p[0] - circle[0][0], p[1] - circle[0][1]) >= circle[1] + RADIUS + CLEARANCE


def draw_points(rng, count, buildings, pentagon, circle, starts=None):
    half_w, half_h = COLS * PITCH / 2, ROWS * PITCH / 2
    out = []
    for k in range(count):
        for _ in range(100000):
            p = (rng.uniform(-half_w, half_w), rng.uniform(-half_h, half_h))
            if starts is not None and math.dist(p, starts[k]) < CROSSING:
                continue
            if any(math.dist(p, q) < SPACING for q in out):
                continue
            if free(p, buildings, pentagon, circle):
                out.append(p)
                break
        else:
            raise SystemExit("city_grid.py: no free point found; the city is too dense")
    return out


def scenario(seed, count):
    rng = random.Random(seed)
    buildings = city(rng)
    pentagon, circle = zones()
    starts = draw_points(rng, count, buildings, pentagon, circle)
    targets = draw_points(rng, count, buildings, pentagon, circle, starts)
    width = len(str(count))
    uavs = [{"id": f"U{k + 1:0{width}d}", "start": to_lonlat(s), "target": to_lonlat(t),
             "radius": RADIUS, "sigma": SIGMA, "v_max": V_MAX} for k, (s, t) in enumerate(zip(starts, targets))]
    # The same check on what is written, projected back: rounding must not move a point into a building.
    for u in uavs:
        for key in ("start", "target"):
            assert free(to_local(u[key]), buildings, pentagon, circle), (u["id"], key)
    obstacles = [{"name": b["name"], "polygon": [to_lonlat(p) for p in b["outer"]],
                  **({"holes": [[to_lonlat(p) for p in h] for h in b["holes"]]} if b["holes"] else {}),
                  "buffer": b["buffer"]} for b in buildings]
    ed269 = {"features": [
        {"identifier": "ZRH-HOSP-1", "name": "Hospital helipad",
         "geometry": [{"horizontalProjection": {"type": "Polygon",
                                                "coordinates": [[to_lonlat(p) for p in pentagon + [pentagon[0]]]]},
                       "lowerLimit": 0, "upperLimit": 120, "uomDimensions": "M"}]},
        {"identifier": "ZRH-STAD-1", "name": "Stadium event",
         "geometry": [{"horizontalProjection": {"type": "Circle", "center": to_lonlat(circle[0]), "radius": circle[1]},
                       "lowerLimit": 0, "upperLimit": 400, "uomDimensions": "FT"}]},
    ]}
    margin = 20.0
    lo = to_lonlat((-COLS * PITCH / 2 - margin, -ROWS * PITCH / 2 - margin))
    hi = to_lonlat((COLS * PITCH / 2 + margin, ROWS * PITCH / 2 + margin))
    return {
        "name": f"city-grid-{count}-seed-{seed}",
        "frame": {"origin": list(ORIGIN)},
        "epsilon": 0.01,
        "obstacle_epsilon": 0.01,
        "tau": TAU,
        "seed": 1,
        "max_steps": 4000,
        "arrival_tolerance": 0.1,
        "stall_steps": 20,
        "area": {"min": lo, "max": hi},
        "planner": {"separation": "polygon", "faces": 8, "uncertainty": "gps", "margin": 1.0},
        "filter": {"process_noise": 0.0},
        "output": {"trajectories": True, "diagnostics": False},
        "obstacles": obstacles,
        "zones": ed269,
        "uavs": uavs,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=7, help="seed of the city and the fleet (default 7)")
    ap.add_argument("--uavs", type=int, default=240, help="fleet size (default 240)")
    args = ap.parse_args()
    if args.uavs < 1 or args.uavs > 2000:
        ap.error("--uavs must be in 1..2000")
    json.dump(scenario(args.seed, args.uavs), sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
