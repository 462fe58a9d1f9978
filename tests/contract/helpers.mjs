// Shared by the contract tests: the dereferenced spec, schema validators, a live server.
//
// ECASO_BASE_URL is the server scripts/contract-test started; ECASO_BINARY lets a test start a
// server of its own (with a one-slot queue, say). Neither has a default: a missing one is a
// failure, never a silent skip.
import { spawn } from 'node:child_process';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import assert from 'node:assert/strict';

import SwaggerParser from '@apidevtools/swagger-parser';
import Ajv2020 from 'ajv/dist/2020.js';
import addFormats from 'ajv-formats';

export const repoRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
export const specPath = path.join(repoRoot, 'openapi', 'openapi.yaml');

export function requiredEnv(name) {
  const value = process.env[name];
  assert.ok(value, `${name} must be set (scripts/contract-test sets it)`);
  return value;
}

export const baseUrl = () => requiredEnv('ECASO_BASE_URL').replace(/\/$/, '');

export function readExample(name) {
  return readFileSync(path.join(repoRoot, 'examples', name), 'utf8');
}

let specPromise;
/** The spec with every $ref resolved; loaded once per test file. */
export function loadSpec() {
  specPromise ??= SwaggerParser.dereference(specPath);
  return specPromise;
}

export function newAjv() {
  // strict mode rejects unknown keywords and so catches typos in the spec's schemas.
  const ajv = new Ajv2020({ strict: true, allErrors: true, validateFormats: true });
  addFormats(ajv);
  // OpenAPI's own annotation keyword in Schema Objects; not part of JSON Schema 2020-12.
  ajv.addKeyword({ keyword: 'example' });
  return ajv;
}

const ajv = newAjv();
const compiled = new WeakMap();
export function validator(schema) {
  if (!compiled.has(schema)) compiled.set(schema, ajv.compile(schema));
  return compiled.get(schema);
}

export function assertValid(schema, value, what) {
  const validate = validator(schema);
  const ok = validate(value);
  assert.ok(ok, `${what} does not match its schema: ${ajv.errorsText(validate.errors)}\n${JSON.stringify(value).slice(0, 600)}`);
}

export function mediaType(contentType) {
  return (contentType ?? '').split(';')[0].trim().toLowerCase();
}

/**
 * Checks a live response against the spec's operation: the status is documented (or the
 * operation has a default), the content type is one the spec lists, and the body matches its schema.
 * Returns the parsed body (JSON), the text, or the bytes.
 */
export async function checkResponse(spec, apiPath, method, response, { allowDefault = false } = {}) {
  const operation = spec.paths[apiPath]?.[method.toLowerCase()];
  assert.ok(operation, `${method} ${apiPath} is not in the spec`);
  const status = String(response.status);
  const documented = operation.responses[status] ?? (allowDefault ? operation.responses.default : undefined);
  assert.ok(documented, `${method} ${apiPath} answered ${status}, which the spec does not document`);
  const type = mediaType(response.headers.get('content-type'));
  const content = documented.content ?? {};
  assert.ok(content[type], `${method} ${apiPath} ${status} sent ${type}; the spec lists ${Object.keys(content).join(', ')}`);
  for (const [name, header] of Object.entries(documented.headers ?? {})) {
    const value = response.headers.get(name);
    assert.ok(value !== null, `${method} ${apiPath} ${status} lacks the documented ${name} header`);
    const typed = header.schema?.type === 'integer' ? Number(value) : value;
    assertValid(header.schema, typed, `header ${name}`);
  }
  const bytes = Buffer.from(await response.arrayBuffer());
  let body;
  if (type === 'application/json' || type.endsWith('+json')) {
    body = JSON.parse(bytes.toString('utf8'));
  } else if (type === 'image/png') {
    assert.deepEqual([...bytes.subarray(0, 8)], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a], 'PNG signature');
    return bytes;
  } else {
    body = bytes.toString('utf8');
  }
  assertValid(content[type].schema, body, `${method} ${apiPath} ${status} body`);
  return body;
}

export async function post(urlPath, body, { contentType = 'application/json', headers = {} } = {}) {
  const allHeaders = { ...headers };
  if (contentType !== null) allHeaders['content-type'] = contentType;
  return fetch(baseUrl() + urlPath, { method: 'POST', body, headers: allHeaders });
}

/**
 * Starts `ecaso serve --port 0 ...args` and resolves once it prints its port. Without a
 * --session-store in args it keeps sessions in memory (`none`), so that servers started at once
 * never share the default store file.
 */
export function startServer(args = []) {
  const binary = requiredEnv('ECASO_BINARY');
  const store = args.includes('--session-store') ? [] : ['--session-store', 'none'];
  const child = spawn(binary, ['serve', '--port', '0', '--no-access-log', ...store, ...args], { stdio: ['ignore', 'ignore', 'pipe'] });
  let stderr = '';
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`server did not start: ${stderr}`)), 15000);
    child.stderr.on('data', (chunk) => {
      stderr += chunk;
      const match = /listening on http:\/\/([^\s:]+):(\d+)/.exec(stderr);
      if (match) {
        clearTimeout(timer);
        resolve({
          child,
          url: `http://${match[1]}:${match[2]}`,
          stop: () => new Promise((done) => {
            if (child.exitCode !== null) return done(child.exitCode);
            child.once('exit', (code, signal) => done(code ?? signal));
            child.kill('SIGTERM');
          }),
        });
      }
    });
    child.once('exit', (code) => reject(new Error(`server exited with ${code}: ${stderr}`)));
  });
}

export async function waitFor(predicate, { timeoutMs = 10000, intervalMs = 20 } = {}) {
  const deadline = Date.now() + timeoutMs;
  while (Date.now() < deadline) {
    if (await predicate()) return true;
    await new Promise((r) => setTimeout(r, intervalMs));
  }
  return false;
}
