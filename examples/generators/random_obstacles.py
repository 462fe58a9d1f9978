#!/usr/bin/env python3
"""Writes a random fleet among random rectangular obstacles (random-1000 with 500 obstacles).

K UAVs (default 1000) and N rotated rectangles (default 500, sides 4 to 16 m, buffer 1 m) in a
square whose free area is that of `ecaso scenario random --uavs K` (side 20 sqrt(K) m), enlarged by
the rectangles' area grown by their buffers, so the fleet is as dense as random-K's. Each pair of
rectangles is at least GAP m apart beyond their buffers (circumscribed circles), so no free pocket
is enclosed. Starts and targets are uniform, at least 3 m apart (as random-K's), at least
buffer + radius + CLEARANCE from every rectangle (room for a planner that keeps 3 m more than
the buffer, as inflated ORCA does), each target at least side / 3 from its start.
Local metres; radius 0.5, sigma 1, v_max 5, tau 1 (the defaults). Deterministic (seeded,
python3 standard library only).

Regenerate: python3 examples/generators/random_obstacles.py --uavs 1000 --obstacles 500 --seed 1 > random-1000-obst-500.json
"""
import argparse
import json
import math
import random
import sys

RADIUS, SIGMA, V_MAX = 0.5, 1.0, 5.0
BUFFER, SIDES, GAP = 1.0, (4.0, 16.0), 4.0
SPACING, CLEARANCE, CELL = 3.0, 4.0, 20.0


def seg_dist(p, a, b):
    ax, ay = b[0] - a[0], b[1] - a[1]
    L = ax * ax + ay * ay
    t = max(0.0, min(1.0, ((p[0] - a[0]) * ax + (p[1] - a[1]) * ay) / L))
    return math.hypot(p[0] - a[0] - t * ax, p[1] - a[1] - t * ay)


def rect_dist(p, ring):
    """Distance from p to a convex counterclockwise ring (0 inside)."""
    n = len(ring)
    if all((ring[(i + 1) % n][0] - ring[i][0]) * (p[1] - ring[i][1]) -
           (ring[(i + 1) % n][1] - ring[i][1]) * (p[0] - ring[i][0]) >= 0 for i in range(n)):
        return 0.0
    return min(seg_dist(p, ring[i], ring[(i + 1) % n]) for i in range(n))


class Grid:
    """Items (index, centre, reach) in square cells, to test only the neighbourhood of a point."""
    def __init__(self):
        self.cells = {}

    def add(self, key_point, item, reach):
        x0, y0 = int((key_point[0] - reach) // CELL), int((key_point[1] - reach) // CELL)
        x1, y1 = int((key_point[0] + reach) // CELL), int((key_point[1] + reach) // CELL)
        for x in range(x0, x1 + 1):
            for y in range(y0, y1 + 1):
                self.cells.setdefault((x, y), []).append(item)

    def near(self, p):
        return self.cells.get((int(p[0] // CELL), int(p[1] // CELL)), [])


def scenario(count, n_obst, seed):
    rng = random.Random(seed)
    free_area = (20.0 * math.sqrt(count)) ** 2
    mean_side = sum(SIDES) / 2 + 2 * BUFFER
    side = math.sqrt(free_area + n_obst * mean_side ** 2)
    rects, circles = [], []  # circles: (centre, circumradius + buffer)
    grid = Grid()
    reach_max = math.hypot(SIDES[1], SIDES[1]) / 2 + BUFFER
    while len(rects) < n_obst:
        w, h = rng.uniform(*SIDES), rng.uniform(*SIDES)
        c = (rng.uniform(0, side), rng.uniform(0, side))
        rc = math.hypot(w, h) / 2 + BUFFER
        if any(math.dist(c, circles[j][0]) < rc + circles[j][1] + GAP for j in grid.near(c)):
            continue
        a = rng.uniform(0, math.pi)
        ca, sa = math.cos(a), math.sin(a)
        ring = [(round(c[0] + ca * x - sa * y, 3), round(c[1] + sa * x + ca * y, 3))
                for x, y in ((-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2))]
        grid.add(c, len(rects), 2 * reach_max + GAP)
        rects.append(ring)
        circles.append((c, rc))
    near_obst = Grid()
    for k, (c, rc) in enumerate(circles):
        near_obst.add(c, k, rc + RADIUS + CLEARANCE)

    def free(p):
        return all(rect_dist(p, rects[k]) >= BUFFER + RADIUS + CLEARANCE for k in near_obst.near(p))

    def draw(others, start=None):
        for _ in range(100000):
            p = (round(rng.uniform(0, side), 3), round(rng.uniform(0, side), 3))
            if start is not None and math.dist(p, start) < side / 3:
                continue
            if not free(p) or any(math.dist(p, others[0][j]) < SPACING for j in others[1].near(p)):
                continue
            others[1].add(p, len(others[0]), SPACING)
            others[0].append(p)
            return p
        raise SystemExit("random_obstacles.py: no free point found")

    starts, targets = ([], Grid()), ([], Grid())
    for _ in range(count):
        draw(starts)
    for k in range(count):
        draw(targets, starts[0][k])
    width = len(str(count))
    return {
        "name": f"random-{count}-obstacles-{n_obst}-seed-{seed}",
        "epsilon": 0.01, "obstacle_epsilon": 0.01, "tau": 1.0, "seed": 1, "max_steps": 1000,
        "arrival_tolerance": 0.1, "stall_steps": 20,
        "area": {"min": [0, 0], "max": [round(side, 3), round(side, 3)]},
        "planner": {"separation": "polygon", "faces": 8, "uncertainty": "gps", "margin": 1.0},
        "filter": {"process_noise": 0.0},
        "output": {"trajectories": False, "diagnostics": False},
        "obstacles": [{"name": f"R{k + 1:03d}", "polygon": [list(p) for p in r], "buffer": BUFFER}
                      for k, r in enumerate(rects)],
        "uavs": [{"id": f"U{k + 1:0{width}d}", "start": list(s), "target": list(t), "radius": RADIUS,
                  "sigma": SIGMA, "v_max": V_MAX} for k, (s, t) in enumerate(zip(starts[0], targets[0]))],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--uavs", type=int, default=1000)
    ap.add_argument("--obstacles", type=int, default=500)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    if not 1 <= a.uavs <= 10000 or not 0 <= a.obstacles <= 5000:
        ap.error("--uavs must be in 1..10000 and --obstacles in 0..5000")
    json.dump(scenario(a.uavs, a.obstacles, a.seed), sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
