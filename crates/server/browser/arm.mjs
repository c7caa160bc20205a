// Browser test of the dashboard on the 3-D arm world (`ferrobot serve --world bookshelf`) in a
// real headless Chromium with WebGL (SwiftShader: no GPU needed).
//
//   FERROBOT_URL=http://127.0.0.1:8080 FERROBOT_TOKEN=... node arm.mjs
//
// Environment:
//   FERROBOT_URL            server base URL (required)
//   FERROBOT_TOKEN          the server's bearer token (required)
//   CHROMIUM_PATH           browser binary (default /usr/bin/chromium)
//   FERROBOT_ARM_SCREENSHOT where the screenshot goes (default docs/dashboard-arm.png)
//
// It opens the dashboard and checks the 3-D view came up with every body of /api/v1/world's
// `scene3d` and drew them (pixels of the table's colour, not just the background); searches the
// library for "the book about robots that flock" and checks the hit that stands in this world
// (Swarm Intelligence, the red book) is marked and lit in the 3-D view; types "find the red book
// and move it to the shelf"; checks `motion` frames arrive while the arm moves, the red book's pose in them
// rises, the joint table follows, and the task succeeds; that the overhead and wrist cameras'
// images (320 × 240) load and refresh; orbits the view by dragging; toggles to
// the map and back; takes a screenshot. The page loads nothing from anywhere else. Any failure
// exits 1.

import { chromium } from 'playwright-core';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { jsonGetter, logger, step as timedStep } from './common.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const baseUrl = (process.env.FERROBOT_URL || '').replace(/\/+$/, '');
const token = process.env.FERROBOT_TOKEN || '';
const executablePath = process.env.CHROMIUM_PATH || '/usr/bin/chromium';
const screenshot = process.env.FERROBOT_ARM_SCREENSHOT || path.join(here, '..', '..', '..', 'docs', 'dashboard-arm.png');

const log = logger('arm');
const fail = (message) => { throw new Error(message); };
const step = (name, fn) => timedStep(log, name, fn);

const getJson = jsonGetter(baseUrl, token);

