#!/usr/bin/env python3
"""An external simulator flying a fleet through a live `ecaso serve` session.

Standard library only:
    examples/ground_controller.py [--url http://127.0.0.1:8080] [--seed 7] [SCENARIO.json]
    examples/ground_controller.py --ecaso build/ecaso --restart-at 20    (a service restart mid-flight)
    examples/ground_controller.py --intruder --drop-fixes 0.1            (other traffic, lost fixes)

The script keeps its own world: the true positions (starting at the scenario's starts), its
own GPS noise (Gaussian, the scenario's sigma per axis, from its own seeded RNG) and its own
integration of each commanded velocity over tau. Each step it sends every flying UAV's fix to
POST /v1/sessions/{id}/steps and flies the velocities it gets back. A UAV the service reports
as arrived lands and leaves the airspace.

While the service is unreachable the fleet does what the README asks of a UAV: each holds its
last command for the answer's command_valid_for (tau: it runs out just as the next fixes are
taken) and then hovers, and the controller resends the same step body, which is idempotent,
until the service answers. With --ecaso the script runs its own `ecaso serve` on a session
store, and --restart-at STEP kills it with SIGKILL just before that step and starts it again on
the same store: the same session id carries on, from the step it was at.

--intruder adds one aircraft that takes no commands: declared `cooperative: false`, it flies
straight through the middle of the fleet at the fleet's top speed, from beyond one side of the
scenario's extent to beyond the other, reporting noisy fixes and a noisy velocity; the script
asks it to leave once it is through. --drop-fixes P loses each cooperative fix with probability
P (never a UAV's first): the service then predicts that UAV without an update.

Collisions are counted by the script itself in continuous time: over each step every pair of
flying UAVs moves in straight lines, so the closest approach has a closed form. Contacts with
the intruder are counted apart.

Exit status: 0 when every UAV arrived with 0 collisions, 3 otherwise, 2 when the service
rejects a request (its problem document's field errors are printed), 1 when it cannot be
reached.
"""
import argparse
import json
import math
import os
import random
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
SESSION_KEYS = ("name", "epsilon", "tau", "arrival_tolerance", "planner", "filter")
UAV_KEYS = ("id", "target", "radius", "sigma", "v_max")


class Rejected(Exception):
    def __init__(self, status, problem):
        super().__init__(f"{status}: {problem.get('detail', '')}")
        self.problem = problem


OUTAGE = {"seconds": 0.0, "resends": 0}  # time the service was unreachable, and resends meanwhile


