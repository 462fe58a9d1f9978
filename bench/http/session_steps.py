#!/usr/bin/env python3
"""Latency of POST /v1/sessions/{id}/steps with several sessions stepping at once.

Standard library only:
    bench/http/session_steps.py --url URL [--uavs 8|N] [--sessions 4] [--steps 30]
                                [--method M] [--missions-in-background]

Each session flies its own copy of a fleet in its own small world (true positions, Gaussian GPS
noise, the commands integrated over tau) on its own thread, so the service sees independent
controllers stepping at the same time. --uavs 8 is the paper scenario; any other N is N UAVs on a
ring 6 m apart bound for the antipode. With --missions-in-background, one more thread keeps
POSTing the circle-16 scenario (miqp) to /v1/missions for the whole run, so the step latencies
show what a long batch mission does to them. Prints p50, p99 and max of the step requests (wall
time seen by the client, ms) and the load average before and after.
"""
import argparse
import json
import math
import os
import random
import threading
import time
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def post(url, document, method="POST"):
    request = urllib.request.Request(url, data=json.dumps(document).encode(), method=method,
                                     headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=600) as response:
        return response.status, dict(response.headers), json.loads(response.read() or b"null")


def fleet(uav_count):
    if uav_count == 8:
        with open(os.path.join(ROOT, "examples", "paper-8uav.json")) as f:
            return json.load(f)["uavs"]
    radius = max(12.0, 6.0 * uav_count / (2 * math.pi))
    out = []
    for k in range(uav_count):
        a = 2 * math.pi * k / uav_count
        start = [radius * math.cos(a), radius * math.sin(a)]
        out.append({"id": f"U{k}", "start": start, "target": [-start[0], -start[1]]})
    return out


def fly(base, uavs, method, steps, seed, latencies, lock):
    session = {"planner": {"method": method}, "uavs": [{k: u[k] for k in ("id", "target")} for u in uavs]}
    _, headers, _ = post(base + "/v1/sessions", session)
    location = base + headers["Location"]
    rng = random.Random(seed)
    truth = {u["id"]: list(u["start"]) for u in uavs}
    flying = [u["id"] for u in uavs]
    mine = []
    for step in range(steps):
        if not flying:
            break
        fixes = [{"id": i, "position": [truth[i][0] + rng.gauss(0, 1), truth[i][1] + rng.gauss(0, 1)]} for i in flying]
        began = time.perf_counter()
        _, _, answer = post(location + "/steps", {"step": step, "fixes": fixes})
        mine.append((time.perf_counter() - began) * 1e3)
        for c in answer["uavs"]:
            truth[c["id"]][0] += c["velocity"][0]
            truth[c["id"]][1] += c["velocity"][1]
            if c["arrived"]:
                flying.remove(c["id"])
    urllib.request.urlopen(urllib.request.Request(location, method="DELETE"), timeout=60).read()
    with lock:
        latencies.extend(mine)


def missions_forever(base, stop):
    with open(os.path.join(ROOT, "examples", "circle-16.json")) as f:
        scenario = json.load(f)
    while not stop.is_set():
        post(base + "/v1/missions", scenario)


def percentile(values, q):
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, math.ceil(q * len(ordered)) - 1))]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--url", required=True)
    parser.add_argument("--uavs", type=int, default=8)
    parser.add_argument("--sessions", type=int, default=4)
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--method", default="miqp")
    parser.add_argument("--missions-in-background", action="store_true")
    args = parser.parse_args()
    base = args.url.rstrip("/")
    uavs = fleet(args.uavs)
    load_before = os.getloadavg()
    latencies, lock, stop = [], threading.Lock(), threading.Event()
    background = None
    if args.missions_in_background:
        background = threading.Thread(target=missions_forever, args=(base, stop), daemon=True)
        background.start()
        time.sleep(1.0)
    threads = [threading.Thread(target=fly, args=(base, uavs, args.method, args.steps, 100 + s, latencies, lock))
               for s in range(args.sessions)]
    began = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    elapsed = time.perf_counter() - began
    stop.set()
    load_after = os.getloadavg()
    print(f"uavs={args.uavs} method={args.method} sessions={args.sessions} "
          f"background_missions={'yes' if background else 'no'} steps={len(latencies)} "
          f"p50_ms={percentile(latencies, 0.5):.1f} p99_ms={percentile(latencies, 0.99):.1f} "
          f"max_ms={max(latencies):.1f} steps_per_s={len(latencies) / elapsed:.1f} "
          f"load_before={load_before[0]:.1f} load_after={load_after[0]:.1f}")


if __name__ == "__main__":
    main()
