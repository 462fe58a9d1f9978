// The live control session API: every endpoint and every error, from real servers, against the spec.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { baseUrl, checkResponse, loadSpec, startServer } from './helpers.mjs';

const json = 'application/json';

function request(base, method, urlPath, body, contentType = json) {
  const headers = body === undefined ? {} : { 'content-type': contentType };
  return fetch(base + urlPath, { method, headers, body: body === undefined ? undefined : typeof body === 'string' ? body : JSON.stringify(body) });
}

const twoUavs = { planner: { method: 'linearized' }, uavs: [{ id: 'A', target: [60, 0] }, { id: 'B', target: [0, 0] }] };
const fixes0 = { step: 0, fixes: [{ id: 'A', position: [0, 0] }, { id: 'B', position: [60, 0] }] };

async function create(spec, base, body = twoUavs) {
  const response = await request(base, 'POST', '/v1/sessions', body);
  const state = await checkResponse(spec, '/v1/sessions', 'post', response);
  assert.equal(response.status, 201, JSON.stringify(state));
  assert.equal(response.headers.get('location'), `/v1/sessions/${state.id}`);
  return state;
}

function errorPaths(problem) {
  return problem.errors.map((e) => e.path);
}

async function expectProblem(spec, apiPath, method, response, status, paths = undefined) {
  assert.equal(response.status, status);
  const problem = await checkResponse(spec, apiPath, method, response);
  assert.equal(problem.status, status);
  if (paths) assert.deepEqual(errorPaths(problem), paths, JSON.stringify(problem.errors));
  return problem;
}

test('a session: create, step, retry, patch, get, delete', async () => {
  const spec = await loadSpec();
  const base = baseUrl();
  const state = await create(spec, base);
  assert.equal(state.next_step, 0);
  assert.deepEqual(state.uavs.map((u) => u.state), ['awaiting_first_fix', 'awaiting_first_fix']);
  const at = `/v1/sessions/${state.id}`;

  const first = await request(base, 'POST', `${at}/steps`, fixes0);
  const answer = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post', first);
  assert.equal(first.status, 200);
  assert.equal(answer.step, 0);
  assert.deepEqual(answer.uavs.map((u) => u.id), ['A', 'B']);
  for (const u of answer.uavs) {
    assert.ok(Math.hypot(...u.velocity) <= 5 + 1e-9, 'within v_max');
    assert.deepEqual(u.covariance, [[1, 0], [0, 1]], 'P0 = sigma^2 I');
  }
  // 60 m apart: farther than lambda plus both reaches, so no pair is in the problem.
  assert.deepEqual(answer.pairs, []);

  // An identical resend gets the same answer; other step numbers get 409.
  const again = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post', await request(base, 'POST', `${at}/steps`, fixes0));
  assert.deepEqual(again, answer);
  // The last step resent with another body: answered already, and said so.
  const resent = await expectProblem(spec, '/v1/sessions/{id}/steps', 'post',
    await request(base, 'POST', `${at}/steps`, { ...fixes0, fixes: [{ id: 'A', position: [1, 0] }] }), 409, ['step']);
  assert.equal(resent.type, 'urn:ecaso:problem:step-already-answered');
  assert.match(resent.detail, /^step 0 was already answered, and this body differs/);
  assert.match(resent.detail, /send step 1 next/);
  const skipped = await expectProblem(spec, '/v1/sessions/{id}/steps', 'post',
    await request(base, 'POST', `${at}/steps`, { step: 3, fixes: [] }), 409, ['step']);
  assert.equal(skipped.type, 'urn:ecaso:problem:conflict');
  assert.match(skipped.detail, /out of order: the session expects step 1/);

  // B misses its fix: predicted only.
  const second = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post',
    await request(base, 'POST', `${at}/steps`, { step: 1, fixes: [{ id: 'A', position: [5, 0] }] }));
  const b = second.uavs.find((u) => u.id === 'B');
  assert.equal(b.fix, false);
  assert.deepEqual(b.estimate, [60 + answer.uavs[1].velocity[0], answer.uavs[1].velocity[1]]);

  const patched = await request(base, 'PATCH', at, { join: [{ id: 'C', target: [30, 30] }], targets: [{ id: 'A', target: [0, 60] }] });
  const after = await checkResponse(spec, '/v1/sessions/{id}', 'patch', patched);
  assert.equal(patched.status, 200);
  assert.deepEqual(after.uavs.map((u) => [u.id, u.state]), [['A', 'flying'], ['B', 'flying'], ['C', 'awaiting_first_fix']]);
  assert.deepEqual(after.uavs[0].target, [0, 60]);
  // C has no estimate yet, so the next step must carry its fix.
  await expectProblem(spec, '/v1/sessions/{id}/steps', 'post',
    await request(base, 'POST', `${at}/steps`, { step: 2, fixes: [] }), 422, ['fixes']);

  const got = await request(base, 'GET', at);
  const now = await checkResponse(spec, '/v1/sessions/{id}', 'get', got);
  assert.equal(now.next_step, 2);
  assert.equal(now.uavs.length, 3);

  const deleted = await request(base, 'DELETE', at);
  assert.equal(deleted.status, 204);
  const gone = await expectProblem(spec, '/v1/sessions/{id}', 'get', await request(base, 'GET', at), 404, ['id']);
  assert.match(gone.detail, /it was deleted, it expired after 300 s without a request/);
  await expectProblem(spec, '/v1/sessions/{id}/steps', 'post', await request(base, 'POST', `${at}/steps`, fixes0), 404, ['id']);
  await expectProblem(spec, '/v1/sessions/{id}', 'delete', await request(base, 'DELETE', at), 404, ['id']);
});

