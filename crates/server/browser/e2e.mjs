// End-to-end test of the ferrobot dashboard in a real headless Chromium.
//
//   FERROBOT_URL=http://127.0.0.1:8080 FERROBOT_TOKEN=... node e2e.mjs
//
// Environment:
//   FERROBOT_URL         server base URL (required)
//   FERROBOT_TOKEN       the server's bearer token (required: the test submits a task)
//   FERROBOT_COMMAND     command to run (default "go to the dock", or the kitchen / the door when
//                        the robot is already at the dock)
//   FERROBOT_SCREENSHOT  where to write the PNG (default docs/dashboard.png under the repo root)
//   CHROMIUM_PATH        browser binary (default /usr/bin/chromium, Debian's `chromium` package)
//   FERROBOT_TASK_TIMEOUT_S  how long the task may take to succeed (default 240)
//
// It loads the page with ?token=, checks the token left the address bar, waits for the world to be
// drawn and the WebSocket to stream state, asks something the parser cannot understand (expects a
// clarification), submits a real command, sees the robot pose change in the WebSocket frames, waits
// for the task to turn `succeeded` in the list and its behavior tree to show in the detail panel,
// downloads its MCAP recording from the detail panel (checked for the MCAP magic at both ends),
// takes the screenshot, clicks a suggestion chip (it must send its answer), checks that no two map
// labels overlap (fitted and zoomed out, with an object lying in a bin), pages the task list with
// newer/older and filters it by status (55 tasks queued behind a latched e-stop), then latches the
// e-stop (checked in the page and with GET /api/v1/robots) and resets it. It also fails if the page throws or requests anything from another origin.
// Any failure exits 1 with the step that failed.

import { chromium } from 'playwright-core';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { jsonGetter, logger, step as timedStep } from './common.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const repoRoot = path.resolve(here, '..', '..', '..');

const baseUrl = (process.env.FERROBOT_URL || '').replace(/\/+$/, '');
const token = process.env.FERROBOT_TOKEN || '';
// Without FERROBOT_COMMAND: drive to the first of these places that is not where the robot already
// is, so the pose must change even on a server that has run tasks before.
const DEFAULT_COMMANDS = [['go to the dock', 'dock'], ['go to the kitchen', 'kitchen'], ['go to the door', 'door']];
let command = process.env.FERROBOT_COMMAND || '';
const screenshot = path.resolve(repoRoot, process.env.FERROBOT_SCREENSHOT || 'docs/dashboard.png');
const executablePath = process.env.CHROMIUM_PATH || '/usr/bin/chromium';
const taskTimeoutMs = 1000 * Number(process.env.FERROBOT_TASK_TIMEOUT_S || 240);

const log = logger('e2e');

function fail(message) {
  const err = new Error(message);
  err.e2e = true;
  throw err;
}

const step = (name, fn) => timedStep(log, name, fn);

const getJson = jsonGetter(baseUrl, token);

async function postJson(p, body) {
  const res = await fetch(baseUrl + p, {
    method: 'POST',
    headers: { Accept: 'application/json', 'Content-Type': 'application/json', Authorization: `Bearer ${token}` },
    body: JSON.stringify(body),
  });
  if (!res.ok) fail(`POST ${p} -> HTTP ${res.status}: ${await res.text()}`);
  return res.json();
}

// The first pair of label boxes (screen px) that overlap, or null.
function overlappingPair(boxes) {
  for (let i = 0; i < boxes.length; i += 1) {
    for (let j = i + 1; j < boxes.length; j += 1) {
      const a = boxes[i];
      const b = boxes[j];
      if (a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + b.h && b.y < a.y + a.h) return [a, b];
    }
  }
  return null;
}

// GET /api/v1/robots until every robot reports `estop === want` (the server answers from a snapshot
// the simulator refreshes about ten times a second, so allow it a moment).
async function robotsEstop(want) {
  const deadline = Date.now() + 5000;
  for (;;) {
    const { robots } = await getJson('/api/v1/robots');
    if (!Array.isArray(robots) || robots.length === 0) fail('GET /api/v1/robots lists no robots');
    const wrong = robots.filter((r) => r.estop !== want).map((r) => r.name);
    if (!wrong.length) return;
    if (Date.now() > deadline) fail(`GET /api/v1/robots: estop is not ${want} for ${wrong.join(', ')} after 5 s`);
    await new Promise((r) => setTimeout(r, 100));
  }
}

