// Three-dimensional scenarios: 3 coordinates in and out, GeoJSON with altitude, and each 3D error
// with its field.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';

import Ajv from 'ajv';

import { baseUrl, checkResponse, loadSpec, post } from './helpers.mjs';

const require = createRequire(import.meta.url);
const featureCollection = JSON.parse(readFileSync(require.resolve('geojson-schema/FeatureCollection.json'), 'utf8'));
const validateGeoJson = new Ajv({ allErrors: true, strict: false }).compile(featureCollection);

const uav = (id, start, target, extra = {}) => ({ id, start, target, sigma: 0.5, ...extra });
const scenario = (extra = {}, uavs = [uav('A', [0, 0, 20], [40, 0, 30]), uav('B', [40, 10, 30], [0, 10, 20])]) =>
  JSON.stringify({ name: '3d', planner: { method: 'none' }, altitude: { min: 10, max: 60 }, uavs, ...extra });

function errorPaths(problem) {
  return problem.errors.map((e) => e.path);
}

test('POST /v1/missions 200: a 3D scenario flies under none with 3 coordinates out', async () => {
  const spec = await loadSpec();
  const exact = { sigma: 1e-9, sigma_vertical: 1e-9 };
  const body = scenario({}, [uav('A', [0, 0, 20], [40, 0, 35], { ...exact, v_max_vertical: 1.5 }), uav('B', [40, 10, 30], [0, 10, 20], exact)]);
  const result = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', body));
  assert.equal(result.status, 'completed');
  for (const trajectory of result.trajectories) {
    for (const key of ['true', 'gps', 'estimate', 'velocity']) assert.ok(trajectory[key].every((p) => p.length === 3), key);
  }
  assert.deepEqual(result.trajectories[0].true[0], [0, 0, 20]);
  // Straight at both limits: A climbs 15 m at 1.5 m/s (10 s, more than 40 m at 5 m/s); B's 40 m
  // at 5 m/s (8 s) outlast its 10 m descent at 2 m/s.
  assert.equal(result.uavs[0].arrival_time, 10);
  assert.equal(result.uavs[1].arrival_time, 8);
  assert.ok(Math.abs(result.uavs[0].straight_distance - Math.hypot(40, 15)) < 1e-9);
  assert.ok(result.metrics.estimation_rmse_vertical.gps > 0);
});

test('POST /v1/missions 200: qp flies a 3D head-on pair apart, within the floor and ceiling', async () => {
  const spec = await loadSpec();
  const body = scenario({ planner: { method: 'qp' } }, [uav('A', [0, 0, 30], [40, 0, 30]), uav('B', [40, 0.2, 30], [0, 0.2, 30])]);
  const result = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', body));
  assert.equal(result.status, 'completed');
  assert.equal(result.metrics.collisions, 0);
  const [a, b] = result.trajectories.map((t) => t.true);
  let least = Infinity;
  for (let k = 0; k < Math.min(a.length, b.length); ++k) least = Math.min(least, Math.hypot(a[k][0] - b[k][0], a[k][1] - b[k][1], a[k][2] - b[k][2]));
  assert.ok(least > 1.0, `least sampled 3D distance ${least} m, bodies 1 m`);
  for (const path of [a, b]) assert.ok(path.every((p) => p[2] >= 10 && p[2] <= 60), 'altitudes within [10, 60]');
});

test('POST /v1/missions 200: a geodetic 3D scenario passes its altitudes through, GeoJSON [lon, lat, alt]', async () => {
  const spec = await loadSpec();
  const origin = [8.54, 47.37];
  const body = JSON.stringify({
    frame: { origin }, planner: { method: 'none' }, altitude: { min: 400, max: 700 },
    uavs: [{ id: 'A', start: [8.54, 47.37, 512.5], target: [8.541, 47.3705, 600.25] }],
  });
  const result = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', body));
  assert.equal(result.trajectories[0].true[0][2], 512.5);
  const response = await post('/v1/missions', body, { headers: { accept: 'application/geo+json' } });
  const geo = await checkResponse(spec, '/v1/missions', 'post', response);
  assert.ok(validateGeoJson(geo), JSON.stringify(validateGeoJson.errors));
  const line = geo.features.find((f) => f.geometry.type === 'LineString');
  assert.ok(line.geometry.coordinates.every((p) => p.length === 3));
  assert.equal(line.geometry.coordinates[0][2], 512.5);
});

