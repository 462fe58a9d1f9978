#!/usr/bin/env python3
"""Posts a scenario to a running `ecaso serve` and prints the mission's metrics.

Standard library only:
    examples/client.py [--url http://127.0.0.1:8080] [SCENARIO.json]

Exit status: 0 for a flown mission, 2 when the service rejects the scenario (its problem
document's field errors are printed), 1 when the service cannot be reached.
"""
import argparse
import json
import os
import sys
import urllib.error
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))


def post_json(url, document, timeout_s):
    request = urllib.request.Request(
        url,
        data=json.dumps(document).encode("utf-8"),
        headers={"Content-Type": "application/json", "Accept": "application/json"},
        method="POST",
    )
    with urllib.request.urlopen(request, timeout=timeout_s) as response:
        return json.load(response)


def print_metrics(result):
    metrics = result["metrics"]
    solver = metrics["solver"]
    print(f"{result['name']}: {result['status']} after {result['steps']} steps, "
          f"mission time {result['mission_time']:.1f} s")
    print(f"  collisions          {metrics['collisions']}")
    print(f"  min separation      {metrics['min_separation']} m")
    print(f"  min clearance       {metrics['min_clearance']} m")
    print(f"  extra distance      {metrics['extra_distance']:.2f} m "
          f"(straight {metrics['straight_distance']:.2f} m)")
    print(f"  safety distance     {metrics['safety_distance']} m")
    print(f"  chance violations   {metrics['chance_violations']}")
    print(f"  solver              {solver['method']}: {solver['solves']} solves, "
          f"{solver['failures']} failures, {solver['total_ms']:.1f} ms total")
    arrived = sum(1 for uav in result["uavs"] if uav["arrived"])
    print(f"  arrived             {arrived} of {len(result['uavs'])} UAVs")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=os.path.join(HERE, "paper-8uav.json"),
                        help="scenario JSON file (default: the paper's 8-UAV scenario)")
    parser.add_argument("--url", default=os.environ.get("ECASO_URL", "http://127.0.0.1:8080"),
                        help="base URL of the service (default: $ECASO_URL or http://127.0.0.1:8080)")
    parser.add_argument("--timeout", type=float, default=120.0,
                        help="seconds to wait for the mission (default: 120)")
    args = parser.parse_args()

    with open(args.scenario, encoding="utf-8") as file:
        scenario = json.load(file)
    try:
        result = post_json(args.url.rstrip("/") + "/v1/missions", scenario, args.timeout)
    except urllib.error.HTTPError as error:
        body = error.read().decode("utf-8", "replace")
        try:
            problem = json.loads(body)
            print(f"error {error.code}: {problem.get('detail', '')}", file=sys.stderr)
            for field in problem.get("errors", []):
                print(f"  {field['path'] or '(body)'}: {field['message']}", file=sys.stderr)
        except ValueError:
            print(f"error {error.code}: {body}", file=sys.stderr)
        return 2 if 400 <= error.code < 500 else 1
    except (urllib.error.URLError, OSError) as error:
        print(f"cannot reach {args.url}: {error}", file=sys.stderr)
        return 1
    print_metrics(result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