async function until(what, ms, probe) {
  const deadline = Date.now() + ms;
  for (;;) {
    const v = await probe();
    if (v) return v;
    if (Date.now() > deadline) fail(`gave up after ${ms / 1000} s waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 100));
  }
}

async function main() {
  if (!baseUrl || !token) fail('FERROBOT_URL and FERROBOT_TOKEN must be set');
  const world = await getJson('/api/v1/world');
  const bodies = world.scene3d && world.scene3d.bodies;
  if (!Array.isArray(bodies) || bodies.length < 10) fail(`/api/v1/world has no scene3d bodies: ${JSON.stringify(world.scene3d)}`);
  const red = bodies.findIndex((b) => b.role === 'object' && world.objects[b.object] && world.objects[b.object].name === 'red book');
  if (red < 0) fail('no body for the red book in scene3d');
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'ferrobot-arm-'));
  const context = await step('launch chromium with WebGL on SwiftShader', () => chromium.launchPersistentContext(userDataDir, {
    executablePath,
    headless: true,
    args: ['--headless', '--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-quic',
      '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
    viewport: { width: 1440, height: 1000 },
    deviceScaleFactor: 1,
    timeout: 60000,
  }));
  const pageErrors = [];
  const foreign = [];
  try {
    const page = context.pages()[0] || await context.newPage();
    page.on('pageerror', (e) => { pageErrors.push(String(e && e.stack ? e.stack : e)); log(`page error: ${e}`); });
    page.on('request', (r) => {
      const u = r.url();
      // blob: URLs of this origin are the spoken replies the page fetched and plays.
      if (!u.startsWith(`${baseUrl}/`) && !u.startsWith(baseUrl.replace(/^http/, 'ws') + '/') && !u.startsWith('data:')
        && !u.startsWith(`blob:${baseUrl}/`)) foreign.push(u);
    });
    page.on('console', (m) => { if (m.type() === 'error') log(`console error: ${m.text()}`); });
    await step('open the dashboard', () => page.goto(`${baseUrl}/?token=${encodeURIComponent(token)}`, { waitUntil: 'load' }));

    await step('the 3-D view shows every body', async () => {
      await until('the 3-D view', 30000, () => page.evaluate(() => window.__ferrobot && window.__ferrobot.view3d));
      const shown = await page.getAttribute('[data-testid=view3d]', 'data-bodies');
      if (Number(shown) !== bodies.length) fail(`the view has ${shown} bodies, the world ${bodies.length}`);
      if (!await page.isHidden('[data-testid=world-canvas]')) fail('the map from above is shown over the 3-D view');
    });

    await step('the 3-D view is drawn (table-coloured pixels, not only background)', async () => {
      const table = bodies.find((b) => b.name === 'table');
      const stats = await until('a drawn frame', 20000, () => page.evaluate((colour) => {
        const c = document.querySelector('[data-testid=view3d-canvas]');
        if (!c || !c.width) return null;
        const probe = document.createElement('canvas');
        probe.width = c.width; probe.height = c.height;
        const g = probe.getContext('2d');
        g.drawImage(c, 0, 0);
        const px = g.getImageData(0, 0, probe.width, probe.height).data;
        let near = 0;
        const colours = new Set();
        for (let i = 0; i < px.length; i += 4 * 7) {
          colours.add((px[i] >> 4) * 256 + (px[i + 1] >> 4) * 16 + (px[i + 2] >> 4));
          // Lit and shaded, the table stays brownish: red > green > blue.
          if (px[i] > px[i + 1] + 10 && px[i + 1] > px[i + 2] + 10 && Math.abs(px[i] - colour[0]) < 90) near += 1;
        }
        return near > 200 && colours.size > 20 ? { near, colours: colours.size } : null;
      }, table.colour));
      log(`drawn: ${stats.near} table-coloured samples, ${stats.colours} colours`);
    });

    const before = await page.evaluate(() => window.__ferrobot.poses3d);
    const startZ = before[red][2];
    const jointsBefore = await page.textContent('[data-testid=joints]');
    await step('the library search box finds a book by meaning and lights it on the shelf', async () => {
      await page.fill('[data-testid=book-input]', 'the book about swarms');
      await page.click('[data-testid=book-submit]');
      const hits = await until('book hits', 30000, () => page.evaluate(() => {
        const list = document.querySelector('[data-testid=book-hits]');
        if (!list || list.dataset.state !== 'done') return null;
        return [...list.querySelectorAll('[data-testid=book-hit]')].map((li) => ({
          title: li.querySelector('.book-title').textContent, here: li.dataset.here === 'true' }));
      }));
      if (!hits.length) fail('the library search found nothing');
      const here = hits.filter((b) => b.here).map((b) => b.title);
      if (!here.includes('Swarm Intelligence')) fail(`Swarm Intelligence (the red book) is not marked here: ${JSON.stringify(hits)}`);
      const lit = await page.getAttribute('[data-testid=view3d]', 'data-highlighted');
      if (!String(lit).split('|').includes(String(bodies[red].name || ''))) fail(`the red book is not lit in the 3-D view: "${lit}"`);
      log(`library: ${hits.map((b) => (b.here ? `${b.title} (here)` : b.title)).join('; ')}`);
    });

    let taskId;
    await step('type "find the red book and move it to the shelf"', async () => {
      await page.fill('[data-testid=command-input]', 'find the red book and move it to the shelf');
      const answer = page.waitForResponse((r) => r.url().endsWith('/api/v1/tasks') && r.request().method() === 'POST');
      await page.click('[data-testid=command-submit]');
      const res = await answer;
      if (res.status() !== 201) fail(`POST /api/v1/tasks -> ${res.status()}: ${await res.text()}`);
      taskId = (await res.json()).id;
    });

    await step('motion frames show the book rising while the arm picks it', async () => {
      let highest = startZ;
      const done = await until('the task to end', 180000, async () => {
        const s = await page.evaluate(() => ({ poses: window.__ferrobot.poses3d, motion: window.__ferrobot.motionFrames }));
        if (Array.isArray(s.poses) && s.poses[red]) highest = Math.max(highest, s.poses[red][2]);
        const task = await getJson(`/api/v1/tasks/${taskId}`);
        return ['succeeded', 'failed', 'cancelled'].includes(task.status) ? { task, motion: s.motion } : null;
      });
      if (done.task.status !== 'succeeded') fail(`the pick ended ${done.task.status}: ${done.task.failure_reason}`);
      if (done.motion < 30) fail(`only ${done.motion} motion frames reached the page during the pick`);
      if (highest - startZ < 0.05) fail(`the red book rose ${(highest - startZ).toFixed(3)} m in the view`);
      log(`${done.motion} motion frames; the book rose ${(highest - startZ).toFixed(3)} m`);
      const jointsAfter = await page.textContent('[data-testid=joints]');
      if (!jointsAfter.includes('shoulder_pan_joint') || jointsAfter === jointsBefore) fail(`the joint table did not follow: ${jointsAfter}`);
    });

    await step('the overhead and wrist cameras show live images', async () => {
      const cams = await until('both camera images, refreshed', 20000, () => page.evaluate(() => {
        const imgs = [...document.querySelectorAll('[data-testid=cameras] img[data-camera]')];
        const ok = imgs.length === 2 && imgs.every((i) => i.naturalWidth === 320 && i.naturalHeight === 240
          && Number(i.dataset.loads) >= 3);
        return ok ? imgs.map((i) => `${i.dataset.camera} ${i.dataset.loads}`) : null;
      }));
      log(`cameras: ${cams.join(', ')} loads`);
    });

    await step('drag orbits the view, the toggle shows the map and back', async () => {
      const renders = Number(await page.getAttribute('[data-testid=view3d]', 'data-renders'));
      const box = await page.locator('[data-testid=view3d-canvas]').boundingBox();
      await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
      await page.mouse.down();
      await page.mouse.move(box.x + box.width / 2 + 120, box.y + box.height / 2 + 30, { steps: 6 });
      await page.mouse.up();
      await until('a render after the drag', 5000, async () =>
        Number(await page.getAttribute('[data-testid=view3d]', 'data-renders')) > renders);
      await page.click('[data-testid=view-toggle]');
      if (await page.isHidden('[data-testid=world-canvas]')) fail('the toggle did not show the map');
      await page.click('[data-testid=view-toggle]');
      if (!await page.isVisible('[data-testid=view3d-canvas]')) fail('the toggle did not bring the 3-D view back');
    });

    await step(`screenshot → ${path.relative(process.cwd(), screenshot)}`, async () => {
      fs.mkdirSync(path.dirname(screenshot), { recursive: true });
      await page.screenshot({ path: screenshot });
    });
    if (foreign.length) fail(`the page loaded from elsewhere: ${foreign.join(', ')}`);
    if (pageErrors.length) fail(`page errors: ${pageErrors.join('\n')}`);
  } finally {
    await context.close();
    fs.rmSync(userDataDir, { recursive: true, force: true });
  }
}

main().then(() => log('all arm checks passed'), (e) => { log(`FAILED: ${e.message}`); process.exit(1); });
