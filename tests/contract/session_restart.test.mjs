// Sessions that survive a restart: a session driven through a server that is killed with SIGKILL
// at a seeded step and restarted on the same session store answers every step as an
// uninterrupted run does, byte for byte (but for the wall-clock solver.solve_ms).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';

import { checkResponse, loadSpec, requiredEnv, startServer } from './helpers.mjs';
import { lonLat, origin } from './local_frame.mjs';

const json = 'application/json';

function request(base, method, urlPath, body) {
  const headers = body === undefined ? {} : { 'content-type': json };
  return fetch(base + urlPath, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
}

// mulberry32: a seeded generator, so that the fixes and the kill step are the same every run.
function rng(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

function gaussian(next) {
  return Math.sqrt(-2 * Math.log(1 - next())) * Math.cos(2 * Math.PI * next());
}

// Four UAVs crossing at (20, 0), so that the chance constraints bind; E joins and A is
// re-targeted mid-flight, so that the log holds patches as well as steps. The simulator's truth
// is in metres; `position` is what a fix or target of the session is.
const metresFleet = {
  position: (p) => p,
  session: {
    tau: 1.0,
    uavs: [
      { id: 'A', target: [40, 0], sigma: 0.3 },
      { id: 'B', target: [0, 0], sigma: 0.3 },
      { id: 'C', target: [20, 20], sigma: 0.3 },
      { id: 'D', target: [20, -20], sigma: 0.3 },
    ],
  },
  starts: { A: [0, 0], B: [40, 0], C: [20, -20], D: [20, 20], E: [0, 12] },
  patches: {
    4: { join: [{ id: 'E', target: [40, 12], sigma: 0.3 }] },
    9: { targets: [{ id: 'A', target: [36, 6] }] },
  },
};
// The same crossing over a real site: [lon, lat] everywhere, an obstacle and an ED-269 zone at
// create, a zone patched on A's way (and one removed) mid-flight.
const geodeticFleet = {
  position: lonLat,
  session: {
    ...metresFleet.session,
    frame: { origin },
    uavs: metresFleet.session.uavs.map((u) => ({ ...u, target: lonLat(u.target) })),
    obstacles: [{ name: 'mast', circle: { center: lonLat([-10, 20]), radius: 2 } }],
    zones: { features: [{ identifier: 'Z-1', name: 'school', geometry: [{ uomDimensions: 'FT', lowerLimit: 0, upperLimit: 200,
      horizontalProjection: { type: 'Circle', center: lonLat([50, -15]), radius: 20 } }] }] },
  },
  starts: metresFleet.starts,
  patches: {
    4: { join: [{ id: 'E', target: lonLat([40, 12]), sigma: 0.3 }],
      zones: { add: { type: 'FeatureCollection', features: [{ type: 'Feature', properties: { name: 'tfr', radius: 3 },
        geometry: { type: 'Point', coordinates: lonLat([30, 6]) } }] } } },
    9: { targets: [{ id: 'A', target: lonLat([36, 8]) }], zones: { remove: ['school'] } },
  },
};
// The same crossing under a mission budget: each step's epsilon follows from what the steps
// before it spent, so the rebuilt session must hold the budget's whole account.
const budgetFleet = { ...metresFleet, session: { ...metresFleet.session, risk: { mission: 0.01 } } };
// The same crossing in 3D: [x, y, z] fixes (altitude noise 1.5 times the horizontal), the four
// UAVs at different heights, E joining and A re-targeted with altitudes. The step in which the
// pairs first meet computes their ball (about 0.2 s of CPU), which a loaded machine can push past
// the default deadline in one run and not the other: the largest deadline keeps the clock out.
const threeDFleet = {
  position: (p) => p,
  session: {
    tau: 1.0,
    step_deadline: 3600,
    altitude: { min: 10, max: 60 },
    uavs: metresFleet.session.uavs.map((u, k) => ({ ...u, target: [...u.target, 25 + 5 * k] })),
  },
  starts: { A: [0, 0, 40], B: [40, 0, 25], C: [20, -20, 35], D: [20, 20, 30], E: [0, 12, 20] },
  patches: {
    4: { join: [{ id: 'E', target: [40, 12, 45], sigma: 0.3, v_max_vertical: 3 }] },
    9: { targets: [{ id: 'A', target: [36, 6, 50] }] },
  },
};
const steps = 24;

// The wall-clock field is the only one that differs between runs.
const deterministic = (text) => text.replace(/"solve_ms":[^,}]*/g, '"solve_ms":0');

async function stepText(base, id, body) {
  const response = await request(base, 'POST', `/v1/sessions/${id}/steps`, body);
  const text = await response.text();
  assert.equal(response.status, 200, text);
  return text;
}

async function patchSession(base, id, body) {
  const response = await request(base, 'PATCH', `/v1/sessions/${id}`, body);
  const text = await response.text();
  assert.equal(response.status, 200, text);
}

async function createSession(base, session) {
  const response = await request(base, 'POST', '/v1/sessions', session);
  const state = await response.json();
  assert.equal(response.status, 201, JSON.stringify(state));
  return state.id;
}

// The uninterrupted run: an external simulator flies the fleet from the answers (truth moves by
// the command, fixes are truth plus seeded noise) and records every request it sent.
async function uninterrupted(base, { session, starts, patches, position }) {
  const id = await createSession(base, session);
  const next = rng(28);
  const truth = {};
  for (const u of session.uavs) truth[u.id] = [...starts[u.id]];
  const actions = [];
  const answers = [];
  for (let step = 0; step < steps; ++step) {
    if (patches[step]) {
      await patchSession(base, id, patches[step]);
      actions.push({ patch: patches[step] });
      for (const u of patches[step].join ?? []) truth[u.id] = [...starts[u.id]];
    }
    const fixes = Object.entries(truth).map(([uav, p]) => {
      const fix = [p[0] + 0.3 * gaussian(next), p[1] + 0.3 * gaussian(next)];
      if (p.length === 3) fix.push(p[2] + 0.45 * gaussian(next));
      return { id: uav, position: position(fix) };
    });
    const body = { step, fixes };
    const text = await stepText(base, id, body);
    actions.push({ step: body });
    answers.push(text);
    for (const u of JSON.parse(text).uavs) u.velocity.forEach((v, axis) => { truth[u.id][axis] += v * session.tau; });
  }
  const state = await (await request(base, 'GET', `/v1/sessions/${id}`)).text();
  return { actions, answers, state: state.replaceAll(id, 'ID') };
}

function killHard(server) {
  return new Promise((done) => {
    server.child.once('exit', () => done());
    server.child.kill('SIGKILL');
  });
}

async function restartRun(fleet) {
  const { session } = fleet;
  const spec = await loadSpec();
  const dir = mkdtempSync(path.join(os.tmpdir(), 'ecaso-restart-'));
  try {
    const reference = await startServer(['--session-store', path.join(dir, 'reference.db')]);
    const expected = await uninterrupted(reference.url, fleet);
    await reference.stop();

    // The kill comes after a seeded step's answer, past the first patch.
    const killAfter = 5 + Math.floor(rng(7)() * (steps - 7));
    const store = path.join(dir, 'sessions.db');
    let server = await startServer(['--session-store', store]);
    const id = await createSession(server.url, session);
    const got = [];
    let lastBody;
    for (const action of expected.actions) {
      if (action.patch) {
        await patchSession(server.url, id, action.patch);
        continue;
      }
      const text = await stepText(server.url, id, action.step);
      got.push(text);
      lastBody = action.step;
      if (action.step.step !== killAfter) continue;

      await killHard(server);
      server = await startServer(['--session-store', store]);
      // The answer a client may have lost in the crash is its stored bytes, solve_ms and all.
      assert.equal(await stepText(server.url, id, lastBody), text, 'a resend after the restart gets the stored answer');
      const resent = await request(server.url, 'POST', `/v1/sessions/${id}/steps`, { ...lastBody, fixes: [] });
      const problem = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post', resent);
      assert.equal(resent.status, 409);
      assert.equal(problem.type, 'urn:ecaso:problem:step-already-answered');
      const skipped = await request(server.url, 'POST', `/v1/sessions/${id}/steps`, { step: killAfter + 2, fixes: [] });
      assert.equal(skipped.status, 409);
      assert.match((await skipped.json()).detail, new RegExp(`expects step ${killAfter + 1}$`));
    }
    assert.equal(got.length, expected.answers.length);
    for (let k = 0; k < got.length; ++k)
      assert.equal(deterministic(got[k]), deterministic(expected.answers[k]), `step ${k} (killed after step ${killAfter})`);
    const state = await (await request(server.url, 'GET', `/v1/sessions/${id}`)).text();
    assert.equal(state.replaceAll(id, 'ID'), expected.state);
    const metrics = await (await fetch(`${server.url}/metrics`)).text();
    assert.match(metrics, /^ecaso_sessions_restored_total 1$/m);
    const answer = JSON.parse(got.at(-1));
    await checkResponse(spec, '/v1/sessions/{id}/steps', 'post',
      new Response(got.at(-1), { status: 200, headers: { 'content-type': json } }));
    assert.equal(answer.command_valid_for, session.tau);

    // An ended session leaves the store: after another restart its id is unknown.
    assert.equal((await request(server.url, 'DELETE', `/v1/sessions/${id}`)).status, 204);
    await killHard(server);
    server = await startServer(['--session-store', store]);
    assert.equal((await request(server.url, 'GET', `/v1/sessions/${id}`)).status, 404);
    await server.stop();
    return JSON.parse(expected.state);
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
}

test('a session carries on after kill -9 and a restart on the same store, answering as an uninterrupted run', async () => {
  await restartRun(metresFleet);
});

test('a geodetic session with zones carries on after kill -9 and a restart, answering as an uninterrupted run', async () => {
  const state = await restartRun(geodeticFleet);
  // The store's create and patch events held the frame and the zones.
  assert.deepEqual(state.frame, { origin });
  assert.deepEqual(state.zones, ['tfr']);
  assert.deepEqual(state.obstacles.map((o) => o.name), ['mast', 'tfr']);
});

test('a session under a mission budget carries on after kill -9 and a restart, answering as an uninterrupted run', async () => {
  const state = await restartRun(budgetFleet);
  const budget = state.risk.budget;
  assert.equal(budget.mission, 0.01);
  assert.ok(budget.remaining >= 0 && budget.remaining <= 0.01, JSON.stringify(budget));
  assert.equal(state.epsilon, undefined);
});

test('a 3D session carries on after kill -9 and a restart, answering as an uninterrupted run', async () => {
  const state = await restartRun(threeDFleet);
  assert.equal(state.dimensions, 3);
  assert.deepEqual(state.uavs.map((u) => u.id), ['A', 'B', 'C', 'D', 'E']);
  assert.deepEqual(state.uavs[0].target, [36, 6, 50]);
  for (const u of state.uavs) assert.equal(u.last_velocity.length, 3);
});

// Steps cut by their deadline depend on the clock, so no second run can repeat them: the session
// rebuilt after the kill must be the one that answered them. A crowded swap under the least
// step_deadline is cut at most steps; after kill -9 and a restart the resend of the last step
// gets the bytes it got before, and the state (every filter and last command) is the one before
// the kill. Under a mission budget a step may be cut in a re-plan, after a first plan in time.
for (const [name, extra] of [['', {}], [' under a mission budget', { risk: { mission: 0.01 } }]])
test(`a session whose steps the deadline cut is rebuilt after kill -9 as it answered them${name}`, async () => {
  const dir = mkdtempSync(path.join(os.tmpdir(), 'ecaso-restart-'));
  try {
    const count = 32;
    const ring = 6 * count / (2 * Math.PI);
    const starts = Array.from({ length: count }, (_, k) => [ring * Math.cos(2 * Math.PI * k / count), ring * Math.sin(2 * Math.PI * k / count)]);
    const session = { tau: 1.0, step_deadline: 0.001, planner: { method: 'qp' }, ...extra,
      uavs: starts.map((p, k) => ({ id: `R${k}`, target: [-p[0], -p[1]] })) };
    const store = path.join(dir, 'sessions.db');
    let server = await startServer(['--session-store', store]);
    const id = await createSession(server.url, session);
    const next = rng(5);
    const truth = starts.map((p) => [...p]);
    const killAfter = 3 + Math.floor(rng(11)() * 4);
    let cut = 0;
    for (let step = 0; step <= killAfter + 2; ++step) {
      const body = { step, fixes: truth.map((p, k) => ({ id: `R${k}`, position: [p[0] + gaussian(next), p[1] + gaussian(next)] })) };
      const text = await stepText(server.url, id, body);
      const answer = JSON.parse(text);
      cut += answer.solver.deadline_hit;
      answer.uavs.forEach((u, k) => { truth[k][0] += u.velocity[0]; truth[k][1] += u.velocity[1]; });
      if (step !== killAfter) continue;
      const before = await (await request(server.url, 'GET', `/v1/sessions/${id}`)).text();
      await killHard(server);
      server = await startServer(['--session-store', store]);
      assert.equal(await stepText(server.url, id, body), text, 'the resend after the restart gets the bytes it got');
      assert.equal(await (await request(server.url, 'GET', `/v1/sessions/${id}`)).text(), before,
        `the rebuilt session is the one that answered (killed after step ${killAfter})`);
    }
    assert.ok(cut > 0, 'the deadline cut no step');
    await server.stop();
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('a stored session idle past --session-ttl is removed at the restart', async () => {
  const dir = mkdtempSync(path.join(os.tmpdir(), 'ecaso-restart-'));
  try {
    const store = path.join(dir, 'sessions.db');
    const args = ['--session-store', store, '--session-ttl', '2'];
    let server = await startServer(args);
    const id = await createSession(server.url, metresFleet.session);
    await stepText(server.url, id, { step: 0, fixes: Object.entries(metresFleet.starts).slice(0, 4).map(([uav, p]) => ({ id: uav, position: p })) });
    await killHard(server);
    await new Promise((r) => setTimeout(r, 2300));
    server = await startServer(args);
    assert.equal((await request(server.url, 'GET', `/v1/sessions/${id}`)).status, 404);
    await server.stop();
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('a second server on a store in use exits 1 naming it', async () => {
  const dir = mkdtempSync(path.join(os.tmpdir(), 'ecaso-restart-'));
  try {
    const store = path.join(dir, 'sessions.db');
    const first = await startServer(['--session-store', store]);
    const second = spawn(requiredEnv('ECASO_BINARY'), ['serve', '--port', '0', '--session-store', store], { stdio: ['ignore', 'ignore', 'pipe'] });
    let stderr = '';
    second.stderr.on('data', (chunk) => { stderr += chunk; });
    const code = await new Promise((done) => second.once('exit', (c) => done(c)));
    assert.equal(code, 1, stderr);
    assert.match(stderr, /session store .*sessions\.db is in use by another process/);
    assert.ok(existsSync(store));
    await first.stop();
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
