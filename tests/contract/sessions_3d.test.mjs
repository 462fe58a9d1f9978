// Live sessions in 3D: a create with an altitude band and 3-coordinate targets, steps with
// [x, y, z] fixes answered with climb rates and altitude variances, and each wrong coordinate
// count a 422 naming its field.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { baseUrl, checkResponse, loadSpec } from './helpers.mjs';

const json = 'application/json';

function request(method, urlPath, body) {
  const headers = body === undefined ? {} : { 'content-type': json };
  return fetch(baseUrl() + urlPath, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
}

const session = {
  planner: { method: 'none' },
  altitude: { min: 10, max: 60 },
  filter: { preflight_fixes: 4 },
  uavs: [{ id: 'A', target: [50, 0, 30] }, { id: 'B', target: [0, 50, 20], sigma: 0.5, sigma_vertical: 1, v_max_vertical: 1 }],
};

async function expectProblem(spec, apiPath, method, response, status, paths) {
  assert.equal(response.status, status);
  const problem = await checkResponse(spec, apiPath, method, response);
  assert.deepEqual(problem.errors.map((e) => e.path), paths, JSON.stringify(problem.errors));
  return problem;
}

test('a 3D session: create, a step with [x, y, z] fixes, a 3D answer, a 3D patch', async () => {
  const spec = await loadSpec();
  const created = await request('POST', '/v1/sessions', session);
  const state = await checkResponse(spec, '/v1/sessions', 'post', created);
  assert.equal(created.status, 201, JSON.stringify(state));
  assert.equal(state.dimensions, 3);
  assert.deepEqual(state.altitude, { min: 10, max: 60 });
  assert.deepEqual(state.uavs.map((u) => u.target), [[50, 0, 30], [0, 50, 20]]);
  assert.deepEqual(state.uavs.map((u) => u.sigma_vertical), [1.5, 1]);
  const at = `/v1/sessions/${state.id}`;

  const step = await request('POST', `${at}/steps`, { step: 0, fixes: [{ id: 'A', position: [0, 0, 20] }, { id: 'B', position: [0, 5, 30] }] });
  const answer = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post', step);
  assert.equal(step.status, 200, JSON.stringify(answer));
  const [a, b] = answer.uavs;
  assert.deepEqual(a.estimate, [0, 0, 20]);
  // Four pad fixes: P0 = sigma_v^2 / 4.
  assert.equal(a.altitude_variance, 2.25 / 4);
  assert.equal(b.altitude_variance, 1 / 4);
  // The 3D straight line: 50 m at 5 m/s and 10 m at 2 m/s arrive together; B's 45 m at 5 m/s
  // (9 s) and 10 m down at its 1 m/s (10 s): the descent sets the pace.
  assert.deepEqual(a.velocity, [5, 0, 1]);
  assert.ok(Math.abs(b.velocity[1] - 4.5) < 1e-12 && b.velocity[2] === -1, JSON.stringify(b.velocity));
  assert.equal(answer.command_valid_for, 1);
  assert.equal(answer.status, 'flying');
  assert.ok(answer.risk.total >= 0);

  const patched = await request('PATCH', at, { leave: ['B'], join: [{ id: 'C', target: [10, 10, 40] }], targets: [{ id: 'A', target: [40, 0, 50] }] });
  const after = await checkResponse(spec, '/v1/sessions/{id}', 'patch', patched);
  assert.equal(patched.status, 200, JSON.stringify(after));
  assert.deepEqual(after.uavs.map((u) => [u.id, u.state, u.target]), [['A', 'flying', [40, 0, 50]], ['C', 'awaiting_first_fix', [10, 10, 40]]]);
  assert.equal((await request('DELETE', at)).status, 204);
});

test('a 3D session: a fix, a target or a join with the wrong coordinate count is a 422 naming it', async () => {
  const spec = await loadSpec();
  const created = await request('POST', '/v1/sessions', session);
  const state = await checkResponse(spec, '/v1/sessions', 'post', created);
  const at = `/v1/sessions/${state.id}`;
  const flat = await request('POST', `${at}/steps`, { step: 0, fixes: [{ id: 'A', position: [0, 0, 20] }, { id: 'B', position: [0, 5] }] });
  const problem = await expectProblem(spec, '/v1/sessions/{id}/steps', 'post', flat, 422, ['fixes[1].position']);
  assert.match(problem.errors[0].message, /three numbers \[x, y, z\]/);
  const patch = await request('PATCH', at, { join: [{ id: 'C', target: [10, 10] }], targets: [{ id: 'A', target: [40, 0] }] });
  await expectProblem(spec, '/v1/sessions/{id}', 'patch', patch, 422, ['join[0].target', 'targets[0].target']);
  // Nothing was applied: step 0 is still next.
  const stepped = await request('POST', `${at}/steps`, { step: 0, fixes: [{ id: 'A', position: [0, 0, 20] }, { id: 'B', position: [0, 5, 30] }] });
  assert.equal(stepped.status, 200);
  assert.equal((await request('DELETE', at)).status, 204);

  // At create: a target with the other count, and one outside the band.
  const mixed = await request('POST', '/v1/sessions', { ...session, uavs: [session.uavs[0], { id: 'B', target: [0, 50] }, { id: 'C', target: [5, 5, 90] }] });
  await expectProblem(spec, '/v1/sessions', 'post', mixed, 422, ['uavs[1].target', 'uavs[2].target[2]']);
});
