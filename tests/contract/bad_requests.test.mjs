// At least thirty bad requests, each answered with its documented 4xx naming the bad field,
// and a server that is still healthy afterwards.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { baseUrl, checkResponse, loadSpec, post, readExample } from './helpers.mjs';

const uav = (id, start, target, extra = {}) => ({ id, start, target, radius: 0.5, sigma: 1.0, v_max: 5.0, ...extra });
const scenario = (extra = {}, uavs = [uav('A', [0, 0], [20, 0]), uav('B', [20, 0], [0, 0])]) =>
  JSON.stringify({ name: 'bad', planner: { method: 'linearized' }, uavs, ...extra });
const withUav = (fields) => scenario({}, [uav('A', [0, 0], [20, 0], fields)]);
const nested = (depth) => '['.repeat(depth) + ']'.repeat(depth);
const fleet = (count) => Array.from({ length: count }, (_, i) => uav(`U${i}`, [i * 3, 0], [i * 3, 50]));

// [name, path, body, status, expected error paths, options]
const missionCases = [
  ['malformed JSON', '{"uavs": [', 400, ['uavs[0]']],
  ['truncated mid-string', '{"name": "pap', 400, ['name']],
  ['truncated after a key', '{"epsilon":', 400, ['epsilon']],
  ['trailing garbage', '{"uavs": []} trailing', 400, ['']],
  ['empty body', '', 400, ['']],
  ['NaN literal', '{"epsilon": NaN, "uavs": []}', 400, ['epsilon']],
  ['Infinity literal', '{"tau": Infinity, "uavs": []}', 400, ['tau']],
  ['1e999 overflows a double', withUav({}).replace('"sigma":1', '"sigma":1e999'), 422, ['uavs[0].sigma']],
  ['-1e999 in a position', '{"uavs": [{"id": "A", "start": [-1e999, 0], "target": [1, 1]}]}', 422, ['uavs[0].start[0]']],
  ['epsilon as a string', scenario({ epsilon: '0.01' }), 422, ['epsilon']],
  ['uavs not an array', JSON.stringify({ uavs: { id: 'A' } }), 422, ['uavs']],
  ['epsilon 0', scenario({ epsilon: 0 }), 422, ['epsilon']],
  ['epsilon 1', scenario({ epsilon: 1 }), 422, ['epsilon']],
  ['zero sigma', withUav({ sigma: 0 }), 422, ['uavs[0].sigma']],
  ['negative sigma', withUav({ sigma: -1 }), 422, ['uavs[0].sigma']],
  ['zero radius', withUav({ radius: 0 }), 422, ['uavs[0].radius']],
  ['negative radius', withUav({ radius: -0.5 }), 422, ['uavs[0].radius']],
  ['zero v_max', withUav({ v_max: 0 }), 422, ['uavs[0].v_max']],
  ['negative tau', scenario({ tau: -1 }), 422, ['tau']],
  ['duplicate ids', scenario({}, [uav('A', [0, 0], [20, 0]), uav('A', [20, 0], [0, 0])]), 422, ['uavs[1].id']],
  ['empty uavs', scenario({}, []), 422, ['uavs']],
  ['missing uavs', JSON.stringify({ name: 'no fleet' }), 422, ['uavs']],
  ['unknown top-level key', scenario({ epsilom: 0.01 }), 422, ['epsilom']],
  ['unknown UAV key', withUav({ colour: 'red' }), 422, ['uavs[0].colour']],
  ['unknown planner key', scenario({ planner: { method: 'miqp', speed: 3 } }), 422, ['planner.speed']],
  ['unknown method', scenario({ planner: { method: 'magic' } }), 422, ['planner.method']],
  ['too many UAVs', scenario({}, fleet(257)), 422, ['uavs']],
  ['max_steps over the server limit', scenario({ max_steps: 20001 }), 422, ['max_steps']],
  ['node_limit over the service cap', scenario({ planner: { method: 'miqp', node_limit: 1001 } }), 422, ['planner.node_limit']],
  ['tree_iteration_limit over the service cap', scenario({ planner: { method: 'miqp', tree_iteration_limit: 10001 } }), 422, ['planner.tree_iteration_limit']],
  ['max_iterations over the service cap', scenario({ planner: { method: 'nlp', max_iterations: 3001 } }), 422, ['planner.max_iterations']],
  ['step_time_limit over the service cap', scenario({ planner: { method: 'nlp', step_time_limit: 1e9 } }), 422, ['planner.step_time_limit']],
  ['the default step_time_limit of 10 tau over the cap', scenario({ tau: 4 }), 422, ['planner.step_time_limit']],
  ['every budget over its cap at once', scenario({ planner: { method: 'miqp', node_limit: 1e6, tree_iteration_limit: 1e7, max_iterations: 1e5, step_time_limit: 60 } }), 422,
    ['planner.step_time_limit', 'planner.node_limit', 'planner.tree_iteration_limit', 'planner.max_iterations']],
  ['start equal to target', withUav({ target: [0, 0] }), 422, ['uavs[0].target']],
  ['a cooperative UAV without target', JSON.stringify({ uavs: [{ id: 'A', start: [0, 0] }] }), 422, ['uavs[0].target']],
  ['a non-cooperative UAV with neither target nor waypoints', scenario({}, [uav('A', [0, 0], [20, 0]), { id: 'X', start: [0, 10], cooperative: false }]), 422, ['uavs[1].target']],
  ['a lost link on a non-cooperative UAV', scenario({}, [uav('A', [0, 0], [20, 0]), uav('X', [0, 10], [20, 10], { cooperative: false, lost_link: true })]), 422, ['uavs[1].lost_link']],
  ['lost_link not a boolean', withUav({ lost_link: 1 }), 422, ['uavs[0].lost_link']],
  ['overlapping starts', scenario({}, [uav('A', [0, 0], [20, 0]), uav('B', [0.5, 0], [0, 20])]), 422, ['uavs[1].start']],
  ['start outside the area', scenario({ area: { min: [0, 0], max: [10, 10] } }, [uav('A', [-5, 0], [5, 5])]), 422, ['uavs[0].start']],
  ['a 3D start with a 2D target', withUav({ start: [0, 0, 0] }), 422, ['uavs[0].target']],
  ['a position with four coordinates', withUav({ start: [0, 0, 0, 0] }), 422, ['uavs[0].start']],
  ['missing id', JSON.stringify({ uavs: [{ start: [0, 0], target: [5, 5] }] }), 422, ['uavs[0].id']],
  ['two faces', scenario({ planner: { faces: 2 } }), 422, ['planner.faces']],
  ['unknown direction correction', scenario({ planner: { direction_correction: 'magic' } }), 422, ['planner.direction_correction']],
  ['a rule switch not a boolean', scenario({ planner: { rules: { young_filter: 'no' } } }), 422, ['planner.rules.young_filter']],
  ['an unknown rule', scenario({ planner: { rules: { swap_plan: false } } }), 422, ['planner.rules.swap_plan']],
  ['output.rules not a boolean', scenario({ output: { rules: 1 } }), 422, ['output.rules']],
  ['negative seed', scenario({ seed: -1 }), 422, ['seed']],
  ['no pre-flight fix', scenario({ filter: { preflight_fixes: 0 } }), 422, ['filter.preflight_fixes']],
  ['pre-flight fixes not a whole number', scenario({ filter: { preflight_fixes: 2.5 } }), 422, ['filter.preflight_fixes']],
  ['every problem at once', scenario({ epsilon: 2, tau: 0, bogus: true }, [uav('A', [0, 0], [0, 0], { sigma: -1 }), uav('A', [0, 0], [5, 5])]), 422,
    ['epsilon', 'tau', 'bogus', 'uavs[0].sigma', 'uavs[0].target', 'uavs[1].id', 'uavs[1].start']],
  ['a query parameter that is not one', readExample('two-uav-head-on.json'), 422, ['colour'], { query: '?colour=red' }],
  ['include other than image', readExample('two-uav-head-on.json'), 422, ['include'], { query: '?include=video' }],
  ['width over 4096', readExample('two-uav-head-on.json'), 422, ['width'], { query: '?width=5000' }],
  ['height not a number', readExample('two-uav-head-on.json'), 422, ['height'], { query: '?height=tall' }],
  ['background not light or dark', readExample('two-uav-head-on.json'), 422, ['background'], { query: '?background=pink' }],
  ['wrong content type', readExample('two-uav-head-on.json'), 415, ['Content-Type'], { contentType: 'text/plain' }],
  ['no content type', readExample('two-uav-head-on.json'), 415, ['Content-Type'], { contentType: null }],
  ['form-encoded body', 'uavs=1', 415, ['Content-Type'], { contentType: 'application/x-www-form-urlencoded' }],
  ['unacceptable Accept', readExample('two-uav-head-on.json'), 406, ['Accept'], { headers: { accept: 'text/plain' } }],
  ['body over 1 MiB', JSON.stringify({ name: 'x'.repeat(2 * 1024 * 1024), uavs: [] }), 413, ['']],
  // Hostile and degenerate input.
  ['100,000 nested arrays under planner.method', `{"planner": {"method": ${nested(100000)}}, "uavs": []}`, 422, ['planner.method']],
  ['100,000 nested arrays under planner.separation', `{"planner": {"separation": ${nested(100000)}}, "uavs": []}`, 422, ['planner.separation']],
  ['1e400 epsilon', scenario().replace('{', '{"epsilon": 1e400, '), 422, ['epsilon']],
  ['seed 2^64 is not wrapped to 0', scenario().replace('{', '{"seed": 18446744073709551616, '), 422, ['seed']],
  ['max_steps 2^63', scenario().replace('{', '{"max_steps": 9223372036854775808, '), 422, ['max_steps']],
  ['epsilon 1e-300 below its bound', scenario({ epsilon: 1e-300 }), 422, ['epsilon']],
  ['v_max 5e-324 cannot reach the target', withUav({ v_max: 5e-324 }), 422, ['uavs[0].target']],
  ['sigma 1e300 above its bound', withUav({ sigma: 1e300 }), 422, ['uavs[0].sigma']],
  ['target beyond max_steps at v_max', scenario({ max_steps: 3 }), 422, ['uavs[0].target', 'uavs[1].target']],
  ['256 UAVs x 20000 steps would answer gigabytes', scenario({ planner: { method: 'none' }, max_steps: 20000, output: { diagnostics: true } }, fleet(256)), 422,
    ['max_steps', 'uavs', 'output.trajectories', 'output.diagnostics']],
];

