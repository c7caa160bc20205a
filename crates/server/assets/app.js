// ferrobot dashboard: the live world on a canvas, the command box, the task queue and its detail,
// metrics charts and the emergency stop. Plain JavaScript, no build step, no network access beyond
// the server that serves this file (same origin): REST under /api/v1 and the WebSocket /api/v1/ws.
//
// Frames: the world is REP-103 (x right, y up, metres, yaw counter-clockwise); the canvas is y down,
// so the view transform flips y. Every handler tolerates missing or unexpected fields: the page must
// never throw because the server sent something it did not expect.
'use strict';

(() => {
  const API = '/api/v1';
  const TOKEN_KEY = 'ferrobot.token';
  const FINISHED = new Set(['succeeded', 'failed', 'cancelled', 'interrupted']);
  const TASK_POLL_MS = 3000;
  const METRICS_POLL_MS = 5000;
  const MAX_LIVE_EVENTS = 5000;
  const MAX_SHOWN_EVENTS = 1000;
  const DEFAULT_ROBOT_RADIUS = 0.105;
  const TASK_PAGE = 50;
  // Label placement on the map: line height and how far (in lines) a label may move from its anchor.
  const LABEL_LINE_PX = 14;
  const LABEL_MAX_SHIFT = 6;

  const $ = (id) => document.getElementById(id);
  const el = {
    canvas: $('world-canvas'), wsStatus: $('ws-status'), simTime: $('sim-time'), banner: $('banner'), alerts: $('alerts'),
    tokenForm: $('token-form'), tokenInput: $('token-input'),
    estopState: $('estop-state'), estopButton: $('estop-button'), estopReset: $('estop-reset'),
    worldName: $('world-name'), fit: $('fit-button'), cursorPos: $('cursor-pos'), robotInfo: $('robot-info'),
    showLidar: $('show-lidar'), showPath: $('show-path'), showLabels: $('show-labels'),
    commandForm: $('command-form'), commandInput: $('command-input'), commandSubmit: $('command-submit'),
    talkButton: $('talk-button'), speechMute: $('speech-mute'),
    parseReply: $('parse-reply'), taskList: $('task-list'), taskTotal: $('task-total'),
    taskFilter: $('task-filter'), taskNewer: $('task-newer'), taskOlder: $('task-older'), taskRange: $('task-range'),
    detail: $('task-detail'), metricsText: $('metrics-text'),
    view3d: $('view3d'), viewToggle: $('view-toggle'), joints: $('joints'), cameras: $('cameras'),
    chartCompletion: $('chart-completion'), chartTimes: $('chart-times'),
    bookForm: $('book-form'), bookInput: $('book-input'), bookHits: $('book-hits'),
  };

  // This tab's conversation with the robot: "it", "there" and an open "which one?" are kept
  // per session on the server, so two people (or a tab and a curl) never share them.
  function sessionId() {
    const key = 'ferrobot-session';
    let id = null;
    try { id = sessionStorage.getItem(key); } catch (_) { id = null; }
    if (!id) {
      const bytes = new Uint8Array(12);
      (window.crypto || {}).getRandomValues ? window.crypto.getRandomValues(bytes) : bytes.forEach((_, i) => { bytes[i] = Math.floor(Math.random() * 256); });
      id = 'dash-' + Array.from(bytes, (b) => b.toString(16).padStart(2, '0')).join('');
      try { sessionStorage.setItem(key, id); } catch (_) { /* private mode: one id per page load */ }
    }
    return id;
  }

  const app = {
    session: sessionId(),
    token: '',
    alerts: [],
    world: null,
    state: null,
    tasks: new Map(),
    total: 0,
    // The list's page: the newest `offset` tasks (of the filter) are skipped.
    offset: 0,
    // Map labels collected while drawing, then laid out together so none overlap.
    pendingLabels: [],
    labelBoxes: [],
    selected: null,
    detail: null,
    liveEvents: new Map(),
    estop: false,
    estopPending: null,
    metrics: null,
    ws: { socket: null, status: 'connecting', frames: 0, stateFrames: 0, unknown: 0, attempts: 0, timer: null },
    view: { scale: 100, cx: 0, cy: 0, fitted: false, userMoved: false },
    trails: new Map(),
    drawCount: 0,
    worldDrawn: false,
    lastError: null,
    drawPending: false,
  };

  // ---------------------------------------------------------------- small helpers

  const isNum = (v) => typeof v === 'number' && Number.isFinite(v);
  const isPt = (p) => Array.isArray(p) && p.length >= 2 && isNum(p[0]) && isNum(p[1]);
  const arr = (v) => (Array.isArray(v) ? v : []);
  const str = (v) => (v === null || v === undefined ? '' : String(v));

  function h(tag, attrs, ...children) {
    const node = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (v === null || v === undefined || v === false) continue;
      if (k === 'class') node.className = v;
      else if (k === 'text') node.textContent = v;
      else if (k.startsWith('on') && typeof v === 'function') node.addEventListener(k.slice(2), v);
      else node.setAttribute(k, v === true ? '' : String(v));
    }
    for (const c of children.flat(Infinity)) {
      if (c === null || c === undefined || c === false) continue;
      node.append(c instanceof Node ? c : document.createTextNode(String(c)));
    }
    return node;
  }

  function colourCss(c, alpha) {
    const a = alpha === undefined ? 1 : alpha;
    if (Array.isArray(c) && c.length >= 3 && c.every(isNum)) {
      return `rgba(${c[0] | 0}, ${c[1] | 0}, ${c[2] | 0}, ${a})`;
    }
    if (typeof c === 'string' && c) {
      if (a >= 1) return c;
      // Named colours with alpha: let the canvas resolve the name, then add alpha.
      const probe = document.createElement('canvas').getContext('2d');
      probe.fillStyle = c;
      const v = probe.fillStyle;
      if (/^#[0-9a-f]{6}$/i.test(v)) {
        const n = parseInt(v.slice(1), 16);
        return `rgba(${n >> 16}, ${(n >> 8) & 255}, ${n & 255}, ${a})`;
      }
      return v;
    }
    return `rgba(150, 150, 150, ${a})`;
  }

  function fmtTime(iso) {
    if (!iso) return '';
    const d = new Date(iso);
    return Number.isNaN(d.getTime()) ? str(iso) : d.toLocaleTimeString();
  }

  function durationS(a, b) {
    const t0 = Date.parse(a);
    const t1 = b ? Date.parse(b) : Date.now();
    return Number.isNaN(t0) || Number.isNaN(t1) ? null : (t1 - t0) / 1000;
  }

  const fmtS = (s) => (isNum(s) ? `${s.toFixed(s < 10 ? 2 : 1)} s` : '—');

  // ---------------------------------------------------------------- token and HTTP

  function initToken() {
    let token = '';
    try {
      const url = new URL(window.location.href);
      const fromUrl = url.searchParams.get('token');
      if (fromUrl) {
        try { localStorage.setItem(TOKEN_KEY, fromUrl); } catch (_) { /* storage disabled */ }
        token = fromUrl;
        // Keep the secret out of the address bar, history and screenshots.
        url.searchParams.delete('token');
        window.history.replaceState(null, '', url.pathname + url.search + url.hash);
      }
    } catch (_) { /* not a parseable URL: nothing to read */ }
    if (!token) {
      try { token = localStorage.getItem(TOKEN_KEY) || ''; } catch (_) { token = ''; }
    }
    setToken(token, false);
  }

  function setToken(token, persist) {
    app.token = token.trim();
    if (persist) {
      try {
        if (app.token) localStorage.setItem(TOKEN_KEY, app.token);
        else localStorage.removeItem(TOKEN_KEY);
      } catch (_) { /* storage disabled: keep it for this page only */ }
    }
    el.tokenInput.value = app.token;
    el.tokenForm.classList.toggle('has-token', !!app.token);
    el.tokenForm.classList.remove('bad-token');
    el.tokenInput.placeholder = app.token ? 'token saved' : 'paste token';
  }

  async function api(method, path, body) {
    const headers = { Accept: 'application/json' };
    if (body !== undefined) headers['Content-Type'] = 'application/json';
    // Reads too: a server off loopback protects them with the same token.
    if (app.token) headers.Authorization = `Bearer ${app.token}`;
    let res;
    try {
      res = await fetch(API + path, {
        method, headers, body: body === undefined ? undefined : JSON.stringify(body), cache: 'no-store',
      });
    } catch (e) {
      return { ok: false, status: 0, error: { code: 'network', message: `network error: ${e && e.message}` } };
    }
    let text = '';
    try { text = await res.text(); } catch (_) { text = ''; }
    let data = null;
    try { data = text ? JSON.parse(text) : null; } catch (_) { data = null; }
    if (res.ok) return { ok: true, status: res.status, data };
    const error = (data && typeof data.error === 'object' && data.error) ||
      { code: `http_${res.status}`, message: text || res.statusText || `HTTP ${res.status}` };
    if (res.status === 401) showUnauthorized(error);
    app.lastError = { status: res.status, path, error };
    return { ok: false, status: res.status, error, data };
  }

  function errorText(r) {
    const e = r.error || {};
    const code = e.code ? `${e.code}: ` : '';
    return `${r.status ? `HTTP ${r.status} ` : ''}${code}${str(e.message) || 'request failed'}`;
  }

  function showBanner(message, kind, code) {
    el.banner.hidden = false;
    el.banner.dataset.code = code || '';
    el.banner.className = `banner ${kind || 'error'}`;
    el.banner.textContent = '';
    el.banner.append(message, ' ', h('button', {
      type: 'button', 'aria-label': 'dismiss message', 'data-testid': 'banner-dismiss',
      onclick: () => { el.banner.hidden = true; },
    }, 'dismiss'));
  }

  function showUnauthorized(error) {
    el.tokenForm.classList.add('bad-token');
    showBanner(`401 unauthorized — ${str(error && error.message) || 'the API token is missing or wrong'}. ` +
      'Enter the server\'s token (printed by `ferrobot serve`) in the token field.', 'error', 'unauthorized');
    el.tokenInput.focus();
  }

  // ---------------------------------------------------------------- world view

  const ctx = el.canvas.getContext('2d');

  function canvasSize() {
    const r = el.canvas.getBoundingClientRect();
    return { w: Math.max(1, r.width), h: Math.max(1, r.height) };
  }

  function resizeCanvas() {
    const dpr = window.devicePixelRatio || 1;
    const { w, h: hh } = canvasSize();
    const pw = Math.round(w * dpr);
    const ph = Math.round(hh * dpr);
    if (el.canvas.width !== pw || el.canvas.height !== ph) {
      el.canvas.width = pw;
      el.canvas.height = ph;
    }
    if (!app.view.userMoved) fitView();
    requestDraw();
  }

  function worldBounds() {
    const b = app.world && app.world.bounds;
    if (b && isPt(b.min) && isPt(b.max)) return { min: b.min, max: b.max };
    return { min: [-1, -1], max: [5, 4] };
  }

  function fitView() {
    const { w, h: hh } = canvasSize();
    const { min, max } = worldBounds();
    const bw = Math.max(0.1, max[0] - min[0]);
    const bh = Math.max(0.1, max[1] - min[1]);
    app.view.scale = Math.min(w / (bw * 1.08), hh / (bh * 1.08));
    app.view.cx = (min[0] + max[0]) / 2;
    app.view.cy = (min[1] + max[1]) / 2;
    app.view.fitted = true;
  }

  function toScreen(x, y) {
    const { w, h: hh } = canvasSize();
    return [(x - app.view.cx) * app.view.scale + w / 2, (app.view.cy - y) * app.view.scale + hh / 2];
  }

  function toWorld(sx, sy) {
    const { w, h: hh } = canvasSize();
    return [app.view.cx + (sx - w / 2) / app.view.scale, app.view.cy - (sy - hh / 2) / app.view.scale];
  }

  function requestDraw() {
    if (app.drawPending) return;
    app.drawPending = true;
    window.requestAnimationFrame(() => {
      app.drawPending = false;
      try { draw(); } catch (e) { app.lastError = { draw: String(e && e.message) }; console.warn('draw', e); }
    });
  }

  // World transform: draw in metres, y up. Line widths are given in CSS pixels via px().
  function setWorldTransform() {
    const dpr = window.devicePixelRatio || 1;
    const { w, h: hh } = canvasSize();
    const s = app.view.scale;
    ctx.setTransform(dpr * s, 0, 0, -dpr * s, dpr * (w / 2 - app.view.cx * s), dpr * (hh / 2 + app.view.cy * s));
  }

  function setScreenTransform() {
    const dpr = window.devicePixelRatio || 1;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  }

  const px = (n) => n / app.view.scale;

  function shapeCentre(shape) {
    if (!shape || typeof shape !== 'object') return null;
    if (isPt(shape.center)) return shape.center;
    if (isPt(shape.centre)) return shape.centre;
    const pts = arr(shape.points).filter(isPt);
    if (pts.length) {
      return [pts.reduce((a, p) => a + p[0], 0) / pts.length, pts.reduce((a, p) => a + p[1], 0) / pts.length];
    }
    return null;
  }

  // Adds `shape` to the current path, moved by (dx, dy) and scaled about its centre.
  function shapePath(shape, dx, dy, scale) {
    if (!shape || typeof shape !== 'object') return false;
    const k = scale || 1;
    const type = shape.type || shape.shape;
    const c = shapeCentre(shape);
    if (type === 'circle' && c && isNum(shape.radius)) {
      ctx.moveTo(c[0] + dx + shape.radius * k, c[1] + dy);
      ctx.arc(c[0] + dx, c[1] + dy, Math.max(0, shape.radius * k), 0, Math.PI * 2);
      return true;
    }
    if ((type === 'box' || type === 'rect' || type === 'rectangle') && c && isPt(shape.size)) {
      const yaw = isNum(shape.yaw) ? shape.yaw : (isNum(shape.angle) ? shape.angle : 0);
      const hw = (shape.size[0] * k) / 2;
      const hh = (shape.size[1] * k) / 2;
      const cos = Math.cos(yaw);
      const sin = Math.sin(yaw);
      const corners = [[-hw, -hh], [hw, -hh], [hw, hh], [-hw, hh]];
      corners.forEach(([u, v], i) => {
        const x = c[0] + dx + u * cos - v * sin;
        const y = c[1] + dy + u * sin + v * cos;
        if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
      });
      ctx.closePath();
      return true;
    }
    const pts = arr(shape.points).filter(isPt);
    if (pts.length >= 2) {
      const cc = c || [0, 0];
      pts.forEach((p, i) => {
        const x = cc[0] + (p[0] - cc[0]) * k + dx;
        const y = cc[1] + (p[1] - cc[1]) * k + dy;
        if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
      });
      ctx.closePath();
      return true;
    }
    return false;
  }

  // A label is only collected here; drawLabels() places them all once the map is drawn.
  // `rank` orders who gets the preferred spot: robots (0), objects (1), bins (2), places (3).
  function label(text, x, y, colour, rank) {
    if (!el.showLabels.checked || !text) return;
    const [sx, sy] = toScreen(x, y);
    app.pendingLabels.push({ text, sx, sy, colour: colour || '#222', rank: isNum(rank) ? rank : 3 });
  }

  const boxesOverlap = (a, b) => a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + b.h && b.y < a.y + a.h;

  // Greedy placement: each label, in rank order, takes the first free spot among right of its
  // anchor, then one line up or down at a time (alternating), then the same on the left. A label
  // that finds no free spot within LABEL_MAX_SHIFT lines is left out rather than drawn over
  // another. A moved label gets a thin leader line back to its anchor.
  function drawLabels() {
    const labels = app.pendingLabels;
    app.pendingLabels = [];
    setScreenTransform();
    ctx.font = '11px system-ui, sans-serif';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'middle';
    const placed = [];
    const order = labels.map((l, i) => [l, i]).sort((a, b) => a[0].rank - b[0].rank || a[1] - b[1]);
    for (const [l] of order) {
      const w = Math.ceil(ctx.measureText(l.text).width) + 4;
      const hgt = LABEL_LINE_PX - 1;
      let spot = null;
      for (const side of [1, -1]) {
        for (let k = 0; k <= 2 * LABEL_MAX_SHIFT && !spot; k += 1) {
          const shift = k === 0 ? 0 : (k % 2 ? -1 : 1) * Math.ceil(k / 2);
          const cy = l.sy - 8 + shift * LABEL_LINE_PX;
          const x = side > 0 ? l.sx + 4 : l.sx - 4 - w;
          const box = { x, y: cy - hgt / 2, w, h: hgt };
          if (!placed.some((p) => boxesOverlap(p, box))) spot = { box, cy, shift };
        }
        if (spot) break;
      }
      if (!spot) continue;
      placed.push({ ...spot.box, text: l.text });
      if (spot.shift !== 0 || spot.box.x < l.sx) {
        ctx.beginPath();
        ctx.moveTo(l.sx, l.sy);
        ctx.lineTo(spot.box.x < l.sx ? spot.box.x + spot.box.w : spot.box.x, spot.cy);
        ctx.strokeStyle = 'rgba(40, 40, 40, 0.45)';
        ctx.lineWidth = 1;
        ctx.stroke();
      }
      ctx.lineWidth = 3;
      ctx.strokeStyle = 'rgba(255, 255, 255, 0.85)';
      ctx.strokeText(l.text, spot.box.x + 2, spot.cy);
      ctx.fillStyle = l.colour;
      ctx.fillText(l.text, spot.box.x + 2, spot.cy);
    }
    app.labelBoxes = placed;
    setWorldTransform();
  }

  function robotsNow() {
    return arr(app.state && app.state.robots).filter((r) => r && Array.isArray(r.pose) && isPt(r.pose));
  }

  function objectPositions() {
    const m = new Map();
    for (const o of arr(app.state && app.state.objects)) {
      if (o && typeof o.name === 'string') m.set(o.name, o);
    }
    return m;
  }

  function draw() {
    app.pendingLabels = [];
    app.labelBoxes = [];
    const dpr = window.devicePixelRatio || 1;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.clearRect(0, 0, el.canvas.width, el.canvas.height);
    ctx.fillStyle = '#0c0e11';
    ctx.fillRect(0, 0, el.canvas.width, el.canvas.height);
    ctx.lineJoin = 'round';
    ctx.lineCap = 'round';
    const world = app.world;
    setScreenTransform();
    if (!world) {
      ctx.fillStyle = '#9aa3b2';
      ctx.font = '14px system-ui, sans-serif';
      ctx.textAlign = 'center';
      const { w, h: hh } = canvasSize();
      ctx.fillText('waiting for the world…', w / 2, hh / 2);
      app.drawCount += 1;
      return;
    }
    setWorldTransform();
    const { min, max } = worldBounds();

    // Floor, a 1 m grid, and the walls at the bounds.
    ctx.fillStyle = '#ebe8e1';
    ctx.fillRect(min[0], min[1], max[0] - min[0], max[1] - min[1]);
    ctx.beginPath();
    for (let x = Math.ceil(min[0]); x <= max[0]; x += 1) { ctx.moveTo(x, min[1]); ctx.lineTo(x, max[1]); }
    for (let y = Math.ceil(min[1]); y <= max[1]; y += 1) { ctx.moveTo(min[0], y); ctx.lineTo(max[0], y); }
    ctx.strokeStyle = 'rgba(0, 0, 0, 0.07)';
    ctx.lineWidth = px(1);
    ctx.stroke();
    ctx.strokeStyle = '#3a3f47';
    ctx.lineWidth = px(4);
    ctx.strokeRect(min[0], min[1], max[0] - min[0], max[1] - min[1]);

    // Floor lines.
    const lg = world.line_graph || {};
    const nodeList = arr(lg.nodes);
    const nodes = new Map();
    for (const n of nodeList) if (n && isPt(n.position)) nodes.set(n.name, n.position);
    // An edge end is a node index (what the server sends) or a node name.
    const node = (ref) => (isNum(ref) ? (nodeList[ref] && isPt(nodeList[ref].position) ? nodeList[ref].position : null) : nodes.get(ref));
    const used = new Set();
    ctx.beginPath();
    for (const e of arr(lg.edges)) {
      const ra = Array.isArray(e) ? e[0] : e && e.from;
      const rb = Array.isArray(e) ? e[1] : e && e.to;
      const a = node(ra);
      const b = node(rb);
      if (a && b) { ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); used.add(a); used.add(b); }
    }
    ctx.strokeStyle = '#e2b714';
    ctx.lineWidth = isNum(lg.width) ? Math.max(lg.width, px(2)) : Math.max(0.04, px(2));
    ctx.stroke();
    for (const p of used) {
      ctx.beginPath();
      ctx.arc(p[0], p[1], px(2.5), 0, Math.PI * 2);
      ctx.fillStyle = '#a8860b';
      ctx.fill();
    }

    // Bins (floor zones: filled in their colour, outlined).
    for (const b of arr(world.bins)) {
      ctx.beginPath();
      if (!shapePath(b && b.shape, 0, 0)) continue;
      ctx.fillStyle = colourCss(b.colour, 0.35);
      ctx.fill();
      ctx.strokeStyle = colourCss(b.colour, 1);
      ctx.lineWidth = px(2);
      ctx.stroke();
      const c = shapeCentre(b.shape);
      if (c) label(str(b.name), c[0], c[1], '#333', 2);
    }

    // Static obstacles.
    for (const o of arr(world.obstacles)) {
      ctx.beginPath();
      if (!shapePath(o, 0, 0)) continue;
      ctx.fillStyle = o && o.colour ? colourCss(o.colour, 1) : '#5b616b';
      ctx.fill();
      ctx.strokeStyle = '#2c3036';
      ctx.lineWidth = px(1.5);
      ctx.stroke();
    }

    // Places (labelled dots; the dock as a charging pad).
    for (const p of arr(world.places)) {
      if (!p || !isPt(p.position)) continue;
      const [x, y] = p.position;
      const isDock = str(p.kind).toLowerCase() === 'dock' || str(p.name).toLowerCase() === 'dock';
      if (isDock) {
        const s = Math.max(0.12, px(10));
        ctx.fillStyle = 'rgba(47, 191, 113, 0.25)';
        ctx.fillRect(x - s, y - s, 2 * s, 2 * s);
        ctx.strokeStyle = '#1f8f52';
        ctx.lineWidth = px(2);
        ctx.strokeRect(x - s, y - s, 2 * s, 2 * s);
        ctx.beginPath();
        ctx.moveTo(x + s * 0.2, y + s * 0.7);
        ctx.lineTo(x - s * 0.3, y);
        ctx.lineTo(x + s * 0.15, y);
        ctx.lineTo(x - s * 0.2, y - s * 0.7);
        ctx.stroke();
      } else if (p.kind === 'line_node') {
        ctx.beginPath();
        ctx.arc(x, y, px(3), 0, Math.PI * 2);
        ctx.fillStyle = '#a8860b';
        ctx.fill();
      } else {
        ctx.beginPath();
        ctx.arc(x, y, px(4.5), 0, Math.PI * 2);
        ctx.fillStyle = '#6a4bc4';
        ctx.fill();
        ctx.strokeStyle = '#fff';
        ctx.lineWidth = px(1.5);
        ctx.stroke();
      }
      label(str(p.name), x, y, isDock ? '#1f6f42' : (p.kind === 'line_node' ? '#7a6210' : '#4a3391'), 3);
    }

    const robots = robotsNow();
    const robotsByName = new Map(robots.map((r) => [r.name, r]));

    // Trails: where each robot has been since the page loaded.
    for (const trail of app.trails.values()) {
      if (trail.length < 2) continue;
      ctx.beginPath();
      trail.forEach((p, i) => (i === 0 ? ctx.moveTo(p[0], p[1]) : ctx.lineTo(p[0], p[1])));
      ctx.strokeStyle = 'rgba(74, 163, 255, 0.45)';
      ctx.lineWidth = px(2);
      ctx.stroke();
    }

    // Planned paths.
    if (el.showPath.checked) {
      for (const r of robots) {
        const path = arr(r.path).filter(isPt);
        if (path.length < 2) continue;
        ctx.beginPath();
        path.forEach((p, i) => (i === 0 ? ctx.moveTo(p[0], p[1]) : ctx.lineTo(p[0], p[1])));
        ctx.setLineDash([px(6), px(4)]);
        ctx.strokeStyle = '#0b8fb3';
        ctx.lineWidth = px(2);
        ctx.stroke();
        ctx.setLineDash([]);
        const end = path[path.length - 1];
        ctx.beginPath();
        ctx.arc(end[0], end[1], px(4), 0, Math.PI * 2);
        ctx.strokeStyle = '#0b8fb3';
        ctx.stroke();
      }
    }

    // LiDAR: faint rays and red hit points.
    if (el.showLidar.checked) {
      for (const r of robots) {
        const scan = r.scan;
        if (!scan || !Array.isArray(scan.ranges)) continue;
        const a0 = isNum(scan.angle_min) ? scan.angle_min : 0;
        const da = isNum(scan.angle_increment) ? scan.angle_increment : (2 * Math.PI) / Math.max(1, scan.ranges.length);
        const [x, y, yaw] = [r.pose[0], r.pose[1], isNum(r.pose[2]) ? r.pose[2] : 0];
        const hits = [];
        // Every hit is a point; only about 90 rays are drawn, so they do not merge into a blob.
        const every = Math.max(1, Math.ceil(scan.ranges.length / 90));
        ctx.beginPath();
        scan.ranges.forEach((range, i) => {
          if (!isNum(range)) return;
          const a = yaw + a0 + i * da;
          const hx = x + range * Math.cos(a);
          const hy = y + range * Math.sin(a);
          if (i % every === 0) {
            ctx.moveTo(x, y);
            ctx.lineTo(hx, hy);
          }
          hits.push([hx, hy]);
        });
        ctx.strokeStyle = 'rgba(239, 79, 79, 0.12)';
        ctx.lineWidth = px(1);
        ctx.stroke();
        ctx.fillStyle = 'rgba(214, 40, 40, 0.9)';
        const d = px(2.2);
        for (const p of hits) ctx.fillRect(p[0] - d / 2, p[1] - d / 2, d, d);
      }
    }

    // Objects, where the latest state frame says they are; a held object rides at the gripper.
    const positions = objectPositions();
    for (const o of arr(world.objects)) {
      if (!o || !o.shape) continue;
      const live = positions.get(o.name);
      const heldBy = live && 'held_by' in live ? live.held_by : o.held_by;
      const c0 = shapeCentre(o.shape);
      if (!c0) continue;
      let target = live && isPt(live.position) ? live.position : c0;
      let k = 1;
      if (heldBy) {
        const robot = robotsByName.get(heldBy) || (robots.length === 1 ? robots[0] : null);
        if (!robot) continue; // held by something we cannot see: hide it
        const yaw = isNum(robot.pose[2]) ? robot.pose[2] : 0;
        const reach = (isNum(robot.radius) ? robot.radius : DEFAULT_ROBOT_RADIUS) + 0.04;
        target = [robot.pose[0] + reach * Math.cos(yaw), robot.pose[1] + reach * Math.sin(yaw)];
        k = 0.9;
      }
      ctx.beginPath();
      if (!shapePath(o.shape, target[0] - c0[0], target[1] - c0[1], k)) continue;
      ctx.fillStyle = colourCss(o.colour, 1);
      ctx.fill();
      ctx.strokeStyle = heldBy ? '#ffffff' : 'rgba(0, 0, 0, 0.6)';
      ctx.lineWidth = px(heldBy ? 2 : 1);
      ctx.stroke();
      // Tiny objects (3 cm balls) vanish when zoomed out: add a screen-size halo.
      const minR = px(4);
      if (isNum(o.shape.radius) && o.shape.radius < minR) {
        ctx.beginPath();
        ctx.arc(target[0], target[1], minR, 0, Math.PI * 2);
        ctx.fillStyle = colourCss(o.colour, 1);
        ctx.fill();
        ctx.strokeStyle = 'rgba(0, 0, 0, 0.6)';
        ctx.stroke();
      }
      if (!heldBy) label(str(o.name), target[0], target[1], '#333', 1);
    }

    // Robots: a disc with a heading arrow.
    for (const r of robots) {
      const [x, y] = r.pose;
      const yaw = isNum(r.pose[2]) ? r.pose[2] : 0;
      const rad = isNum(r.radius) ? r.radius : DEFAULT_ROBOT_RADIUS;
      ctx.beginPath();
      ctx.arc(x, y, rad, 0, Math.PI * 2);
      ctx.fillStyle = r.colour ? colourCss(r.colour, 1) : '#2a2d33';
      ctx.fill();
      ctx.strokeStyle = app.estop ? '#ef4f4f' : '#4aa3ff';
      ctx.lineWidth = px(app.estop ? 3 : 2);
      ctx.stroke();
      const c = Math.cos(yaw);
      const s = Math.sin(yaw);
      const tip = [x + rad * 0.95 * c, y + rad * 0.95 * s];
      const back = rad * 0.45;
      const wide = rad * 0.5;
      ctx.beginPath();
      ctx.moveTo(tip[0], tip[1]);
      ctx.lineTo(x - back * c - wide * s, y - back * s + wide * c);
      ctx.lineTo(x - back * 0.3 * c, y - back * 0.3 * s);
      ctx.lineTo(x - back * c + wide * s, y - back * s - wide * c);
      ctx.closePath();
      ctx.fillStyle = '#f5f7fa';
      ctx.fill();
      label(str(r.name), x + rad, y + rad, '#0b4f8a', 0);
    }
    drawLabels();

    // Screen-space overlays: a scale bar and the e-stop warning.
    setScreenTransform();
    const { w, h: hh } = canvasSize();
    const barM = niceLength(80 / app.view.scale);
    const barPx = barM * app.view.scale;
    ctx.fillStyle = 'rgba(12, 14, 17, 0.7)';
    ctx.fillRect(6, hh - 36, barPx + 14, 30);
    ctx.strokeStyle = '#e6e9ee';
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(12, hh - 14); ctx.lineTo(12 + barPx, hh - 14);
    ctx.moveTo(12, hh - 18); ctx.lineTo(12, hh - 10);
    ctx.moveTo(12 + barPx, hh - 18); ctx.lineTo(12 + barPx, hh - 10);
    ctx.stroke();
    ctx.fillStyle = '#e6e9ee';
    ctx.font = '11px system-ui, sans-serif';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'bottom';
    ctx.fillText(`${barM} m`, 12, hh - 20);
    if (app.estop) {
      ctx.font = 'bold 22px system-ui, sans-serif';
      ctx.textAlign = 'center';
      ctx.textBaseline = 'top';
      ctx.fillStyle = 'rgba(239, 79, 79, 0.92)';
      ctx.fillRect(w / 2 - 130, 10, 260, 36);
      ctx.fillStyle = '#fff';
      ctx.fillText('E-STOP LATCHED', w / 2, 16);
    }
    void dpr;
    app.drawCount += 1;
    app.worldDrawn = true;
    el.canvas.dataset.drawn = 'true';
  }

  function niceLength(m) {
    const p = 10 ** Math.floor(Math.log10(Math.max(m, 1e-6)));
    for (const k of [1, 2, 5, 10]) if (k * p >= m) return +(k * p).toPrecision(3);
    return +(10 * p).toPrecision(3);
  }

  function initViewControls() {
    let drag = null;
    el.canvas.addEventListener('pointerdown', (e) => {
      drag = { x: e.clientX, y: e.clientY, cx: app.view.cx, cy: app.view.cy };
      el.canvas.setPointerCapture(e.pointerId);
      el.canvas.classList.add('dragging');
    });
    el.canvas.addEventListener('pointermove', (e) => {
      const r = el.canvas.getBoundingClientRect();
      const [wx, wy] = toWorld(e.clientX - r.left, e.clientY - r.top);
      el.cursorPos.textContent = `x ${wx.toFixed(2)}  y ${wy.toFixed(2)} m`;
      if (!drag) return;
      app.view.cx = drag.cx - (e.clientX - drag.x) / app.view.scale;
      app.view.cy = drag.cy + (e.clientY - drag.y) / app.view.scale;
      app.view.userMoved = true;
      requestDraw();
    });
    const end = () => { drag = null; el.canvas.classList.remove('dragging'); };
    el.canvas.addEventListener('pointerup', end);
    el.canvas.addEventListener('pointercancel', end);
    el.canvas.addEventListener('pointerleave', () => { el.cursorPos.textContent = ''; });
    el.canvas.addEventListener('wheel', (e) => {
      e.preventDefault();
      const r = el.canvas.getBoundingClientRect();
      const sx = e.clientX - r.left;
      const sy = e.clientY - r.top;
      const [wx, wy] = toWorld(sx, sy);
      const factor = Math.exp(-e.deltaY * 0.0015);
      const s = Math.min(5000, Math.max(2, app.view.scale * factor));
      const { w, h: hh } = canvasSize();
      // Keep the point under the cursor fixed while zooming.
      app.view.scale = s;
      app.view.cx = wx - (sx - w / 2) / s;
      app.view.cy = wy + (sy - hh / 2) / s;
      app.view.userMoved = true;
      requestDraw();
    }, { passive: false });
    el.fit.addEventListener('click', () => { app.view.userMoved = false; fitView(); requestDraw(); });
    for (const c of [el.showLidar, el.showPath, el.showLabels]) c.addEventListener('change', requestDraw);
    window.addEventListener('resize', () => { resizeCanvas(); drawCharts(); });
    if (window.ResizeObserver) {
      // The panel can change size without the window doing so (a scroll bar appears, fonts load).
      new ResizeObserver(() => resizeCanvas()).observe(el.canvas);
    }
    if (window.matchMedia) {
      // Re-render sharply when the window moves to a screen with another pixel ratio.
      const watch = () => {
        const mq = window.matchMedia(`(resolution: ${window.devicePixelRatio || 1}dppx)`);
        const onChange = () => { resizeCanvas(); drawCharts(); watch(); };
        if (mq.addEventListener) mq.addEventListener('change', onChange, { once: true });
      };
      watch();
    }
  }

  let worldTimer = null;
  async function loadWorld() {
    clearTimeout(worldTimer);
    const r = await api('GET', '/world');
    if (!r.ok || !r.data || typeof r.data !== 'object') {
      worldTimer = setTimeout(loadWorld, 2000);
      return;
    }
    const first = !app.world;
    app.world = r.data;
    el.worldName.textContent = `world: ${str(r.data.name) || 'unnamed'}`;
    if (r.data.scene3d && typeof r.data.scene3d === 'object' && !app.view3d) mountView3d(r.data.scene3d);
    if (first && !app.view.userMoved) fitView();
    requestDraw();
  }

  // ---------------------------------------------------------------- the library

  // The titles on the 3-D world's spines, to mark the hits that stand in this world.
  function shelfTitles() {
    const bodies = app.world && app.world.scene3d && Array.isArray(app.world.scene3d.bodies) ? app.world.scene3d.bodies : [];
    const key = (t) => String(t || '').split(':')[0].trim().toLowerCase();
    return new Map(bodies.filter((b) => typeof b.label === 'string' && b.label).map((b) => [key(b.label), str(b.name)]));
  }

  async function searchBooks(query) {
    el.bookHits.textContent = '';
    el.bookHits.dataset.state = 'searching';
    const r = await api('GET', `/books?q=${encodeURIComponent(query)}&k=5`);
    if (!r.ok || !r.data || !Array.isArray(r.data.hits)) {
      el.bookHits.dataset.state = 'error';
      el.bookHits.append(h('li', { class: 'muted' }, errorText(r)));
      return;
    }
    const here = shelfTitles();
    const key = (t) => String(t || '').split(':')[0].trim().toLowerCase();
    const lit = [];
    r.data.hits.forEach((hit) => {
      const b = hit.book || {};
      const object = here.get(key(b.title));
      if (object) lit.push(b.title);
      el.bookHits.append(h('li', { 'data-testid': 'book-hit', 'data-id': str(b.id), 'data-here': object ? 'true' : 'false' },
        h('span', { class: 'book-title' }, str(b.title)), ' — ', str(b.author), ` (${Number(b.year) || ''})`,
        object ? h('span', { class: 'pill pill-on small', title: `in this world: ${object}` }, 'here') : ''));
    });
    if (!r.data.hits.length) el.bookHits.append(h('li', { class: 'muted' }, 'no book matches'));
    if (r.data.note) el.bookHits.append(h('li', { class: 'muted small' }, `by keyword only: ${str(r.data.note)}`));
    el.bookHits.dataset.mode = str(r.data.mode);
    el.bookHits.dataset.state = 'done';
    if (app.view3d && app.view3d.highlight) app.view3d.highlight(lit);
  }

  // ---------------------------------------------------------------- 3-D view (the arm world)

  // A world with solids (`scene3d`) is drawn in 3-D by view3d.js (three.js, loaded only then);
  // the map from above stays one click away.
  function mountView3d(scene3d) {
    app.view3d = { pending: true };
    import('/assets/view3d.js').then((m) => {
      el.view3d.hidden = false;
      el.canvas.parentElement.hidden = true;
      el.viewToggle.hidden = false;
      el.viewToggle.textContent = 'map';
      app.view3d = m.mount(el.view3d, scene3d);
      if (app.lastPoses) app.view3d.update(app.lastPoses);
      startCameras();
    }).catch((e) => {
      app.view3d = null;
      app.lastError = { view3d: String(e && e.message) };
      showBanner(`the 3-D view could not start: ${String(e && e.message)}`, 'warn');
    });
  }

  // The robot's cameras beside the 3-D view: each image fetched twice a second while the page
  // is visible (the server renders them only while someone asks).
  const CAMERA_POLL_MS = 500;
  async function startCameras() {
    const r = await api('GET', '/cameras');
    const list = r.ok && r.data && Array.isArray(r.data.cameras) ? r.data.cameras : [];
    if (!list.length) return;
    const shown = new Map();
    el.cameras.replaceChildren(...list.map((c) => {
      const img = h('img', { alt: `${str(c.name)} camera`, 'data-camera': str(c.name) });
      shown.set(str(c.name), img);
      return h('figure', {}, img, h('figcaption', {}, `${str(c.name)} camera`));
    }));
    el.cameras.hidden = false;
    const tick = async () => {
      if (!document.hidden) {
        for (const [name, img] of shown) {
          try {
            const res = await fetch(`${API}/cameras/${encodeURIComponent(name)}.png`, {
              headers: app.token ? { Authorization: `Bearer ${app.token}` } : {},
            });
            if (!res.ok) continue;
            const url = URL.createObjectURL(await res.blob());
            const old = img.dataset.url;
            img.src = url;
            img.dataset.url = url;
            img.dataset.loads = String((Number(img.dataset.loads) || 0) + 1);
            if (old) URL.revokeObjectURL(old);
          } catch (_) { /* the next tick tries again */ }
        }
      }
      setTimeout(tick, CAMERA_POLL_MS);
    };
    tick();
  }

  function toggleView() {
    const to3d = el.view3d.hidden;
    el.view3d.hidden = !to3d;
    el.canvas.parentElement.hidden = to3d;
    el.viewToggle.textContent = to3d ? 'map' : '3-D';
    if (to3d && app.view3d && app.view3d.resize) app.view3d.resize();
    else { resizeCanvas(); requestDraw(); }
  }

  // Joints in degrees (the gripper's opening in mm), efforts in N·m (N), the wrist force in N.
  function renderJoints(joints, wrench) {
    if (!joints || !Array.isArray(joints.names)) return;
    const rows = [h('tr', {}, h('th', {}, 'joint'), h('th', {}, 'position'), h('th', {}, 'effort'))];
    joints.names.forEach((name, i) => {
      const p = Array.isArray(joints.positions) ? joints.positions[i] : null;
      const e = Array.isArray(joints.efforts) ? joints.efforts[i] : null;
      const prismatic = /gripper|finger/.test(str(name));
      const pos = !isNum(p) ? '?' : (prismatic ? `${(p * 1000).toFixed(1)} mm` : `${((p * 180) / Math.PI).toFixed(1)}°`);
      const eff = !isNum(e) ? '' : `${e.toFixed(2)} ${prismatic ? 'N' : 'N·m'}`;
      rows.push(h('tr', { 'data-joint': str(name) }, h('td', {}, str(name)), h('td', {}, pos), h('td', {}, eff)));
    });
    if (wrench && Array.isArray(wrench.force_n) && wrench.force_n.every(isNum)) {
      const f = wrench.force_n;
      rows.push(h('tr', { 'data-joint': 'wrench' }, h('td', {}, `wrist F (${str(wrench.frame)})`),
        h('td', {}, `${Math.hypot(f[0], f[1], f[2]).toFixed(2)} N`),
        h('td', {}, f.map((v) => v.toFixed(1)).join(' '))));
    }
    el.joints.replaceChildren(...rows);
    el.joints.hidden = false;
  }

  // A state or motion frame's 3-D part.
  function on3d(frame) {
    if (!Array.isArray(frame.poses3d)) return;
    app.lastPoses = frame.poses3d;
    if (app.view3d && app.view3d.update) app.view3d.update(frame.poses3d);
    renderJoints(frame.joints, frame.wrench);
    if (isNum(frame.t_s)) el.simTime.textContent = `sim t = ${frame.t_s.toFixed(1)} s`;
  }

  // ---------------------------------------------------------------- WebSocket

  function setWsStatus(status, detail) {
    app.ws.status = status;
    el.wsStatus.dataset.state = status;
    el.wsStatus.textContent = detail || status;
    el.wsStatus.className = `pill ${status === 'connected' ? 'pill-on' : 'pill-off'}`;
  }

  function connectWs() {
    clearTimeout(app.ws.timer);
    const proto = window.location.protocol === 'https:' ? 'wss:' : 'ws:';
    let socket;
    try {
      // A browser cannot put headers on a WebSocket: the token rides in the query.
      const query = app.token ? `?token=${encodeURIComponent(app.token)}` : '';
      socket = new WebSocket(`${proto}//${window.location.host}${API}/ws${query}`);
    } catch (_) {
      scheduleReconnect();
      return;
    }
    app.ws.socket = socket;
    setWsStatus('connecting', 'connecting…');
    socket.onopen = () => {
      app.ws.attempts = 0;
      setWsStatus('connected', 'live');
      // After a reconnect the server may have restarted: refresh everything once.
      loadWorld();
      refreshTasks();
      refreshMetrics();
      refreshAlerts();
    };
    socket.onmessage = (ev) => handleFrame(ev.data);
    socket.onclose = () => {
      if (app.ws.socket !== socket) return;
      app.ws.socket = null;
      scheduleReconnect();
    };
    socket.onerror = () => { /* onclose follows and reconnects */ };
  }

  function scheduleReconnect() {
    // Exponential backoff with jitter, 0.5 s → 10 s, so a restarting server is not hammered.
    const base = Math.min(10000, 500 * 2 ** app.ws.attempts);
    const delay = Math.round(base * (0.75 + Math.random() * 0.5));
    app.ws.attempts += 1;
    setWsStatus('disconnected', `offline — retrying in ${(delay / 1000).toFixed(1)} s`);
    app.ws.timer = setTimeout(connectWs, delay);
  }

  function handleFrame(data) {
    let frame;
    try { frame = JSON.parse(typeof data === 'string' ? data : ''); } catch (_) { frame = null; }
    app.ws.frames += 1;
    if (!frame || typeof frame !== 'object') { app.ws.unknown += 1; return; }
    try {
      switch (frame.type) {
        case 'state': onState(frame); on3d(frame); break;
        case 'motion': app.ws.motionFrames = (app.ws.motionFrames || 0) + 1; on3d(frame); break;
        case 'task': if (frame.task && typeof frame.task === 'object') onTaskFrame(frame.task); break;
        case 'event': onEventFrame(frame); break;
        case 'alerts': renderAlerts(frame.active); break;
        case 'gesture': onGesture(frame); break;
        default: app.ws.unknown += 1;
      }
    } catch (e) {
      app.ws.unknown += 1;
      app.lastError = { frame: String(e && e.message) };
      console.warn('frame', e);
    }
  }

  function onState(frame) {
    app.state = frame;
    app.ws.stateFrames += 1;
    if (typeof frame.estop === 'boolean') {
      // Right after the button's POST answered, a frame built before it may still say the old
      // value: keep the acknowledged state until a frame agrees or a second has passed.
      const pending = app.estopPending;
      if (pending && frame.estop !== pending.engaged && Date.now() < pending.until) {
        // stale frame: ignore its e-stop field
      } else {
        app.estopPending = null;
        setEstop(frame.estop);
      }
    }
    for (const r of robotsNow()) {
      let trail = app.trails.get(r.name);
      if (!trail) { trail = []; app.trails.set(r.name, trail); }
      const last = trail[trail.length - 1];
      if (!last || Math.hypot(last[0] - r.pose[0], last[1] - r.pose[1]) > 0.01) {
        trail.push([r.pose[0], r.pose[1]]);
        if (trail.length > 2000) trail.splice(0, trail.length - 2000);
      }
    }
    if (isNum(frame.t_s)) el.simTime.textContent = `sim t = ${frame.t_s.toFixed(1)} s`;
    el.robotInfo.textContent = robotsNow().map((r) => {
      const yaw = isNum(r.pose[2]) ? ((r.pose[2] * 180) / Math.PI).toFixed(0) : '?';
      const held = r.holding ? ` holding ${r.holding}` : '';
      const vel = Array.isArray(r.velocity) && r.velocity.every(isNum)
        ? ` v ${r.velocity[0].toFixed(2)} m/s ω ${r.velocity[1].toFixed(2)} rad/s`
        : (isNum(r.speed_mps) ? ` v ${r.speed_mps.toFixed(2)} m/s` : '');
      // A fleet's robots say what they do and which task they run.
      const state = r.state ? ` ${str(r.state)}` : '';
      const task = isNum(r.task) ? ` task #${r.task}` : '';
      return `${str(r.name)}:${state}${task} x ${r.pose[0].toFixed(2)} y ${r.pose[1].toFixed(2)} θ ${yaw}°${vel}${held}`;
    }).join('   ');
    requestDraw();
  }

  function onTaskFrame(task) {
    if (!isNum(task.id)) return;
    const prev = app.tasks.get(task.id);
    // On an older page only the tasks shown there are updated; a new task belongs to page one.
    if (app.offset === 0 || prev) upsertTask(task);
    if (app.selected === task.id) {
      if (FINISHED.has(task.status) && (!prev || prev.status !== task.status)) loadDetail(task.id);
      else renderDetail();
    }
    if (FINISHED.has(task.status)) refreshMetrics();
    speakTaskReply(task);
  }

  function onEventFrame(frame) {
    const id = frame.task_id;
    if (!isNum(id) || !frame.event || typeof frame.event !== 'object') { app.ws.unknown += 1; return; }
    let list = app.liveEvents.get(id);
    if (!list) {
      list = [];
      app.liveEvents.set(id, list);
      // Keep live logs of the last few tasks only; finished ones reload theirs from the report.
      if (app.liveEvents.size > 20) app.liveEvents.delete(app.liveEvents.keys().next().value);
    }
    list.push(frame.event);
    if (list.length > MAX_LIVE_EVENTS) list.splice(0, list.length - MAX_LIVE_EVENTS);
    if (app.selected === id && !(app.detail && app.detail.report)) scheduleDetailRender();
  }

  let detailRenderTimer = null;
  function scheduleDetailRender() {
    // Transitions can arrive hundreds a second; re-render the panel at most 4 times a second.
    if (detailRenderTimer) return;
    detailRenderTimer = setTimeout(() => { detailRenderTimer = null; renderDetail(); }, 250);
  }

  // ---------------------------------------------------------------- e-stop

  function setEstop(engaged) {
    app.estop = !!engaged;
    el.estopState.dataset.engaged = String(app.estop);
    el.estopState.textContent = app.estop ? 'E-STOP LATCHED' : 'e-stop released';
    el.estopReset.classList.toggle('attention', app.estop);
    document.body.classList.toggle('estop-latched', app.estop);
    requestDraw();
  }

  async function postEstop(engaged) {
    const r = await api('POST', '/estop', { engaged });
    if (r.ok && r.data && typeof r.data.engaged === 'boolean') {
      app.estopPending = { engaged: r.data.engaged, until: Date.now() + 1000 };
      setEstop(r.data.engaged);
    }
    else if (!r.ok && r.status !== 401) showBanner(`e-stop request failed: ${errorText(r)}`, 'error');
  }

  // ---------------------------------------------------------------- commands

  function describeQuery(q) {
    if (!q || typeof q !== 'object') return 'something';
    if (q.name) return str(q.name).replace(/_/g, ' ');
    const sel = { any: 'any', nearest: 'the nearest', farthest: 'the farthest', left_most: 'the left-most',
      right_most: 'the right-most', all: 'all', the: 'the' }[q.selector] || 'the';
    const words = [sel, q.size, q.colour, q.kind ? (q.selector === 'all' ? `${q.kind}s` : q.kind)
      : (q.selector === 'all' ? 'objects' : 'object')].filter(Boolean);
    let s = words.join(' ');
    if (q.near) s += ` ${describeLocation(q.near)}`;
    return s;
  }

  function describeLocation(l) {
    if (!l || typeof l !== 'object') return 'somewhere';
    switch (l.kind) {
      case 'bin': return l.colour ? `the ${l.colour} bin` : (l.name ? str(l.name).replace(/_/g, ' ') : 'the matching bin');
      case 'place': return str(l.name).replace(/_/g, ' ');
      case 'point': return `(${l.x}, ${l.y})`;
      case 'next_to': return `next to ${describeQuery(l.object)}`;
      case 'home': return 'home';
      case 'dock': return 'the dock';
      case 'there': return 'there';
      default: return str(l.kind) || 'somewhere';
    }
  }

  function describeStep(s) {
    if (!s || typeof s !== 'object') return '?';
    switch (s.action) {
      case 'pick': return `pick up ${describeQuery(s.object)}`;
      case 'place': return `put ${s.object ? describeQuery(s.object) : 'what it holds'} → ${describeLocation(s.target)}`;
      case 'bring': return `bring ${describeQuery(s.object)} → ${describeLocation(s.target)}`;
      case 'navigate': return `go to ${describeLocation(s.target)}`;
      case 'find': return `find ${describeQuery(s.object)}`;
      case 'sort': return `sort ${describeQuery(s.objects)} into their bins`;
      case 'follow_line': return `follow the line to ${describeLocation(s.target)}`;
      case 'stop': return 'stop';
      case 'wait': return `wait ${isNum(s.seconds) ? s.seconds : '?'} s`;
      case 'return': return 'return home';
      case 'charge': return 'charge at the dock';
      default: return str(s.action) || '?';
    }
  }

  function describeSpec(spec) {
    const steps = arr(spec && spec.steps);
    return steps.length ? steps.map(describeStep).join(', then ') : '(no steps)';
  }

  function reply(kind, ...content) {
    el.parseReply.dataset.kind = kind;
    el.parseReply.textContent = '';
    el.parseReply.append(...content);
  }

  function showClarification(error) {
    const sugg = arr(error && error.suggestions).map(str).filter(Boolean);
    const box = sugg.length
      ? h('div', { class: 'suggestions', 'data-testid': 'suggestions' }, h('span', { class: 'muted' }, 'try: '), sugg.map((s) => h('button', {
        type: 'button', 'data-testid': 'suggestion', 'aria-label': `use suggestion: ${s}`,
        // The chip is the answer: send it, as if typed and sent.
        onclick: () => { el.commandInput.value = s; submitCommand(s); },
      }, s)))
      : null;
    el.parseReply.dataset.clarification = str(error && error.kind);
    reply('clarification', h('span', { 'data-testid': 'clarification' }, str(error && error.message) || 'I did not understand.'), box);
  }

  let submitting = false;
  async function submitCommand(text) {
    const command = text.trim();
    if (!command) { reply('error', 'Type a command first, e.g. “go to the dock”.'); return; }
    if (submitting) return;
    submitting = true;
    el.commandSubmit.disabled = true;
    try {
      reply('pending', 'parsing…');
      const p = await api('POST', '/parse', { command, session: app.session });
      if (!p.ok) {
        if (p.status === 422) showClarification(p.error);
        else reply('error', errorText(p));
        return;
      }
      // A question about the world comes back answered; nothing is queued.
      if (p.data && typeof p.data.answer === 'string') {
        reply('answer', h('span', { 'data-testid': 'answer' }, p.data.answer));
        return;
      }
      const summary = describeSpec(p.data && p.data.spec);
      reply('pending', `Understood: ${summary} — submitting…`);
      const t = await api('POST', '/tasks', { command, session: app.session });
      if (!t.ok) {
        if (t.status === 422) showClarification(t.error);
        else reply('error', errorText(t));
        return;
      }
      const task = t.data || {};
      if (isNum(task.id)) {
        speech.mine.add(task.id);
        upsertTask(task);
        speakTaskReply(app.tasks.get(task.id) || task);
        selectTask(task.id);
      }
      reply('ok', `Understood: ${summary}. Task #${str(task.id)} is ${str(task.status) || 'queued'}.`);
      el.commandInput.value = '';
    } finally {
      submitting = false;
      el.commandSubmit.disabled = false;
    }
  }

  // ---------------------------------------------------------------- speech
  // Push-to-talk: click to record from the microphone, click again (or wait MAX_TALK_S) to send.
  // The page records raw PCM through Web Audio and sends it as a 16-bit WAV, which the server
  // reads at any rate. Replies about the tasks this page submitted are spoken unless muted.
  const MAX_TALK_S = 8;
  const speech = { rec: null, played: 0, lastHeard: null, mine: new Set(), spoken: new Set(), muted: false, gestures: [] };
  try { speech.muted = localStorage.getItem('ferrobot.mute') === '1'; } catch (_) { speech.muted = false; }

  function wavBytes(chunks, rate) {
    const n = chunks.reduce((a, c) => a + c.length, 0);
    const buf = new ArrayBuffer(44 + 2 * n);
    const v = new DataView(buf);
    const text = (o, s) => { for (let i = 0; i < s.length; i++) v.setUint8(o + i, s.charCodeAt(i)); };
    text(0, 'RIFF'); v.setUint32(4, 36 + 2 * n, true); text(8, 'WAVEfmt ');
    v.setUint32(16, 16, true); v.setUint16(20, 1, true); v.setUint16(22, 1, true);
    v.setUint32(24, rate, true); v.setUint32(28, 2 * rate, true); v.setUint16(32, 2, true); v.setUint16(34, 16, true);
    text(36, 'data'); v.setUint32(40, 2 * n, true);
    let o = 44;
    for (const c of chunks) {
      for (let i = 0; i < c.length; i++, o += 2) v.setInt16(o, Math.max(-1, Math.min(1, c[i])) * 32767, true);
    }
    return new Uint8Array(buf);
  }

  async function startTalking() {
    if (!navigator.mediaDevices || !navigator.mediaDevices.getUserMedia) {
      reply('error', 'This browser gives the page no microphone (it needs https or localhost).');
      return;
    }
    let stream;
    try {
      stream = await navigator.mediaDevices.getUserMedia({ audio: { channelCount: 1, echoCancellation: false } });
    } catch (e) {
      reply('error', `No microphone: ${str(e && e.message) || e}`);
      return;
    }
    const ctx = new (window.AudioContext || window.webkitAudioContext)();
    const source = ctx.createMediaStreamSource(stream);
    const node = ctx.createScriptProcessor(4096, 1, 1);
    const chunks = [];
    node.onaudioprocess = (ev) => chunks.push(new Float32Array(ev.inputBuffer.getChannelData(0)));
    source.connect(node);
    node.connect(ctx.destination);
    speech.rec = { stream, ctx, source, node, chunks, timer: setTimeout(stopTalking, MAX_TALK_S * 1000) };
    el.talkButton.classList.add('recording');
    el.talkButton.setAttribute('aria-pressed', 'true');
    el.talkButton.textContent = 'send';
    reply('pending', 'listening… (click again to send)');
  }

  async function stopTalking() {
    const rec = speech.rec;
    if (!rec) return;
    speech.rec = null;
    clearTimeout(rec.timer);
    rec.node.disconnect();
    rec.source.disconnect();
    rec.stream.getTracks().forEach((t) => t.stop());
    const rate = rec.ctx.sampleRate;
    rec.ctx.close();
    el.talkButton.classList.remove('recording');
    el.talkButton.setAttribute('aria-pressed', 'false');
    el.talkButton.textContent = 'talk';
    reply('pending', 'recognizing…');
    const headers = { 'Content-Type': 'audio/wav' };
    if (app.token) headers.Authorization = `Bearer ${app.token}`;
    let r;
    try {
      r = await fetch(`/api/v1/speech?session=${encodeURIComponent(app.session)}`, { method: 'POST', headers, body: wavBytes(rec.chunks, rate) });
    } catch (e) {
      reply('error', `sending the recording failed: ${e}`);
      return;
    }
    let data = null;
    try { data = await r.json(); } catch (_) { data = null; }
    if (!r.ok && r.status !== 201) {
      if (r.status === 401) showUnauthorized(data && data.error);
      reply('error', str(data && data.error && data.error.message) || `HTTP ${r.status}`);
      return;
    }
    onHeard(data || {});
  }

  function onHeard(data) {
    speech.lastHeard = data;
    const heard = h('span', { 'data-testid': 'heard' }, `heard “${str(data.transcript)}”`);
    const conf = isNum(data.confidence) ? ` (${Math.round(100 * data.confidence)} %)` : '';
    if (data.action === 'task' && data.task && isNum(data.task.id)) {
      speech.mine.add(data.task.id);
      upsertTask(data.task);
      // It may have finished before this answer came (the robot was already there).
      speakTaskReply(app.tasks.get(data.task.id) || data.task);
      selectTask(data.task.id);
      reply('ok', heard, `${conf}: task #${data.task.id} is ${str(data.task.status) || 'queued'}.`);
    } else if (data.action === 'confirm') {
      const yes = h('button', { type: 'button', 'data-testid': 'heard-yes' }, 'yes');
      const no = h('button', { type: 'button', 'data-testid': 'heard-no' }, 'no');
      yes.addEventListener('click', () => submitCommand(str(data.command)));
      no.addEventListener('click', () => reply('answer', 'Then say it again, or type it.'));
      reply('clarification', heard, `${conf}. ${str(data.question)} `, yes, ' ', no);
      say(str(data.question));
    } else if (data.action === 'answer') {
      reply('answer', heard, ': ', h('span', { 'data-testid': 'answer' }, str(data.answer)));
      say(str(data.answer));
    } else {
      reply('clarification', heard, `${conf}. ${str(data.question)}`);
      say(str(data.question));
    }
  }

  async function playWav(path, init) {
    if (speech.muted) return;
    const headers = { ...(init && init.headers) };
    if (app.token) headers.Authorization = `Bearer ${app.token}`;
    try {
      const r = await fetch(path, { ...init, headers });
      if (!r.ok) return;
      const url = URL.createObjectURL(await r.blob());
      const audio = new Audio(url);
      audio.addEventListener('ended', () => URL.revokeObjectURL(url));
      await audio.play();
      speech.played += 1;
    } catch (_) {
      // No audio output (a headless browser without autoplay): the reply is on screen anyway.
    }
  }

  function say(text) {
    if (!text) return Promise.resolve();
    return playWav('/api/v1/speech/say', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ text }) });
  }

  function speakTaskReply(task) {
    if (!speech.mine.has(task.id) || speech.spoken.has(task.id) || !FINISHED.has(task.status)) return;
    speech.spoken.add(task.id);
    playWav(`/api/v1/tasks/${task.id}/speech`);
  }

  // A gesture from any camera (POST /api/v1/gestures): the server already engaged the e-stop for
  // an open palm; here a fist or point opens a voice command, thumbs-up answers "yes" to the
  // question asked, a wave drops it.
  function onGesture(frame) {
    const e = frame.event || {};
    speech.gestures.push({ gesture: str(e.gesture), source: str(frame.source) });
    if (speech.gestures.length > 50) speech.gestures.shift();
    const line = h('span', { 'data-testid': 'gesture' }, `gesture: ${str(e.gesture).replace('_', ' ')} — ${str(e.meaning)}`);
    const pending = speech.lastHeard && speech.lastHeard.action === 'confirm' ? speech.lastHeard : null;
    if (e.gesture === 'thumbs_up' && pending) {
      speech.lastHeard = null;
      submitCommand(str(pending.command));
    } else if (e.gesture === 'wave' && pending) {
      speech.lastHeard = null;
      reply('answer', line);
    } else if ((e.gesture === 'fist' || e.gesture === 'point') && !speech.rec) {
      startTalking();
    } else {
      reply(e.gesture === 'open_palm' ? 'error' : 'answer', line);
    }
  }

  function initSpeech() {
    el.speechMute.checked = speech.muted;
    el.speechMute.addEventListener('change', () => {
      speech.muted = el.speechMute.checked;
      try { localStorage.setItem('ferrobot.mute', speech.muted ? '1' : '0'); } catch (_) { /* private mode */ }
    });
    el.talkButton.addEventListener('click', () => (speech.rec ? stopTalking() : startTalking()));
  }

  // ---------------------------------------------------------------- tasks

  function upsertTask(task) {
    if (!task || !isNum(task.id)) return;
    const prev = app.tasks.get(task.id) || {};
    // A finished task never goes back: the POST's answer ("queued") can arrive after the
    // WebSocket already said it finished (a task that ends at once).
    const stale = FINISHED.has(prev.status) && !FINISHED.has(task.status);
    app.tasks.set(task.id, stale ? { ...task, ...prev } : { ...prev, ...task });
    renderTaskList();
  }

  function sortedTasks() {
    return [...app.tasks.values()].sort((a, b) => b.id - a.id);
  }

  let taskTimer = null;
  async function refreshTasks() {
    clearTimeout(taskTimer);
    const filter = el.taskFilter.value;
    const offset = app.offset;
    const r = await api('GET', `/tasks?limit=${TASK_PAGE}&offset=${offset}${filter ? `&status=${encodeURIComponent(filter)}` : ''}`);
    // The filter or the page changed meanwhile; a newer refresh runs.
    if (filter !== el.taskFilter.value || offset !== app.offset) return;
    if (r.ok && r.data && Array.isArray(r.data.tasks)) {
      const listed = r.data.tasks.filter((t) => t && isNum(t.id));
      const maxId = listed.reduce((m, t) => Math.max(m, t.id), -Infinity);
      const next = new Map();
      // On the first page, keep tasks the WebSocket told us about that are newer than the list.
      if (offset === 0) for (const [id, t] of app.tasks) if (id > maxId) next.set(id, t);
      for (const t of listed) next.set(t.id, { ...(app.tasks.get(t.id) || {}), ...t });
      app.tasks = next;
      app.total = isNum(r.data.total) ? r.data.total : listed.length;
      // The page emptied (tasks were filtered away): step back to the last page that has some.
      if (!listed.length && offset > 0 && app.total > 0) {
        app.offset = Math.max(0, Math.floor((app.total - 1) / TASK_PAGE) * TASK_PAGE);
        refreshTasks();
        return;
      }
      renderTaskList();
    }
    taskTimer = setTimeout(refreshTasks, TASK_POLL_MS);
  }

  function taskTimes(t) {
    const parts = [`queued ${fmtTime(t.created_at)}`];
    if (t.started_at) {
      const d = durationS(t.started_at, t.finished_at);
      parts.push(`${t.finished_at ? 'ran' : 'running'} ${fmtS(d)}`);
    }
    if (isNum(t.sim_time_s)) parts.push(`sim ${fmtS(t.sim_time_s)}`);
    if (isNum(t.retries) && t.retries > 0) parts.push(`${t.retries} retr${t.retries === 1 ? 'y' : 'ies'}`);
    return parts.join(' · ');
  }

  function badge(status) {
    const s = str(status) || 'unknown';
    return h('span', { class: `badge badge-${s}`, 'data-testid': 'task-status', 'data-status': s }, s);
  }

  function renderTaskList() {
    const filter = el.taskFilter.value;
    const tasks = sortedTasks().filter((t) => !filter || t.status === filter);
    el.taskTotal.textContent = app.total > tasks.length ? `${tasks.length} of ${app.total}` : `${tasks.length}`;
    // Newest first: "newer" goes toward page one, "older" toward the first task ever queued.
    const first = tasks.length ? app.offset + 1 : 0;
    const last = app.offset + Math.min(tasks.length, TASK_PAGE);
    el.taskRange.textContent = app.total > TASK_PAGE || app.offset > 0 ? `${first}–${last} of ${Math.max(app.total, last)}` : '';
    el.taskNewer.disabled = app.offset === 0;
    el.taskOlder.disabled = app.offset + TASK_PAGE >= app.total;
    const items = tasks.map((t) => h('li', {
      'data-testid': 'task-row', 'data-task-id': t.id, 'data-status': str(t.status),
      class: app.selected === t.id ? 'selected' : '', tabindex: 0, role: 'button',
      'aria-label': `task ${t.id}: ${str(t.command)}, ${str(t.status)}`,
      onclick: () => selectTask(t.id),
      onkeydown: (e) => { if (e.key === 'Enter' || e.key === ' ') { e.preventDefault(); selectTask(t.id); } },
    },
    h('span', { class: 'task-id' }, `#${t.id}`),
    badge(t.status),
    h('span', { class: 'task-command', 'data-testid': 'task-command', title: str(t.command) }, str(t.command) || '(spec)'),
    h('span', { class: 'task-times', 'data-testid': 'task-times' }, taskTimes(t)),
    t.failure_reason ? h('span', { class: 'task-reason' }, str(t.failure_reason)) : null));
    if (!items.length) {
      items.push(h('li', { class: 'muted', 'data-testid': 'task-empty' },
        filter ? `No ${filter} tasks.` : 'No tasks yet — type a command above.'));
    }
    el.taskList.replaceChildren(...items);
  }

  // ---------------------------------------------------------------- task detail

  function selectTask(id) {
    app.selected = id;
    app.detail = app.tasks.get(id) || { id };
    renderTaskList();
    renderDetail();
    loadDetail(id);
  }

  async function loadDetail(id) {
    const r = await api('GET', `/tasks/${encodeURIComponent(id)}`);
    if (app.selected !== id) return;
    if (r.ok && r.data && typeof r.data === 'object') {
      app.detail = r.data;
      upsertTask(Object.fromEntries(Object.entries(r.data).filter(([k]) => k !== 'report')));
    }
    renderDetail();
  }

  function treeFromXml(xml, lastStatus) {
    let doc;
    try { doc = new DOMParser().parseFromString(xml, 'application/xml'); } catch (_) { return null; }
    if (!doc || doc.getElementsByTagName('parsererror').length) return null;
    let count = 0;
    const walk = (node, depth) => {
      if (count > 3000 || depth > 64) return null;
      count += 1;
      const attrs = [...node.attributes];
      const name = node.getAttribute('name') || node.getAttribute('ID') || '';
      const status = lastStatus.get(name) || lastStatus.get(node.tagName) || '';
      const attrText = attrs.map((a) => `${a.name}="${a.value}"`).join(' ');
      const kids = [...node.children].filter((c) => c.tagName !== 'TreeNodesModel')
        .map((c) => walk(c, depth + 1)).filter(Boolean);
      return h('li', { class: 'bt-node', 'data-testid': 'bt-node', 'data-last': status || null, title: status ? `last: ${status}` : null },
        h('span', { class: 'bt-node-tag' }, node.tagName), attrText ? ' ' : '',
        h('span', { class: 'bt-node-attrs' }, attrText),
        kids.length ? h('ul', {}, kids) : null);
    };
    const root = doc.documentElement;
    const top = root.tagName === 'root' ? [...root.children].filter((c) => c.tagName !== 'TreeNodesModel') : [root];
    return h('ul', { class: 'bt-tree', 'data-testid': 'task-tree' }, top.map((c) => walk(c, 0)).filter(Boolean));
  }

  function eventLine(ev) {
    const kind = str(ev.event) || 'event';
    const t = isNum(ev.t_s) ? `${ev.t_s.toFixed(2)}s` : '';
    let text;
    switch (kind) {
      case 'transition': text = `${str(ev.node)}: ${str(ev.from)} → ${str(ev.to)}`; break;
      case 'intervention': text = `${str(ev.action)} — ${str(ev.reason)}`; break;
      case 'recovery': text = `${str(ev.kind)} after ${str(ev.cause)}`; break;
      case 'log': text = str(ev.message); break;
      default: text = JSON.stringify(ev);
    }
    return h('li', { class: `ev-${kind}`, 'data-testid': 'task-event', 'data-kind': kind },
      h('span', { class: 'ev-t' }, t), h('span', { class: 'ev-kind' }, kind), ' ', text);
  }

  function renderDetail() {
    const d = app.detail;
    if (!d || !isNum(d.id)) return;
    const t = { ...(app.tasks.get(d.id) || {}), ...d };
    const report = d.report && typeof d.report === 'object' ? d.report : null;
    const finished = FINISHED.has(t.status);
    const events = report && Array.isArray(report.events) ? report.events : (app.liveEvents.get(d.id) || []);
    const lastStatus = new Map();
    for (const ev of events) if (ev && ev.event === 'transition') lastStatus.set(str(ev.node), str(ev.to));

    const kv = [['status', badge(t.status)], ['created', fmtTime(t.created_at)], ['started', fmtTime(t.started_at) || '—'],
      ['finished', fmtTime(t.finished_at) || '—'],
      ['wall time', t.started_at ? fmtS(durationS(t.started_at, t.finished_at)) : '—'],
      ['sim time', fmtS(t.sim_time_s)], ['retries', isNum(t.retries) ? t.retries : '—']];
    if (t.failure_reason) kv.push(['failure', str(t.failure_reason)]);
    if (report) {
      if (isNum(report.distance_m)) kv.push(['distance', `${report.distance_m.toFixed(2)} m`]);
      if (isNum(report.safety_interventions)) kv.push(['safety interventions', report.safety_interventions]);
      if (isNum(report.safety_violations)) kv.push(['safety violations', report.safety_violations]);
      if (isNum(report.planning_s)) kv.push(['planning (wall)', fmtS(report.planning_s)]);
      if (report.model_source) kv.push(['world model', str(report.model_source)]);
    }
    const spec = t.spec || (report && report.parsed) || null;
    const tree = report && typeof report.tree_xml === 'string' && report.tree_xml ? treeFromXml(report.tree_xml, lastStatus) : null;
    const shown = events.slice(-MAX_SHOWN_EVENTS);

    const prevLog = el.detail.querySelector('.event-log');
    const stick = !prevLog || prevLog.scrollTop + prevLog.clientHeight >= prevLog.scrollHeight - 8;

    el.detail.dataset.taskId = String(d.id);
    el.detail.dataset.status = str(t.status);
    el.detail.replaceChildren(
      h('div', { class: 'detail-head' },
        h('h2', {}, `Task #${d.id}`), badge(t.status),
        h('span', { 'data-testid': 'detail-command' }, str(t.command) || '(spec)'),
        h('span', { class: 'spacer' }),
        h('button', { type: 'button', 'data-testid': 'task-cancel', 'aria-label': `cancel task ${d.id}`, disabled: finished,
          onclick: () => taskAction(d.id, 'cancel') }, 'cancel'),
        h('button', { type: 'button', 'data-testid': 'task-rerun', 'aria-label': `run task ${d.id} again`,
          onclick: () => taskAction(d.id, 'rerun') }, 're-run'),
        typeof d.recording === 'string' && d.recording.startsWith('/api/v1/')
          ? h('button', { type: 'button', 'data-testid': 'task-recording', 'aria-label': `download task ${d.id}'s recording`,
            title: 'MCAP: opens in Foxglove, Lichtblick, ros2 bag', onclick: () => downloadRecording(d.id, d.recording) }, 'recording (MCAP)')
          : null),
      h('dl', { class: 'kv' }, kv.map(([k, v]) => [h('dt', {}, k), h('dd', {}, v)])),
      h('h3', {}, 'TaskSpec'),
      spec ? h('p', { class: 'muted' }, describeSpec(spec)) : null,
      h('pre', { 'data-testid': 'task-spec' }, spec ? JSON.stringify(spec, null, 2) : '(not parsed yet)'),
      h('h3', {}, 'Behavior tree'),
      tree || h('p', { class: 'muted', 'data-testid': 'task-tree-missing' },
        report ? 'no tree recorded' : (finished ? 'loading…' : 'shown when the task finishes')),
      h('h3', {}, `Events (${events.length}${events.length > shown.length ? `, last ${shown.length} shown` : ''})`),
      h('ul', { class: 'event-log', 'data-testid': 'task-events' }, shown.map(eventLine)));
    const log = el.detail.querySelector('.event-log');
    if (log && stick) log.scrollTop = log.scrollHeight;
  }

  // The recording is fetched with the token (reads may need it) and handed to the browser as a
  // file, so a protected server works as well as one on loopback.
  async function downloadRecording(id, path) {
    const headers = app.token ? { Authorization: `Bearer ${app.token}` } : {};
    let res;
    try { res = await fetch(path, { headers, cache: 'no-store' }); } catch (e) {
      showBanner(`downloading task #${id}'s recording failed: ${e && e.message}`, 'error');
      return;
    }
    if (!res.ok) {
      showBanner(`downloading task #${id}'s recording failed: HTTP ${res.status}`, 'error');
      return;
    }
    const url = URL.createObjectURL(await res.blob());
    const a = h('a', { href: url, download: `ferrobot-task-${id}.mcap` });
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
  }

  async function taskAction(id, action) {
    const r = await api('POST', `/tasks/${encodeURIComponent(id)}/${action}`);
    if (!r.ok) {
      if (r.status !== 401) showBanner(`${action} task #${id} failed: ${errorText(r)}`, 'error');
      return;
    }
    if (r.data && isNum(r.data.id)) {
      upsertTask(r.data);
      if (action === 'rerun') selectTask(r.data.id); else loadDetail(id);
    }
  }

  // ---------------------------------------------------------------- metrics

  let metricsTimer = null;
  let metricsInFlight = false;
  // The monitor's alerts: the server evaluates them and sends the firing set when it changes
  // (and on connect); the page also asks once per connection.
  async function refreshAlerts() {
    const r = await api('GET', '/alerts');
    if (r.ok && r.data && Array.isArray(r.data.alerts)) renderAlerts(r.data.alerts);
  }

  function renderAlerts(active) {
    const list = Array.isArray(active) ? active.filter((a) => a && typeof a === 'object') : [];
    app.alerts = list;
    el.alerts.replaceChildren(...list.map((a) => h('li', {
      'data-testid': 'alert', 'data-name': str(a.name), 'data-robot': str(a.robot),
    }, h('b', {}, str(a.name)), ' ', str(a.summary))));
    el.alerts.hidden = list.length === 0;
  }

  async function refreshMetrics() {
    if (metricsInFlight) return;
    metricsInFlight = true;
    clearTimeout(metricsTimer);
    try {
      const r = await api('GET', '/metrics/summary');
      if (r.ok && r.data && typeof r.data === 'object') {
        app.metrics = r.data;
        renderMetrics();
      }
    } finally {
      metricsInFlight = false;
      metricsTimer = setTimeout(refreshMetrics, METRICS_POLL_MS);
    }
  }

  function renderMetrics() {
    const m = app.metrics || {};
    const by = m.tasks_by_status && typeof m.tasks_by_status === 'object' ? m.tasks_by_status : {};
    const counts = Object.entries(by).filter(([, n]) => isNum(n) && n > 0).map(([k, n]) => `${k} ${n}`).join(', ');
    el.metricsText.replaceChildren(
      h('span', { 'data-testid': 'metric-completion' }, 'completion ', h('b', {}, isNum(m.completion_rate) ? `${(m.completion_rate * 100).toFixed(0)}%` : '—')),
      h('span', {}, 'mean ', h('b', {}, fmtS(m.mean_task_s))),
      h('span', {}, 'p95 ', h('b', {}, fmtS(m.p95_task_s))),
      h('span', { class: 'muted' }, counts || 'no tasks yet'));
    drawCharts();
  }

  function chartCtx(canvas) {
    const dpr = window.devicePixelRatio || 1;
    const r = canvas.getBoundingClientRect();
    const w = Math.max(1, r.width);
    const hh = Math.max(1, r.height);
    if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(hh * dpr)) {
      canvas.width = Math.round(w * dpr);
      canvas.height = Math.round(hh * dpr);
    }
    const c = canvas.getContext('2d');
    c.setTransform(dpr, 0, 0, dpr, 0, 0);
    c.clearRect(0, 0, w, hh);
    c.font = '10px system-ui, sans-serif';
    return { c, w, h: hh };
  }

  function recentFinished() {
    const recent = arr(app.metrics && app.metrics.recent).filter((r) => r && typeof r === 'object');
    // Oldest first, so the charts read left to right in time.
    return recent.slice().sort((a, b) => {
      const ta = Date.parse(a.finished_at) || 0;
      const tb = Date.parse(b.finished_at) || 0;
      return ta - tb || (a.id || 0) - (b.id || 0);
    }).slice(-40);
  }

  function drawCharts() {
    const recent = recentFinished();
    // Completion rate: the running success fraction over the recent tasks, with each outcome as a tick.
    {
      const { c, w, h: hh } = chartCtx(el.chartCompletion);
      const pad = { l: 30, r: 8, t: 8, b: 16 };
      const iw = w - pad.l - pad.r;
      const ih = hh - pad.t - pad.b;
      c.strokeStyle = '#343b47';
      c.fillStyle = '#9aa3b2';
      c.textAlign = 'right';
      c.textBaseline = 'middle';
      for (const f of [0, 0.5, 1]) {
        const y = pad.t + ih * (1 - f);
        c.beginPath(); c.moveTo(pad.l, y); c.lineTo(w - pad.r, y); c.stroke();
        c.fillText(`${f * 100}%`, pad.l - 4, y);
      }
      if (recent.length) {
        let ok = 0;
        const pts = recent.map((r, i) => {
          if (r.success) ok += 1;
          return [pad.l + (recent.length === 1 ? iw / 2 : (iw * i) / (recent.length - 1)), pad.t + ih * (1 - ok / (i + 1)), !!r.success];
        });
        c.beginPath();
        pts.forEach(([x, y], i) => (i === 0 ? c.moveTo(x, y) : c.lineTo(x, y)));
        c.strokeStyle = '#4aa3ff';
        c.lineWidth = 2;
        c.stroke();
        c.lineWidth = 1;
        c.fillStyle = '#4aa3ff';
        for (const [x, y] of pts) { c.beginPath(); c.arc(x, y, 2.5, 0, Math.PI * 2); c.fill(); }
        for (const [x, , s] of pts) {
          c.fillStyle = s ? '#2fbf71' : '#ef4f4f';
          c.fillRect(x - 1.5, hh - pad.b + 4, 3, 6);
        }
      } else {
        c.textAlign = 'center';
        c.fillText('no finished tasks yet', pad.l + iw / 2, pad.t + ih / 2);
      }
    }
    // Task times: one bar per recent task (simulated seconds).
    {
      const { c, w, h: hh } = chartCtx(el.chartTimes);
      const pad = { l: 30, r: 8, t: 8, b: 16 };
      const iw = w - pad.l - pad.r;
      const ih = hh - pad.t - pad.b;
      const times = recent.map((r) => (isNum(r.sim_time_s) ? r.sim_time_s : 0));
      const top = Math.max(1, ...times, isNum(app.metrics && app.metrics.p95_task_s) ? app.metrics.p95_task_s : 0);
      const yTop = niceLength(top);
      c.strokeStyle = '#343b47';
      c.fillStyle = '#9aa3b2';
      c.textAlign = 'right';
      c.textBaseline = 'middle';
      for (const f of [0, 0.5, 1]) {
        const y = pad.t + ih * (1 - f);
        c.beginPath(); c.moveTo(pad.l, y); c.lineTo(w - pad.r, y); c.stroke();
        c.fillText(`${+(yTop * f).toPrecision(3)}`, pad.l - 4, y);
      }
      if (recent.length) {
        const bw = iw / recent.length;
        recent.forEach((r, i) => {
          const v = times[i];
          const bh = (ih * v) / yTop;
          c.fillStyle = r.success ? '#2fbf71' : '#ef4f4f';
          c.fillRect(pad.l + i * bw + bw * 0.15, pad.t + ih - bh, Math.max(1, bw * 0.7), bh);
        });
        const p95 = app.metrics && app.metrics.p95_task_s;
        if (isNum(p95) && p95 > 0) {
          const y = pad.t + ih * (1 - p95 / yTop);
          c.setLineDash([4, 3]);
          c.strokeStyle = '#f2b233';
          c.beginPath(); c.moveTo(pad.l, y); c.lineTo(w - pad.r, y); c.stroke();
          c.setLineDash([]);
          c.fillStyle = '#f2b233';
          c.textAlign = 'left';
          c.fillText('p95', pad.l + 2, y - 6);
        }
      } else {
        c.textAlign = 'center';
        c.fillText('no finished tasks yet', pad.l + iw / 2, pad.t + ih / 2);
      }
    }
  }

  // ---------------------------------------------------------------- wiring

  function init() {
    initToken();
    el.tokenForm.addEventListener('submit', (e) => {
      e.preventDefault();
      setToken(el.tokenInput.value, true);
      if (el.banner.dataset.code === 'unauthorized') { el.banner.hidden = true; el.banner.dataset.code = ''; }
      // Where reads need the token, nothing could load before it: load it all now, and reconnect
      // the WebSocket with it.
      const old = app.ws.socket;
      app.ws.socket = null;
      if (old) old.close();
      connectWs();
      loadWorld();
      refreshTasks();
      refreshMetrics();
    });
    el.bookForm.addEventListener('submit', (e) => {
      e.preventDefault();
      const q = el.bookInput.value.trim();
      if (q) searchBooks(q);
    });
    el.commandForm.addEventListener('submit', (e) => {
      e.preventDefault();
      submitCommand(el.commandInput.value);
    });
    el.taskFilter.addEventListener('change', () => { app.offset = 0; app.tasks = new Map(); renderTaskList(); refreshTasks(); });
    const turnPage = (offset) => {
      app.offset = Math.max(0, offset);
      app.tasks = new Map();
      renderTaskList();
      refreshTasks();
    };
    el.taskNewer.addEventListener('click', () => turnPage(app.offset - TASK_PAGE));
    el.taskOlder.addEventListener('click', () => turnPage(app.offset + TASK_PAGE));
    el.viewToggle.addEventListener('click', toggleView);
    el.estopButton.addEventListener('click', () => postEstop(true));
    el.estopReset.addEventListener('click', () => postEstop(false));
    initViewControls();
    initSpeech();
    resizeCanvas();
    renderTaskList();
    renderMetrics();
    loadWorld();
    refreshTasks();
    refreshMetrics();
    connectWs();
  }

  // A read-only view of the page's state for the browser test and for debugging in the console.
  window.__ferrobot = Object.freeze({
    get world() { return app.world; },
    get state() { return app.state; },
    get tasks() { return sortedTasks(); },
    get total() { return app.total; },
    get selected() { return app.selected; },
    get detail() { return app.detail; },
    get estop() { return app.estop; },
    get metrics() { return app.metrics; },
    get ws() { return app.ws.status; },
    get frames() { return app.ws.frames; },
    get stateFrames() { return app.ws.stateFrames; },
    get unknownFrames() { return app.ws.unknown; },
    get motionFrames() { return app.ws.motionFrames || 0; },
    get poses3d() { return app.lastPoses || null; },
    get view3d() { return Boolean(app.view3d && app.view3d.update); },
    get drawCount() { return app.drawCount; },
    get worldDrawn() { return app.worldDrawn; },
    get view() { return { ...app.view }; },
    get hasToken() { return !!app.token; },
    get lastError() { return app.lastError; },
    get offset() { return app.offset; },
    // Speech: replies played, the last recognition answer, whether muted.
    get speech() { return { played: speech.played, lastHeard: speech.lastHeard, muted: speech.muted, gestures: speech.gestures.slice() }; },
    // Screen boxes (CSS px) of the map labels last drawn: {x, y, w, h, text}.
    get labelBoxes() { return app.labelBoxes.map((b) => ({ ...b })); },
  });

  if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', init);
  else init();
})();