test('bad fixes: every bad field is named, and nothing is applied', async () => {
  const spec = await loadSpec();
  const base = baseUrl();
  const { id } = await create(spec, base);
  const steps = `/v1/sessions/${id}/steps`;
  const cases = [
    ['unknown UAV', { step: 0, fixes: [{ id: 'A', position: [0, 0] }, { id: 'B', position: [1, 0] }, { id: 'Z', position: [0, 0] }] }, ['fixes[2].id']],
    ['duplicate id', { step: 0, fixes: [{ id: 'A', position: [0, 0] }, { id: 'B', position: [1, 0] }, { id: 'A', position: [2, 0] }] }, ['fixes[2].id']],
    ['bad position', { step: 0, fixes: [{ id: 'A', position: [0] }, { id: 'B', position: [1e9, 0] }] }, ['fixes[0].position', 'fixes[1].position']],
    ['missing keys', { fixes: [{ id: 'A' }, { position: [1, 1] }, 'B'], extra: 1 }, ['extra', 'step', 'fixes[0].position', 'fixes[1].id', 'fixes[2]', 'fixes']],
    // Both UAVs still await their first fix, so an empty fixes list is named too.
    ['negative step', { step: -1, fixes: [] }, ['step', 'fixes', 'fixes']],
    ['fixes not an array', { step: 0, fixes: {} }, ['fixes']],
  ];
  for (const [name, body, paths] of cases) {
    const problem = await expectProblem(spec, '/v1/sessions/{id}/steps', 'post', await request(base, 'POST', steps, body), 422);
    assert.deepEqual(errorPaths(problem).sort(), [...paths].sort(), `${name}: ${JSON.stringify(problem.errors)}`);
  }
  await expectProblem(spec, '/v1/sessions/{id}/steps', 'post', await request(base, 'POST', steps, '{"step": 0,'), 400);
  await expectProblem(spec, '/v1/sessions/{id}/steps', 'post', await request(base, 'POST', steps, JSON.stringify(fixes0), 'text/plain'), 415);
  // None of them counted as a step.
  const state = await checkResponse(spec, '/v1/sessions/{id}', 'get', await request(base, 'GET', `/v1/sessions/${id}`));
  assert.equal(state.next_step, 0);
  assert.equal((await request(base, 'DELETE', `/v1/sessions/${id}`)).status, 204);
});

