// The mission budget (docs/method.md, "Mission budget") at the API: a mission's and a session's
// account against the spec, and the 422s that name risk.mission.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { baseUrl, checkResponse, loadSpec, post } from './helpers.mjs';

const uavs = [
  { id: 'A', start: [0, 0], target: [40, 0] },
  { id: 'B', start: [40, 1], target: [0, 1] },
];
const mission = (extra = {}) => JSON.stringify({ name: 'budget', planner: { method: 'qp' }, uavs, ...extra });

test('POST /v1/missions 200: a budget reports its account, within delta when kept', async () => {
  const spec = await loadSpec();
  const response = await post('/v1/missions', mission({ risk: { mission: 0.01 } }));
  const result = await checkResponse(spec, '/v1/missions', 'post', response);
  assert.equal(response.status, 200, JSON.stringify(result));
  assert.equal(result.epsilon, null);
  const budget = result.metrics.risk.budget;
  assert.equal(budget.mission, 0.01);
  assert.equal(typeof budget.kept, 'boolean');
  assert.equal(budget.kept, result.metrics.risk.total <= 0.01, JSON.stringify(result.metrics.risk));
  assert.equal(budget.steps_not_kept.length, Math.min(budget.not_kept, 20));
  assert.ok(budget.least_step_epsilon > 0 && budget.least_step_epsilon <= 0.01);
});

test('POST /v1/missions 200: without a budget there is no account', async () => {
  const spec = await loadSpec();
  const result = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', mission()));
  assert.equal(result.metrics.risk.budget, undefined);
  assert.equal(result.epsilon, 0.01);
});

for (const [name, extra] of [
  ['with epsilon', { epsilon: 0.01, risk: { mission: 0.01 } }],
  ['with obstacle_epsilon', { obstacle_epsilon: 0.01, risk: { mission: 0.01 } }],
  ['at 0', { risk: { mission: 0 } }],
  ['at 1', { risk: { mission: 1 } }],
  ['below 1e-12', { risk: { mission: 1e-13 } }],
  ['as a string', { risk: { mission: '0.1' } }],
]) {
  test(`POST /v1/missions 422: risk.mission ${name}`, async () => {
    const spec = await loadSpec();
    const response = await post('/v1/missions', mission(extra));
    const problem = await checkResponse(spec, '/v1/missions', 'post', response);
    assert.equal(response.status, 422);
    assert.deepEqual(problem.errors.map((e) => e.path), ['risk.mission'], JSON.stringify(problem.errors));
  });
}

test('a session with a budget answers its step epsilon and what is left', async () => {
  const spec = await loadSpec();
  const base = baseUrl();
  const body = { planner: { method: 'linearized' }, risk: { mission: 0.05 }, uavs: [{ id: 'A', target: [60, 0] }, { id: 'B', target: [0, 0] }] };
  const created = await fetch(base + '/v1/sessions', { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(body) });
  const state = await checkResponse(spec, '/v1/sessions', 'post', created);
  assert.equal(created.status, 201, JSON.stringify(state));
  assert.equal(state.risk.budget.mission, 0.05);
  const step = await fetch(`${base}/v1/sessions/${state.id}/steps`, {
    method: 'POST',
    headers: { 'content-type': 'application/json' },
    body: JSON.stringify({ step: 0, fixes: [{ id: 'A', position: [0, 0] }, { id: 'B', position: [60, 0] }] }),
  });
  const answer = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post', step);
  assert.equal(step.status, 200, JSON.stringify(answer));
  const budget = answer.risk.budget;
  assert.ok(budget.step_epsilon > 0 && budget.step_epsilon <= budget.share);
  // The limit is the larger of the share and a quarter of what is left.
  assert.ok(Math.abs(budget.limit - Math.max(budget.share, 0.25 * 0.05)) < 1e-15, JSON.stringify(budget));
  assert.equal(budget.borrowed, answer.risk.step > budget.share && answer.risk.step <= budget.limit);
  // Charged its ledger within its limit, else its share; the rest is the overrun.
  const charged = answer.risk.step <= budget.limit ? answer.risk.step : budget.share;
  assert.ok(Math.abs(budget.remaining + charged - 0.05) < 1e-12, JSON.stringify(budget));
  assert.ok(Math.abs(budget.overrun - (answer.risk.step - charged)) < 1e-12, JSON.stringify(budget));
  assert.equal(budget.kept, answer.risk.total <= 0.05);
  const both = await fetch(base + '/v1/sessions', { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify({ ...body, epsilon: 0.01 }) });
  const problem = await checkResponse(spec, '/v1/sessions', 'post', both);
  assert.equal(both.status, 422);
  assert.deepEqual(problem.errors.map((e) => e.path), ['risk.mission']);
  await fetch(`${base}/v1/sessions/${state.id}`, { method: 'DELETE' });
});
