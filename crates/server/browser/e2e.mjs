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
// takes the screenshot, then latches the e-stop (checked in the page and with GET /api/v1/robots)
// and resets it. It also fails if the page throws or requests anything from another origin.
// Any failure exits 1 with the step that failed.

import { chromium } from 'playwright-core';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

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

const started = Date.now();
const log = (msg) => console.error(`[e2e ${((Date.now() - started) / 1000).toFixed(1).padStart(6)}s] ${msg}`);

function fail(message) {
  const err = new Error(message);
  err.e2e = true;
  throw err;
}

async function step(name, fn) {
  const t0 = Date.now();
  log(`${name} …`);
  try {
    const out = await fn();
    log(`${name}: ok (${((Date.now() - t0) / 1000).toFixed(1)} s)`);
    return out;
  } catch (e) {
    throw new Error(`step "${name}" failed: ${e && e.message ? e.message : e}`);
  }
}

async function getJson(p) {
  const res = await fetch(baseUrl + p, { headers: { Accept: 'application/json' } });
  if (!res.ok) fail(`GET ${p} -> HTTP ${res.status}: ${await res.text()}`);
  return res.json();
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
      if (!u.startsWith(`${baseUrl}/`) && !u.startsWith(baseUrl.replace(/^http/, 'ws') + '/') && !u.startsWith('data:')) foreign.push(u);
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

    await step('metrics charts updated', async () => {
      await page.waitForFunction(() => {
        const m = window.__ferrobot.metrics;
        return m && Array.isArray(m.recent) && m.recent.length > 0;
      }, null, { timeout: 20000, polling: 250 });
    });

    await step(`screenshot ${path.relative(repoRoot, screenshot)}`, async () => {
      fs.mkdirSync(path.dirname(screenshot), { recursive: true });
      await page.screenshot({ path: screenshot, fullPage: true });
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