test('bad creates and bad patches name every field', async () => {
  const spec = await loadSpec();
  const base = baseUrl();
  const badCreate = await expectProblem(spec, '/v1/sessions', 'post', await request(base, 'POST', '/v1/sessions', {
    epsilon: 1, seed: 3, planner: { method: 'fastest' },
    uavs: [{ id: 'A', target: [0, 0], sigma: -1 }, { id: 'A', target: [1, 1] }, { target: 'here' }],
  }), 422);
  assert.deepEqual(errorPaths(badCreate).sort(),
    ['seed', 'epsilon', 'planner.method', 'uavs[0].sigma', 'uavs[1].id', 'uavs[2].id', 'uavs[2].target'].sort());
  await expectProblem(spec, '/v1/sessions', 'post', await request(base, 'POST', '/v1/sessions', { uavs: [] }), 422, ['uavs']);

  const { id } = await create(spec, base);
  const at = `/v1/sessions/${id}`;
  const badPatch = await expectProblem(spec, '/v1/sessions/{id}', 'patch', await request(base, 'PATCH', at, {
    leave: ['Q', 'B', 'B'], join: [{ id: 'A', target: [1, 1] }, { id: 'D' }], targets: [{ id: 'B', target: [0, 0] }, { id: 'A', target: [0, 'x'] }],
  }), 422);
  assert.deepEqual(errorPaths(badPatch).sort(),
    ['leave[0]', 'leave[2]', 'join[0].id', 'join[1].target', 'targets[0].id', 'targets[1].target'].sort());
  await expectProblem(spec, '/v1/sessions/{id}', 'patch', await request(base, 'PATCH', at, {}), 422, ['(document)']);
  await expectProblem(spec, '/v1/sessions/{id}', 'patch', await request(base, 'PATCH', at, { rename: 'x' }), 422,
    ['rename', '(document)']);
  const state = await checkResponse(spec, '/v1/sessions/{id}', 'get', await request(base, 'GET', at));
  assert.deepEqual(state.uavs.map((u) => u.id), ['A', 'B'], 'a rejected patch changes nothing');
  assert.equal((await request(base, 'DELETE', at)).status, 204);
});

test('a session\'s UAVs and settings are held to a mission\'s bounds', async () => {
  const spec = await loadSpec();
  const base = baseUrl();
  const uav = { id: 'A', target: [10, 0] };
  const cases = [
    [{ uavs: [{ ...uav, sigma: 1e-100 }] }, ['uavs[0].sigma']],
    [{ uavs: [{ ...uav, v_max: 2000 }] }, ['uavs[0].v_max']],
    [{ tau: 1e-4, uavs: [uav] }, ['tau']],
    [{ tau: 3601, uavs: [uav] }, ['tau']],
    [{ epsilon: 1e-13, uavs: [uav] }, ['epsilon']],
    [{ filter: { process_noise: 2e6 }, uavs: [uav] }, ['filter.process_noise']],
    [{ filter: { preflight_fixes: 3601 }, uavs: [uav] }, ['filter.preflight_fixes']],
  ];
  for (const [body, paths] of cases) {
    await expectProblem(spec, '/v1/sessions', 'post', await request(base, 'POST', '/v1/sessions', body), 422, paths);
  }
  const { id } = await create(spec, base);
  await expectProblem(spec, '/v1/sessions/{id}', 'patch', await request(base, 'PATCH', `/v1/sessions/${id}`, {
    join: [{ id: 'C', target: [1, 1], sigma: 1e-100, v_max: 2000 }], targets: [{ id: 'A', target: [2e7, 0] }],
  }), 422, ['join[0].sigma', 'join[0].v_max', 'targets[0].target[0]']);
  assert.equal((await request(base, 'DELETE', `/v1/sessions/${id}`)).status, 204);
});

