#!/usr/bin/env python3
"""Writes examples/blocks-100.json: RVO2's Blocks demo as an ECASO scenario.

Four 30 m square building blocks (B-NE, B-NW, B-SW, B-SE, 1 m buffer) around a central cross of
20 m wide streets; 100 UAVs in four 5 x 5 groups (10 m apart) near the corners, each bound for its
mirror point through the centre, i.e. the same slot of the opposite corner's group. Every straight
line crosses a block, so a UAV must turn into the streets. sigma 1 m, v_max 2 m/s, tau 0.25 s as in
RVO2's demo. No randomness: the output is the same on every run.

Regenerate: python3 examples/generators/blocks.py > examples/blocks-100.json
"""
import json
import sys


def scenario():
    uavs = []
    for gx, gy, group in ((1, 1, "NE"), (-1, 1, "NW"), (-1, -1, "SW"), (1, -1, "SE")):
        for i in range(5):
            for j in range(5):
                x, y = gx * (55 + 10 * i), gy * (55 + 10 * j)
                uavs.append({"id": f"{group}{5 * i + j + 1:02d}", "start": [x, y], "target": [-x, -y],
                             "radius": 0.5, "sigma": 1.0, "v_max": 2.0})
    obstacles = []
    for gx, gy, group in ((1, 1, "NE"), (-1, 1, "NW"), (-1, -1, "SW"), (1, -1, "SE")):
        x0, x1 = sorted((gx * 10, gx * 40))
        y0, y1 = sorted((gy * 10, gy * 40))
        obstacles.append({"name": f"B-{group}", "polygon": [[x0, y0], [x1, y0], [x1, y1], [x0, y1]], "buffer": 1.0})
    return {
        "name": "blocks-100",
        "epsilon": 0.01,
        "obstacle_epsilon": 0.01,
        "tau": 0.25,
        "seed": 1,
        "max_steps": 4000,
        "arrival_tolerance": 0.1,
        "stall_steps": 20,
        "area": {"min": [-100, -100], "max": [100, 100]},
        "planner": {"separation": "polygon", "faces": 8, "uncertainty": "gps", "margin": 1.0,
                    "rules": {"opposed_flows": True}},
        "filter": {"process_noise": 0.0},
        "output": {"trajectories": True, "diagnostics": False},
        "obstacles": obstacles,
        "uavs": uavs,
    }


if __name__ == "__main__":
    json.dump(scenario(), sys.stdout, indent=2)
    sys.stdout.write("\n")