const safetyCases = [
  ['epsilon 0', { epsilon: 0, sigma: 1, d_th: 1 }, 422, ['epsilon']],
  ['epsilon 1', { epsilon: 1, sigma: 1, d_th: 1 }, 422, ['epsilon']],
  ['zero sigma', { epsilon: 0.01, sigma: 0, d_th: 1 }, 422, ['sigma']],
  ['negative second sigma', { epsilon: 0.01, sigma: [1, -1], d_th: 1 }, 422, ['sigma[1]']],
  ['one-element sigma', { epsilon: 0.01, sigma: [1], d_th: 1 }, 422, ['sigma']],
  ['sigma as a string', { epsilon: 0.01, sigma: '1', d_th: 1 }, 422, ['sigma']],
  ['missing d_th', { epsilon: 0.01, sigma: 1 }, 422, ['d_th']],
  ['negative d_th', { epsilon: 0.01, sigma: 1, d_th: -1 }, 422, ['d_th']],
  ['unknown key', { epsilon: 0.01, sigma: 1, d_th: 1, formula: 'q2' }, 422, ['formula']],
  ['not an object', [0.01, 1, 1], 422, ['']],
  ['everything wrong', { epsilon: -1, sigma: [0, 0], d_th: 0 }, 422, ['epsilon', 'sigma[0]', 'sigma[1]', 'd_th']],
];
// Raw bodies the JSON encoder cannot write: [name, body, status, paths].
const safetyRawCases = [
  ['100,000 nested arrays in sigma', `{"epsilon": 0.01, "sigma": ${nested(100000)}, "d_th": 1}`, 422, ['sigma']],
  ['100,000 nested arrays in epsilon', `{"epsilon": ${nested(100000)}, "sigma": 1, "d_th": 1}`, 422, ['epsilon']],
  ['1e400 d_th', '{"epsilon": 0.01, "sigma": 1, "d_th": 1e400}', 422, ['d_th']],
];