test('pre-flight fixes: a created UAV starts from P0 = sigma^2 / n; a joiner starts from one fix', async () => {
  const spec = await loadSpec();
  const base = baseUrl();
  const state = await create(spec, base, { ...twoUavs, filter: { preflight_fixes: 16 } });
  assert.equal(state.filter.preflight_fixes, 16);
  const at = `/v1/sessions/${state.id}`;
  const first = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post', await request(base, 'POST', `${at}/steps`, fixes0));
  for (const u of first.uavs) assert.deepEqual(u.covariance, [[1 / 16, 0], [0, 1 / 16]], 'sigma 1 m over 16 fixes');
  await checkResponse(spec, '/v1/sessions/{id}', 'patch', await request(base, 'PATCH', at, { join: [{ id: 'C', target: [30, 30] }] }));
  const next = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post', await request(base, 'POST', `${at}/steps`, {
    step: 1, fixes: [{ id: 'A', position: [5, 0] }, { id: 'B', position: [55, 0] }, { id: 'C', position: [0, 30] }] }));
  assert.deepEqual(next.uavs.find((u) => u.id === 'C').covariance, [[1, 0], [0, 1]], 'airborne: one fix');
  assert.equal((await request(base, 'DELETE', at)).status, 204);
});

test('stall_steps and arrival_priority are a session\'s too, and a jam is reported as a deadlock', async () => {
  const spec = await loadSpec();
  const base = baseUrl();
  // At 1 mm/s the UAV cannot gain the 0.5 m that counts as progress: after its first step (its
  // first mark) every step is a stalled one.
  const state = await create(spec, base, { stall_steps: 2, arrival_priority: false, uavs: [{ id: 'A', target: [10, 0], v_max: 0.001 }] });
  assert.deepEqual([state.stall_steps, state.arrival_priority, state.status, state.stalled_steps], [2, false, 'flying', 0]);
  const at = `/v1/sessions/${state.id}`;
  const seen = [];
  for (let step = 0; step < 3; step++) {
    const answer = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post',
      await request(base, 'POST', `${at}/steps`, { step, fixes: [{ id: 'A', position: [0, 0] }] }));
    seen.push([answer.status, answer.stalled_steps]);
  }
  assert.deepEqual(seen, [['flying', 0], ['flying', 1], ['deadlock', 2]]);
  const jammed = await checkResponse(spec, '/v1/sessions/{id}', 'get', await request(base, 'GET', at));
  assert.equal(jammed.status, 'deadlock');
  // A new target is progress.
  await checkResponse(spec, '/v1/sessions/{id}', 'patch', await request(base, 'PATCH', at, { targets: [{ id: 'A', target: [0, 10] }] }));
  const moved = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post',
    await request(base, 'POST', `${at}/steps`, { step: 3, fixes: [{ id: 'A', position: [0, 0] }] }));
  assert.deepEqual([moved.status, moved.stalled_steps], ['flying', 0]);
  await expectProblem(spec, '/v1/sessions', 'post', await request(base, 'POST', '/v1/sessions', { stall_steps: 0, uavs: [{ id: 'A', target: [1, 1] }] }), 422, ['stall_steps']);
  assert.equal((await request(base, 'DELETE', at)).status, 204);
});

test('step_deadline: tau / 2 by default, set at create, its bounds named; a mission refuses it', async () => {
  const spec = await loadSpec();
  const base = baseUrl();
  const uav = { id: 'A', target: [10, 0] };
  const defaulted = await create(spec, base, { tau: 0.5, uavs: [uav] });
  assert.equal(defaulted.step_deadline, 0.25);
  const set = await create(spec, base, { step_deadline: 0.05, uavs: [uav] });
  assert.equal(set.step_deadline, 0.05);
  const at = `/v1/sessions/${set.id}`;
  const answer = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post',
    await request(base, 'POST', `${at}/steps`, { step: 0, fixes: [{ id: 'A', position: [0, 0] }] }));
  assert.deepEqual([answer.solver.deadline_hit, answer.solver.deadline_fallback, answer.solver.deadline_hovering], [false, null, 0]);
  for (const value of [0, -1, 0.0009, 3601, 'fast']) {
    await expectProblem(spec, '/v1/sessions', 'post',
      await request(base, 'POST', '/v1/sessions', { step_deadline: value, uavs: [uav] }), 422, ['step_deadline']);
  }
  await expectProblem(spec, '/v1/missions', 'post', await request(base, 'POST', '/v1/missions',
    { step_deadline: 0.5, uavs: [{ id: 'A', start: [0, 0], target: [10, 0] }] }), 422, ['step_deadline']);
  for (const id of [defaulted.id, set.id]) assert.equal((await request(base, 'DELETE', `/v1/sessions/${id}`)).status, 204);
});

