#!/usr/bin/env python3
"""Latency of POST /v1/sessions/{id}/steps with several sessions stepping at once.

Standard library only:
    bench/http/session_steps.py --url URL [--uavs 8|N | --scenario FILE] [--sessions 4]
                                [--steps 30] [--method M] [--keep-alive] [--missions-in-background]

Each session flies its own copy of a fleet in its own small world (true positions, Gaussian GPS
noise, the commands integrated over tau) on its own thread, so the service sees independent
controllers stepping at the same time. --uavs 8 is the paper scenario; any other N is N UAVs on a
ring 6 m apart bound for the antipode; --scenario flies the UAVs (and tau) of a scenario file, such
as one `ecaso scenario random --uavs 100` writes. With --missions-in-background, one more thread keeps
POSTing the circle-16 scenario (miqp) to /v1/missions for the whole run, so the step latencies
show what a long batch mission does to them. With --keep-alive, each session sends its create,
steps and delete over one kept-open connection (as a ground station would) instead of one
connection per request. Prints p50, p99 and max of the step requests (wall time seen by the
client, ms), the p50 and p99 of the server's own solve time (solver.solve_ms) for comparison,
and the load average before and after.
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


def fly(base, uavs, tau, method, steps, seed, keep_alive, latencies, solves, lock):
    client = Client(base, keep_alive)
    session = {"tau": tau, "planner": {"method": method},
               "uavs": [{k: u[k] for k in ("id", "target", "radius", "sigma", "v_max") if k in u} for u in uavs]}
    _, headers, _ = client.post("/v1/sessions", session)
    location = headers["Location"]
    rng = random.Random(seed)
    truth = {u["id"]: list(u["start"]) for u in uavs}
    sigma = {u["id"]: u.get("sigma", 1.0) for u in uavs}
    flying = [u["id"] for u in uavs]
    mine, solved = [], []
    for step in range(steps):
        if not flying:
            break
        fixes = [{"id": i, "position": [truth[i][0] + rng.gauss(0, sigma[i]), truth[i][1] + rng.gauss(0, sigma[i])]}
                 for i in flying]
        began = time.perf_counter()
        _, _, answer = client.post(location + "/steps", {"step": step, "fixes": fixes})
        mine.append((time.perf_counter() - began) * 1e3)
        solved.append(answer["solver"]["solve_ms"])
        for c in answer["uavs"]:
            truth[c["id"]][0] += c["velocity"][0] * tau
            truth[c["id"]][1] += c["velocity"][1] * tau
            if c["arrived"]:
                flying.remove(c["id"])
    client.delete(location)
    with lock:
        latencies.extend(mine)
        solves.extend(solved)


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
    parser.add_argument("--keep-alive", action="store_true", help="one kept-open connection per session")
    parser.add_argument("--missions-in-background", action="store_true")
    args = parser.parse_args()
    base = args.url.rstrip("/")
    uavs, tau = fleet(args.uavs, args.scenario)
    load_before = os.getloadavg()
    latencies, solves, lock, stop = [], [], threading.Lock(), threading.Event()
    background = None
    if args.missions_in_background:
        background = threading.Thread(target=missions_forever, args=(base, stop), daemon=True)
        background.start()
        time.sleep(1.0)
    threads = [threading.Thread(target=fly, args=(base, uavs, tau, args.method, args.steps, 100 + s, args.keep_alive,
                                                  latencies, solves, lock))
               for s in range(args.sessions)]
    began = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    elapsed = time.perf_counter() - began
    stop.set()
    load_after = os.getloadavg()
    print(f"uavs={len(uavs)} method={args.method} sessions={args.sessions} "
          f"keep_alive={'yes' if args.keep_alive else 'no'} "
          f"background_missions={'yes' if background else 'no'} steps={len(latencies)} "
          f"p50_ms={percentile(latencies, 0.5):.1f} p99_ms={percentile(latencies, 0.99):.1f} "
          f"max_ms={max(latencies):.1f} solve_p50_ms={percentile(solves, 0.5):.2f} "
          f"solve_p99_ms={percentile(solves, 0.99):.2f} steps_per_s={len(latencies) / elapsed:.1f} "
          f"load_before={load_before[0]:.1f} load_after={load_after[0]:.1f}")


if __name__ == "__main__":
    main()
