// Airspace in the JSON contract: obstacles, waypoints and on_arrival in local metres, GeoJSON and
// ED-269 zones in a geodetic scenario, the result fields they bring, the GeoJSON result's zones
// (checked against the GeoJSON schema, RFC 7946), and every reader error by its path. Avoidance
// itself is the planners'; these check structure and validation.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';

import Ajv from 'ajv';

import { baseUrl, checkResponse, loadSpec, post } from './helpers.mjs';

const require = createRequire(import.meta.url);
const featureCollection = JSON.parse(readFileSync(require.resolve('geojson-schema/FeatureCollection.json'), 'utf8'));
const validateGeoJson = new Ajv({ allErrors: true, strict: false }).compile(featureCollection);

const geo = { headers: { accept: 'application/geo+json' } };

// Local metres: a building with a courtyard north of the path, a mast south of it, a waypoint
// between them, and a UAV that hovers at its target.
const local = () => ({
  name: 'airspace-local',
  max_steps: 200,
  obstacle_epsilon: 0.001,
  obstacles: [
    { name: 'B1', polygon: [[0, 20], [20, 20], [20, 40], [0, 40], [0, 20]], holes: [[[5, 25], [8, 25], [8, 28], [5, 28]]], buffer: 2 },
    { name: 'mast', circle: { center: [50, -20], radius: 4 }, buffer: 1, lower: 0, upper: 60 },
  ],
  uavs: [
    { id: 'u0', start: [-10, 0], target: [80, 0], waypoints: [{ position: [30, 5], tolerance: 2 }, { position: [60, 0] }], on_arrival: 'hover' },
    { id: 'u1', start: [80, 8], target: [-10, 8] },
  ],
});

// Zurich; offsets in degrees: 1e-5 lat is 1.11 m, 1e-5 lon 0.75 m here.
const origin = [8.5417, 47.3769];
const at = (dlon, dlat) => [origin[0] + dlon, origin[1] + dlat];
const square = (dlon, dlat, half) => [[at(dlon - half, dlat - half), at(dlon + half, dlat - half), at(dlon + half, dlat + half),
  at(dlon - half, dlat + half), at(dlon - half, dlat - half)]];
const geodetic = (zones, extra = {}) => ({
  name: 'airspace-geodetic',
  max_steps: 200,
  frame: { origin },
  uavs: [{ id: 'A', start: at(-0.0013, 0), target: at(0.0013, 0) }, { id: 'B', start: at(0.0013, 0.0001), target: at(-0.0013, 0.0001) }],
  zones,
  ...extra,
});
const geoJsonZones = () => ({
  type: 'FeatureCollection',
  features: [
    { type: 'Feature', properties: { name: 'school', buffer: 3 }, geometry: { type: 'Polygon', coordinates: [...square(0, 0.0005, 0.0002), ...[square(0, 0.0005, 0.00005)[0].reverse()]] } },
    { type: 'Feature', properties: { name: 'park' },
      geometry: { type: 'MultiPolygon', coordinates: [square(-0.0005, 0.001, 0.0001), square(0.0005, 0.001, 0.0001)] } },
    { type: 'Feature', properties: { radius: 20 }, geometry: { type: 'Point', coordinates: at(0, -0.0006) } },
  ],
});
const ed269Zones = () => ({
  title: 'test zones',
  features: [
    { identifier: 'CTR-1', name: 'tower', country: 'CHE', restriction: 'PROHIBITED',
      geometry: [{ uomDimensions: 'FT', lowerLimit: 0, upperLimit: 400, lowerVerticalReference: 'AGL', upperVerticalReference: 'AGL',
        horizontalProjection: { type: 'Polygon', coordinates: square(0, 0.0006, 0.0002) } }] },
    { identifier: 'R-12',
      geometry: [{ uomDimensions: 'M', lowerLimit: 0, upperLimit: 120, horizontalProjection: { type: 'Circle', center: at(0, -0.0006), radius: 25 } }] },
  ],
});