test('pairs: the answers list the pairs that bind or nearly bind, or every pair with "all"', async () => {
  const spec = await loadSpec();
  const base = baseUrl();
  // A and B head-on 12 m apart (their pair binds); C 30 m off, within reach of the look-ahead.
  const uavs = [{ id: 'A', target: [30, 0] }, { id: 'B', target: [-18, 0] }, { id: 'C', target: [30, 30] }];
  const fixes = { step: 0, fixes: [{ id: 'A', position: [0, 0] }, { id: 'B', position: [12, 0] }, { id: 'C', position: [0, 30] }] };
  const answers = {};
  for (const pairs of [undefined, 'binding', 'all']) {
    const state = await create(spec, base, { planner: { method: 'qp' }, uavs, ...(pairs ? { pairs } : {}) });
    assert.equal(state.pairs, pairs === 'all' ? 'all' : undefined);
    answers[pairs ?? 'default'] = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post',
      await request(base, 'POST', `/v1/sessions/${state.id}/steps`, fixes));
    assert.equal((await request(base, 'DELETE', `/v1/sessions/${state.id}`)).status, 204);
  }
  const all = answers.all;
  assert.equal(all.pairs.length, all.pairs_total);
  assert.ok(all.pairs_total >= 2, JSON.stringify(all.pairs));
  const close = all.pairs.filter((p) => p.planned_distance <= 1.1 * p.required);
  assert.ok(close.length >= 1 && close.length < all.pairs.length, JSON.stringify(all.pairs));
  for (const name of ['default', 'binding']) {
    assert.deepEqual(answers[name].pairs, close);
    assert.equal(answers[name].pairs_total, all.pairs_total);
    assert.deepEqual(answers[name].uavs, all.uavs);
  }
  for (const value of ['some', 1, null]) {
    await expectProblem(spec, '/v1/sessions', 'post',
      await request(base, 'POST', '/v1/sessions', { pairs: value, uavs }), 422, ['pairs']);
  }
});

test('unknown sessions and wrong methods', async () => {
  const spec = await loadSpec();
  const base = baseUrl();
  await expectProblem(spec, '/v1/sessions/{id}', 'get', await request(base, 'GET', '/v1/sessions/no-such-session'), 404, ['id']);
  await expectProblem(spec, '/v1/sessions/{id}', 'patch', await request(base, 'PATCH', '/v1/sessions/nope', { leave: [] }), 404, ['id']);
  const getList = await request(base, 'GET', '/v1/sessions');
  assert.equal(getList.headers.get('allow'), 'POST');
  await expectProblem(spec, '/v1/sessions', 'post', getList, 405, ['method']);
  const getSteps = await request(base, 'GET', '/v1/sessions/x/steps');
  assert.equal(getSteps.headers.get('allow'), 'POST');
  await expectProblem(spec, '/v1/sessions/{id}/steps', 'post', getSteps, 405);
  const postSession = await request(base, 'POST', '/v1/sessions/x', {});
  assert.equal(postSession.headers.get('allow'), 'GET, PATCH, DELETE');
  await expectProblem(spec, '/v1/sessions/{id}', 'get', postSession, 405);
});

test('an idle session expires after --session-ttl and then gets 404', async () => {
  const spec = await loadSpec();
  const server = await startServer(['--session-ttl', '1']);
  try {
    const { id } = await create(spec, server.url);
    await new Promise((r) => setTimeout(r, 1500));
    const problem = await expectProblem(spec, '/v1/sessions/{id}/steps', 'post',
      await request(server.url, 'POST', `/v1/sessions/${id}/steps`, fixes0), 404, ['id']);
    assert.match(problem.detail, /expired after 1 s/);
    const metrics = await (await fetch(`${server.url}/metrics`)).text();
    assert.match(metrics, /^ecaso_sessions_ended_total\{reason="expired"\} 1$/m);
    assert.match(metrics, /^ecaso_sessions_active 0$/m);
  } finally {
    await server.stop();
  }
});

