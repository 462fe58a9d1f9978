#!/usr/bin/env python3
"""Whether a small scenario has a noise-free plan in N steps that keeps every pair apart.

Searches the UAVs' positions at t = 1 .. N-1 (starts and targets fixed, straight flight within a
step) for a plan whose every pair stays at least `separation` apart, sampled 8 times a step, at
speed <= v_max: a penalty method (squared shortfalls of separation and speed), minimised by Adam
from the straight lines. It prints the best plan's least separation and fastest step. A plan
found is a proof that one exists (up to the sampling); none found proves nothing. Pure Python,
so for a few UAVs and steps only (random-8: a minute).

  build/ecaso scenario random --uavs 8 --seed 1554470722224670 > r8.json
  bench/plan_search.py r8.json 9              # lambda at sigma 1 m: 3.7363 m
  bench/plan_search.py r8.json 9 --separation 4.5
"""
import argparse
import json
import math


def search(scenario, steps, separation, iterations=6000, samples=8, rate=0.05):
    uavs = scenario["uavs"]
    count = len(uavs)
    v_max = min(u["v_max"] for u in uavs) * scenario.get("tau", 1.0)
    starts = [u["start"] for u in uavs]
    targets = [u["target"] for u in uavs]
    inner = [[[starts[k][c] + (targets[k][c] - starts[k][c]) * t / steps for c in range(2)]
              for t in range(1, steps)] for k in range(count)]
    first = [[[0.0, 0.0] for _ in range(steps - 1)] for _ in range(count)]
    second = [[[0.0, 0.0] for _ in range(steps - 1)] for _ in range(count)]
    best = None
    aim = separation + 0.02  # a little over, so that the optimum lands on the right side
    for iteration in range(1, iterations + 1):
        paths = [[starts[k]] + inner[k] + [targets[k]] for k in range(count)]
        grad = [[[0.0, 0.0] for _ in range(steps + 1)] for _ in range(count)]
        least, fastest = math.inf, 0.0
        for k in range(count):
            for t in range(steps):
                dx, dy = (paths[k][t + 1][c] - paths[k][t][c] for c in range(2))
                length = math.hypot(dx, dy)
                fastest = max(fastest, length)
                if length > v_max:
                    g = 20.0 * (length - v_max) / length
                    for c, d in ((0, dx), (1, dy)):
                        grad[k][t + 1][c] += g * d
                        grad[k][t][c] -= g * d
        for a in range(count):
            for b in range(a + 1, count):
                for t in range(steps):
                    for j in range(samples + (1 if t == steps - 1 else 0)):
                        f = j / samples
                        d = [paths[a][t][c] * (1 - f) + paths[a][t + 1][c] * f
                             - paths[b][t][c] * (1 - f) - paths[b][t + 1][c] * f for c in range(2)]
                        distance = math.hypot(*d) + 1e-12
                        least = min(least, distance)
                        if distance < aim:
                            g = -2.0 * (aim - distance) / distance
                            for index, weight in ((t, 1 - f), (t + 1, f)):
                                for c in range(2):
                                    grad[a][index][c] += g * d[c] * weight
                                    grad[b][index][c] -= g * d[c] * weight
        if fastest <= v_max + 1e-3 and (best is None or least >= best[0]):
            best = (least, fastest)
        for k in range(count):
            for t in range(steps - 1):
                for c in range(2):
                    g = grad[k][t + 1][c]
                    first[k][t][c] = 0.9 * first[k][t][c] + 0.1 * g
                    second[k][t][c] = 0.999 * second[k][t][c] + 0.001 * g * g
                    step = (first[k][t][c] / (1 - 0.9 ** iteration)) / (
                        math.sqrt(second[k][t][c] / (1 - 0.999 ** iteration)) + 1e-9)
                    inner[k][t][c] -= rate * step
    return best


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("steps", type=int)
    parser.add_argument("--separation", type=float, default=3.7363, help="m (default: lambda at sigma 1 m, eps 0.01)")
    parser.add_argument("--iterations", type=int, default=6000)
    args = parser.parse_args()
    with open(args.scenario) as f:
        scenario = json.load(f)
    best = search(scenario, args.steps, args.separation, args.iterations)
    if best is None or best[0] < args.separation:
        print(f"no plan found in {args.steps} steps keeping {args.separation} m"
              + (f" (best {best[0]:.3f} m)" if best else ""))
    else:
        print(f"a plan in {args.steps} steps: least separation {best[0]:.3f} m, fastest step {best[1]:.3f} m")


if __name__ == "__main__":
    main()