function errorPaths(problem) {
  return problem.errors.map((e) => e.path);
}

test(`${missionCases.length + safetyCases.length} bad requests each get their documented 4xx naming the field`, async (t) => {
  const spec = await loadSpec();
  assert.ok(missionCases.length + safetyCases.length >= 30);
  for (const [name, body, status, paths, options = {}] of missionCases) {
    await t.test(`POST /v1/missions: ${name}`, async () => {
      const response = await post(`/v1/missions${options.query ?? ''}`, body, options);
      assert.equal(response.status, status, name);
      const problem = await checkResponse(spec, '/v1/missions', 'post', response);
      assert.equal(problem.status, status);
      for (const expected of paths) {
        assert.ok(errorPaths(problem).includes(expected), `${name}: ${expected} not in ${JSON.stringify(problem.errors)}`);
      }
      for (const error of problem.errors) {
        assert.ok(error.message.length > 0);
        assert.doesNotMatch(error.message, /json\.exception|std::|what\(\)/, 'no internals in messages');
      }
    });
  }
  for (const [name, value, status, paths] of safetyCases) {
    await t.test(`POST /v1/safety-distance: ${name}`, async () => {
      const response = await post('/v1/safety-distance', JSON.stringify(value));
      assert.equal(response.status, status, name);
      const problem = await checkResponse(spec, '/v1/safety-distance', 'post', response);
      assert.deepEqual(errorPaths(problem).filter((p) => paths.includes(p)).sort(), [...paths].sort());
    });
  }
  for (const [name, body, status, paths] of safetyRawCases) {
    await t.test(`POST /v1/safety-distance: ${name}`, async () => {
      const response = await post('/v1/safety-distance', body);
      assert.equal(response.status, status, name);
      const problem = await checkResponse(spec, '/v1/safety-distance', 'post', response);
      assert.deepEqual(errorPaths(problem).filter((p) => paths.includes(p)).sort(), [...paths].sort());
      for (const error of problem.errors) assert.ok(error.message.length < 300, 'messages quote at most a short excerpt');
    });
  }
  await t.test('POST /v1/safety-distance: NaN is malformed JSON', async () => {
    const response = await post('/v1/safety-distance', '{"epsilon": NaN, "sigma": 1, "d_th": 1}');
    assert.equal(response.status, 400);
    const problem = await checkResponse(spec, '/v1/safety-distance', 'post', response);
    assert.deepEqual(errorPaths(problem), ['epsilon']);
  });
  await t.test('POST /v1/safety-distance: wrong content type', async () => {
    const response = await post('/v1/safety-distance', '{}', { contentType: 'text/csv' });
    assert.equal(response.status, 415);
    await checkResponse(spec, '/v1/safety-distance', 'post', response);
  });
  await t.test('POST /v1/safety-distance: body over 1 MiB', async () => {
    const response = await post('/v1/safety-distance', ' '.repeat(1024 * 1024 + 1));
    assert.equal(response.status, 413);
    await checkResponse(spec, '/v1/safety-distance', 'post', response);
  });
});

