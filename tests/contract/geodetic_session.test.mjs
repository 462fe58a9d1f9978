// Live sessions over a real site: `frame` at create, every position in and out in [lon, lat],
// zones at create and by PATCH, and every error naming its field. Local metres come from a closed
// form (local_frame.mjs), never from the service.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { baseUrl, checkResponse, loadSpec } from './helpers.mjs';

import { enu, lonLat, origin } from './local_frame.mjs';

function call(method, urlPath, body) {
  return fetch(baseUrl() + urlPath, {
    method,
    headers: body === undefined ? {} : { 'content-type': 'application/json' },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
}
const dist = (p, q) => Math.hypot(p[0] - q[0], p[1] - q[1]);
const circleZone = (name, centre, radius) =>
  ({ type: 'Feature', properties: { name, radius }, geometry: { type: 'Point', coordinates: centre } });

test('a geodetic session: [lon, lat] in and out, a zone patched in front of the fleet, its 422s', async () => {
  const spec = await loadSpec();
  const roof = [[-40, -40], [-30, -40], [-30, -30], [-40, -30], [-40, -40]].map(lonLat);
  const create = {
    frame: { origin },
    planner: { method: 'qp' },
    obstacles: [{ name: 'mast', circle: { center: lonLat([40, -40]), radius: 3 } }],
    zones: { type: 'FeatureCollection', features: [{ type: 'Feature', properties: { name: 'roof' }, geometry: { type: 'Polygon', coordinates: [roof] } }] },
    uavs: [{ id: 'A', target: lonLat([80, 0]), sigma: 0.2, v_max: 4 }, { id: 'B', target: lonLat([0, 60]), sigma: 0.2, v_max: 4 }],
  };
  const created = await call('POST', '/v1/sessions', create);
  const state = await checkResponse(spec, '/v1/sessions', 'post', created);
  assert.equal(created.status, 201, JSON.stringify(state));
  const at = `/v1/sessions/${state.id}`;
  try {
    assert.deepEqual(state.frame, { origin });
    assert.deepEqual(state.zones, ['roof']);
    assert.deepEqual(state.obstacles.map((x) => x.name), ['mast', 'roof']);
    for (const [k, u] of state.uavs.entries()) assert.ok(dist(u.target, create.uavs[k].target) < 1e-10, JSON.stringify(u.target));
    assert.ok(dist(state.obstacles[1].polygon[2], roof[2]) < 1e-10);

    const truth = { A: [0, 0], B: [-40, 30] };
    const fixes = () => Object.entries(truth).map(([id, p]) => ({ id, position: lonLat(p) }));
    const wall = lonLat([30, 0]);
    let crane;
    let closest = Infinity;
    let arrived = false;
    for (let step = 0; step < 40; ++step) {
      if (step === 2) {
        crane = lonLat([truth.B[0] - 2, truth.B[1] - 1.5]);  // 2.5 m south-west of B
        const patched = await call('PATCH', at, { zones: { add: { type: 'FeatureCollection', features: [circleZone('wall', wall, 6), circleZone('crane', crane, 5)] } } });
        const after = await checkResponse(spec, '/v1/sessions/{id}', 'patch', patched);
        assert.equal(patched.status, 200, JSON.stringify(after));
        assert.deepEqual(after.zones, ['roof', 'wall', 'crane']);
        assert.ok(dist(after.obstacles[2].circle.center, wall) < 1e-10);
      }
      const sent = fixes();
      const response = await call('POST', `${at}/steps`, { step, fixes: sent });
      const answer = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post', response);
      assert.equal(response.status, 200, JSON.stringify(answer));
      for (const u of answer.uavs) {
        if (step === 0) {
          // The first fix initialises the filter: the estimate is the fix, in [lon, lat].
          assert.ok(dist(u.estimate, sent.find((x) => x.id === u.id).position) < 1e-10, JSON.stringify(u));
          // Nothing in the way: straight at the target, east-north m/s, at v_max.
          const target = enu(create.uavs.find((x) => x.id === u.id).target);
          const from = enu(sent.find((x) => x.id === u.id).position);
          const heading = Math.atan2(target[1] - from[1], target[0] - from[0]);
          assert.ok(Math.abs(Math.atan2(u.velocity[1], u.velocity[0]) - heading) < 1e-6, JSON.stringify(u));
          assert.ok(Math.abs(Math.hypot(...u.velocity) - 4) < 1e-6, JSON.stringify(u));
        }
        if (step === 2) {
          // B is caught inside the crane's disc: it escapes, outwards; A is outside every zone.
          assert.equal(u.escaping, u.id === 'B', JSON.stringify(u));
          if (u.id === 'B') {
            const c = enu(crane);
            const away = [truth.B[0] - c[0], truth.B[1] - c[1]];
            const along = (u.velocity[0] * away[0] + u.velocity[1] * away[1]) / Math.hypot(...away);
            assert.ok(along > 0.5 * Math.hypot(...u.velocity), JSON.stringify(u));
          }
        }
        if (u.id === 'A' && u.arrived) arrived = true;
        truth[u.id][0] += u.velocity[0];
        truth[u.id][1] += u.velocity[1];
      }
      if (step >= 2) closest = Math.min(closest, dist(truth.A, enu(wall)));
    }
    // A's straight path crossed the wall's centre; its body (0.5 m) kept out of the 6 m disc.
    assert.ok(closest > 6.5, `A came within ${closest} m of the wall's centre`);
    assert.ok(arrived, 'A arrived around the wall');
    assert.ok(dist(truth.B, enu(crane)) > 5.5, 'B left the crane');

    const step = (await (await call('GET', at)).json()).next_step;
    const cases = [
      ['PATCH', at, { zones: { remove: ['nothing'] } }, ['zones.remove[0]']],
      ['PATCH', at, { obstacles: { remove: ['wall'] } }, ['obstacles.remove[0]']],
      ['PATCH', at, { zones: { add: { type: 'FeatureCollection', features: [{ type: 'Feature', properties: { name: 'P' },
        geometry: { type: 'Polygon', coordinates: [[lonLat([0, 90]), lonLat([5, 90]), [2.35, 95]]] } }] } } },
      ['zones.add.features[0].geometry.coordinates[0][2]']],
      ['PATCH', at, { zones: { add: { type: 'FeatureCollection', features: [circleZone('roof', lonLat([0, -80]), 2)] } } },
        ['zones.add.features[0].properties.name']],
      ['PATCH', at, { zones: { add: { features: [{ name: 'ed', geometry: [{ horizontalProjection: { type: 'Circle', center: lonLat([0, -80]) } }] }] } } },
        ['zones.add.features[0].geometry[0].horizontalProjection.radius']],
      ['PATCH', at, { targets: [{ id: 'B', target: [2.35, 50.0] }] }, ['targets[0].target']],
      ['PATCH', at, { join: [{ id: 'C', target: [30, 40] }] }, ['join[0].target']],
      ['POST', `${at}/steps`, { step, fixes: [{ id: 'B', position: [200, 0] }] }, ['fixes[0].position']],
      ['POST', `${at}/steps`, { step, fixes: [{ id: 'B', position: [2.35, 47.9] }] }, ['fixes[0].position']],
    ];
    for (const [method, url, body, paths] of cases) {
      const response = await call(method, url, body);
      assert.equal(response.status, 422, JSON.stringify(body));
      const problem = await checkResponse(spec, url === at ? '/v1/sessions/{id}' : '/v1/sessions/{id}/steps', method.toLowerCase(), response);
      assert.deepEqual(problem.errors.map((e) => e.path), paths, `${JSON.stringify(body)}: ${JSON.stringify(problem.errors)}`);
    }
    const removed = await checkResponse(spec, '/v1/sessions/{id}', 'patch', await call('PATCH', at, { zones: { remove: ['wall'] } }));
    assert.deepEqual(removed.zones, ['roof', 'crane']);
  } finally {
    await call('DELETE', at);
  }
});

test('a geodetic session 422s at create: zones without a frame, positions out of range', async () => {
  const spec = await loadSpec();
  const zones = { type: 'FeatureCollection', features: [circleZone('z', lonLat([0, 20]), 3)] };
  const cases = [
    [{ zones, uavs: [{ id: 'A', target: [10, 0] }] }, ['zones']],
    [{ frame: { origin }, uavs: [{ id: 'A', target: [4.0, 48.85] }] }, ['uavs[0].target']],
    [{ frame: { origin }, uavs: [{ id: 'A', target: lonLat([10, 0]), waypoints: [{ position: [2.35, 91] }] }] }, ['uavs[0].waypoints[0].position']],
    [{ frame: { origin: [190, 0] }, uavs: [{ id: 'A', target: [10, 0] }] }, ['frame.origin']],
    [{ frame: { origin }, zones: { type: 'FeatureCollection', features: [circleZone('z', lonLat([10, 0]), 3)] },
      uavs: [{ id: 'A', target: lonLat([10, 0]) }] }, ['uavs[0].target']],
  ];
  for (const [body, paths] of cases) {
    const response = await call('POST', '/v1/sessions', body);
    assert.equal(response.status, 422, JSON.stringify(body));
    const problem = await checkResponse(spec, '/v1/sessions', 'post', response);
    assert.deepEqual(problem.errors.map((e) => e.path), paths, `${JSON.stringify(body)}: ${JSON.stringify(problem.errors)}`);
  }
  // A session in metres takes no zones by PATCH either.
  const created = await call('POST', '/v1/sessions', { uavs: [{ id: 'A', target: [10, 0] }] });
  const state = await checkResponse(spec, '/v1/sessions', 'post', created);
  try {
    assert.ok(!('frame' in state) && !('zones' in state));
    const response = await call('PATCH', `/v1/sessions/${state.id}`, { zones: { add: zones } });
    assert.equal(response.status, 422);
    const problem = await checkResponse(spec, '/v1/sessions/{id}', 'patch', response);
    assert.deepEqual(problem.errors.map((e) => e.path), ['zones']);
  } finally {
    await call('DELETE', `/v1/sessions/${state.id}`);
  }
});
