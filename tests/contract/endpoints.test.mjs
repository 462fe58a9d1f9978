// Every path and every documented status code, from a real server, checked against the spec.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { baseUrl, checkResponse, loadSpec, post, readExample, startServer, waitFor } from './helpers.mjs';

// A per-step wall-clock guard far above any solve, so only the deterministic budgets act and
// two runs agree whatever the machine's load.
const headOnScenario = JSON.parse(readExample('two-uav-head-on.json'));
headOnScenario.planner = { ...(headOnScenario.planner ?? {}), step_time_limit: 30 };
const headOn = JSON.stringify(headOnScenario);

function withoutWallClock(result) {
  const copy = structuredClone(result);
  for (const key of ['total_ms', 'p50_ms', 'max_ms']) delete copy.metrics.solver[key];
  delete copy.image_png_base64;
  return copy;
}

test('POST /v1/missions 200: the paper scenario completes without collisions', async () => {
  const spec = await loadSpec();
  const response = await post('/v1/missions', readExample('paper-8uav.json'));
  const result = await checkResponse(spec, '/v1/missions', 'post', response);
  assert.equal(result.status, 'completed');
  assert.equal(result.metrics.collisions, 0);
  assert.equal(result.uavs.length, 8);
  assert.ok(result.uavs.every((u) => u.arrived));
  assert.equal(result.trajectories.length, 8);
});

test('POST /v1/missions 200: output.rules lists each step\'s rules and each pair\'s requirement', async () => {
  const spec = await loadSpec();
  // Head-on, 20 m apart: the pair is in the first step's problem, where both estimates rest on one fix.
  const uav = (id, start, target) => ({ id, start, target, radius: 0.5, sigma: 1.0, v_max: 5.0 });
  const headOnPair = {
    name: 'rules', planner: { method: 'qp', step_time_limit: 30 },
    output: { trajectories: false, diagnostics: true, rules: true },
    uavs: [uav('A', [0, 0], [20, 0]), uav('B', [20, 0], [0, 0])],
  };
  const result = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', JSON.stringify(headOnPair)));
  assert.equal(result.step_rules.length, result.steps);
  const first = result.step_rules[0];
  assert.equal(first.t, 0);
  assert.equal(first.rules.single_fix, 1, JSON.stringify(first));
  assert.equal(first.rules.roundabout, 1, JSON.stringify(first));
  assert.equal(first.stage, 'look-ahead rows');
  assert.equal(result.diagnostics[0].requirement, 'single_fix');

  // With the pair rules switched off every requirement is lambda, and the echo says so.
  headOnPair.planner.rules = { single_fix: false, young_filter: false };
  const plain = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', JSON.stringify(headOnPair)));
  assert.equal(plain.planner.rules.single_fix, false);
  assert.equal(plain.planner.rules.critical_path, true);
  assert.ok(plain.diagnostics.length > 0);
  assert.ok(plain.diagnostics.every((d) => d.requirement === 'lambda'), JSON.stringify(plain.diagnostics[0]));
  assert.ok(plain.step_rules.every((s) => !('single_fix' in s.rules) && !('young_filter' in s.rules)));
});

test('POST /v1/missions 200: same scenario and seed, same result', async () => {
  const spec = await loadSpec();
  const first = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', headOn));
  const second = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', headOn));
  assert.deepEqual(withoutWallClock(first), withoutWallClock(second));
});

test('POST /v1/missions 200: Accept image/png gives the picture at the asked size', async () => {
  const spec = await loadSpec();
  const response = await post('/v1/missions?width=300&height=200&background=dark&show_safety=true', headOn, {
    headers: { accept: 'image/png' },
  });
  assert.equal(response.headers.get('content-type'), 'image/png');
  const png = await checkResponse(spec, '/v1/missions', 'post', response);
  assert.equal(png.readUInt32BE(16), 300);
  assert.equal(png.readUInt32BE(20), 200);
});

test('POST /v1/missions 200: include=image adds the same PNG as base64', async () => {
  const spec = await loadSpec();
  const query = '?width=256&height=256';
  const png = await checkResponse(spec, '/v1/missions', 'post',
    await post(`/v1/missions${query}`, headOn, { headers: { accept: 'image/png' } }));
  const result = await checkResponse(spec, '/v1/missions', 'post', await post(`/v1/missions${query}&include=image`, headOn));
  assert.equal(result.image_png_base64, png.toString('base64'));
  const plain = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', headOn));
  assert.equal(plain.image_png_base64, undefined);
  assert.deepEqual(withoutWallClock(result), withoutWallClock(plain));
});

