// Browser test of the AI System Planner page (/planner) in a real headless Chromium.
//
//   FERROBOT_URL=http://127.0.0.1:8080 FERROBOT_TOKEN=... node planner.mjs
//
// Environment:
//   FERROBOT_URL                server base URL (required)
//   FERROBOT_TOKEN              the server's bearer token (required: export and run need it)
//   FERROBOT_PLANNER_SCREENSHOT where to write the PNG (default docs/planner.png under the repo root)
//   CHROMIUM_PATH               browser binary (default /usr/bin/chromium)
//   FERROBOT_TASK_TIMEOUT_S     how long the queued task may take to succeed (default 240)
//
// It opens the page with ?token= (the token must leave the address bar), fills in a delivery robot
// (kind, world, sensors, detector, a task, the grid planner — whose measured figure must show —,
// a safety limit and a training run), reloads and checks every choice survived (localStorage),
// checks that no request reached the API before the first export, downloads the Word, Excel and
// PDF files (checked by their magic bytes) and the YAML, gets a field-pointing 422 for a task the
// parser cannot read, clicks Run and waits for the queued task to succeed on the server's robot
// (the training run is named as not started here), and writes the screenshot. Any failure exits 1.

import { chromium } from 'playwright-core';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { jsonGetter, logger, step as timedStep } from './common.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const repoRoot = path.resolve(here, '..', '..', '..');
const baseUrl = (process.env.FERROBOT_URL || '').replace(/\/+$/, '');
const token = process.env.FERROBOT_TOKEN || '';
const screenshot = path.resolve(repoRoot, process.env.FERROBOT_PLANNER_SCREENSHOT || 'docs/planner.png');
const executablePath = process.env.CHROMIUM_PATH || '/usr/bin/chromium';
const taskTimeoutMs = 1000 * Number(process.env.FERROBOT_TASK_TIMEOUT_S || 240);

const log = logger('planner');

function fail(message) {
  throw new Error(message);
}

const step = (name, fn) => timedStep(log, name, fn);

const getJson = jsonGetter(baseUrl, token);

const TASK = 'go to the kitchen';

