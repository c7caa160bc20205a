// Browser test of the dashboard's voice and gestures in a real headless Chromium.
//
//   FERROBOT_URL=http://127.0.0.1:8080 FERROBOT_TOKEN=... FERROBOT_SPEECH_WAV=cmd.wav node voice.mjs
//
// Environment:
//   FERROBOT_URL        server base URL (required)
//   FERROBOT_TOKEN      the server's bearer token (required)
//   FERROBOT_SPEECH_WAV a WAV of the spoken command (espeak-ng's "go to the kitchen", written by
//                       run.sh with `ferrobot voice say`); Chromium plays it as the microphone
//                       (--use-file-for-fake-audio-capture)
//   CHROMIUM_PATH       browser binary (default /usr/bin/chromium)
//
// It opens the dashboard, clicks "talk", lets the fake microphone speak, clicks "send", and checks
// what the server heard ("go to the kitchen": a task, or "Did you say …?" answered with "yes");
// waits for the task to succeed and for the page to fetch and play the spoken reply
// (GET /api/v1/tasks/{id}/speech, a WAV); then posts an open palm's landmark frames through the
// same API the page uses (POST /api/v1/gestures) and checks the e-stop is engaged, shown on the
// page and in the gesture line. Any failure exits 1.

import { chromium } from 'playwright-core';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { jsonGetter, logger, step as timedStep } from './common.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const baseUrl = (process.env.FERROBOT_URL || '').replace(/\/+$/, '');
const token = process.env.FERROBOT_TOKEN || '';
const wav = process.env.FERROBOT_SPEECH_WAV || '';
const executablePath = process.env.CHROMIUM_PATH || '/usr/bin/chromium';

const log = logger('voice');
const fail = (message) => { throw new Error(message); };
const step = (name, fn) => timedStep(log, name, fn);

const getJson = jsonGetter(baseUrl, token);