test('POST /v1/missions 200 with status timeout when the wall-time budget runs out', async () => {
  const spec = await loadSpec();
  // A long --kill-grace: the step in flight at the deadline always ends, so the between-steps check answers.
  const server = await startServer(['--timeout', '0.2', '--kill-grace', '60']);
  try {
    const circle = JSON.parse(readExample('circle-16.json'));
    circle.planner = { ...(circle.planner ?? {}), method: 'miqp', miqp_solver: 'bonmin' };
    const response = await fetch(`${server.url}/v1/missions`, {
      method: 'POST', body: JSON.stringify(circle), headers: { 'content-type': 'application/json' },
    });
    const result = await checkResponse(spec, '/v1/missions', 'post', response);
    assert.equal(result.status, 'timeout');
    assert.ok(result.steps > 0, 'a timed-out mission carries what was flown');
  } finally {
    assert.equal(await server.stop(), 0);
  }
});

test('POST /v1/missions 503 with Retry-After when the queue is full', async () => {
  const spec = await loadSpec();
  const server = await startServer(['--queue', '1', '--mission-workers', '1', '--threads', '4', '--timeout', '3', '--kill-grace', '600']);
  try {
    const circle = JSON.parse(readExample('circle-16.json'));
    circle.planner = { ...(circle.planner ?? {}), method: 'miqp', miqp_solver: 'bonmin' };
    circle.max_steps = 20000;
    const body = JSON.stringify(circle);
    const send = () => fetch(`${server.url}/v1/missions`, { method: 'POST', body, headers: { 'content-type': 'application/json' } });
    const first = send();
    const flying = await waitFor(async () => (await (await fetch(`${server.url}/metrics`)).text()).includes('\necaso_missions_running 1\n'));
    assert.ok(flying, 'the first mission never started');
    const rejected = await send();
    assert.equal(rejected.status, 503);
    const problem = await checkResponse(spec, '/v1/missions', 'post', rejected);
    assert.equal(problem.status, 503);
    const retryAfter = Number(rejected.headers.get('retry-after'));
    assert.ok(retryAfter >= 1 && retryAfter <= 120, `Retry-After ${retryAfter}`);
    const health = await fetch(`${server.url}/v1/health`);
    assert.equal(health.status, 200, 'health answers while the queue is full');
    assert.equal((await first).status, 200);
  } finally {
    assert.equal(await server.stop(), 0);
  }
});

test('POST /v1/missions 504 when a mission is still inside a step past its deadline', async () => {
  const spec = await loadSpec();
  const server = await startServer(['--mission-workers', '1', '--timeout', '1', '--kill-grace', '0.5']);
  try {
    // One miqp step (Bonmin) of sixteen UAVs head-on with budgets far above the defaults runs for many seconds.
    // The circle is shrunk to a quarter (10 m) so that the very first step is that crowded one: on
    // the 40 m circle the conflict-free early steps could reach the between-steps check at 1 s.
    const circle = JSON.parse(readExample('circle-16.json'));
    for (const uav of circle.uavs) {
      uav.start = uav.start.map((x) => x / 4);
      uav.target = uav.target.map((x) => x / 4);
    }
    circle.planner = { method: 'miqp', miqp_solver: 'bonmin', node_limit: 1000, tree_iteration_limit: 10000, step_time_limit: 30 };
    const response = await fetch(`${server.url}/v1/missions`, {
      method: 'POST', body: JSON.stringify(circle), headers: { 'content-type': 'application/json' },
    });
    assert.equal(response.status, 504);
    const problem = await checkResponse(spec, '/v1/missions', 'post', response);
    assert.equal(problem.type, 'urn:ecaso:problem:mission-deadline');
    // The slot has a new worker: the next mission flies (qp: well inside the 1 s deadline even on a loaded machine).
    const headOnQp = JSON.parse(readExample('two-uav-head-on.json'));
    headOnQp.planner = { ...headOnQp.planner, method: 'qp' };
    const next = await fetch(`${server.url}/v1/missions`, {
      method: 'POST', body: JSON.stringify(headOnQp), headers: { 'content-type': 'application/json' },
    });
    assert.equal(next.status, 200);
  } finally {
    assert.equal(await server.stop(), 0);
  }
});