test('past --max-sessions a create gets 429 with Retry-After; a delete frees the slot', async () => {
  const spec = await loadSpec();
  const server = await startServer(['--max-sessions', '2', '--session-ttl', '60']);
  try {
    const first = await create(spec, server.url);
    await create(spec, server.url);
    const refused = await request(server.url, 'POST', '/v1/sessions', twoUavs);
    await expectProblem(spec, '/v1/sessions', 'post', refused, 429);
    const retry = Number(refused.headers.get('retry-after'));
    assert.ok(retry >= 1 && retry <= 60, `Retry-After ${retry} is within the TTL`);
    assert.equal((await request(server.url, 'DELETE', `/v1/sessions/${first.id}`)).status, 204);
    await create(spec, server.url);
    const metrics = await (await fetch(`${server.url}/metrics`)).text();
    assert.match(metrics, /^ecaso_sessions_rejected_total 1$/m);
    assert.match(metrics, /^ecaso_sessions_created_total 3$/m);
    assert.match(metrics, /^ecaso_sessions_active 2$/m);
  } finally {
    await server.stop();
  }
});

test('past the concurrent-step limit a step gets 503 with Retry-After and is not applied', async () => {
  const spec = await loadSpec();
  // 4 threads and a 1-mission queue leave one step slot (threads - queue - 2).
  const server = await startServer(['--threads', '4', '--queue', '1', '--mission-workers', '1']);
  try {
    // 8 UAVs 3 m apart in a row, each bound for the far side: 28 close pairs make a miqp step
    // under Bonmin take hundreds of milliseconds.
    const ids = [...Array(8).keys()].map((i) => `U${i}`);
    const fleet = { planner: { method: 'miqp', miqp_solver: 'bonmin' }, uavs: ids.map((id, i) => ({ id, target: [21 - 3 * i, 40] })) };
    const step0 = { step: 0, fixes: ids.map((id, i) => ({ id, position: [3 * i, 0] })) };
    const sessions = [];
    for (let i = 0; i < 4; i++) sessions.push((await create(spec, server.url, fleet)).id);
    // Four such steps sent at once, each taking far longer than the others take to arrive.
    const responses = await Promise.all(sessions.map((id) => request(server.url, 'POST', `/v1/sessions/${id}/steps`, step0)));
    const statuses = responses.map((r) => r.status);
    assert.ok(statuses.includes(200), `statuses ${statuses}`);
    assert.ok(statuses.includes(503), `statuses ${statuses}`);
    for (const [i, response] of responses.entries()) {
      if (response.status === 200) {
        await checkResponse(spec, '/v1/sessions/{id}/steps', 'post', response);
        continue;
      }
      await expectProblem(spec, '/v1/sessions/{id}/steps', 'post', response, 503);
      // Not applied: the same step 0 is answered afterwards.
      const retried = await request(server.url, 'POST', `/v1/sessions/${sessions[i]}/steps`, step0);
      const answer = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post', retried);
      assert.equal(answer.step, 0);
    }
    const metrics = await (await fetch(`${server.url}/metrics`)).text();
    assert.match(metrics, /^ecaso_session_steps_total\{outcome="busy"\} [1-9]/m);
  } finally {
    await server.stop();
  }
});

test('session counters are exposed', async () => {
  const metrics = await (await fetch(`${baseUrl()}/metrics`)).text();
  for (const name of ['ecaso_sessions_active', 'ecaso_sessions_created_total', 'ecaso_sessions_rejected_total']) {
    assert.match(metrics, new RegExp(`^# TYPE ${name} (gauge|counter)$`, 'm'));
  }
  assert.match(metrics, /^ecaso_session_steps_total\{outcome="answered"\} [1-9]/m);
  assert.match(metrics, /^ecaso_session_steps_total\{outcome="out_of_order"\} [1-9]/m);
  assert.match(metrics, /^ecaso_session_steps_total\{outcome="already_answered"\} [1-9]/m);
  assert.match(metrics, /^ecaso_http_requests_total\{route="\/v1\/sessions\/\{id\}\/steps",method="POST",status="200"\} [1-9]/m);
});

