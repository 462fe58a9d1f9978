#!/usr/bin/env python3
"""Latency of POST /v1/sessions/{id}/steps with several sessions stepping at once.

Standard library only:
    bench/http/session_steps.py --url URL [--uavs 8|N | --scenario FILE] [--sessions 4]
                                [--steps 30] [--method M] [--step-deadline S] [--keep-alive]
                                [--missions-in-background] [--p99-target MS]

Each session flies its own copy of a fleet in its own small world (true positions, Gaussian GPS
noise, the commands integrated over tau) on its own thread, so the service sees independent
controllers stepping at the same time. --uavs 8 is the paper scenario; any other N is N UAVs on a
ring 6 m apart bound for the antipode; --scenario flies the UAVs (starts included, so that a
circle-K swap searches its swap plan) and tau of a scenario file, such as one `ecaso scenario
random --uavs 100` writes. With --missions-in-background, one more thread keeps POSTing the
circle-16 scenario (miqp) to /v1/missions for the whole run, so the step latencies show what a
long batch mission does to them. With --keep-alive, each session sends its create, steps and
delete over one kept-open connection (as a ground station would) instead of one connection per
request. --step-deadline sets the sessions' step_deadline (default: the service's, tau / 2).
Prints p50, p99 and max of the step requests (wall time seen by the client, ms) and of the
server's own solve time (solver.solve_ms), both for the first step (the slowest session's), the
steps over the deadline by either, the steps the deadline cut (solver.deadline_hit) and their
fallbacks, the collisions of the true positions (continuous time, closer than r_a + r_b), and the
load average before and after. With --p99-target, exits 1 when the client p99 is above it.
"""
import argparse
import http.client
import json
import math
import os
import random
import threading
import time
import urllib.parse
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def post(url, document, method="POST"):
    request = urllib.request.Request(url, data=json.dumps(document).encode(), method=method,
                                     headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=600) as response:
        return response.status, dict(response.headers), json.loads(response.read() or b"null")


class Client:
    """POST and DELETE on one server: a new connection per request, or one kept open for all."""

    def __init__(self, base, keep_alive):
        self.base = base
        parts = urllib.parse.urlsplit(base)
        self.connection = http.client.HTTPConnection(parts.hostname, parts.port, timeout=600) if keep_alive else None

    def post(self, path, document):
        if self.connection is None:
            return post(self.base + path, document)
        self.connection.request("POST", path, body=json.dumps(document).encode(),
                                headers={"Content-Type": "application/json"})
        response = self.connection.getresponse()
        body = response.read()
        return response.status, dict(response.headers), json.loads(body or b"null")

    def delete(self, path):
        if self.connection is None:
            urllib.request.urlopen(urllib.request.Request(self.base + path, method="DELETE"), timeout=60).read()
            return
        self.connection.request("DELETE", path)
        self.connection.getresponse().read()
        self.connection.close()


def fleet(uav_count, scenario=None):
    """The UAVs (each with id, start and target) and tau."""
    if scenario or uav_count == 8:
        with open(scenario or os.path.join(ROOT, "examples", "paper-8uav.json")) as f:
            document = json.load(f)
        return document["uavs"], document.get("tau", 1.0)
    radius = max(12.0, 6.0 * uav_count / (2 * math.pi))
    out = []
    for k in range(uav_count):
        a = 2 * math.pi * k / uav_count
        start = [radius * math.cos(a), radius * math.sin(a)]
        out.append({"id": f"U{k}", "start": start, "target": [-start[0], -start[1]]})
    return out, 1.0


def collisions_in_step(before, after, radius, reach):
    """Pairs whose true positions come closer than r_a + r_b during the step (linear motion).

    One contact is one collision, as a mission counts them: a pair already in contact at the start
    of the step is not counted again.
    """
    cell = max(reach, 1e-9)
    grid = {}
    for i, p in before.items():
        grid.setdefault((math.floor(p[0] / cell), math.floor(p[1] / cell)), []).append(i)
    count = 0
    for (cx, cy), members in grid.items():
        near = [j for dx in (-1, 0, 1) for dy in (-1, 0, 1) for j in grid.get((cx + dx, cy + dy), [])]
        for a in members:
            for b in near:
                if b <= a:
                    continue
                d = (before[a][0] - before[b][0], before[a][1] - before[b][1])
                if math.hypot(d[0], d[1]) < radius[a] + radius[b]:
                    continue
                e = (after[a][0] - after[b][0], after[a][1] - after[b][1])
                w = (e[0] - d[0], e[1] - d[1])
                ww = w[0] * w[0] + w[1] * w[1]
                f = min(1.0, max(0.0, -(d[0] * w[0] + d[1] * w[1]) / ww)) if ww > 0 else 0.0
                if math.hypot(d[0] + f * w[0], d[1] + f * w[1]) < radius[a] + radius[b]:
                    count += 1
    return count


