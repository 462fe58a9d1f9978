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


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("uavs", type=int)
    parser.add_argument("--offsets", type=float, nargs="+", default=[0.0], help="m, cycled over the UAVs")
    parser.add_argument("--delays", type=float, nargs="+", default=[0.0], help="s, cycled over the UAVs")
    parser.add_argument("--samples", type=int, default=400, help="time samples over the mission")
    parser.add_argument("--search", action="store_true",
                        help="alternate UAVs: offsets 20..30 and -20..25 m, the second set 0..2 s late")
    parser.add_argument("--ratio", type=float, default=1.10, help="with --search, keep patterns within this")
    args = parser.parse_args()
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
