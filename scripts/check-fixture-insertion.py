#!/usr/bin/env python3
"""A field added to every result must change nothing else. This runs each world-regression case
(tests/world_regression_test.cpp) with build/ecaso, zeroes the timing fields as the test does, and
checks that the output without the added field is byte-identical to the fixture as recorded at
--base (default: main). --field status_counts (the default: the metrics.solver block, whose
counts must also sum to `solves`), --field look_ahead / swap_plan (the planner's line) or --field
risk (the metrics' risk ledger and each UAV's share).
With --write it re-records a fixture only when that check passed.
Usage: scripts/check-fixture-insertion.py [--base REV] [--field NAME] [--write] [fixture ...]"""
import json, os, re, subprocess, sys, tempfile
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
binary = f'{root}/build/ecaso'
base = sys.argv[sys.argv.index('--base') + 1] if '--base' in sys.argv else 'main'
cases = [
    ('examples/two-uav-head-on.json', [], 'two-uav-head-on.miqp.result.json'),
    ('tests/fixtures/head-on-filter-diagnostics.scenario.json', [], 'head-on-filter-diagnostics.miqp.result.json'),
    ('tests/fixtures/two-uav-head-on.bonmin.scenario.json', [], 'two-uav-head-on.miqp-bonmin.result.json'),
    ('tests/fixtures/head-on-filter-diagnostics.bonmin.scenario.json', [], 'head-on-filter-diagnostics.miqp-bonmin.result.json'),
    ('tests/fixtures/paper-8uav.bonmin.scenario.json', [], 'paper-8uav.miqp-bonmin.result.json'),
    ('examples/paper-8uav.json', ['--method', 'linearized'], 'paper-8uav.linearized.result.json'),
    ('examples/paper-8uav.json', ['--method', 'miqp'], 'paper-8uav.miqp.result.json'),
    ('examples/circle-16.json', ['--method', 'linearized'], 'circle-16.linearized.result.json'),
    ('examples/paper-8uav.json', ['--method', 'nlp'], 'paper-8uav.nlp.result.json'),
    ('examples/circle-16.json', ['--method', 'nlp'], 'circle-16.nlp.result.json'),
    ('examples/paper-8uav.json', ['--method', 'qp'], 'paper-8uav.qp.result.json'),
    ('examples/circle-16.json', ['--method', 'qp'], 'circle-16.qp.result.json'),
]
field = sys.argv[sys.argv.index('--field') + 1] if '--field' in sys.argv else 'status_counts'
only = [a for a in sys.argv[1:] if not a.startswith('--') and a not in (base, field)]
timing = re.compile(r'^( *"(total_ms|p50_ms|max_ms)": )[^,]*(,?)$')
def zero(text):
    return ''.join(timing.sub(r'\g<1>0\g<3>', line) + '\n' for line in text.split('\n')[:-1])
def strip_added(text):
    if field == 'look_ahead':
        return re.sub(r'\n *"look_ahead": [0-9.e+-]+,', '', text, count=1)
    if field == 'risk':
        # The metrics' risk block (nine lines at dump(2) indentation) and each UAV's risk line.
        text = re.sub(r'\n *"risk": \{\n(?: *"[a-z_]+": [^\n]+\n)+ *\},', '', text, count=1)
        return re.sub(r',\n *"risk": [0-9.e+-]+(?=\n *\})', '', text)
    if field == 'swap_plan':
        return re.sub(r'\n *"swap_plan": (true|false),', '', text, count=1)
    # Remove exactly the status_counts block (its six lines at dump(2) indentation).
    return re.sub(r'\n *"status_counts": \{\n(?: *"[a-z_]+": \d+,?\n)+ *\},', '', text)
ok = True
for scenario, extra, fixture in cases:
    if only and fixture not in only: continue
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, 'r.json')
        subprocess.run([binary, 'run', f'{root}/{scenario}', *extra, '-o', out], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        new = zero(open(out).read())
    old = subprocess.run(['git', '-C', root, 'show', f'{base}:tests/fixtures/{fixture}'], check=True,
                         capture_output=True, text=True).stdout
    counts = json.loads(new)['metrics']['solver']['status_counts']
    same = strip_added(new) == old
    solves = json.loads(new)['metrics']['solver']['solves']
    print(f'{fixture}: without {field} identical={same}; status_counts={counts} (solves {solves}, sum {sum(counts.values())})')
    ok = ok and same and sum(counts.values()) == solves
    if same and '--write' in sys.argv:
        open(f'{root}/tests/fixtures/{fixture}', 'w').write(new)
print('ALL IDENTICAL' if ok else 'DIFFERENCES')
sys.exit(0 if ok else 1)