test('a tiny GPS sigma is valid: lambda tends to D_th, and such a mission flies', async () => {
  const spec = await loadSpec();
  for (const sigma of [1e-5, 1e-6, 1e-9]) {
    const response = await post('/v1/safety-distance', JSON.stringify({ epsilon: 0.01, sigma, d_th: 1 }));
    assert.equal(response.status, 200, `sigma ${sigma}`);
    const body = await checkResponse(spec, '/v1/safety-distance', 'post', response);
    const s = Math.SQRT2 * sigma;
    assert.ok(Math.abs(body.lambda - (1 + 2.3263478740408408 * s)) <= 1e-3 * s, `lambda ${body.lambda} for sigma ${sigma}`);
  }
  const mission = await post('/v1/missions', withUav({ sigma: 1e-6 }));
  assert.equal(mission.status, 200);
  assert.equal((await checkResponse(spec, '/v1/missions', 'post', mission)).status, 'completed');
});

test('the server is healthy after every bad request', async () => {
  const spec = await loadSpec();
  const health = await fetch(`${baseUrl()}/v1/health`);
  assert.equal((await checkResponse(spec, '/v1/health', 'get', health)).status, 'ok');
  const result = await checkResponse(spec, '/v1/missions', 'post', await post('/v1/missions', readExample('two-uav-head-on.json')));
  assert.equal(result.status, 'completed');
  const metrics = await (await fetch(`${baseUrl()}/metrics`)).text();
  assert.doesNotMatch(metrics, /status="500"/, 'no bad request produced a 500');
});
