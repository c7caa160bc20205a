// ferrobot AI System Planner: one page, no framework. The catalogue comes inlined in the page, so
// nothing is requested from the server until the user exports or runs. The draft lives in
// localStorage and survives a reload.
(() => {
  'use strict';
  const DRAFT_KEY = 'ferrobot.planner.draft';
  const TOKEN_KEY = 'ferrobot.token';
  const $ = (id) => document.getElementById(id);
  const cat = JSON.parse($('catalogue').textContent || '{}');

  // ------------------------------------------------------------------ token (as the dashboard)
  let token = '';
  try {
    const url = new URL(location.href);
    const fromUrl = url.searchParams.get('token');
    if (fromUrl) {
      token = fromUrl;
      localStorage.setItem(TOKEN_KEY, token);
      url.searchParams.delete('token');
      history.replaceState(null, '', url.pathname + url.search + url.hash);
    } else {
      token = localStorage.getItem(TOKEN_KEY) || '';
    }
  } catch (_) { /* storage may be off: the field still works */ }
  $('token').value = token;
  $('token').addEventListener('change', () => {
    token = $('token').value.trim();
    try { localStorage.setItem(TOKEN_KEY, token); } catch (_) { /* ignore */ }
  });

  // ------------------------------------------------------------------ choices
  const applies = (c, kind) => !c.kinds || c.kinds.length === 0 || c.kinds.includes(kind);
  const text = (s) => document.createTextNode(s);

  function fill(select, choices, kind, { none = null } = {}) {
    const keep = select.value;
    select.replaceChildren();
    if (none) {
      const o = document.createElement('option');
      o.value = '';
      o.textContent = none;
      select.append(o);
    }
    for (const c of choices.filter((c) => applies(c, kind))) {
      const o = document.createElement('option');
      o.value = c.id;
      o.textContent = c.in_spec_run ? c.label : `${c.label} — not started by a spec (${c.implemented_by})`;
      o.disabled = !c.in_spec_run;
      select.append(o);
    }
    const options = [...select.options];
    if (options.some((o) => o.value === keep && !o.disabled)) select.value = keep;
    else {
      const first = options.find((o) => !o.disabled);
      select.value = first ? first.value : '';
    }
  }

  function figure(target, choices, id) {
    const c = choices.find((x) => x.id === id);
    target.replaceChildren();
    if (!c) return;
    if (c.figure) {
      const b = document.createElement('b');
      b.textContent = c.figure;
      target.append(b, text(' — '));
    }
    target.append(text(c.implemented_by + (c.source ? ` · ${c.source}` : '')));
  }

  const envs = (cat.rl_envs || []);
  const sensors = (cat.sensors || []);

  function renderKind() {
    const kind = $('kind').value;
    fill($('world'), cat.worlds, kind);
    fill($('detector'), cat.detectors, kind);
    fill($('camera'), cat.cameras, kind, { none: 'none (ground truth needs none)' });
    fill($('framework'), cat.decision_frameworks, kind);
    fill($('grid'), cat.grid_planners, kind, { none: 'none' });
    fill($('sampling'), cat.sampling_planners, kind, { none: 'none' });
    fill($('mapf'), cat.mapf_solvers, kind, { none: 'none' });
    fill($('shape'), cat.formation_shapes, kind);
    fill($('assignment'), cat.assignments, kind);
    fill($('target'), cat.deployments, kind);
    const box = $('sensors');
    const checked = new Set([...box.querySelectorAll('input:checked')].map((i) => i.value));
    box.replaceChildren();
    for (const s of sensors.filter((s) => applies(s, kind))) {
      const l = document.createElement('label');
      const i = document.createElement('input');
      i.type = 'checkbox';
      i.value = s.id;
      i.checked = checked.has(s.id);
      i.dataset.testid = `sensor-${s.id}`;
      l.append(i, text(`${s.label}${s.rate_hz ? ` (${s.rate_hz} Hz)` : ' (on demand)'}`));
      l.title = (s.figure ? s.figure + ' — ' : '') + s.implemented_by;
      box.append(l);
    }
    const limits = $('limits');
    const values = Object.fromEntries([...limits.querySelectorAll('input')].map((i) => [i.name, i.value]));
    limits.replaceChildren();
    for (const l of (cat.safety_limits || []).filter((l) => l.kinds.includes(kind))) {
      const row = document.createElement('label');
      row.className = 'field';
      const span = document.createElement('span');
      span.textContent = l.label;
      const input = document.createElement('input');
      input.type = 'number';
      input.name = l.field;
      input.step = 'any';
      input.min = l.min;
      input.max = l.max;
      input.placeholder = `robot's own: ${l.default} (${l.min}–${l.max})`;
      input.dataset.testid = `limit-${l.field}`;
      input.value = values[l.field] || '';
      row.append(span, input);
      limits.append(row);
    }
    $('swarm-set').classList.toggle('hidden', kind !== 'swarm');
    $('perception-set').classList.toggle('hidden', kind === 'swarm');
    $('safety-set').classList.toggle('hidden', limits.children.length === 0);
    $('tasks-row').classList.toggle('hidden', kind === 'swarm');
    $('count').disabled = kind === 'mobile' || kind === 'arm';
    if ($('count').disabled) $('count').value = 1;
    else if (Number($('count').value) < 2 && kind === 'swarm') $('count').value = 6;
    renderDetails();
  }

  function renderDetails() {
    const kind = $('kind').value;
    figure($('kind-figure'), cat.robot_kinds, kind);
    figure($('world-figure'), cat.worlds, $('world').value);
    figure($('detector-figure'), cat.detectors, $('detector').value);
    figure($('camera-figure'), cat.cameras, $('camera').value);
    figure($('framework-figure'), cat.decision_frameworks, $('framework').value);
    figure($('grid-figure'), cat.grid_planners, $('grid').value);
    figure($('sampling-figure'), cat.sampling_planners, $('sampling').value);
    figure($('mapf-figure'), cat.mapf_solvers, $('mapf').value);
    figure($('assignment-figure'), cat.assignments, $('assignment').value);
    figure($('target-figure'), cat.deployments, $('target').value);
    const env = envs.find((e) => e.id === $('env').value);
    const algos = (cat.rl_algorithms || []).filter((a) => !env || env.algorithms.includes(a.id));
    fill($('algorithm'), algos, kind);
    figure($('algorithm-figure'), cat.rl_algorithms, $('algorithm').value);
    $('learn-rows').classList.toggle('hidden', !$('learn').checked);
    const framework = $('framework').value;
    $('bt-rows').classList.toggle('hidden', framework !== 'behavior-tree' && !$('bt-xml').value.trim());
    $('fsm-rows').classList.toggle('hidden', framework !== 'fsm' && !$('fsm').value.trim());
  }

  // ------------------------------------------------------------------ draft <-> form
  const FIELDS = ['name', 'description', 'notes', 'kind', 'count', 'world', 'seed', 'detector', 'camera', 'framework',
    'tasks', 'bt-xml', 'bt-mock', 'fsm', 'grid', 'sampling', 'mapf', 'shape', 'assignment', 'swarm-limit', 'learn',
    'env', 'algorithm', 'steps', 'eval', 'target'];

  function draftOf() {
    const d = {};
    for (const f of FIELDS) d[f] = $(f).type === 'checkbox' ? $(f).checked : $(f).value;
    d.sensors = [...$('sensors').querySelectorAll('input:checked')].map((i) => i.value);
    d.limits = Object.fromEntries([...$('limits').querySelectorAll('input')].filter((i) => i.value !== '').map((i) => [i.name, i.value]));
    return d;
  }

  function setValue(id, v) {
    if ($(id).type === 'checkbox') $(id).checked = !!v;
    else if (v !== undefined && v !== null) $(id).value = v;
  }

  function applyDraft(d) {
    // Kind first: it decides which options the other selects offer.
    setValue('kind', d.kind);
    renderKind();
    for (const f of FIELDS) setValue(f, d[f]);
    renderKind();
    for (const f of ['world', 'detector', 'camera', 'framework', 'grid', 'sampling', 'mapf', 'shape', 'assignment', 'target', 'env']) setValue(f, d[f]);
    renderDetails();
    setValue('algorithm', d.algorithm);
    for (const i of $('sensors').querySelectorAll('input')) i.checked = (d.sensors || []).includes(i.value);
    for (const i of $('limits').querySelectorAll('input')) i.value = (d.limits || {})[i.name] || '';
    renderDetails();
  }

  function save() {
    try {
      localStorage.setItem(DRAFT_KEY, JSON.stringify(draftOf()));
      $('saved').textContent = `Draft auto-saved ${new Date().toLocaleTimeString()}`;
      $('saved').dataset.saved = 'true';
    } catch (_) {
      $('saved').textContent = 'this browser does not keep drafts (storage is off)';
    }
  }

  const lines = (s) => s.split('\n').map((l) => l.trim()).filter((l) => l);

  function parseJson(what, s) {
    if (!s.trim()) return undefined;
    try { return JSON.parse(s); } catch (e) { throw new Error(`${what} is not JSON: ${e.message}`); }
  }

  // The SystemSpec the server and `ferrobot spec` read.
  function specOf() {
    const d = draftOf();
    const kind = d.kind;
    const spec = { name: d.name.trim(), robot: { kind, count: Number(d.count) || 1, seed: Number(d.seed) || 0 } };
    if (d.description.trim()) spec.description = d.description.trim();
    const notes = lines(d.notes);
    if (notes.length) spec.notes = notes;
    if (d.world) spec.robot.world = d.world;
    if (d.sensors.length) spec.robot.sensors = d.sensors.map((k) => ({ kind: k }));
    if (kind !== 'swarm') {
      spec.perception = { detectors: d.detector ? [d.detector] : [] };
      if (d.camera) spec.perception.camera = d.camera;
    }
    spec.decision = { framework: d.framework };
    const tasks = kind === 'swarm' ? [] : lines(d.tasks);
    if (tasks.length) spec.decision.tasks = tasks;
    if (d['bt-xml'].trim()) {
      spec.decision.behavior_tree = { xml: d['bt-xml'] };
      const mock = parseJson('the mock', d['bt-mock']);
      if (mock !== undefined) spec.decision.behavior_tree.mock = mock;
    }
    const fsm = parseJson('the state machine', d.fsm);
    if (fsm !== undefined) spec.decision.fsm = fsm;
    const planning = {};
    if (d.grid) planning.grid = d.grid;
    if (d.sampling) planning.sampling = d.sampling;
    if (d.mapf) planning.mapf = d.mapf;
    spec.planning = planning;
    if (d.learn) spec.learning = { algorithm: d.algorithm, env: d.env, steps: Number(d.steps) || 1, eval_episodes: Number(d.eval) || 1 };
    if (kind === 'swarm') spec.swarm = { shape: d.shape, assignment: d.assignment, time_limit_s: Number(d['swarm-limit']) || 120 };
    spec.safety = Object.fromEntries(Object.entries(d.limits).map(([k, v]) => [k, Number(v)]));
    spec.deployment = { target: d.target };
    return spec;
  }

  // ------------------------------------------------------------------ talking to the server
  function status(message, kind) {
    $('status').textContent = message;
    $('status').className = kind || '';
    $('status').dataset.state = kind || 'info';
  }

  async function post(path, spec) {
    const headers = { 'Content-Type': 'application/json' };
    if (token) headers.Authorization = `Bearer ${token}`;
    return fetch(path, { method: 'POST', headers, body: JSON.stringify(spec) });
  }

  async function problemText(res) {
    try {
      const body = await res.json();
      const e = body.error || {};
      if (e.problems && e.problems.length) return e.problems.map((p) => `${p.field}: ${p.message}`).join('\n');
      return e.message || JSON.stringify(body);
    } catch (_) {
      return `HTTP ${res.status}`;
    }
  }

  async function download(format) {
    let spec;
    try { spec = specOf(); } catch (e) { return status(e.message, 'bad'); }
    status(`Writing ${format.toUpperCase()}…`);
    const res = await post(`/api/v1/system/export?format=${format}`, spec);
    if (!res.ok) return status(`Not exported (HTTP ${res.status}):\n${await problemText(res)}`, 'bad');
    const blob = await res.blob();
    const disposition = res.headers.get('content-disposition') || '';
    const name = (disposition.match(/filename="([^"]+)"/) || [])[1] || `system_spec.${format}`;
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = name;
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
    status(`Downloaded ${name} (${blob.size.toLocaleString()} bytes).`, 'ok');
  }

  async function run() {
    let spec;
    try { spec = specOf(); } catch (e) { return status(e.message, 'bad'); }
    status('Starting…');
    const res = await post('/api/v1/system/run', spec);
    if (!res.ok) return status(`Not started (HTTP ${res.status}):\n${await problemText(res)}`, 'bad');
    const body = await res.json();
    const queued = body.tasks.map((t) => `#${t.id} “${t.command}”`).join('\n');
    const rest = body.not_started.map((n) => `${n.launch}: ${n.reason}`).join('\n');
    $('status').dataset.tasks = body.tasks.map((t) => t.id).join(',');
    status(`Queued on this server's robot (watch them on the dashboard):\n${queued}${rest ? `\n\nNot started here:\n${rest}` : ''}${body.note ? `\n\n${body.note}` : ''}`, 'ok');
  }

  // ------------------------------------------------------------------ the capability sheet
  function renderSheet() {
    const sections = [
      ['Robots', cat.robot_kinds], ['Worlds', cat.worlds], ['Sensors', sensors], ['Cameras', cat.cameras],
      ['Detectors', cat.detectors], ['Decision making', cat.decision_frameworks], ['Grid planners', cat.grid_planners],
      ['Sampling planners', cat.sampling_planners], ['Multi-agent path finding', cat.mapf_solvers],
      ['RL algorithms', cat.rl_algorithms], ['RL environments', envs], ['Formation assignment', cat.assignments],
      ['Deployment', cat.deployments],
    ];
    const root = $('sheet');
    root.replaceChildren();
    for (const [title, choices] of sections) {
      const h = document.createElement('h3');
      h.textContent = title;
      const table = document.createElement('table');
      for (const c of choices || []) {
        const tr = document.createElement('tr');
        if (!c.in_spec_run) tr.className = 'off';
        for (const cell of [c.label, c.figure ? `${c.figure}${c.source ? ` (${c.source})` : ''}` : '', c.implemented_by]) {
          const td = document.createElement('td');
          td.textContent = cell;
          tr.append(td);
        }
        table.append(tr);
      }
      root.append(h, table);
    }
  }

  // ------------------------------------------------------------------ wiring
  fill($('kind'), cat.robot_kinds, 'mobile');
  fill($('env'), envs, 'mobile');
  renderKind();
  renderSheet();
  let saved = null;
  try { saved = JSON.parse(localStorage.getItem(DRAFT_KEY) || 'null'); } catch (_) { saved = null; }
  if (saved) {
    applyDraft(saved);
    $('saved').textContent = 'Draft restored from this browser';
    $('saved').dataset.saved = 'true';
  }
  const form = $('planner');
  form.addEventListener('change', (e) => {
    if (e.target.id === 'kind') renderKind();
    else renderDetails();
    save();
  });
  form.addEventListener('input', (e) => {
    if (e.target.tagName !== 'SELECT') save();
  });
  $('bt-file').addEventListener('change', async () => {
    const file = $('bt-file').files[0];
    if (!file) return;
    $('bt-xml').value = await file.text();
    renderDetails();
    save();
  });
  for (const b of document.querySelectorAll('button[data-format]')) b.addEventListener('click', () => download(b.dataset.format));
  $('run').addEventListener('click', run);
  $('reset').addEventListener('click', () => {
    try { localStorage.removeItem(DRAFT_KEY); } catch (_) { /* ignore */ }
    location.reload();
  });
  document.body.dataset.ready = 'true';
})();