test('a session with a non-cooperative UAV: its track is answered, with no command', async () => {
  const spec = await loadSpec();
  const base = baseUrl();
  const state = await create(spec, base, {
    filter: { fix_monitor: true },
    uavs: [{ id: 'A', target: [100, 0] }, { id: 'X', target: [0, 0], cooperative: false }],
  });
  assert.equal(state.uavs[1].cooperative, false);
  const at = `/v1/sessions/${state.id}`;
  const body = { step: 0, fixes: [{ id: 'A', position: [0, 0] }, { id: 'X', position: [30, 0], velocity: [-5, 0] }] };
  const response = await request(base, 'POST', `${at}/steps`, body);
  const answer = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post', response);
  assert.equal(response.status, 200);
  assert.deepEqual(answer.uavs.map((u) => u.id), ['A']);
  assert.equal(answer.uavs[0].flagged, false);
  assert.deepEqual(answer.intruders.map((u) => u.id), ['X']);
  assert.equal(answer.intruders[0].velocity_estimate[0], -5);
  assert.equal(answer.rules.intruder, 1);
  // A cooperative UAV's velocity is its command: a report of it is refused by field.
  const bad = { step: 1, fixes: [{ id: 'A', position: [5, 0], velocity: [5, 0] }] };
  await expectProblem(spec, '/v1/sessions/{id}/steps', 'post', await request(base, 'POST', `${at}/steps`, bad), 422,
    ['fixes[0].velocity']);
  // Wind and a lost link are the simulated world's; a session refuses them.
  const windy = await request(base, 'POST', '/v1/sessions', { uavs: [{ id: 'A', target: [1, 0], wind: [1, 0] }] });
  await expectProblem(spec, '/v1/sessions', 'post', windy, 422, ['uavs[0].wind']);
  const lost = await request(base, 'POST', '/v1/sessions', { uavs: [{ id: 'A', target: [1, 0], lost_link: true }] });
  await expectProblem(spec, '/v1/sessions', 'post', lost, 422, ['uavs[0].lost_link']);
  // Only a non-cooperative UAV may come without a target.
  const untargeted = await request(base, 'POST', '/v1/sessions', { uavs: [{ id: 'A' }] });
  await expectProblem(spec, '/v1/sessions', 'post', untargeted, 422, ['uavs[0].target']);
  await request(base, 'DELETE', at);
});

test('a session intruder needs no target, and a track whose fixes stop is lost, then found again', async () => {
  const spec = await loadSpec();
  const base = baseUrl();
  const state = await create(spec, base, { uavs: [{ id: 'A', target: [100, 0] }, { id: 'X', cooperative: false }] });
  assert.equal(state.uavs[1].target, undefined);
  const at = `/v1/sessions/${state.id}`;
  const step = async (n, fixes) => {
    const response = await request(base, 'POST', `${at}/steps`, { step: n, fixes });
    assert.equal(response.status, 200);
    return checkResponse(spec, '/v1/sessions/{id}/steps', 'post', response);
  };
  const a = (n) => ({ id: 'A', position: [5 * n, 0] });
  let answer = await step(0, [a(0), { id: 'X', position: [8, 0] }]);
  assert.ok(answer.intruders[0].avoided_by > 0);
  assert.equal(answer.intruders[0].lost, undefined);
  // No fix for X: its predicted sigma grows until it passes 10 times the fixes' (lost_track).
  let n = 1;
  for (; n < 40 && !answer.intruders[0].lost; ++n) answer = await step(n, [a(n)]);
  assert.equal(answer.intruders[0].lost, true);
  assert.equal(answer.intruders[0].avoided_by, 0);
  assert.equal(answer.rules.lost_track, 1);
  assert.ok(Math.sqrt(answer.intruders[0].covariance[0][0]) > 10);
  // Its next fix starts it again.
  answer = await step(n, [a(n), { id: 'X', position: [5 * n + 8, 0] }]);
  assert.equal(answer.intruders[0].lost, undefined);
  assert.equal(answer.intruders[0].covariance[0][0], 1);
  await request(base, 'DELETE', at);
});