def fly(base, uavs, tau, method, steps, seed, keep_alive, step_deadline, out, lock):
    client = Client(base, keep_alive)
    session = {"tau": tau, "planner": {"method": method},
               "uavs": [{k: u[k] for k in ("id", "start", "target", "radius", "sigma", "v_max") if k in u} for u in uavs]}
    if step_deadline is not None:
        session["step_deadline"] = step_deadline
    _, headers, state = client.post("/v1/sessions", session)
    location = headers["Location"]
    deadline_ms = state["step_deadline"] * 1e3
    rng = random.Random(seed)
    truth = {u["id"]: list(u["start"]) for u in uavs}
    sigma = {u["id"]: u.get("sigma", 1.0) for u in uavs}
    radius = {u["id"]: u.get("radius", 0.5) for u in uavs}
    reach = 2 * max(u.get("v_max", 5.0) for u in uavs) * tau + 2 * max(radius.values())
    flying = [u["id"] for u in uavs]
    mine = {"client": [], "server": [], "hits": 0, "fallbacks": {}, "collisions": 0, "deadline_ms": deadline_ms}
    for step in range(steps):
        if not flying:
            break
        fixes = [{"id": i, "position": [truth[i][0] + rng.gauss(0, sigma[i]), truth[i][1] + rng.gauss(0, sigma[i])]}
                 for i in flying]
        began = time.perf_counter()
        _, _, answer = client.post(location + "/steps", {"step": step, "fixes": fixes})
        mine["client"].append((time.perf_counter() - began) * 1e3)
        solver = answer["solver"]
        mine["server"].append(solver["solve_ms"])
        if solver.get("deadline_hit"):
            mine["hits"] += 1
            name = solver["deadline_fallback"]
            mine["fallbacks"][name] = mine["fallbacks"].get(name, 0) + 1
        before = {i: tuple(truth[i]) for i in flying}
        for c in answer["uavs"]:
            truth[c["id"]][0] += c["velocity"][0] * tau
            truth[c["id"]][1] += c["velocity"][1] * tau
        mine["collisions"] += collisions_in_step(before, {i: tuple(truth[i]) for i in flying}, radius, reach)
        for c in answer["uavs"]:
            if c["arrived"]:
                flying.remove(c["id"])
    client.delete(location)
    with lock:
        out.append(mine)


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
    parser.add_argument("--scenario", help="fly this scenario file's UAVs instead")
    parser.add_argument("--sessions", type=int, default=4)
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--method", default="miqp")
    parser.add_argument("--step-deadline", type=float, help="the sessions' step_deadline, s (default tau / 2)")
    parser.add_argument("--keep-alive", action="store_true", help="one kept-open connection per session")
    parser.add_argument("--missions-in-background", action="store_true")
    parser.add_argument("--p99-target", type=float, help="exit 1 when the client p99 is above this, ms")
    parser.add_argument("--label", default="", help="a name printed first on the line")
    args = parser.parse_args()
    base = args.url.rstrip("/")
    uavs, tau = fleet(args.uavs, args.scenario)
    load_before = os.getloadavg()
    runs, lock, stop = [], threading.Lock(), threading.Event()
    background = None
    if args.missions_in_background:
        background = threading.Thread(target=missions_forever, args=(base, stop), daemon=True)
        background.start()
        time.sleep(1.0)
    threads = [threading.Thread(target=fly, args=(base, uavs, tau, args.method, args.steps, 100 + s, args.keep_alive,
                                                  args.step_deadline, runs, lock))
               for s in range(args.sessions)]
    began = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    elapsed = time.perf_counter() - began
    stop.set()
    load_after = os.getloadavg()
    latencies = [x for r in runs for x in r["client"]]
    solves = [x for r in runs for x in r["server"]]
    deadline_ms = runs[0]["deadline_ms"]
    fallbacks = {}
    for r in runs:
        for name, n in r["fallbacks"].items():
            fallbacks[name] = fallbacks.get(name, 0) + n
    p99 = percentile(latencies, 0.99)
    print(f"{args.label + ' ' if args.label else ''}uavs={len(uavs)} method={args.method} sessions={args.sessions} "
          f"keep_alive={'yes' if args.keep_alive else 'no'} "
          f"background_missions={'yes' if background else 'no'} steps={len(latencies)} "
          f"deadline_ms={deadline_ms:g} "
          f"p50_ms={percentile(latencies, 0.5):.2f} p99_ms={p99:.2f} max_ms={max(latencies):.2f} "
          f"solve_p50_ms={percentile(solves, 0.5):.2f} solve_p99_ms={percentile(solves, 0.99):.2f} "
          f"solve_max_ms={max(solves):.2f} first_ms={max(r['client'][0] for r in runs):.2f} "
          f"first_solve_ms={max(r['server'][0] for r in runs):.2f} "
          f"over_deadline_client={sum(x > deadline_ms for x in latencies)} "
          f"over_deadline_server={sum(x > deadline_ms for x in solves)} "
          f"deadline_hits={sum(r['hits'] for r in runs)} "
          f"fallbacks={','.join(f'{k}:{v}' for k, v in sorted(fallbacks.items())) or '-'} "
          f"collisions={sum(r['collisions'] for r in runs)} steps_per_s={len(latencies) / elapsed:.1f} "
          f"load_before={load_before[0]:.1f} load_after={load_after[0]:.1f}")
    if args.p99_target is not None and p99 > args.p99_target:
        print(f"FAIL: client p99 {p99:.2f} ms is above the target {args.p99_target:g} ms")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
