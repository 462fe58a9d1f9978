// Geodetic scenarios: [lon, lat] in, [lon, lat] out, GeoJSON results checked against the GeoJSON
// schema (geojson-schema, RFC 7946), and every frame error with its field.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';

import Ajv from 'ajv';

import { checkResponse, loadSpec, post, readExample } from './helpers.mjs';

const require = createRequire(import.meta.url);
const featureCollection = JSON.parse(readFileSync(require.resolve('geojson-schema/FeatureCollection.json'), 'utf8'));
const validateGeoJson = new Ajv({ allErrors: true, strict: false }).compile(featureCollection);

const example = JSON.parse(readExample('geodetic-8uav.json'));
const origin = example.frame.origin;
// Small offsets from the origin in degrees: about 100 m east and west at this latitude.
const east = [origin[0] + 0.00133, origin[1]];
const west = [origin[0] - 0.00133, origin[1]];
const pair = (extra = {}) => JSON.stringify({
  name: 'geo-pair',
  frame: { origin },
  planner: { method: 'linearized', step_time_limit: 30 },
  uavs: [{ id: 'A', start: west, target: east }, { id: 'B', start: east, target: west }],
  ...extra,
});

test('POST /v1/missions 200: a geodetic scenario comes back in [lon, lat]', async () => {
  const spec = await loadSpec();
  const result = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', readExample('geodetic-8uav.json')));
  assert.equal(result.status, 'completed');
  assert.equal(result.metrics.collisions, 0);
  assert.deepEqual(result.frame, example.frame);
  for (const [i, trajectory] of result.trajectories.entries()) {
    const [lon, lat] = trajectory.true[0];
    assert.ok(Math.abs(lon - example.uavs[i].start[0]) < 1e-9 && Math.abs(lat - example.uavs[i].start[1]) < 1e-9,
      `${trajectory.id} starts at its [lon, lat]`);
  }
  // The paper's square is 100 m a side: diagonals of 141 m, metres in the metrics.
  assert.ok(Math.abs(result.uavs[0].straight_distance - 141.42) < 0.05, String(result.uavs[0].straight_distance));
});

test('POST /v1/missions 200: Accept application/geo+json is a valid RFC 7946 FeatureCollection', async () => {
  const spec = await loadSpec();
  const response = await post('/v1/missions', readExample('geodetic-8uav.json'), { headers: { accept: 'application/geo+json' } });
  assert.equal(response.status, 200);
  assert.equal(response.headers.get('content-type'), 'application/geo+json');
  const geo = await checkResponse(spec, '/v1/missions', 'post', response);
  assert.ok(validateGeoJson(geo), JSON.stringify(validateGeoJson.errors));
  const lines = geo.features.filter((f) => f.geometry.type === 'LineString');
  assert.equal(lines.length, 8);
  assert.deepEqual(lines.map((f) => f.properties.id), example.uavs.map((u) => u.id));
  assert.ok(lines.every((f) => f.properties.arrived && f.properties.path_length > 0));
  assert.equal(geo.features.filter((f) => f.geometry.type === 'Point').length, geo.metrics.collisions);
});

test('POST /v1/missions: collisions are GeoJSON Points in [lon, lat]', async () => {
  // No avoidance: the pair meets head-on in the middle.
  const body = JSON.parse(pair());
  body.planner = { method: 'none' };
  const response = await post('/v1/missions', JSON.stringify(body), { headers: { accept: 'application/geo+json' } });
  const geo = await checkResponse(await loadSpec(), '/v1/missions', 'post', response);
  assert.ok(validateGeoJson(geo), JSON.stringify(validateGeoJson.errors));
  const points = geo.features.filter((f) => f.geometry.type === 'Point');
  assert.ok(points.length >= 1);
  assert.equal(points[0].properties.kind, 'collision');
  const [lon, lat] = points[0].geometry.coordinates;
  assert.ok(Math.abs(lon - origin[0]) < 1e-4 && Math.abs(lat - origin[1]) < 1e-4, `${lon}, ${lat}`);
});

test('POST /v1/missions 406: application/geo+json for a scenario without frame', async () => {
  const spec = await loadSpec();
  const response = await post('/v1/missions', readExample('two-uav-head-on.json'), { headers: { accept: 'application/geo+json' } });
  assert.equal(response.status, 406);
  const problem = await checkResponse(spec, '/v1/missions', 'post', response);
  assert.deepEqual(problem.errors.map((e) => e.path), ['Accept']);
  assert.match(problem.errors[0].message, /frame\.origin/);
});

test('POST /v1/missions 422: every frame error names its field', async () => {
  const spec = await loadSpec();
  const far = [origin[0], origin[1] + 1.5];  // about 167 km north
  const cases = [
    ['origin lon out of range', pair({ frame: { origin: [181, 47] } }), ['frame.origin']],
    ['origin lat out of range', pair({ frame: { origin: [8, -91] } }), ['frame.origin']],
    ['origin not a pair', pair({ frame: { origin: [8] } }), ['frame.origin']],
    ['origin missing', pair({ frame: {} }), ['frame.origin']],
    ['unknown frame key', pair({ frame: { origin, altitude: 400 } }), ['frame.altitude']],
    ['frame not an object', pair({ frame: 'wgs84' }), ['frame']],
    ['start lat out of range', pair({ uavs: [{ id: 'A', start: [8.5, 95], target: east }] }), ['uavs[0].start']],
    ['target beyond 100 km', pair({ uavs: [{ id: 'A', start: west, target: far }] }), ['uavs[0].target']],
    ['area corner out of range', pair({ area: { min: [-200, 47], max: east } }), ['area.min']],
  ];
  for (const [name, body, paths] of cases) {
    const response = await post('/v1/missions', body);
    assert.equal(response.status, 422, name);
    const problem = await checkResponse(spec, '/v1/missions', 'post', response);
    assert.deepEqual(problem.errors.map((e) => e.path), paths, `${name}: ${JSON.stringify(problem.errors)}`);
  }
});