function assertAirspaceFields(result, uavs) {
  assert.equal(typeof result.metrics.incursions, 'number');
  assert.ok('min_obstacle_clearance' in result.metrics && 'route_distance' in result.metrics, JSON.stringify(result.metrics));
  assert.ok(Array.isArray(result.incursion_events));
  assert.equal(result.incursion_events.length, Math.min(result.metrics.incursions, 1000));
  assert.deepEqual(result.uavs.map((u) => u.id), uavs);
  for (const u of result.uavs) {
    assert.ok('route_distance' in u, u.id);
    assert.ok(Number.isInteger(u.waypoints_passed) && u.waypoints_passed >= 0, u.id);
  }
}

test('POST /v1/missions 200: obstacles with a hole, a circle, waypoints and hover', async () => {
  const spec = await loadSpec();
  const result = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', JSON.stringify(local())));
  assertAirspaceFields(result, ['u0', 'u1']);
  assert.ok(result.uavs[0].waypoints_passed <= 2);
  for (const e of result.incursion_events) {
    assert.ok(['B1', 'mast'].includes(e.obstacle) && ['u0', 'u1'].includes(e.uav), JSON.stringify(e));
    assert.ok(e.clearance < 0);
  }
});

test('POST /v1/missions 200: waypoints alone bring the airspace fields; none at all keeps the old result', async () => {
  const spec = await loadSpec();
  const body = local();
  delete body.obstacles;
  delete body.obstacle_epsilon;
  const routed = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', JSON.stringify(body)));
  assertAirspaceFields(routed, ['u0', 'u1']);
  for (const u of body.uavs) { delete u.waypoints; delete u.on_arrival; }
  const plain = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', JSON.stringify(body)));
  assert.ok(!('incursions' in plain.metrics) && !('route_distance' in plain.metrics));
  assert.ok(!('incursion_events' in plain));
  assert.ok(plain.uavs.every((u) => !('route_distance' in u) && !('waypoints_passed' in u)));
});

function obstacleFeatures(collection) {
  return collection.features.filter((f) => f.properties.kind === 'obstacle');
}

function assertClosedRings(feature) {
  assert.equal(feature.geometry.type, 'Polygon');
  for (const ring of feature.geometry.coordinates) {
    assert.ok(ring.length >= 4, feature.properties.name);
    assert.deepEqual(ring[0], ring[ring.length - 1], `${feature.properties.name}: a closed ring`);
  }
}

test('POST /v1/missions 200: GeoJSON zones come back as named Polygons in [lon, lat]', async () => {
  const spec = await loadSpec();
  const body = JSON.stringify(geodetic(geoJsonZones(), { obstacles: [{ name: 'kiosk', circle: { center: at(-0.0008, -0.0004), radius: 3 } }] }));
  const collection = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', body, geo));
  assert.ok(validateGeoJson(collection), JSON.stringify(validateGeoJson.errors));
  const zones = obstacleFeatures(collection);
  // The scenario's own obstacles first, then the zones in document order; a MultiPolygon gives one per polygon.
  assert.deepEqual(zones.map((f) => f.properties.name), ['kiosk', 'school', 'park#1', 'park#2', 'zone-2']);
  zones.forEach(assertClosedRings);
  assert.equal(zones[1].geometry.coordinates.length, 2, 'the school keeps its hole');
  assert.equal(zones[1].properties.buffer, 3);
  // A circle is a 64-gon: 65 positions with the closing one, each about its radius from the centre.
  const point = zones[4];
  assert.equal(point.properties.shape, 'circle');
  assert.equal(point.geometry.coordinates[0].length, 65);
  const [clon, clat] = at(0, -0.0006);
  const metresPerDegLat = 111_195, metresPerDegLon = 111_195 * Math.cos(origin[1] * Math.PI / 180);
  for (const [lon, lat] of point.geometry.coordinates[0]) {
    const r = Math.hypot((lon - clon) * metresPerDegLon, (lat - clat) * metresPerDegLat);
    assert.ok(Math.abs(r - 20) < 0.2, `vertex ${r} m from the centre`);
  }
  // The school's outer ring comes back where it went in (to 1e-9 degrees, 0.1 mm).
  const sent = square(0, 0.0005, 0.0002)[0];
  const ring = zones[1].geometry.coordinates[0];
  for (const p of sent) assert.ok(ring.some((q) => Math.abs(q[0] - p[0]) < 1e-9 && Math.abs(q[1] - p[1]) < 1e-9), JSON.stringify(p));
  assert.equal(collection.features.filter((f) => f.properties.kind === 'incursion').length, Math.min(collection.metrics.incursions, 1000));
  // The JSON result of the same mission has the airspace fields.
  const result = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', body));
  assertAirspaceFields(result, ['A', 'B']);
  for (const e of result.incursion_events) assert.ok(Math.abs(e.position[0] - origin[0]) < 0.01, 'incursions in [lon, lat]');
});