async function main() {
  if (!baseUrl || !token) fail('FERROBOT_URL and FERROBOT_TOKEN are required');
  const browser = await chromium.launch({ executablePath, headless: true, args: ['--no-sandbox'] });
  const context = await browser.newContext({ acceptDownloads: true, viewport: { width: 1400, height: 1250 } });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  const requests = [];
  page.on('request', (r) => requests.push(r.url()));
  const apiRequests = () => requests.filter((u) => new URL(u).pathname.startsWith('/api/'));
  try {
    await step('open the planner with the token', async () => {
      await page.goto(`${baseUrl}/planner?token=${encodeURIComponent(token)}`);
      await page.waitForSelector('body[data-ready="true"]', { timeout: 15000 });
      if (page.url().includes('token=')) fail(`the token stayed in the address bar: ${page.url()}`);
      const options = await page.$$eval('#kind option', (os) => os.map((o) => o.value));
      if (options.join(',') !== 'mobile,arm,swarm,fleet') fail(`robot kinds offered: ${options}`);
    });

    await step('fill in a delivery robot', async () => {
      await page.fill('#name', 'Browser delivery robot');
      await page.fill('#description', 'Drives to the kitchen with a package; a DQN policy is trained on the side.');
      await page.selectOption('#kind', 'mobile');
      await page.selectOption('#world', 'home');
      await page.check('[data-testid="sensor-lidar"]');
      await page.check('[data-testid="sensor-odometry"]');
      await page.selectOption('#detector', 'ground-truth');
      await page.selectOption('#framework', 'tasks');
      await page.fill('#tasks', TASK);
      await page.selectOption('#grid', 'astar');
      const figure = await page.textContent('#grid-figure');
      if (!figure.includes('100 % optimal')) fail(`the A* figure is not shown beside the choice: "${figure}"`);
      const jps = await page.$eval('#grid option[value="jps"]', (o) => [o.disabled, o.textContent]);
      if (!jps[0] || !jps[1].includes('ferrobot plan grid')) fail(`JPS should be offered greyed with its command: ${jps}`);
      await page.fill('[data-testid="limit-max_speed_mps"]', '0.2');
      await page.check('#learn');
      await page.selectOption('#env', 'CartPole-v1');
      await page.selectOption('#algorithm', 'dqn');
      await page.fill('#steps', '5000');
      await page.waitForFunction(() => document.getElementById('saved').dataset.saved === 'true');
    });

    await step('reload: the draft survived in localStorage', async () => {
      await page.reload();
      await page.waitForSelector('body[data-ready="true"]');
      const got = await page.evaluate(() => ({
        name: document.getElementById('name').value,
        tasks: document.getElementById('tasks').value,
        world: document.getElementById('world').value,
        grid: document.getElementById('grid').value,
        speed: document.querySelector('[data-testid="limit-max_speed_mps"]').value,
        learn: document.getElementById('learn').checked,
        env: document.getElementById('env').value,
        algorithm: document.getElementById('algorithm').value,
        steps: document.getElementById('steps').value,
        lidar: document.querySelector('[data-testid="sensor-lidar"]').checked,
        stored: !!localStorage.getItem('ferrobot.planner.draft'),
      }));
      const want = { name: 'Browser delivery robot', tasks: TASK, world: 'home', grid: 'astar', speed: '0.2', learn: true, env: 'CartPole-v1', algorithm: 'dqn', steps: '5000', lidar: true, stored: true };
      for (const [k, v] of Object.entries(want)) if (got[k] !== v) fail(`after the reload ${k} is ${JSON.stringify(got[k])}, not ${JSON.stringify(v)}`);
    });

    await step('nothing reached the API before the user asked', async () => {
      const api = apiRequests();
      if (api.length) fail(`the page called the API before any export: ${api.join(', ')}`);
      const other = requests.filter((u) => !u.startsWith(baseUrl));
      if (other.length) fail(`requests to another origin: ${other.join(', ')}`);
    });

    const magic = { docx: [0x50, 0x4b, 0x03, 0x04], xlsx: [0x50, 0x4b, 0x03, 0x04], pdf: [0x25, 0x50, 0x44, 0x46, 0x2d] };
    for (const format of ['docx', 'xlsx', 'pdf']) {
      await step(`download ${format}`, async () => {
        const [download] = await Promise.all([page.waitForEvent('download', { timeout: 20000 }), page.click(`[data-testid="export-${format}"]`)]);
        const file = await download.path();
        const bytes = fs.readFileSync(file);
        const want = magic[format];
        if (bytes.length < 500 || want.some((b, i) => bytes[i] !== b)) fail(`${download.suggestedFilename()}: ${bytes.length} bytes, starting ${[...bytes.subarray(0, 5)]}`);
        if (download.suggestedFilename() !== `browser_delivery_robot.${format}`) fail(`file name ${download.suggestedFilename()}`);
        log(`${download.suggestedFilename()}: ${bytes.length} bytes`);
      });
    }
    await step('download yaml: the spec as `ferrobot spec` reads it', async () => {
      const [download] = await Promise.all([page.waitForEvent('download'), page.click('[data-testid="export-yaml"]')]);
      const yaml = fs.readFileSync(await download.path(), 'utf8');
      for (const want of ['name: Browser delivery robot', 'kind: mobile', `- ${TASK}`, 'grid: astar', 'max_speed_mps: 0.2', 'algorithm: dqn']) {
        if (!yaml.includes(want)) fail(`the YAML lacks "${want}":\n${yaml}`);
      }
    });

    await step('a task the parser cannot read is refused with its field', async () => {
      await page.fill('#tasks', 'frobnicate the moon');
      await page.click('[data-testid="run"]');
      await page.waitForFunction(() => document.getElementById('status').dataset.state === 'bad', null, { timeout: 15000 });
      const text = await page.textContent('#status');
      if (!text.includes('HTTP 422') || !text.includes('decision.tasks[0]')) fail(`status: ${text}`);
      await page.fill('#tasks', TASK);
    });

    const ids = await step('Run queues the task on the server', async () => {
      await page.click('[data-testid="run"]');
      await page.waitForFunction(() => document.getElementById('status').dataset.state === 'ok', null, { timeout: 15000 });
      const text = await page.textContent('#status');
      if (!text.includes(TASK) || !text.includes('training')) fail(`status: ${text}`);
      return (await page.getAttribute('#status', 'data-tasks')).split(',').map(Number);
    });
    await page.screenshot({ path: screenshot, fullPage: false });
    log(`wrote ${screenshot}`);

    await step('the queued task succeeds on the robot', async () => {
      if (ids.length !== 1) fail(`queued ${ids}`);
      const deadline = Date.now() + taskTimeoutMs;
      for (;;) {
        const task = await getJson(`/api/v1/tasks/${ids[0]}`);
        if (task.command !== TASK) fail(`task ${ids[0]} is "${task.command}"`);
        if (task.status === 'succeeded') break;
        if (['failed', 'cancelled', 'interrupted'].includes(task.status)) fail(`task ${ids[0]} ${task.status}: ${task.failure_reason || ''}`);
        if (Date.now() > deadline) fail(`task ${ids[0]} still ${task.status}`);
        await new Promise((r) => setTimeout(r, 500));
      }
    });

    if (errors.length) fail(`the page threw: ${errors.join('; ')}`);
  } finally {
    await browser.close();
  }
}

main().then(
  () => log('all planner checks passed'),
  (e) => {
    console.error(`planner.mjs: ${e.message}`);
    process.exit(1);
  },
);