test('POST /v1/safety-distance 200: the paper value and the no-root case', async () => {
  const spec = await loadSpec();
  const paper = await checkResponse(spec, '/v1/safety-distance', 'post',
    await post('/v1/safety-distance', JSON.stringify({ epsilon: 0.01, sigma: [1, 1], d_th: 1 })));
  assert.ok(Math.abs(paper.sigma_rel - Math.SQRT2) < 1e-15);
  // Means together: |z|^2 / s^2 ~ chi-square(2), so P = 1 - exp(-d^2 / (2 s^2)).
  assert.ok(Math.abs(paper.p_at_zero - (1 - Math.exp(-1 / 4))) < 1e-12);
  assert.ok(paper.has_root);
  assert.ok(paper.lambda > 1 && paper.lambda < 10, `lambda ${paper.lambda}`);

  const sameSigma = await checkResponse(spec, '/v1/safety-distance', 'post',
    await post('/v1/safety-distance', JSON.stringify({ epsilon: 0.01, sigma: 1, d_th: 1 })));
  assert.deepEqual(sameSigma, paper);

  const noRoot = await checkResponse(spec, '/v1/safety-distance', 'post',
    await post('/v1/safety-distance', JSON.stringify({ epsilon: 0.9, sigma: [0.5, 2], d_th: 1 })));
  assert.equal(noRoot.has_root, false);
  assert.equal(noRoot.lambda, 0);
  assert.ok(Math.abs(noRoot.sigma_rel - Math.hypot(0.5, 2)) < 1e-15);
});

test('GET /v1/health 200', async () => {
  const spec = await loadSpec();
  const health = await checkResponse(spec, '/v1/health', 'get', await fetch(`${baseUrl()}/v1/health`));
  assert.equal(health.status, 'ok');
});

test('GET /v1/openapi.yaml 200', async () => {
  const spec = await loadSpec();
  const text = await checkResponse(spec, '/v1/openapi.yaml', 'get', await fetch(`${baseUrl()}/v1/openapi.yaml`));
  assert.match(text, /^openapi: 3\.1\.0$/m);
});

test('GET /metrics 200 in Prometheus text format with the documented families', async () => {
  const spec = await loadSpec();
  await fetch(`${baseUrl()}/v1/health`);
  const response = await fetch(`${baseUrl()}/metrics`);
  assert.equal(response.headers.get('content-type'), 'text/plain; version=0.0.4; charset=utf-8');
  const text = await checkResponse(spec, '/metrics', 'get', response);
  for (const family of ['ecaso_http_requests_total counter', 'ecaso_http_request_duration_seconds histogram',
    'ecaso_missions_total counter', 'ecaso_missions_rejected_total counter', 'ecaso_solver_seconds_total counter',
    'ecaso_solver_solves_total counter', 'ecaso_solver_failures_total counter']) {
    assert.ok(text.includes(`# TYPE ${family}\n`), family);
  }
  assert.match(text, /^ecaso_http_requests_total\{route="\/v1\/health",method="GET",status="200"\} [1-9]\d*$/m);
  // Every sample line is name{labels} value, the exposition grammar.
  for (const line of text.trimEnd().split('\n').filter((l) => !l.startsWith('#'))) {
    assert.match(line, /^[a-z_:][a-z0-9_:]*(\{[a-z_]+="[^"]*"(,[a-z_]+="[^"]*")*\})? [-+0-9.eInf]+$/, line);
  }
});

const errorPaths = ['/v1/missions', '/v1/safety-distance', '/v1/health', '/v1/openapi.yaml', '/metrics'];

test('404 for unknown paths, as a problem document', async () => {
  const spec = await loadSpec();
  for (const apiPath of ['/v1/mission', '/v2/missions', '/', '/v1/health/extra']) {
    const response = await fetch(baseUrl() + apiPath);
    assert.equal(response.status, 404, apiPath);
    const problem = await checkResponse(spec, '/v1/health', 'get', response);
    assert.equal(problem.errors[0].path, 'path');
  }
});

test('405 with Allow for other methods on every path', async () => {
  const spec = await loadSpec();
  for (const apiPath of errorPaths) {
    const [method] = Object.keys(spec.paths[apiPath]);
    const wrong = method === 'post' ? ['GET', 'PUT', 'DELETE'] : ['POST', 'PATCH', 'DELETE'];
    for (const verb of wrong) {
      const response = await fetch(baseUrl() + apiPath, { method: verb, ...(verb === 'GET' ? {} : { body: '{}' }) });
      assert.equal(response.status, 405, `${verb} ${apiPath}`);
      assert.equal(response.headers.get('allow'), method === 'post' ? 'POST' : 'GET, HEAD');
      const problem = await checkResponse(spec, apiPath, method, response);
      assert.equal(problem.errors[0].path, 'method');
    }
  }
});