test('POST /v1/missions 200: ED-269 zones, limits in metres, names from name or identifier', async () => {
  const spec = await loadSpec();
  const collection = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', JSON.stringify(geodetic(ed269Zones())), geo));
  assert.ok(validateGeoJson(collection), JSON.stringify(validateGeoJson.errors));
  const zones = obstacleFeatures(collection);
  assert.deepEqual(zones.map((f) => f.properties.name), ['tower', 'R-12']);
  zones.forEach(assertClosedRings);
  assert.equal(zones[0].properties.shape, 'polygon');
  assert.ok(Math.abs(zones[0].properties.upper - 400 * 0.3048) < 1e-9, String(zones[0].properties.upper));
  assert.equal(zones[0].properties.lower, 0);
  assert.equal(zones[1].properties.shape, 'circle');
  assert.equal(zones[1].properties.radius, 25);
  assert.equal(zones[1].properties.upper, 120);
});

test('POST /v1/missions 422: every airspace reader error names its path', async () => {
  const spec = await loadSpec();
  const withObstacles = (obstacles) => JSON.stringify({ ...local(), obstacles });
  const withUav = (change) => { const body = local(); Object.assign(body.uavs[0], change); return JSON.stringify(body); };
  const withZones = (zones) => JSON.stringify(geodetic(zones));
  const zone = (geometry, properties = {}) => ({ type: 'FeatureCollection', features: [{ type: 'Feature', properties, geometry }] });
  const ed269 = (geometry) => ({ features: [{ identifier: 'Z', geometry: [geometry] }] });
  const cases = [
    ['a polygon vertex not a pair', withObstacles([{ name: 'B', polygon: [[0, 20], [20, 20], [20], [0, 40]] }]), ['obstacles[0].polygon[2]']],
    ['a hole vertex not a pair', withObstacles([{ name: 'B', polygon: [[0, 20], [20, 20], [20, 40]], holes: [[[5, 25], 'x', [8, 28]]] }]),
      ['obstacles[0].holes[0][1]']],
    ['polygon not an array', withObstacles([{ name: 'B', polygon: { x: 1 } }]), ['obstacles[0].polygon']],
    ['both polygon and circle', withObstacles([{ name: 'B', polygon: [[0, 20], [20, 20], [20, 40]], circle: { center: [0, 0], radius: 1 } }]),
      ['obstacles[0]']],
    ['neither polygon nor circle', withObstacles([{ name: 'B', buffer: 1 }]), ['obstacles[0]']],
    ['a circle without radius', withObstacles([{ name: 'm', circle: { center: [50, -20] } }]), ['obstacles[0].circle.radius']],
    ['a radius not a number', withObstacles([{ name: 'm', circle: { center: [50, -20], radius: '4' } }]), ['obstacles[0].circle.radius']],
    ['an obstacle without name', withObstacles([{ circle: { center: [50, -20], radius: 4 } }]), ['obstacles[0].name']],
    ['an unknown obstacle key', withObstacles([{ name: 'm', circle: { center: [50, -20], radius: 4 }, height: 3 }]), ['obstacles[0].height']],
    ['obstacles not an array', withObstacles({ name: 'm' }), ['obstacles']],
    ['obstacle_epsilon not a number', JSON.stringify({ ...local(), obstacle_epsilon: 'low' }), ['obstacle_epsilon']],
    ['a waypoint without position', withUav({ waypoints: [{ tolerance: 2 }] }), ['uavs[0].waypoints[0].position']],
    ['an unknown on_arrival', withUav({ on_arrival: 'land' }), ['uavs[0].on_arrival']],
    ['zones without frame', JSON.stringify({ ...local(), zones: geoJsonZones() }), ['zones']],
    ['an unknown geometry type', withZones(zone({ type: 'LineString', coordinates: [at(0, 0.001), at(0.001, 0.001)] })),
      ['zones.features[0].geometry.type']],
    ['a Point without radius', withZones(zone({ type: 'Point', coordinates: at(0, 0.001) }, { name: 'p' })),
      ['zones.features[0].properties.radius']],
    ['a GeoJSON ring position out of range', withZones(zone({ type: 'Polygon', coordinates: [[at(0, 0.001), at(0.001, 0.001), [200, 47], at(0, 0.001)]] })),
      ['zones.features[0].geometry.coordinates[0][2]']],
    ['a MultiPolygon hole position not a pair', withZones(zone({ type: 'MultiPolygon', coordinates: [square(0, 0.001, 0.0002), [square(0, 0.002, 0.0002)[0], [at(0, 0.002), 'x', at(0.00001, 0.002)]]] })),
      ['zones.features[0].geometry.coordinates[1][1][1]']],
    ['a feature without geometry', withZones({ type: 'FeatureCollection', features: [{ type: 'Feature', properties: {}, geometry: null }] }),
      ['zones.features[0].geometry']],
    ['not a FeatureCollection', withZones({ type: 'Feature', features: [] }), ['zones.type']],
    ['ED-269 uomDimensions not M or FT', withZones(ed269({ uomDimensions: 'KM', horizontalProjection: { type: 'Circle', center: at(0, 0.001), radius: 5 } })),
      ['zones.features[0].geometry[0].uomDimensions']],
    ['ED-269 projection of unknown type', withZones(ed269({ horizontalProjection: { type: 'Ellipse' } })),
      ['zones.features[0].geometry[0].horizontalProjection.type']],
    ['ED-269 circle without radius', withZones(ed269({ horizontalProjection: { type: 'Circle', center: at(0, 0.001) } })),
      ['zones.features[0].geometry[0].horizontalProjection.radius']],
    ['ED-269 geometry not an array', withZones({ features: [{ identifier: 'Z', geometry: { type: 'Polygon' } }] }), ['zones.features[0].geometry']],
  ];
  for (const [name, body, paths] of cases) {
    const response = await post('/v1/missions', body);
    assert.equal(response.status, 422, name);
    const problem = await checkResponse(spec, '/v1/missions', 'post', response);
    assert.deepEqual(problem.errors.map((e) => e.path), paths, `${name}: ${JSON.stringify(problem.errors)}`);
    for (const e of problem.errors) assert.ok(e.message.startsWith(e.path), `${name}: ${e.message}`);
  }
});

