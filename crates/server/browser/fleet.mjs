// Browser test of the dashboard on a fleet (`ferrobot serve --fleet 2`) in headless Chromium.
//
//   FERROBOT_URL=http://127.0.0.1:8081 FERROBOT_TOKEN=... node fleet.mjs
//
// It loads the page, waits for both robots in the WebSocket's frames, submits two tasks, and
// checks that the page shows each robot busy with its own task (the robot line under the map)
// and draws both planned paths (the frames it drew carry them), takes a screenshot
// (FERROBOT_FLEET_SCREENSHOT, default docs/dashboard-fleet.png), then waits for both tasks to
// turn `succeeded` in the list. It fails if the page throws or requests another origin.

import { chromium } from 'playwright-core';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const repoRoot = path.resolve(here, '..', '..', '..');
const baseUrl = (process.env.FERROBOT_URL || '').replace(/\/+$/, '');
const token = process.env.FERROBOT_TOKEN || '';
const screenshot = path.resolve(repoRoot, process.env.FERROBOT_FLEET_SCREENSHOT || 'docs/dashboard-fleet.png');
const executablePath = process.env.CHROMIUM_PATH || '/usr/bin/chromium';
const started = Date.now();
const log = (msg) => console.error(`[fleet ${((Date.now() - started) / 1000).toFixed(1).padStart(6)}s] ${msg}`);

async function step(name, fn) {
  log(`${name} …`);
  try {
    const out = await fn();
    log(`${name}: ok`);
    return out;
  } catch (e) {
    throw new Error(`step "${name}" failed: ${e && e.message ? e.message : e}`);
  }
}

async function postJson(p, body) {
  const res = await fetch(baseUrl + p, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json', Authorization: `Bearer ${token}` },
    body: JSON.stringify(body),
  });
  if (!res.ok) throw new Error(`POST ${p} -> HTTP ${res.status}: ${await res.text()}`);
  return res.json();
}

async function main() {
  if (!baseUrl || !token) throw new Error('FERROBOT_URL and FERROBOT_TOKEN must be set');
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'ferrobot-fleet-e2e-'));
  const pageErrors = [];
  const foreign = [];
  let context;
  try {
    context = await chromium.launchPersistentContext(userDataDir, {
      executablePath,
      headless: true,
      args: ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking'],
      viewport: { width: 1440, height: 1000 },
      timeout: 60000,
    });
    const page = context.pages()[0] || await context.newPage();
    page.on('pageerror', (e) => pageErrors.push(String(e && e.stack ? e.stack : e)));
    page.on('request', (r) => {
      const u = r.url();
      if (!u.startsWith(`${baseUrl}/`) && !u.startsWith(baseUrl.replace(/^http/, 'ws') + '/') && !u.startsWith('data:')) foreign.push(u);
    });

    await step('both robots in the live view', async () => {
      await page.goto(`${baseUrl}/?token=${encodeURIComponent(token)}`, { waitUntil: 'load', timeout: 30000 });
      await page.waitForFunction(() => {
        const f = window.__ferrobot;
        return f && f.worldDrawn && f.ws === 'connected' && f.state && f.state.fleet === true &&
          Array.isArray(f.state.robots) && f.state.robots.length === 2;
      }, null, { timeout: 120000, polling: 200 });
    });

    const ids = await step('two tasks submitted', async () => {
      const a = await postJson('/api/v1/tasks', { command: 'go to the kitchen' });
      const b = await postJson('/api/v1/tasks', { command: 'go to the dock' });
      return [a.id, b.id];
    });

    await step('each robot shown busy with its own task, both paths in the frames drawn', async () => {
      await page.waitForFunction((want) => {
        const f = window.__ferrobot;
        const robots = (f.state && f.state.robots) || [];
        const tasks = robots.map((r) => r.task).filter((t) => typeof t === 'number').sort((x, y) => x - y);
        const paths = robots.every((r) => Array.isArray(r.path) && r.path.length >= 2);
        const text = document.querySelector('[data-testid="robot-info"]').textContent;
        return JSON.stringify(tasks) === JSON.stringify(want) && paths &&
          want.every((id) => text.includes(`busy task #${id}`) || text.includes(`holding task #${id}`));
      }, [...ids].sort((x, y) => x - y), { timeout: 60000, polling: 100 });
      log(`  ${await page.textContent('[data-testid="robot-info"]')}`);
      fs.mkdirSync(path.dirname(screenshot), { recursive: true });
      await page.screenshot({ path: screenshot });
      log(`  screenshot ${screenshot}`);
    });

    await step('both tasks succeed in the list', async () => {
      await page.waitForFunction((want) => want.every((id) => {
        const row = document.querySelector(`[data-testid="task-row"][data-task-id="${id}"]`);
        return row && row.dataset.status === 'succeeded';
      }), ids, { timeout: 180000, polling: 250 });
    });

    if (foreign.length) throw new Error(`the page requested other origins: ${[...new Set(foreign)].join(', ')}`);
    if (pageErrors.length) throw new Error(`the page threw:\n${pageErrors.join('\n')}`);
    log('PASS');
  } finally {
    if (context) await context.close().catch(() => {});
    fs.rmSync(userDataDir, { recursive: true, force: true });
  }
}

main().then(() => process.exit(0), (e) => {
  console.error(`[fleet] FAIL: ${e && e.message ? e.message : e}`);
  process.exit(1);
});
