#!/usr/bin/env python3
"""Closest approach of hand-made crossing patterns for circle-K (README, "The fleet benchmark").

Every UAV of `ecaso scenario circle --uavs K` (radius 5 K / (2 pi) + 20 m, v_max 5 m/s) flies two
straight legs at full speed: from its start to a point offset p metres to the right of the
centre (perpendicular to its start direction), then on to its antipode, starting `delay` seconds
late. Offsets and delays cycle over the UAVs (alternate UAVs take the second entry, and so on).
The script samples every pair's distance over time by brute force and prints, per pattern, the
mission time over the bound ceil(2 R / v_max) in whole steps, and the least distance of any pair.

  bench/circle_patterns.py 64 --offsets 38                    # one pinwheel
  bench/circle_patterns.py 64 --search                        # the two-lane and staggered grid
  bench/circle_patterns.py 64 --symmetric                     # the best rotationally symmetric plan

With --symmetric it prints, instead, the shortest mission of any rotationally symmetric plan (every
UAV's path the same path rotated by 2 pi k / K). Such a plan keeps the fleet on a regular K-gon
of radius r(t) at every instant, whose neighbours are 2 r sin(pi / K) apart, so every UAV must stay
outside the disc of radius separation / (2 sin(pi / K)); the shortest way round it at v_max is a
tangent, an arc and a tangent. That is a lower bound on every symmetric plan, not on all plans.

No third-party modules: it runs on the python3 of Debian 12 as it is.
"""
import argparse
import itertools
import math


def closest_approach(uavs, offsets, delays, v_max=5.0, samples=400):
    radius = 5.0 * uavs / (2.0 * math.pi) + 20.0
    starts, turns, leg = [], [], []
    for k in range(uavs):
        angle = 2.0 * math.pi * k / uavs
        offset = offsets[k % len(offsets)]
        starts.append((radius * math.cos(angle), radius * math.sin(angle)))
        turns.append((-offset * math.sin(angle), offset * math.cos(angle)))
        leg.append(math.dist(starts[k], turns[k]))
    late = [delays[k % len(delays)] for k in range(uavs)]
    end = max(2.0 * leg[k] / v_max + late[k] for k in range(uavs))
    bound = math.ceil(2.0 * radius / v_max - 1e-9)
    least = math.inf
    for i in range(samples + 1):
        t = end * i / samples
        points = []
        for k in range(uavs):
            s = min(max(v_max * (t - late[k]), 0.0), 2.0 * leg[k])
            (sx, sy), (px, py) = starts[k], turns[k]
            if s <= leg[k]:
                f = s / leg[k]
                points.append((sx + (px - sx) * f, sy + (py - sy) * f))
            else:
                f = (s - leg[k]) / leg[k]
                points.append((px + (-sx - px) * f, py + (-sy - py) * f))
        for a in range(uavs):
            ax, ay = points[a]
            for b in range(a + 1, uavs):
                least = min(least, math.hypot(ax - points[b][0], ay - points[b][1]))
    return math.ceil(end - 1e-9) / bound, least


def symmetric_bound(uavs, separation, radius, v_max=5.0, tau=1.0):
    """Shortest rotationally symmetric plan: (inner radius m, path m, time s, steps, bound steps)."""
    inner = separation / (2.0 * math.sin(math.pi / uavs))
    if inner >= radius:
        return inner, math.inf, math.inf, math.inf, math.ceil(2.0 * radius / v_max / tau - 1e-9)
    tangent = math.sqrt(radius * radius - inner * inner)
    arc = inner * (math.pi - 2.0 * math.acos(inner / radius)) if inner > 0.0 else 0.0
    path = 2.0 * tangent + max(arc, 0.0)
    time = path / v_max
    return inner, path, time, math.ceil(time / tau - 1e-9), math.ceil(2.0 * radius / v_max / tau - 1e-9)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("uavs", type=int)
    parser.add_argument("--offsets", type=float, nargs="+", default=[0.0], help="m, cycled over the UAVs")
    parser.add_argument("--delays", type=float, nargs="+", default=[0.0], help="s, cycled over the UAVs")
    parser.add_argument("--samples", type=int, default=400, help="time samples over the mission")
    parser.add_argument("--search", action="store_true",
                        help="alternate UAVs: offsets 20..30 and -20..25 m, the second set 0..2 s late")
    parser.add_argument("--ratio", type=float, default=1.10, help="with --search, keep patterns within this")
    parser.add_argument("--symmetric", action="store_true", help="the best rotationally symmetric plan")
    parser.add_argument("--separation", type=float, default=3.7363,
                        help="m, with --symmetric: the required separation (default: lambda at sigma 1 m, "
                             "eps 0.01, D_th 1 m, from `ecaso safety-distance --sigma 1 --epsilon 0.01 --d-th 1`)")
    parser.add_argument("--radius", type=float, help="m, with --symmetric: the circle (default 5 K / (2 pi) + 20)")
    args = parser.parse_args()
    if args.symmetric:
        radius = args.radius if args.radius else 5.0 * args.uavs / (2.0 * math.pi) + 20.0
        inner, path, time, steps, bound = symmetric_bound(args.uavs, args.separation, radius)
        print(f"circle of {args.uavs} UAVs, radius {radius:.2f} m, separation {args.separation} m: "
              f"stay outside {inner:.2f} m, path {path:.2f} m against {2 * radius:.2f} m straight, "
              f"{time:.2f} s, {steps} steps on a {bound}-step bound: time ratio {steps / bound:.3f}")
        return
    if not args.search:
        ratio, least = closest_approach(args.uavs, args.offsets, args.delays, samples=args.samples)
        print(f"offsets {args.offsets} delays {args.delays}: time ratio {ratio:.3f}, least distance {least:.2f} m")
        return
    kept = []
    for first, second, delay in itertools.product((20, 25, 28, 30), (-20, -10, 0, 10, 15, 20, 25), (0, 0.5, 1, 1.5, 2)):
        ratio, least = closest_approach(args.uavs, [first, second], [0.0, delay], samples=240)
        if ratio <= args.ratio:
            kept.append((least, ratio, first, second, delay))
    kept.sort(reverse=True)
    print(f"{len(kept)} of 140 patterns land within {args.ratio}; the best:")
    for least, ratio, first, second, delay in kept[:5]:
        print(f"  offsets {first}, {second} m, second set {delay} s late: ratio {ratio:.3f}, least {least:.2f} m")


if __name__ == "__main__":
    main()