test('POST /v1/missions 422: each 3D problem names its field', async (t) => {
  const spec = await loadSpec();
  const cases = [
    ['a 2D target in a 3D scenario', scenario({}, [uav('A', [0, 0, 20], [40, 0, 30]), uav('B', [0, 5, 20], [40, 5, 30]),
      uav('C', [0, 10, 20], [40, 10, 30]), uav('D', [0, 15, 20], [40, 15])]), ['uavs[3].target']],
    ['a 3D waypoint in a 2D scenario', JSON.stringify({ uavs: [uav('A', [0, 0], [40, 0], { waypoints: [{ position: [20, 0, 5] }] })] }),
      ['uavs[0].waypoints[0].position']],
    ['dimensions 3 with a 2D start', JSON.stringify({ dimensions: 3, altitude: { min: 0, max: 50 }, planner: { method: 'none' },
      uavs: [uav('A', [0, 0], [40, 0, 30])] }), ['uavs[0].start']],
    ['dimensions 4', scenario({ dimensions: 4 }), ['dimensions']],
    ['no altitude band', JSON.stringify({ planner: { method: 'none' }, uavs: [uav('A', [0, 0, 20], [40, 0, 30])] }), ['altitude']],
    ['altitude max not above min', scenario({ altitude: { min: 30, max: 30 } }), ['altitude.max']],
    ['a start below the floor', scenario({}, [uav('A', [0, 0, 5], [40, 0, 30])]), ['uavs[0].start[2]']],
    ['a target above the ceiling', scenario({}, [uav('A', [0, 0, 20], [40, 0, 61])]), ['uavs[0].target[2]']],
    ['zero v_max_vertical', scenario({}, [uav('A', [0, 0, 20], [40, 0, 30], { v_max_vertical: 0 })]), ['uavs[0].v_max_vertical']],
    ['zero sigma_vertical', scenario({}, [uav('A', [0, 0, 20], [40, 0, 30], { sigma_vertical: 0 })]), ['uavs[0].sigma_vertical']],
    ['v_max_vertical in 2D', JSON.stringify({ uavs: [uav('A', [0, 0], [40, 0], { v_max_vertical: 1 })] }), ['uavs[0].v_max_vertical']],
    ['altitude in 2D', JSON.stringify({ altitude: { min: 0, max: 9 }, uavs: [uav('A', [0, 0], [40, 0])] }), ['altitude']],
    ['nlp in 3D', scenario({ planner: { method: 'nlp' } }), ['planner.method']],
    ['waypoints under qp in 3D', scenario({ planner: { method: 'qp' } }, [uav('A', [0, 0, 20], [40, 0, 30], { waypoints: [{ position: [20, 5, 25] }] }),
      uav('B', [40, 10, 30], [0, 10, 20])]), ['uavs[0].waypoints']],
    ['a mission budget in 3D', scenario({ risk: { mission: 0.01 } }), ['risk.mission']],
    ['filter uncertainty in 3D', scenario({ planner: { method: 'none', uncertainty: 'filter' } }), ['planner.uncertainty']],
    ['paper-q2 in 3D', scenario({ planner: { method: 'none', chance_formula: 'paper-q2' } }), ['planner.chance_formula']],
    ['fix monitor in 3D', scenario({ filter: { fix_monitor: true } }), ['filter.fix_monitor']],
    ['an intruder in 3D', scenario({}, [uav('A', [0, 0, 20], [40, 0, 30]), uav('B', [40, 10, 30], [0, 10, 20], { cooperative: false })]),
      ['uavs[1].cooperative']],
    ['a lost link in 3D', scenario({}, [uav('A', [0, 0, 20], [40, 0, 30]), uav('B', [40, 10, 30], [0, 10, 20], { lost_link: true })]),
      ['uavs[1].lost_link']],
    ['opposed flows in 3D', scenario({ planner: { method: 'none', rules: { opposed_flows: true } } }), ['planner.rules.opposed_flows']],
  ];
  for (const [name, body, paths] of cases) {
    await t.test(name, async () => {
      const response = await post('/v1/missions', body);
      assert.equal(response.status, 422, name);
      const problem = await checkResponse(spec, '/v1/missions', 'post', response);
      for (const expected of paths) assert.ok(errorPaths(problem).includes(expected), `${expected} not in ${JSON.stringify(problem.errors)}`);
    });
  }
});

test('POST /v1/sessions 201: a 3D scenario\'s UAVs, starts included, open a 3D session', async () => {
  const spec = await loadSpec();
  const body = JSON.stringify({ planner: { method: 'none' }, altitude: { min: 10, max: 60 }, uavs: [uav('A', [0, 0, 20], [40, 0, 30])] });
  const response = await post('/v1/sessions', body);
  const state = await checkResponse(spec, '/v1/sessions', 'post', response);
  assert.equal(response.status, 201, JSON.stringify(state));
  assert.equal(state.dimensions, 3);
  assert.deepEqual(state.uavs[0].target, [40, 0, 30]);
  assert.equal((await fetch(`${baseUrl()}/v1/sessions/${state.id}`, { method: 'DELETE' })).status, 204);
});