// Live sessions: obstacles at create, PATCH adds and removes them, and the answers' route fields.
function call(method, urlPath, body) {
  return fetch(baseUrl() + urlPath, {
    method,
    headers: body === undefined ? {} : { 'content-type': 'application/json' },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
}

const sessionBody = () => ({
  planner: { method: 'qp' },
  obstacles: [{ name: 'B1', polygon: [[20, 10], [40, 10], [40, 30], [20, 30]], buffer: 1 }, { name: 'mast', circle: { center: [30, -15], radius: 3 } }],
  uavs: [{ id: 'A', target: [60, 0], waypoints: [{ position: [30, 2], tolerance: 2 }], on_arrival: 'hover' }, { id: 'B', target: [0, 0] }],
});

test('a session with obstacles: create, step, PATCH obstacles add and remove, and its 422s', async () => {
  const spec = await loadSpec();
  const created = await call('POST', '/v1/sessions', sessionBody());
  const state = await checkResponse(spec, '/v1/sessions', 'post', created);
  assert.equal(created.status, 201, JSON.stringify(state));
  assert.deepEqual(state.obstacles.map((o) => o.name), ['B1', 'mast']);
  assert.deepEqual(state.uavs[0].waypoints, [{ position: [30, 2], tolerance: 2 }]);
  assert.equal(state.uavs[0].on_arrival, 'hover');
  const at = `/v1/sessions/${state.id}`;
  try {
    const step = await call('POST', `${at}/steps`, { step: 0, fixes: [{ id: 'A', position: [0, 0] }, { id: 'B', position: [60, 0] }] });
    const answer = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post', step);
    assert.equal(step.status, 200);
    for (const u of answer.uavs) {
      assert.ok(Number.isInteger(u.next_waypoint) && u.next_waypoint >= 0, JSON.stringify(u));
      assert.equal(typeof u.escaping, 'boolean');
      assert.equal(typeof u.unreachable, 'boolean');
    }

    const patched = await call('PATCH', at, { obstacles: { add: [{ name: 'TFR', circle: { center: [10, 40], radius: 5 }, buffer: 2 }], remove: ['mast'] } });
    const after = await checkResponse(spec, '/v1/sessions/{id}', 'patch', patched);
    assert.equal(patched.status, 200, JSON.stringify(after));
    assert.deepEqual(after.obstacles.map((o) => o.name), ['B1', 'TFR']);
    assert.deepEqual(after.obstacles[1], { name: 'TFR', circle: { center: [10, 40], radius: 5 }, buffer: 2 });

    const cases = [
      ['remove an unknown name', { obstacles: { remove: ['mast'] } }, ['obstacles.remove[0]']],
      ['remove a name twice', { obstacles: { remove: ['TFR', 'TFR'] } }, ['obstacles.remove[1]']],
      ['add a circle without radius', { obstacles: { add: [{ name: 'X', circle: { center: [0, 50] } }] } }, ['obstacles.add[0].circle.radius']],
      ['add a bad ring vertex', { obstacles: { add: [{ name: 'X', polygon: [[0, 50], [5, 50], [5]] }] } }, ['obstacles.add[0].polygon[2]']],
      ['an unknown obstacles key', { obstacles: { replace: [] } }, ['obstacles.replace']],
      ['add not an array', { obstacles: { add: { name: 'X' } } }, ['obstacles.add']],
    ];
    for (const [name, body, paths] of cases) {
      const response = await call('PATCH', at, body);
      assert.equal(response.status, 422, name);
      const problem = await checkResponse(spec, '/v1/sessions/{id}', 'patch', response);
      assert.deepEqual(problem.errors.map((e) => e.path), paths, `${name}: ${JSON.stringify(problem.errors)}`);
    }
    // A refused patch changed nothing.
    const unchanged = await checkResponse(spec, '/v1/sessions/{id}', 'get', await call('GET', at));
    assert.deepEqual(unchanged.obstacles.map((o) => o.name), ['B1', 'TFR']);
  } finally {
    await call('DELETE', at);
  }
});

test('sessions: no airspace, no route fields; zones and bad obstacles are 422s naming the field', async () => {
  const spec = await loadSpec();
  const plain = sessionBody();
  delete plain.obstacles;
  for (const u of plain.uavs) { delete u.waypoints; delete u.on_arrival; }
  const created = await call('POST', '/v1/sessions', plain);
  const state = await checkResponse(spec, '/v1/sessions', 'post', created);
  assert.ok(!('obstacles' in state));
  try {
    const step = await call('POST', `/v1/sessions/${state.id}/steps`, { step: 0, fixes: [{ id: 'A', position: [0, 0] }, { id: 'B', position: [60, 0] }] });
    const answer = await checkResponse(spec, '/v1/sessions/{id}/steps', 'post', step);
    assert.ok(answer.uavs.every((u) => !('next_waypoint' in u) && !('escaping' in u)));
  } finally {
    await call('DELETE', `/v1/sessions/${state.id}`);
  }
  const cases = [
    ['zones without frame', { ...sessionBody(), zones: geoJsonZones() }, ['zones']],
    ['a bad obstacle ring', { ...sessionBody(), obstacles: [{ name: 'B', polygon: [[0, 0], 'x', [1, 1]] }] }, ['obstacles[0].polygon[1]']],
    ['a bad waypoint', { ...sessionBody(), uavs: [{ id: 'A', target: [1, 1], waypoints: [{ position: [1] }] }] }, ['uavs[0].waypoints[0].position']],
  ];
  for (const [name, body, paths] of cases) {
    const response = await call('POST', '/v1/sessions', body);
    assert.equal(response.status, 422, name);
    const problem = await checkResponse(spec, '/v1/sessions', 'post', response);
    assert.deepEqual(problem.errors.map((e) => e.path), paths, `${name}: ${JSON.stringify(problem.errors)}`);
  }
});
