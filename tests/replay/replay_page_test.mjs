// The replay page in headless Chromium: it loads offline with no console error and no network
// request, plays, pauses, follows the slider, shows a UAV on hover, and two times look different.
//   node tests/replay/replay_page_test.mjs PATH/TO/ecaso SCENARIO.json
// Chromium is /usr/bin/chromium (scripts/install-deps); without it the test fails.
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';

const [binary, scenario] = process.argv.slice(2);
assert.ok(binary && scenario, 'usage: replay_page_test.mjs ECASO SCENARIO');
const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'ecaso-replay-'));
const page_path = path.join(dir, 'replay.html');
execFileSync(binary, ['run', scenario, '-o', path.join(dir, 'result.json'), '--html', page_path], { stdio: 'pipe' });

const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
         '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
try {
  const page = await browser.newPage({ viewport: { width: 1000, height: 900 } });
  const errors = [];
  const requests = [];
  page.on('console', (message) => { if (message.type() === 'error') errors.push(message.text()); });
  page.on('pageerror', (error) => errors.push(String(error)));
  page.on('request', (request) => { if (!request.url().startsWith('file:')) requests.push(request.url()); });
  await page.goto('file://' + page_path);
  await page.waitForFunction(() => window.ecasoReplay !== undefined);
  const steps = await page.evaluate(() => window.ecasoReplay.steps);
  assert.ok(steps > 10, `the mission has ${steps} steps`);

  // Play, then pause: the step moves while playing and stays once paused.
  await page.click('#play');
  await page.waitForFunction(() => window.ecasoReplay.step() >= 3, null, { timeout: 15000 });
  await page.click('#play');
  const paused = await page.evaluate(() => window.ecasoReplay.step());
  await page.waitForTimeout(400);
  assert.equal(await page.evaluate(() => window.ecasoReplay.step()), paused, 'paused, the step stays');

  const setSlider = (value) => page.$eval('#slider', (element, v) => {
    element.value = String(v);
    element.dispatchEvent(new Event('input'));
  }, value);
  // Distinct colours in the canvas: a blank one has one or two.
  const colours = () => page.evaluate(() => {
    const canvas = document.getElementById('view');
    const pixels = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
    const seen = new Set();
    for (let i = 0; i < pixels.length; i += 4 * 7) seen.add((pixels[i] << 16) | (pixels[i + 1] << 8) | pixels[i + 2]);
    return seen.size;
  });
  await setSlider(0);
  assert.equal(await page.evaluate(() => window.ecasoReplay.step()), 0);
  const early = await page.locator('#view').screenshot();
  assert.ok(await colours() > 5, 'the first frame is not blank');
  const middle = Math.floor(steps / 2);
  await setSlider(middle);
  assert.equal(await page.evaluate(() => window.ecasoReplay.step()), middle, 'the slider sets the step');
  const later = await page.locator('#view').screenshot();
  assert.ok(await colours() > 5, 'the middle frame is not blank');
  assert.ok(!early.equals(later), 'two times give different pictures');

  // Hover over the first UAV: the tip names it.
  const [x, y, id] = await page.evaluate(() => window.ecasoReplay.pixelOf(0));
  const box = await page.locator('#view').boundingBox();
  await page.mouse.move(box.x + x, box.y + y);
  await page.waitForSelector('#tip', { state: 'visible', timeout: 5000 });
  const tip = await page.textContent('#tip');
  assert.ok(tip.startsWith(id) && tip.includes('m/s') && tip.includes('estimate'), `tip: ${tip}`);

  assert.deepEqual(errors, [], 'no console error');
  assert.deepEqual(requests, [], 'no network request');
  console.log(`replay page: ${steps} steps, ${fs.statSync(page_path).size} bytes: ok`);
} finally {
  await browser.close();
  fs.rmSync(dir, { recursive: true, force: true });
}