async function main() {
  if (!baseUrl) fail('FERROBOT_URL is not set (e.g. http://127.0.0.1:8080)');
  if (!token) fail('FERROBOT_TOKEN is not set (the server\'s --token)');
  if (!fs.existsSync(executablePath)) {
    fail(`no browser at ${executablePath}: install Debian's chromium (apt-get install -y chromium) or set CHROMIUM_PATH`);
  }
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'ferrobot-e2e-'));
  const pageErrors = [];
  let context;
  try {
    context = await step('launch chromium', () => chromium.launchPersistentContext(userDataDir, {
      executablePath,
      headless: true,
      args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
        '--disable-background-networking', '--disable-component-update', '--disable-sync'],
      viewport: { width: 1440, height: 1000 },
      deviceScaleFactor: 1,
      timeout: 60000,
    }));
    const page = context.pages()[0] || await context.newPage();
    page.on('pageerror', (e) => { pageErrors.push(String(e && e.stack ? e.stack : e)); log(`page error: ${e}`); });
    // The dashboard must work offline: every request goes to the server that served it.
    const foreign = [];
    page.on('request', (r) => {
      const u = r.url();
      // blob: URLs of this origin are the spoken replies the page fetched and plays.
      if (!u.startsWith(`${baseUrl}/`) && !u.startsWith(baseUrl.replace(/^http/, 'ws') + '/') && !u.startsWith('data:')
        && !u.startsWith(`blob:${baseUrl}/`)) foreign.push(u);
    });
    page.on('console', (m) => { if (m.type() === 'error') log(`console error: ${m.text()}`); });
    const state = () => page.evaluate(() => {
      const f = window.__ferrobot;
      return f ? { ws: f.ws, estop: f.estop, state: f.state, tasks: f.tasks, selected: f.selected } : null;
    });

    await step('open the dashboard with ?token=', async () => {
      const res = await page.goto(`${baseUrl}/?token=${encodeURIComponent(token)}`, { waitUntil: 'load', timeout: 30000 });
      if (!res || !res.ok()) fail(`GET / -> ${res ? res.status() : 'no response'}`);
      await page.waitForFunction(() => !!window.__ferrobot, null, { timeout: 10000 });
      const url = page.url();
      if (url.includes('token=')) fail(`the token is still in the address bar: ${url}`);
      const stored = await page.evaluate(() => localStorage.getItem('ferrobot.token'));
      if (stored !== token) fail('the token was not kept in localStorage');
    });

    await step('world drawn and WebSocket streaming state', async () => {
      await page.waitForFunction(() => {
        const f = window.__ferrobot;
        return f.worldDrawn && f.ws === 'connected' && f.stateFrames >= 2 && f.state && Array.isArray(f.state.robots) && f.state.robots.length > 0;
      }, null, { timeout: 30000, polling: 200 });
      // The canvas must show more than the background: count pixels that differ from it.
      const painted = await page.evaluate(() => {
        const c = document.querySelector('[data-testid="world-canvas"]');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 16) if (Math.abs(d[i] - 12) + Math.abs(d[i + 1] - 14) + Math.abs(d[i + 2] - 17) > 30) n += 1;
        return n / (d.length / 16);
      });
      if (painted < 0.05) fail(`the world canvas is almost empty (${(painted * 100).toFixed(1)}% painted)`);
      const s = await state();
      log(`  world "${await page.evaluate(() => window.__ferrobot.world.name)}", robot ${JSON.stringify(s.state.robots[0].pose)}`);
    });

    await step('a wrong token shows 401 clearly; the token field fixes it', async () => {
      await page.fill('[data-testid="token-input"]', 'not-the-token');
      await page.press('[data-testid="token-input"]', 'Enter');
      // Refused by the token check before it is parsed, so nothing is stored or run.
      await page.fill('[data-testid="command-input"]', 'go to the dock');
      await page.press('[data-testid="command-input"]', 'Enter');
      await page.waitForSelector('[data-testid="banner"][data-code="unauthorized"]:not([hidden])', { timeout: 15000 });
      const text = await page.textContent('[data-testid="banner"]');
      if (!/401/.test(text)) fail(`the banner does not say 401: ${text}`);
      await page.fill('[data-testid="token-input"]', token);
      await page.press('[data-testid="token-input"]', 'Enter');
      await page.waitForSelector('[data-testid="banner"]', { state: 'hidden', timeout: 5000 });
    });

    await step('nonsense command gets a clarification', async () => {
      await page.fill('[data-testid="command-input"]', 'flibber the wug');
      await page.press('[data-testid="command-input"]', 'Enter');
      const h = await page.waitForSelector('[data-testid="parse-reply"][data-kind="clarification"], [data-testid="parse-reply"][data-kind="error"], [data-testid="parse-reply"][data-kind="ok"]', { timeout: 15000 });
      const kind = await h.getAttribute('data-kind');
      const text = (await h.textContent()).trim();
      if (kind !== 'clarification') fail(`expected a clarification, got ${kind}: ${text}`);
      const message = await page.textContent('[data-testid="clarification"]');
      const suggestions = await page.$$eval('[data-testid="suggestion"]', (b) => b.map((x) => x.textContent));
      log(`  parser: ${message.trim().slice(0, 160)}`);
      if (suggestions.length) log(`  suggestions: ${suggestions.join(' | ').slice(0, 160)}`);
    });

    await step('a question about the world is answered, and nothing is queued', async () => {
      const before = await page.$$eval('[data-testid="task-row"]', (r) => r.length).catch(() => 0);
      await page.fill('[data-testid="command-input"]', 'how many balls are there?');
      await page.press('[data-testid="command-input"]', 'Enter');
      const h = await page.waitForSelector('[data-testid="parse-reply"][data-kind="answer"], [data-testid="parse-reply"][data-kind="clarification"], [data-testid="parse-reply"][data-kind="error"], [data-testid="parse-reply"][data-kind="ok"]', { timeout: 15000 });
      const kind = await h.getAttribute('data-kind');
      const text = (await h.textContent()).trim();
      if (kind !== 'answer') fail(`expected an answer, got ${kind}: ${text}`);
      if (!/^There (are \d+ balls|is 1 ball)/.test(text)) fail(`unexpected answer: ${text}`);
      const after = await page.$$eval('[data-testid="task-row"]', (r) => r.length).catch(() => 0);
      if (after !== before) fail(`a question queued a task (${before} → ${after} rows)`);
      log(`  answer: ${text.slice(0, 160)}`);
    });

    const pose0 = (await state()).state.robots[0].pose;
    if (!command) {
      const places = await page.evaluate(() => (window.__ferrobot.world.places || []));
      const far = DEFAULT_COMMANDS.find(([, name]) => {
        const p = places.find((q) => q.name === name || (name === 'dock' && q.kind === 'dock'));
        return !p || Math.hypot(p.position[0] - pose0[0], p.position[1] - pose0[1]) > 0.5;
      });
      command = (far || DEFAULT_COMMANDS[0])[0];
    }
    const taskId = await step(`submit "${command}"`, async () => {
      await page.fill('[data-testid="command-input"]', command);
      await page.press('[data-testid="command-input"]', 'Enter');
      const h = await page.waitForSelector('[data-testid="parse-reply"][data-kind="ok"], [data-testid="parse-reply"][data-kind="error"], [data-testid="parse-reply"][data-kind="clarification"]', { timeout: 20000 });
      const kind = await h.getAttribute('data-kind');
      const text = (await h.textContent()).trim();
      if (kind !== 'ok') fail(`the command was not accepted (${kind}): ${text}`);
      log(`  ${text}`);
      const id = (await state()).selected;
      if (typeof id !== 'number') fail('no task was selected after submitting');
      await page.waitForSelector(`[data-testid="task-row"][data-task-id="${id}"]`, { timeout: 10000 });
      return id;
    });

    await step('robot pose changes over WebSocket frames', async () => {
      await page.waitForFunction(([x0, y0, th0]) => {
        const s = window.__ferrobot.state;
        const p = s && s.robots && s.robots[0] && s.robots[0].pose;
        if (!p) return false;
        const dth = Math.abs(Math.atan2(Math.sin(p[2] - th0), Math.cos(p[2] - th0)));
        return Math.hypot(p[0] - x0, p[1] - y0) > 0.05 || dth > 0.1;
      }, pose0, { timeout: 90000, polling: 100 });
      log(`  from ${JSON.stringify(pose0.map((v) => +v.toFixed(3)))} to ${JSON.stringify((await state()).state.robots[0].pose.map((v) => +v.toFixed(3)))}`);
    });

    await step(`task #${taskId} turns succeeded in the list`, async () => {
      const deadline = Date.now() + taskTimeoutMs;
      for (;;) {
        const row = await page.$(`[data-testid="task-row"][data-task-id="${taskId}"]`);
        const status = row ? await row.getAttribute('data-status') : null;
        if (status === 'succeeded') break;
        if (['failed', 'cancelled', 'interrupted'].includes(status)) {
          const t = ((await state()).tasks || []).find((x) => x.id === taskId) || {};
          fail(`task #${taskId} ended ${status}: ${t.failure_reason || '(no reason)'}`);
        }
        if (Date.now() > deadline) fail(`task #${taskId} still ${status} after ${taskTimeoutMs / 1000} s`);
        await page.waitForTimeout(250);
      }
      const badge = await page.textContent(`[data-testid="task-row"][data-task-id="${taskId}"] [data-testid="task-status"]`);
      if (badge.trim() !== 'succeeded') fail(`badge says "${badge}"`);
    });

    await step('task detail shows the behavior tree and the event log', async () => {
      await page.click(`[data-testid="task-row"][data-task-id="${taskId}"]`);
      await page.waitForSelector(`[data-testid="task-detail"][data-task-id="${taskId}"][data-status="succeeded"] [data-testid="task-tree"] [data-testid="bt-node"]`, { timeout: 20000 });
      const nodes = await page.$$eval('[data-testid="task-tree"] [data-testid="bt-node"]', (n) => n.length);
      const events = await page.$$eval('[data-testid="task-events"] [data-testid="task-event"]', (n) => n.length);
      if (events < 1) fail('the event log is empty');
      log(`  ${nodes} tree nodes, ${events} events`);
    });

    await step('the task\'s recording downloads as an MCAP file', async () => {
      // A locator, not an element handle: the task panel re-renders as frames arrive, and a
      // locator finds the button again instead of clicking one that was just replaced.
      const button = page.locator('[data-testid="task-recording"]');
      await button.waitFor({ timeout: 20000 });
      const [download] = await Promise.all([page.waitForEvent('download', { timeout: 20000 }), button.click({ timeout: 20000 })]);
      const file = await download.path();
      const bytes = fs.readFileSync(file);
      const magic = Buffer.from([0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a]);
      if (!bytes.subarray(0, 8).equals(magic) || !bytes.subarray(bytes.length - 8).equals(magic)) {
        fail(`the download (${bytes.length} bytes, "${download.suggestedFilename()}") is not an MCAP file`);
      }
      if (download.suggestedFilename() !== `ferrobot-task-${taskId}.mcap`) fail(`named "${download.suggestedFilename()}"`);
      log(`  ${download.suggestedFilename()}: ${bytes.length} bytes`);
    });

    await step('metrics charts updated', async () => {
      await page.waitForFunction(() => {
        const m = window.__ferrobot.metrics;
        return m && Array.isArray(m.recent) && m.recent.length > 0;
      }, null, { timeout: 20000, polling: 250 });
    });

    await step('the monitor alert shows: the simulated LiDAR (20 Hz) is under the 25 Hz threshold', async () => {
      const alert = '[data-testid="alerts"]:not([hidden]) [data-testid="alert"][data-name="PerceptionRateLow"]';
      await page.waitForSelector(alert, { timeout: 20000 });
      const text = await page.textContent(alert);
      if (!/20 Hz, below 25 Hz/.test(text)) fail(`the alert does not give the rate: ${text}`);
    });

    await step(`screenshot ${path.relative(repoRoot, screenshot)}`, async () => {
      fs.mkdirSync(path.dirname(screenshot), { recursive: true });
      await page.screenshot({ path: screenshot, fullPage: true });
    });

    await step('a suggestion chip sends its answer when clicked', async () => {
      // Any of these gets a question back with suggestions (an unknown place, an unknown word).
      let chip = null;
      for (const ask of ['go to the pantry', 'flibber the wug', 'pick up the wug']) {
        await page.fill('[data-testid="command-input"]', ask);
        await page.press('[data-testid="command-input"]', 'Enter');
        await page.waitForSelector('[data-testid="parse-reply"][data-kind="clarification"], [data-testid="parse-reply"][data-kind="ok"], [data-testid="parse-reply"][data-kind="error"]', { timeout: 15000 });
        chip = await page.$('[data-testid="suggestion"]');
        if (chip) { log(`  "${ask}" -> suggestions`); break; }
      }
      if (!chip) fail('no command got suggestion chips');
      const answer = (await chip.textContent()).trim();
      const question = (await page.textContent('[data-testid="parse-reply"]')).trim();
      const sent = page.waitForRequest((r) => r.url().endsWith('/api/v1/parse') && r.method() === 'POST' &&
        JSON.parse(r.postData() || '{}').command === answer, { timeout: 10000 });
      await chip.click();
      await sent;
      // Answered: the reply is about the chip's text now, not the old question.
      await page.waitForFunction((old) => {
        const r = document.querySelector('[data-testid="parse-reply"]');
        return r && r.dataset.kind !== 'pending' && r.textContent.trim() !== old;
      }, question, { timeout: 15000 });
      log(`  clicked "${answer}": ${(await page.textContent('[data-testid="parse-reply"]')).trim().slice(0, 120)}`);
    });

    await step('map labels never overlap, zoomed in or out, with an object in a bin', async () => {
      // An object lying in a bin puts its label right on the bin's ("red" over "red_bin" before).
      const placed = await postJson('/api/v1/tasks', { command: 'put the red ball in the red bin' });
      const deadline = Date.now() + taskTimeoutMs;
      for (;;) {
        const t = await getJson(`/api/v1/tasks/${placed.id}`);
        if (!['queued', 'running'].includes(t.status)) {
          if (t.status !== 'succeeded') fail(`task #${placed.id} ended ${t.status}: ${t.failure_reason}`);
          break;
        }
        if (Date.now() > deadline) fail(`task #${placed.id} still ${t.status}`);
        await page.waitForTimeout(250);
      }
      const box = await page.locator('[data-testid="world-canvas"]').boundingBox();
      for (const [zoom, steps] of [['fitted', 0], ['zoomed out', 4], ['zoomed out further', 4]]) {
        if (steps) {
          await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
          for (let i = 0; i < steps; i += 1) await page.mouse.wheel(0, 240);
        }
        const before = await page.evaluate(() => window.__ferrobot.drawCount);
        await page.waitForFunction((n) => window.__ferrobot.drawCount > n + 1, before, { timeout: 10000 });
        const boxes = await page.evaluate(() => window.__ferrobot.labelBoxes);
        if (boxes.length < 4) fail(`${zoom}: only ${boxes.length} labels drawn`);
        const pair = overlappingPair(boxes);
        if (pair) fail(`${zoom}: labels "${pair[0].text}" and "${pair[1].text}" overlap: ${JSON.stringify(pair)}`);
        log(`  ${zoom}: ${boxes.length} labels, none overlapping`);
      }
      await page.click('[data-testid="fit-button"]');
    });

    await step('the task list pages with newer/older and filters by status', async () => {
      // Latched, so the new tasks stay queued and the counts hold still.
      await postJson('/api/v1/estop', { engaged: true });
      await robotsEstop(true);
      for (let i = 0; i < 55; i += 1) await postJson('/api/v1/tasks', { command: `wait ${1 + (i % 3)} seconds` });
      const all = await getJson('/api/v1/tasks?limit=500');
      const ids = all.tasks.map((t) => t.id);
      const total = all.total;
      const rowIds = () => page.$$eval('[data-testid="task-row"]', (rows) => rows.map((r) => Number(r.dataset.taskId)));
      await page.waitForFunction((n) => window.__ferrobot.total === n, total, { timeout: 15000 });
      await page.waitForFunction((t) => document.querySelector('[data-testid="task-range"]').textContent === `1–50 of ${t}`, total, { timeout: 15000 });
      let shown = await rowIds();
      if (shown.length !== 50 || shown[0] !== ids[0] || shown[49] !== ids[49]) fail(`page 1 shows ${shown.length} rows from #${shown[0]} to #${shown.at(-1)}`);
      if (!(await page.isDisabled('[data-testid="task-newer"]'))) fail('"newer" is enabled on the first page');
      await page.click('[data-testid="task-older"]');
      await page.waitForFunction((first) => {
        const row = document.querySelector('[data-testid="task-row"]');
        return window.__ferrobot.offset === 50 && row && Number(row.dataset.taskId) === first;
      }, ids[50], { timeout: 10000 });
      shown = await rowIds();
      const expected = ids.slice(50, 100);
      if (JSON.stringify(shown) !== JSON.stringify(expected)) fail(`page 2 shows ${JSON.stringify(shown)}, expected ${JSON.stringify(expected)}`);
      const range = await page.textContent('[data-testid="task-range"]');
      if (range !== `51–${50 + expected.length} of ${total}`) fail(`page 2 range says "${range}"`);
      await page.click('[data-testid="task-newer"]');
      await page.waitForFunction((first) => {
        const row = document.querySelector('[data-testid="task-row"]');
        return window.__ferrobot.offset === 0 && row && Number(row.dataset.taskId) === first;
      }, ids[0], { timeout: 10000 });
      // The status filter asks the server (so paging counts only matching tasks).
      const queued = await getJson('/api/v1/tasks?status=queued&limit=0');
      await page.selectOption('[data-testid="task-filter"]', 'queued');
      await page.waitForFunction((t) => window.__ferrobot.total === t &&
        document.querySelector('[data-testid="task-range"]').textContent === `1–50 of ${t}`, queued.total, { timeout: 10000 });
      const statuses = await page.$$eval('[data-testid="task-row"]', (rows) => rows.map((r) => r.dataset.status));
      if (statuses.length !== 50 || statuses.some((x) => x !== 'queued')) fail(`the queued filter shows ${JSON.stringify([...new Set(statuses)])}`);
      await page.selectOption('[data-testid="task-filter"]', 'succeeded');
      await page.waitForFunction(() => {
        const rows = [...document.querySelectorAll('[data-testid="task-row"]')];
        return window.__ferrobot.offset === 0 && rows.length > 0 && rows.every((r) => r.dataset.status === 'succeeded');
      }, null, { timeout: 10000 });
      await page.selectOption('[data-testid="task-filter"]', '');
      await postJson('/api/v1/estop', { engaged: false });
      await robotsEstop(false);
    });

    await step('e-stop latches', async () => {
      await page.click('[data-testid="estop-button"]');
      await page.waitForSelector('[data-testid="estop-state"][data-engaged="true"]', { timeout: 10000 });
      const text = await page.textContent('[data-testid="estop-state"]');
      if (!/latched/i.test(text)) fail(`e-stop label says "${text}"`);
      await robotsEstop(true);
      await page.waitForFunction(() => window.__ferrobot.estop === true, null, { timeout: 10000 });
    });

    await step('e-stop resets', async () => {
      await page.click('[data-testid="estop-reset"]');
      await page.waitForSelector('[data-testid="estop-state"][data-engaged="false"]', { timeout: 10000 });
      await robotsEstop(false);
      await page.waitForFunction(() => window.__ferrobot.estop === false, null, { timeout: 10000 });
    });

    if (foreign.length) fail(`the page requested other origins: ${[...new Set(foreign)].join(', ')}`);
    if (pageErrors.length) fail(`the page threw ${pageErrors.length} uncaught error(s):\n${pageErrors.join('\n')}`);
    log('PASS');
  } finally {
    if (context) await context.close().catch(() => {});
    fs.rmSync(userDataDir, { recursive: true, force: true });
  }
}

main().then(() => process.exit(0), (e) => {
  console.error(`[e2e] FAIL: ${e && e.message ? e.message : e}`);
  process.exit(1);
});