def call(base, method, path, document=None, timeout_s=120.0, attempts=60):
    """One request; 503 and lost connections are retried (a step resend is safe). While the
    service is unreachable the UAVs hover: the caller flies nothing until an answer comes."""
    data = None if document is None else json.dumps(document).encode("utf-8")
    for attempt in range(attempts):
        request = urllib.request.Request(base + path, data=data, method=method,
                                         headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(request, timeout=timeout_s) as response:
                body = response.read()
                return response.status, dict(response.headers), (json.loads(body) if body else None)
        except urllib.error.HTTPError as error:
            body = error.read()
            problem = json.loads(body) if body else {}
            if error.code == 503 and attempt + 1 < attempts:
                time.sleep(float(error.headers.get("Retry-After", "1")))
                continue
            raise Rejected(error.code, problem) from None
        except (urllib.error.URLError, ConnectionError, TimeoutError):
            if attempt + 1 == attempts:
                raise
            OUTAGE["resends"] += 1
            OUTAGE["seconds"] += 0.5
            time.sleep(0.5)
    raise RuntimeError("unreachable")


def closest_approach(pa, va, pb, vb, tau):
    """Least distance over [0, tau] of two points moving in straight lines, m."""
    px, py = pa[0] - pb[0], pa[1] - pb[1]
    vx, vy = va[0] - vb[0], va[1] - vb[1]
    speed2 = vx * vx + vy * vy
    t = 0.0 if speed2 == 0.0 else min(max(-(px * vx + py * vy) / speed2, 0.0), tau)
    return math.hypot(px + vx * t, py + vy * t)


class OwnService:
    """`ecaso serve` on a free port and a session store of its own, which can be killed -9 and
    started again on the same port and store (the service coming back after a crash)."""

    def __init__(self, binary):
        self.binary = binary
        self.dir = tempfile.mkdtemp(prefix="ground-controller-")
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        self.url = f"http://127.0.0.1:{self.port}"
        self.process = None
        self.start()

    def start(self):
        self.process = subprocess.Popen(
            [self.binary, "serve", "--port", str(self.port), "--no-access-log",
             "--session-store", os.path.join(self.dir, "sessions.db")],
            stdout=subprocess.DEVNULL, stderr=open(os.path.join(self.dir, "serve.log"), "a"))
        for _ in range(150):
            try:
                urllib.request.urlopen(self.url + "/v1/health", timeout=1).read()
                return
            except (urllib.error.URLError, ConnectionError):
                time.sleep(0.1)
        raise SystemExit(f"{self.binary} serve did not come up on {self.url}")

    def crash_and_restart(self, down_s=1.0):
        """SIGKILL now; the service is back `down_s` later, while the controller retries."""
        self.process.send_signal(signal.SIGKILL)
        self.process.wait()
        threading.Timer(down_s, self.start).start()

    def stop(self):
        if self.process and self.process.poll() is None:
            self.process.terminate()
            self.process.wait(timeout=10)
        shutil.rmtree(self.dir, ignore_errors=True)


INTRUDER = "X1"


def intruder_path(scenario):
    """Start, end and speed of a straight crossing through the middle of the fleet's extent."""
    points = [u["start"] for u in scenario["uavs"]] + [u["target"] for u in scenario["uavs"]]
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    cx, cy = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
    reach = 0.75 * max(max(xs) - min(xs), max(ys) - min(ys), 20.0)
    speed = max(u.get("v_max", 5.0) for u in scenario["uavs"])
    # Slightly off the horizontal, so that it does not fly along a row of a symmetric layout.
    dx, dy = math.cos(0.3), math.sin(0.3)
    return [cx - reach * dx, cy - reach * dy], [cx + reach * dx, cy + reach * dy], speed


def fly(base, scenario, seed, max_steps, restart_at=None, service=None, intruder=False, drop_fixes=0.0):
    tau = scenario.get("tau", 1.0)
    uavs = {u["id"]: u for u in scenario["uavs"]}
    session = {k: scenario[k] for k in SESSION_KEYS if k in scenario}
    session["uavs"] = [{k: u[k] for k in UAV_KEYS if k in u} for u in scenario["uavs"]]
    # Streams of their own, so that the fleet's GPS noise is the same with and without them.
    other_rng = random.Random(seed + 1)
    intruder_state = None
    if intruder:
        start, end, speed = intruder_path(scenario)
        sigma = max(u.get("sigma", 1.0) for u in scenario["uavs"])
        length = math.dist(start, end)
        velocity = [(end[0] - start[0]) / length * speed, (end[1] - start[1]) / length * speed]
        intruder_state = {"truth": list(start), "end": end, "velocity": velocity, "sigma": sigma,
                          "flying": True, "collisions": 0, "min_distance": math.inf}
        session["uavs"].append({"id": INTRUDER, "start": start, "target": end, "sigma": sigma,
                                "v_max": speed, "cooperative": False})
    status, headers, state = call(base, "POST", "/v1/sessions", session)
    location = headers["Location"]
    rng = random.Random(seed)
    truth = {i: list(u["start"]) for i, u in uavs.items()}
    flying = set(uavs)
    arrived = set()
    collisions = 0
    min_separation = math.inf
    steps = 0
    try:
        for step in range(max_steps):
            if not flying:
                break
            fixes = []
            for i in sorted(flying, key=list(uavs).index):
                sigma = uavs[i].get("sigma", 1.0)
                position = [truth[i][0] + rng.gauss(0.0, sigma), truth[i][1] + rng.gauss(0.0, sigma)]
                if drop_fixes > 0.0 and step > 0 and other_rng.random() < drop_fixes:
                    continue  # lost on the link: the service predicts this UAV without an update
                fixes.append({"id": i, "position": position})
            if intruder_state and intruder_state["flying"]:
                x, s_x = intruder_state["truth"], intruder_state["sigma"]
                v = intruder_state["velocity"]
                fixes.append({"id": INTRUDER,
                              "position": [x[0] + other_rng.gauss(0.0, s_x), x[1] + other_rng.gauss(0.0, s_x)],
                              "velocity": [v[0] + other_rng.gauss(0.0, s_x / tau), v[1] + other_rng.gauss(0.0, s_x / tau)]})
            if step == restart_at and service:
                service.crash_and_restart()
                print(f"restart: the service was killed (SIGKILL) before step {step} of session {location}")
            # Resent as it is until answered; meanwhile the UAVs hover where these fixes were taken.
            _, _, answer = call(base, "POST", location + "/steps", {"step": step, "fixes": fixes})
            if step == restart_at and service:
                print(f"restart: the same session answered step {step} after {OUTAGE['seconds']:.1f} s of hover "
                      f"({OUTAGE['resends']} resends)")
            steps = step + 1
            velocity = {}
            for command in answer["uavs"]:
                v = command["velocity"]
                v_max = uavs[command["id"]].get("v_max", 5.0)
                if math.hypot(*v) > v_max * (1 + 1e-6):  # the solvers' feasibility tolerance
                    raise SystemExit(f"step {step}: {command['id']} was commanded {v}, faster than {v_max} m/s")
                velocity[command["id"]] = v
            movers = sorted(flying, key=list(uavs).index)
            for k, a in enumerate(movers):
                for b in movers[k + 1:]:
                    d = closest_approach(truth[a], velocity.get(a, (0.0, 0.0)), truth[b], velocity.get(b, (0.0, 0.0)), tau)
                    min_separation = min(min_separation, d)
                    if d < uavs[a].get("radius", 0.5) + uavs[b].get("radius", 0.5):
                        collisions += 1
                        print(f"  collision: {a} and {b} at step {step}, {d:.3f} m apart")
            if intruder_state and intruder_state["flying"]:
                x, v = intruder_state["truth"], intruder_state["velocity"]
                for a in movers:
                    d = closest_approach(truth[a], velocity.get(a, (0.0, 0.0)), x, v, tau)
                    intruder_state["min_distance"] = min(intruder_state["min_distance"], d)
                    if d < uavs[a].get("radius", 0.5) + 0.5:
                        intruder_state["collisions"] += 1
                        print(f"  intruder collision: {a} at step {step}, {d:.3f} m apart")
                x[0] += v[0] * tau
                x[1] += v[1] * tau
                if (x[0] - intruder_state["end"][0]) * v[0] + (x[1] - intruder_state["end"][1]) * v[1] >= 0.0:
                    intruder_state["flying"] = False  # through: it leaves the session's airspace
                    call(base, "PATCH", location, {"leave": [INTRUDER]})
            for i in movers:
                v = velocity.get(i, (0.0, 0.0))
                truth[i][0] += v[0] * tau
                truth[i][1] += v[1] * tau
            for command in answer["uavs"]:
                if command["arrived"]:
                    flying.discard(command["id"])
                    arrived.add(command["id"])
    finally:
        try:
            call(base, "DELETE", location, attempts=2)
        except Exception:
            pass
    final_error = max(math.dist(truth[i], uavs[i]["target"]) for i in uavs)
    return {"steps": steps, "arrived": len(arrived), "uavs": len(uavs), "collisions": collisions,
            "min_separation": min_separation, "final_error": final_error,
            "intruder_collisions": intruder_state["collisions"] if intruder_state else 0,
            "intruder_min_distance": intruder_state["min_distance"] if intruder_state else None}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--url", default="http://127.0.0.1:8080", help="base URL of ecaso serve")
    parser.add_argument("--seed", type=int, default=7, help="seed of this script's own GPS noise")
    parser.add_argument("--method", help="override the scenario's planner.method")
    parser.add_argument("--max-steps", type=int, default=300)
    parser.add_argument("--ecaso", help="run this ecaso binary's own service (on a session store) instead of --url")
    parser.add_argument("--restart-at", type=int, help="with --ecaso: kill -9 and restart the service before this step")
    parser.add_argument("--intruder", action="store_true",
                        help="add one non-cooperative aircraft crossing the fleet at its top speed")
    parser.add_argument("--drop-fixes", type=float, default=0.0, metavar="P",
                        help="lose each cooperative fix with probability P (never a UAV's first)")
    parser.add_argument("scenario", nargs="?", default=os.path.join(HERE, "paper-8uav.json"))
    args = parser.parse_args()
    with open(args.scenario, encoding="utf-8") as f:
        scenario = json.load(f)
    if args.method:
        scenario.setdefault("planner", {})["method"] = args.method
    if not 0.0 <= args.drop_fixes < 1.0:
        parser.error("--drop-fixes must be in [0, 1)")
    if args.restart_at is not None and not args.ecaso:
        parser.error("--restart-at needs --ecaso (the script must own the service to restart it)")
    service = OwnService(args.ecaso) if args.ecaso else None
    if service:
        args.url = service.url
    try:
        outcome = fly(args.url.rstrip("/"), scenario, args.seed, args.max_steps, args.restart_at, service,
                      args.intruder, args.drop_fixes)
    except Rejected as rejected:
        print(f"error: the service answered {rejected}", file=sys.stderr)
        for e in rejected.problem.get("errors", []):
            print(f"  {e.get('path')}: {e.get('message')}", file=sys.stderr)
        return 2
    except (urllib.error.URLError, ConnectionError, TimeoutError) as error:
        print(f"error: cannot reach {args.url}: {error}", file=sys.stderr)
        return 1
    finally:
        if service:
            service.stop()
    name = scenario.get("name", "scenario")
    print(f"{name}: {outcome['arrived']}/{outcome['uavs']} arrived after {outcome['steps']} steps")
    print(f"  collisions          {outcome['collisions']}")
    print(f"  min separation      {outcome['min_separation']:.3f} m (true, continuous time)")
    print(f"  worst final error   {outcome['final_error']:.3f} m (true position to target)")
    if args.intruder:
        print(f"  intruder collisions {outcome['intruder_collisions']}")
        print(f"  intruder least gap  {outcome['intruder_min_distance']:.3f} m (true centres, continuous time)")
    ok = outcome["arrived"] == outcome["uavs"] and outcome["collisions"] == 0 and outcome["intruder_collisions"] == 0
    return 0 if ok else 3


if __name__ == "__main__":
    sys.exit(main())