async function main() {
  if (!baseUrl || !token) fail('FERROBOT_URL and FERROBOT_TOKEN must be set');
  if (!wav || !fs.existsSync(wav)) fail(`FERROBOT_SPEECH_WAV (${wav}) is not a file`);
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'ferrobot-voice-'));
  const context = await step('launch chromium with the WAV as its microphone', () => chromium.launchPersistentContext(userDataDir, {
    executablePath,
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-fake-ui-for-media-stream', '--use-fake-device-for-media-stream',
      `--use-file-for-fake-audio-capture=${wav}%noloop`, '--autoplay-policy=no-user-gesture-required'],
    viewport: { width: 1440, height: 1000 },
    timeout: 60000,
  }));
  const pageErrors = [];
  const replies = [];
  try {
    const page = context.pages()[0] || await context.newPage();
    page.on('pageerror', (e) => pageErrors.push(String(e)));
    page.on('response', (r) => {
      if (/\/api\/v1\/tasks\/\d+\/speech$/.test(new URL(r.url()).pathname)) {
        replies.push({ status: r.status(), type: r.headers()['content-type'] || '' });
      }
    });
    await step('open the dashboard', async () => {
      await page.goto(`${baseUrl}/?token=${encodeURIComponent(token)}`, { waitUntil: 'domcontentloaded' });
      await page.waitForFunction(() => window.__ferrobot && window.__ferrobot.ws === 'connected', null, { timeout: 30000 });
    });
    const heard = await step('talk: record the spoken command and send it', async () => {
      await page.getByTestId('talk-button').click();
      await page.waitForFunction(() => document.querySelector('[data-testid=talk-button]').getAttribute('aria-pressed') === 'true', null, { timeout: 10000 });
      // The WAV is about 1.2 s of speech; record a little longer.
      await page.waitForTimeout(2500);
      await page.getByTestId('talk-button').click();
      await page.waitForFunction(() => window.__ferrobot.speech.lastHeard, null, { timeout: 60000 });
      return page.evaluate(() => window.__ferrobot.speech.lastHeard);
    });
    log(`heard: ${JSON.stringify({ transcript: heard.transcript, confidence: heard.confidence, action: heard.action })}`);
    if (heard.command !== 'go to the kitchen') fail(`the server read "${heard.command}" (heard "${heard.transcript}") for "go to the kitchen"`);
    let id;
    if (heard.action === 'confirm') {
      await step('unsure, so asked "Did you say …?": answer yes', async () => {
        const q = await page.getByTestId('parse-reply').innerText();
        if (!q.includes('Did you say')) fail(`no question on the page: ${q}`);
        await page.getByTestId('heard-yes').click();
        await page.waitForFunction(() => window.__ferrobot.tasks.some((t) => t.command === 'go to the kitchen'), null, { timeout: 20000 });
      });
      id = await page.evaluate(() => window.__ferrobot.tasks.find((t) => t.command === 'go to the kitchen').id);
    } else if (heard.action === 'task') {
      id = heard.task.id;
    } else {
      fail(`unexpected action ${heard.action}: ${JSON.stringify(heard)}`);
    }
    await step(`task #${id} succeeds and its reply is fetched and played`, async () => {
      const deadline = Date.now() + 240000;
      for (;;) {
        const t = await getJson(`/api/v1/tasks/${id}`);
        if (t.status === 'succeeded') break;
        if (['failed', 'cancelled', 'interrupted'].includes(t.status)) fail(`task ${id} ${t.status}: ${t.failure_reason}`);
        if (Date.now() > deadline) fail(`task ${id} still ${t.status}`);
        await new Promise((r) => setTimeout(r, 250));
      }
      const text = await getJson(`/api/v1/tasks/${id}/speech?as=text`);
      if (text.text !== 'Done. I am at the kitchen.') fail(`reply "${text.text}"`);
      await page.waitForFunction(() => window.__ferrobot.speech.played >= 1, null, { timeout: 20000 });
      if (!replies.some((r) => r.status === 200 && r.type.startsWith('audio/wav'))) fail(`no WAV reply fetched: ${JSON.stringify(replies)}`);
    });
    await step('an open palm (landmark frames through the page\'s API) engages the e-stop', async () => {
      const body = fs.readFileSync(path.join(here, 'fixtures', 'open_palm.json'), 'utf8');
      const answer = await page.evaluate(async ({ body, token }) => {
        const r = await fetch('/api/v1/gestures', { method: 'POST', headers: { 'Content-Type': 'application/json', Authorization: `Bearer ${token}` }, body });
        return { status: r.status, data: await r.json() };
      }, { body, token });
      if (answer.status !== 200) fail(`POST /api/v1/gestures -> ${answer.status}: ${JSON.stringify(answer.data)}`);
      const events = answer.data.events || [];
      if (!events.some((e) => e.gesture === 'open_palm' && e.estop)) fail(`no open palm e-stop: ${JSON.stringify(events)}`);
      await page.waitForFunction(() => window.__ferrobot.estop === true, null, { timeout: 10000 });
      await page.waitForFunction(() => window.__ferrobot.speech.gestures.some((g) => g.gesture === 'open_palm'), null, { timeout: 10000 });
      const line = await page.getByTestId('gesture').innerText();
      if (!line.includes('open palm')) fail(`gesture line: ${line}`);
      const reset = await fetch(`${baseUrl}/api/v1/estop`, { method: 'POST', headers: { 'Content-Type': 'application/json', Authorization: `Bearer ${token}` }, body: '{"engaged": false}' });
      if (!reset.ok) fail(`reset e-stop -> ${reset.status}`);
    });
    if (pageErrors.length) fail(`page errors: ${pageErrors.join(' | ')}`);
    log('all voice and gesture checks passed');
  } finally {
    await context.close();
    fs.rmSync(userDataDir, { recursive: true, force: true });
  }
}

main().catch((e) => {
  console.error(`voice.mjs: ${e && e.message ? e.message : e}`);
  process.exit(1);
});
