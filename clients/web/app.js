// The echotwin console: one WebSocket to the daemon (/ws) for pings, state and settings, and the
// JSON API for the data pages. Every panel change goes to the daemon; the panel shows what the
// daemon answers (the settings message every console receives), never its own guess.
// One console shows one own-ship: the one ?ship=ID|INDEX names in the page URL (ship 0 without it);
// with more than one ship the selector in the bar opens the page for another.

import { decodePing } from './frame.js';
import { Echogram, PX_PER_PING, UNIT_M } from './echogram.js';
import { Pages } from './pages.js';
import { Alarm } from './alarm.js';
import { PlaybackBar } from './playback.js';

const $ = (id) => document.getElementById(id);

/// The ?ship= of the page URL, passed on as it is: the daemon resolves it (an id or an index).
const pageShip = new URLSearchParams(location.search).get('ship') ?? '';

const app = {
  ws: null,
  connected: false,
  control: false,
  access: 'open',
  settings: null,
  state: null,
  scene: null,
  ship: null,      // {id, index} from the hello message
  ships: [],       // /api/ships, fetched when the daemon has more than one ship
  lastFrame: null,
  frames: 0,
  framesDropped: 0,
  reconnects: 0,
  nextId: 1,
  pending: new Map(),
  errors: [],
};

const echogram = new Echogram($('panes'));
const pages = new Pages(app);
const alarm = new Alarm();
const playback = new PlaybackBar($('playback'), async (patch) => {
  if (!app.control) return { ok: false };
  const r = await send({ type: 'playback', playback: patch });
  if (!r.ok) message(r.error ?? 'refused');
  return r;
});

// --- connection ------------------------------------------------------------------------------

function token() {
  const m = /(?:^|[#&])token=([^&]+)/.exec(location.hash);
  if (m) {
    try {
      localStorage.setItem('echotwin.token', decodeURIComponent(m[1]));
    } catch (e) { /* storage may be off; the hash still works */ }
    return decodeURIComponent(m[1]);
  }
  try {
    return localStorage.getItem('echotwin.token') ?? '';
  } catch (e) {
    return '';
  }
}

let backoff = 500;
function connect() {
  const t = token();
  const q = new URLSearchParams();
  if (pageShip) q.set('ship', pageShip);
  if (t) q.set('token', t);
  const qs = q.toString();
  const url = `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws${qs ? `?${qs}` : ''}`;
  const ws = new WebSocket(url);
  ws.binaryType = 'arraybuffer';
  app.ws = ws;
  let opened = false;
  ws.onopen = () => {
    opened = true;
    app.connected = true;
    backoff = 500;
    showLink();
  };
  ws.onmessage = (ev) => {
    if (typeof ev.data === 'string') onText(ev.data);
    else onPing(ev.data);
  };
  ws.onclose = async () => {
    if (app.ws !== ws) return;
    app.connected = false;
    app.control = false;
    showLink();
    showControl();
    // Refused before it opened: a ship this daemon does not run stops here, with the ships it does.
    if (!opened && pageShip && await unknownShip()) return;
    // The daemon restarted or the network dropped: try again, backing off to 5 s.
    setTimeout(() => {
      app.reconnects += 1;
      connect();
    }, backoff);
    backoff = Math.min(5000, backoff * 2);
  };
  ws.onerror = () => { /* onclose follows and reconnects */ };
}

/// True (and says so, and offers the daemon's ships) when the daemon answers 404 for pageShip.
async function unknownShip() {
  try {
    const r = await fetch(`/api/scene?ship=${encodeURIComponent(pageShip)}`);
    if (r.status !== 404) return false;
    const j = await r.json().catch(() => ({}));
    message(j.error ?? `no ship '${pageShip}'`, 0);
    loadShips();
    return true;
  } catch (e) {
    return false;  // the daemon is not there: reconnect as usual
  }
}

/// The selector: every ship of the daemon; choosing one opens this page for it (?ship=ID).
async function loadShips() {
  let ships;
  try {
    const r = await fetch('/api/ships');
    if (!r.ok) return;
    ships = (await r.json()).ships ?? [];
  } catch (e) {
    return;
  }
  app.ships = ships;
  const el = $('ship');
  el.replaceChildren(...ships.map((s) => {
    const o = document.createElement('option');
    o.value = s.id;
    o.textContent = `${s.id} · ${s.scene}`;
    o.selected = app.ship != null && s.index === app.ship.index;
    return o;
  }));
  if (app.ship == null) el.selectedIndex = -1;
  el.classList.toggle('hidden', ships.length < 2 && app.ship != null);
}

function chooseShip(id) {
  if (app.ship && id === app.ship.id) return;
  const u = new URL(location.href);
  u.searchParams.set('ship', id);
  location.assign(u.href);  // the hash (#token=...) stays
}

function send(msg) {
  if (!app.ws || app.ws.readyState !== WebSocket.OPEN) return Promise.resolve({ ok: false, error: 'not connected' });
  const id = app.nextId++;
  app.ws.send(JSON.stringify({ ...msg, id }));
  return new Promise((resolve) => {
    app.pending.set(id, resolve);
    setTimeout(() => {
      if (app.pending.delete(id)) resolve({ ok: false, error: 'no answer' });
    }, 5000);
  });
}

async function set(patch) {
  if (!app.control) return;
  const r = await send({ type: 'set', settings: patch });
  if (!r.ok) message(r.error ?? 'refused');
}

function onText(text) {
  let m;
  try {
    m = JSON.parse(text);
  } catch (e) {
    return;
  }
  switch (m.type) {
    case 'hello':
      app.control = !!m.control;
      app.access = m.access;
      app.scene = m.scene;
      app.logbook = !!m.logbook;
      app.ship = m.ship ?? null;
      if (app.ship && (m.ships ?? 1) > 1) {
        document.title = `echotwin ${app.ship.id}`;
        if (!app.ships.length) loadShips();
      }
      showControl();
      pages.scene(m.scene);
      playback.show(m.playback);
      break;
    case 'playback':
      playback.show(m.playback);
      break;
    case 'settings':
      app.settings = m.settings;
      showSettings();
      break;
    case 'state':
      app.state = m.state;
      app.state.consoles = m.consoles;
      if (app.settings && m.alarms) app.settings.alarms = m.alarms;
      showState();
      pages.nav(m.state);
      showFaults(m.state.faults);
      playback.show(m.state.playback);
      break;
    case 'result':
    case 'access':
    case 'pong': {
      if (m.type === 'access') {
        app.control = !!m.control;
        showControl();
      }
      const r = app.pending.get(m.id);
      if (r) {
        app.pending.delete(m.id);
        r(m);
      }
      break;
    }
    case 'error':
      message(m.error);
      break;
    default:
      break;
  }
}

let drawQueued = false;
function onPing(buf) {
  const p = decodePing(buf);
  if (!p) return;
  app.frames += 1;
  app.lastFrame = p;
  app.lastFrameSeen = performance.now();
  echogram.add(p);
  showDepth(p);
  if (!drawQueued) {
    drawQueued = true;
    requestAnimationFrame(() => {
      drawQueued = false;
      redraw();
    });
  }
}

function redraw() {
  if (!app.settings) return;
  echogram.settings = app.settings;
  echogram.setDisplay(app.settings.palette, app.settings.brightness);
  echogram.draw();
  showScroll();
}

// --- what the panel shows --------------------------------------------------------------------

/// The display unit of the settings ("m", "ft", "fm"), and a depth in metres shown in it.
function unit() {
  return UNIT_M[app.settings?.depth_unit] ? app.settings.depth_unit : 'm';
}
function inUnit(m) {
  return m / UNIT_M[unit()];
}
function fmtM(v, digits = 1) {
  return v == null || !Number.isFinite(v) ? '–' : `${inUnit(v).toFixed(digits)} ${unit()}`;
}

function showLink() {
  const el = $('link');
  el.textContent = app.connected ? 'ONLINE' : 'OFFLINE';
  el.className = `badge ${app.connected ? 'up' : 'down'}`;
}

function showControl() {
  const el = $('access');
  el.textContent = app.control ? 'CONTROL' : 'VIEW ONLY';
  el.className = `badge ${app.control ? 'up' : 'ro'}`;
  el.title = app.control ? 'This console may change settings'
    : app.access === 'none' ? 'Viewing only: this daemon has no control token configured (config "control_token")'
      : 'Viewing only: control needs the token (open the console with #token=...)';
  for (const b of document.querySelectorAll('.ctl')) b.disabled = !app.control;
  document.body.classList.toggle('readonly', !app.control);
}

function showSettings() {
  const s = app.settings;
  const u = unit();
  $('range').textContent = u === 'm' ? `${s.range_m} m` : `${Math.round(inUnit(s.range_m))} ${u}`;
  $('shift').textContent = u === 'm' ? `${s.shift_m} m` : `${inUnit(s.shift_m).toFixed(1)} ${u}`;
  $('depth-unit').textContent = u;
  $('vrm').classList.toggle('on', !!s.vrm);
  $('vrm-depth').textContent = fmtM(s.vrm_depth_m);
  $('advance').textContent = s.advance === 0 ? 'STOP' : `1/${s.advance ?? 1}`;
  $('advance-stop').classList.toggle('on', s.advance === 0);
  $('a-scope').classList.toggle('on', !!s.a_scope);
  $('white-line').classList.toggle('on', !!s.white_line);
  const level = (v) => (v ? String(v) : 'OFF');
  $('ir').textContent = `IR ${level(s.interference_rejection)}`;
  $('ir').classList.toggle('on', !!s.interference_rejection);
  $('clutter').textContent = `CLUTTER ${level(s.clutter)}`;
  $('clutter').classList.toggle('on', !!s.clutter);
  $('deep-depth').textContent = fmtM(s.deep_alarm_depth_m);
  $('draft').textContent = fmtM(s.transducer_draft_m, 2);
  $('keel').textContent = fmtM(s.keel_draft_m, 2);
  for (const g of document.querySelectorAll('[data-key]')) {
    for (const b of g.querySelectorAll('button')) b.classList.toggle('on', b.dataset.v === JSON.stringify(s[g.dataset.key]));
  }
  if (app.lastFrame) showDepth(app.lastFrame);
  $('gain').textContent = String(s.gain);
  $('alarm-depth').textContent = fmtM(s.alarm_depth_m);
  $('auto-range').classList.toggle('on', !!s.auto_range);
  for (const [group, value] of [['frequency', s.frequency], ['mode', s.mode], ['palette', s.palette], ['brightness', s.brightness]]) {
    for (const b of $(group).querySelectorAll('button')) b.classList.toggle('on', b.dataset.v === value);
  }
  document.body.classList.remove('day', 'dusk', 'night');
  document.body.classList.add(s.brightness ?? 'day');
  const f = echogram.channels();
  pages.frequency(f[0]);
  showAlarm();
  redraw();
}

/// The digital depth's reference (MENU): below the transducer, the keel or the surface.
function referenced(d, draft_m, keel_below_m) {
  const ref = app.settings?.depth_reference ?? 'transducer';
  if (d == null) return null;
  return ref === 'keel' ? d - keel_below_m : ref === 'surface' ? d + draft_m : d;
}

function showDepth(p) {
  const el = $('depth');
  const ref = app.settings?.depth_reference ?? 'transducer';
  $('depth-ref').textContent = `below ${ref}`;
  if (p.depth_below_transducer_m == null) {
    el.textContent = 'no depth';
    el.className = 'nodepth';
  } else {
    el.textContent = inUnit(referenced(p.depth_below_transducer_m, p.transducer_draft_m, p.keel_below_transducer_m)).toFixed(1);
    el.className = 'ok';
  }
  const d = p.depth_below_transducer_m;
  $('depth-surface').textContent = `surface ${d == null ? '–' : inUnit(d + p.transducer_draft_m).toFixed(1)}`;
  $('depth-keel').textContent = `keel ${d == null ? '–' : inUnit(d - p.keel_below_transducer_m).toFixed(1)}`;
  $('ref-draft').textContent = `TD ${fmtM(p.transducer_draft_m)}`;
  $('ref-keel').textContent = `keel +${fmtM(p.keel_below_transducer_m)}`;
}

function showState() {
  const s = app.state?.sounding;
  // Without pings (no engine, or transmission off) the state's sounding still drives the readout.
  if (s && (!app.lastFrame || performance.now() - (app.lastFrameSeen ?? 0) > 3000)) {
    const el = $('depth');
    if (s.depth_below_transducer_m == null) {
      el.textContent = 'no depth';
      el.className = 'nodepth';
    } else {
      el.textContent = inUnit(referenced(s.depth_below_transducer_m, app.settings?.transducer_draft_m ?? 0,
        (app.settings?.keel_draft_m ?? 0) - (app.settings?.transducer_draft_m ?? 0))).toFixed(1);
      el.className = 'ok';
    }
  }
  showAlarm();
}

function showAlarm() {
  const al = app.settings?.alarms ?? {};
  const a = al.shallow;
  const lost = al.input_lost;
  const chart = al.chart_discrepancy;
  const up = (x) => !!x?.active && !x.acknowledged;
  const unacked = up(a);
  const deep = up(al.deep);
  const bottom = up(al.bottom_lost);
  const box = $('alarm');
  box.classList.toggle('hidden', !unacked && !deep && !bottom && !up(lost) && !up(chart));
  box.classList.toggle('flash', unacked || deep || bottom);
  const residual = app.state?.twin?.residual_m;
  $('alarm-text').textContent = unacked
    ? `SHALLOW < ${fmtM(app.settings.alarm_depth_m)}`
    : deep ? `DEEP > ${fmtM(app.settings.deep_alarm_depth_m)}`
    : bottom ? 'BOTTOM LOST'
    : lost?.active ? 'INPUT LOST'
    : chart?.active ? `CHART DISCREPANCY${residual == null ? '' : ` ${residual.toFixed(1)} m`}` : '';
  alarm.set(unacked || deep || bottom || up(lost));
  app.alarmShown = !box.classList.contains('hidden');
}

function showScroll() {
  const f = echogram.channels()[0];
  const span = echogram.history.span_s(f);
  $('scroll-pos').textContent = echogram.offset === 0 ? 'LIVE' : `-${echogram.offset} pings`;
  $('history-info').textContent = `history ${Math.floor(span / 60)} min ${Math.floor(span % 60)} s`;
}

let messageTimer = 0;
/// Shows text under the panel for hold_ms (0: until the next message).
function message(text, hold_ms = 6000) {
  const el = $('message');
  el.textContent = text;
  clearTimeout(messageTimer);
  if (hold_ms > 0) messageTimer = setTimeout(() => { el.textContent = ''; }, hold_ms);
}

// --- panel actions ---------------------------------------------------------------------------

function stepRange(dir) {
  const s = app.settings;
  if (!s) return;
  const scales = s.range_scales_m ?? [s.range_m];
  let i = scales.findIndex((r) => Math.abs(r - s.range_m) < 1e-6);
  if (i < 0) i = 0;
  const j = Math.max(0, Math.min(scales.length - 1, i + dir));
  if (j !== i || s.auto_range) set({ range_m: scales[j], auto_range: false });
}

function stepShift(dir) {
  const s = app.settings;
  if (!s) return;
  const step = Math.max(1, s.range_m / 10);
  set({ shift_m: Math.max(0, Math.round((s.shift_m + dir * step) * 10) / 10) });
}

function stepGain(dir) {
  const s = app.settings;
  if (s) set({ gain: Math.max(0, Math.min(9, s.gain + dir)) });
}

function stepAlarm(dir) {
  const s = app.settings;
  if (s) set({ alarm_depth_m: Math.max(0.5, Math.round((s.alarm_depth_m + dir * 0.5) * 10) / 10) });
}

function stepDeep(dir) {
  const s = app.settings;
  if (!s) return;
  // Steps of a tenth of the range scale (at least 1 m), as the shift steps.
  const step = Math.max(1, s.range_m / 10);
  set({ deep_alarm_depth_m: Math.max(1, Math.round((s.deep_alarm_depth_m + dir * step) * 10) / 10) });
}

/// VRM: on and one step (a hundredth of the range shown, at least 0.1 m) shallower or deeper.
function stepVrm(dir) {
  const s = app.settings;
  if (!s) return;
  const step = Math.max(0.1, s.range_m / 100);
  set({ vrm: true, vrm_depth_m: Math.max(0.1, Math.round((s.vrm_depth_m + dir * step) * 10) / 10) });
}

const ADVANCE = [1, 2, 4, 8, 16];
let lastAdvance = 1;
function stepAdvance(dir) {
  const s = app.settings;
  if (!s) return;
  const i = Math.max(0, ADVANCE.indexOf(s.advance === 0 ? lastAdvance : s.advance));
  set({ advance: ADVANCE[Math.max(0, Math.min(ADVANCE.length - 1, i + dir))] });
}
function toggleStop() {
  const s = app.settings;
  if (!s) return;
  if (s.advance !== 0) lastAdvance = s.advance;
  set({ advance: s.advance === 0 ? lastAdvance : 0 });
}

/// Interference rejection and clutter suppression: off, 1, 2, 3, off again.
function stepLevel(key) {
  if (app.settings) set({ [key]: ((app.settings[key] ?? 0) + 1) % 4 });
}

// --- instructor faults (NAV page): POST /api/faults, the control rules of /api/settings ----------

/// Which button of each fault's on/off pair is lit: the fault's field in faults_json.
const FAULT_FLAG = { transducer_failure: 'transducer_failure', interference: 'interference', frozen_depth: 'frozen_depth', lost_bottom: 'lost_bottom' };
function showFaults(f) {
  if (!f) return;
  app.faults = f;
  $('faults-active').textContent = f.active || 'none';
  for (const g of document.querySelectorAll('[data-fault]')) {
    const key = FAULT_FLAG[g.dataset.fault];
    if (!key) continue;
    for (const b of g.querySelectorAll('button[data-v]')) b.classList.toggle('on', b.dataset.v === JSON.stringify(!!f[key]));
  }
}

async function fault(name, args) {
  if (!app.control) return { ok: false };
  const t = token();
  const headers = { 'Content-Type': 'application/json', ...(t ? { Authorization: `Bearer ${t}` } : {}) };
  const ship = pageShip ? `?ship=${encodeURIComponent(pageShip)}` : '';
  try {
    const r = await fetch(`/api/faults${ship}`, { method: 'POST', headers, body: JSON.stringify({ fault: name, args }) });
    const j = await r.json().catch(() => ({}));
    if (!r.ok) {
      message(j.error ?? `fault refused (HTTP ${r.status})`);
      return { ok: false, error: j.error };
    }
    showFaults(j);
    message(j.note ?? '', 4000);
    return { ok: true };
  } catch (e) {
    message('the fault could not be sent');
    return { ok: false };
  }
}

/// The arguments of a fault row: its on/off value (data-arg on the row) and its number inputs.
function faultArgs(g, value) {
  const args = {};
  if (value !== undefined && g.dataset.arg) args[g.dataset.arg] = value;
  if (value === undefined || value === true) {
    for (const i of g.querySelectorAll('input[data-arg]')) if (i.value !== '') args[i.dataset.arg] = Number(i.value);
  }
  return args;
}

function toggle(key) {
  if (app.settings) set({ [key]: !app.settings[key] });
}

/// The depth under the pointer on a pane, in the display unit (the cursor readout).
let cursor = null;
function onPointer(e, click) {
  const el = e.target.closest?.('.pane');
  const pane = el && echogram.panes.find((p) => p.el === el);
  if (!pane) return;
  const r = pane.canvas.getBoundingClientRect();
  const y = Math.floor(((e.clientY - r.top) / r.height) * pane.canvas.height);
  const d = pane.depthOfRow(y);
  if (d == null) return;
  cursor = { pane: echogram.panes.indexOf(pane), row: y, depth_m: d };
  $('cursor-readout').textContent = `cursor ${fmtM(d, 2)}`;
  // A click puts the depth marker there (normal and zoom views, whose rows have one depth).
  if (click && pane.view !== 'bottom_lock') set({ vrm: true, vrm_depth_m: Math.round(d * 100) / 100 });
}

function cycle(key, values) {
  const s = app.settings;
  if (!s) return;
  const i = values.indexOf(s[key]);
  set({ [key]: values[(i + 1) % values.length] });
}

function acknowledge() {
  alarm.unlock();
  if (app.control) send({ type: 'ack_alarm' }).then((r) => { if (!r.ok) message(r.error ?? 'refused'); });
}

function showPage(name) {
  for (const t of document.querySelectorAll('.tab')) t.classList.toggle('active', t.dataset.page === name);
  for (const p of document.querySelectorAll('.page')) p.classList.toggle('active', p.id === `page-${name}`);
  pages.show(name);
  if (name === 'echo') redraw();
}

function scrollBy(pings) {
  echogram.scroll(pings);
  redraw();
}

function wire() {
  const click = (id, fn) => $(id).addEventListener('click', () => { alarm.unlock(); fn(); });
  click('range-down', () => stepRange(-1));
  click('range-up', () => stepRange(1));
  click('auto-range', () => set({ auto_range: !app.settings?.auto_range }));
  click('shift-down', () => stepShift(-1));
  click('shift-up', () => stepShift(1));
  click('gain-down', () => stepGain(-1));
  click('gain-up', () => stepGain(1));
  click('alarm-down', () => stepAlarm(-1));
  click('alarm-up', () => stepAlarm(1));
  click('ack', acknowledge);
  click('vrm', () => toggle('vrm'));
  click('vrm-up', () => stepVrm(-1));
  click('vrm-down', () => stepVrm(1));
  click('advance-slower', () => stepAdvance(1));
  click('advance-faster', () => stepAdvance(-1));
  click('advance-stop', toggleStop);
  click('a-scope', () => toggle('a_scope'));
  click('white-line', () => toggle('white_line'));
  click('event', () => set({ event_mark: true }));
  click('deep-down', () => stepDeep(-1));
  click('ir', () => stepLevel('interference_rejection'));
  click('clutter', () => stepLevel('clutter'));
  for (const g of document.querySelectorAll('[data-fault]')) {
    for (const b of g.querySelectorAll('button')) {
      b.addEventListener('click', () => fault(g.dataset.fault, faultArgs(g, b.dataset.v === undefined ? undefined : JSON.parse(b.dataset.v))));
    }
  }
  const stepDraft = (key, dir) => app.settings && set({ [key]: Math.max(0, Math.round((app.settings[key] + dir * 0.1) * 100) / 100) });
  click('draft-down', () => stepDraft('transducer_draft_m', -1));
  click('draft-up', () => stepDraft('transducer_draft_m', 1));
  click('keel-down', () => stepDraft('keel_draft_m', -1));
  click('keel-up', () => stepDraft('keel_draft_m', 1));
  click('deep-up', () => stepDeep(1));
  for (const g of document.querySelectorAll('[data-key]')) {
    for (const b of g.querySelectorAll('button')) b.addEventListener('click', () => set({ [g.dataset.key]: JSON.parse(b.dataset.v) }));
  }
  $('panes').addEventListener('mousemove', (e) => onPointer(e, false));
  $('panes').addEventListener('click', (e) => onPointer(e, true));
  for (const group of ['frequency', 'mode', 'palette', 'brightness']) {
    for (const b of $(group).querySelectorAll('button')) b.addEventListener('click', () => set({ [group]: b.dataset.v }));
  }
  for (const t of document.querySelectorAll('.tab')) t.addEventListener('click', () => showPage(t.dataset.page));
  $('ship').addEventListener('change', (e) => chooseShip(e.target.value));
  const perScreen = () => Math.floor(($('panes').clientWidth || 800) / PX_PER_PING / 2);
  click('back', () => scrollBy(perScreen()));
  click('back-far', () => scrollBy(600));
  click('fwd', () => scrollBy(-perScreen()));
  click('live', () => { echogram.offset = 0; redraw(); });
  document.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement || e.ctrlKey || e.metaKey || e.altKey) return;
    alarm.unlock();
    const k = e.key;
    const actions = {
      ArrowUp: () => stepRange(-1),
      ArrowDown: () => stepRange(1),
      PageUp: () => stepShift(-1),
      PageDown: () => stepShift(1),
      '+': () => stepGain(1),
      '=': () => stepGain(1),
      '-': () => stepGain(-1),
      '[': () => stepAlarm(-1),
      ']': () => stepAlarm(1),
      u: () => set({ auto_range: !app.settings?.auto_range }),
      f: () => cycle('frequency', ['low', 'high', 'dual']),
      m: () => cycle('mode', ['normal', 'zoom', 'bottom_lock']),
      p: () => cycle('palette', ['fe800', 'ek500']),
      b: () => cycle('brightness', ['day', 'dusk', 'night']),
      a: acknowledge,
      d: () => cycle('depth_unit', ['m', 'ft', 'fm']),
      '{': () => stepDeep(-1),
      '}': () => stepDeep(1),
      v: () => toggle('vrm'),
      ',': () => stepVrm(-1),
      '.': () => stepVrm(1),
      '<': () => stepAdvance(1),
      '>': () => stepAdvance(-1),
      ' ': toggleStop,
      s: () => toggle('a_scope'),
      w: () => toggle('white_line'),
      e: () => set({ event_mark: true }),
      i: () => stepLevel('interference_rejection'),
      c: () => stepLevel('clutter'),
      6: () => showPage('menu'),
      ArrowLeft: () => scrollBy(e.shiftKey ? 600 : perScreen()),
      ArrowRight: () => scrollBy(-(e.shiftKey ? 600 : perScreen())),
      End: () => { echogram.offset = 0; redraw(); },
      1: () => showPage('echo'),
      2: () => showPage('nav'),
      3: () => showPage('logbook'),
      4: () => showPage('curves'),
      5: () => showPage('scene'),
    };
    // Letters without Shift only: Shift+, and Shift+. are < and >, Shift+[ ] are { }.
    const fn = actions[k] ?? (k.length === 1 ? actions[k.toLowerCase()] : undefined);
    if (fn) {
      e.preventDefault();
      fn();
    }
  });
  window.addEventListener('resize', () => redraw());
}

// --- for tests and the curious: what the console holds, read-only ----------------------------

window.echotwin = {
  app,
  echogram,
  get settings() { return app.settings; },
  get ship() { return app.ship; },
  get ships() { return app.ships; },
  get lastFrame() {
    const f = app.lastFrame;
    return f && { ...f, samples: undefined, sample_count: f.samples.length };
  },
  /// Mean palette index (0 = background ... steps) over the newest `columns` pings of a pane, read
  /// back off the drawn canvas: the drawn intensity.
  meanLevel(paneIndex = 0, columns = 20) {
    const pane = echogram.panes[paneIndex];
    if (!pane) return null;
    const w = pane.canvas.width;
    const h = pane.canvas.height;
    const x0 = Math.max(0, w - columns * PX_PER_PING);
    const data = new Uint32Array(pane.ctx.getImageData(x0, 0, w - x0, h).data.buffer);
    let sum = 0;
    let known = 0;
    for (const v of data) {
      const i = echogram.lut.index.get(v >>> 0);
      if (i !== undefined) {
        sum += i;
        known += 1;
      }
    }
    return known ? sum / known : null;
  },
  /// Rows of the bottom line in the newest column of a pane, read off the overlay canvas.
  bottomLineRows(paneIndex = 0) {
    const pane = echogram.panes[paneIndex];
    if (!pane) return [];
    const w = pane.overlay.width;
    const h = pane.overlay.height;
    const d = pane.octx.getImageData(w - 1, 0, 1, h).data;
    const want = echogram.lut.lineCss.match(/\d+/g).map(Number);
    const rows = [];
    for (let y = 0; y < h; y++) {
      const o = 4 * y;
      if (d[o + 3] > 200 && d[o] === want[0] && d[o + 1] === want[1] && d[o + 2] === want[2]) rows.push(y);
    }
    return rows;
  },
  paneGeometry(paneIndex = 0) {
    const p = echogram.panes[paneIndex];
    return p && { top_m: p.top, span_m: p.span, height_px: p.canvas.height, width_px: p.canvas.width, view: p.view, frequency_hz: p.frequency_hz,
      columns: p.columns, pings_drawn: p.pingsDrawn, pings_per_column: p.pingsPerColumn, unit: p.scale.dataset.unit };
  },
  get alarmShown() { return !!app.alarmShown; },
  get alarmText() { return app.alarmShown ? $('alarm-text').textContent : ''; },
  get cursor() { return cursor; },
  /// Rows of overlay pixels of colour css (e.g. the VRM's) in column x of a pane.
  overlayRows(paneIndex, css, x = null) {
    const pane = echogram.panes[paneIndex];
    if (!pane) return [];
    const w = pane.overlay.width;
    const h = pane.overlay.height;
    const col = x ?? Math.floor(w / 2);
    const d = pane.octx.getImageData(col, 0, 1, h).data;
    const want = css.match(/\d+/g).map(Number);
    const rows = [];
    for (let y = 0; y < h; y++) {
      const o = 4 * y;
      if (d[o + 3] > 200 && d[o] === want[0] && d[o + 1] === want[1] && d[o + 2] === want[2]) rows.push(y);
    }
    return rows;
  },
  /// Columns of the overlay where a full-height line of colour css stands (event marks).
  overlayColumns(paneIndex, css) {
    const pane = echogram.panes[paneIndex];
    if (!pane) return [];
    const w = pane.overlay.width;
    const h = pane.overlay.height;
    const want = css.match(/\d+/g).map(Number);
    const d = pane.octx.getImageData(0, Math.floor(h / 2), w, 1).data;
    const d2 = pane.octx.getImageData(0, h - 2, w, 1).data;
    const out = [];
    for (let x = 0; x < w; x++) {
      const is = (a) => a[4 * x + 3] > 200 && a[4 * x] === want[0] && a[4 * x + 1] === want[1] && a[4 * x + 2] === want[2];
      if (is(d) && is(d2)) out.push(x);
    }
    return out;
  },
  /// Rows of the echogram canvas in column x whose pixel is exactly colour packed (Uint32 RGBA).
  pictureRows(paneIndex, packed, x) {
    const pane = echogram.panes[paneIndex];
    if (!pane) return [];
    const h = pane.canvas.height;
    const d = new Uint32Array(pane.ctx.getImageData(x, 0, 1, h).data.buffer);
    const rows = [];
    for (let y = 0; y < h; y++) if (d[y] >>> 0 === packed >>> 0) rows.push(y);
    return rows;
  },
  /// The echogram canvas of a pane as packed pixels (a copy), with the newest ping's seq drawn.
  picture(paneIndex = 0) {
    const pane = echogram.panes[paneIndex];
    if (!pane) return null;
    const w = pane.canvas.width;
    const h = pane.canvas.height;
    const last = pane.groups?.length ? pane.groups[pane.groups.length - 1].pings.at(-1) : null;
    return { w, h, pixels: new Uint32Array(pane.ctx.getImageData(0, 0, w, h).data.buffer), seq: last ? last.seq : null };
  },
  /// The A-scope's trace: its level per row, its peak row, the ping it shows, and its height.
  get aScope() {
    const a = echogram.ascope;
    if (!a) return null;
    return { trace: Array.from(a.trace), peak_row: a.peakRow(), height_px: a.canvas.height, width_px: a.canvas.width,
      ping_depth_m: a.ping?.depth_below_transducer_m ?? null, ping_number: a.ping?.number ?? null,
      visible: a.el.getBoundingClientRect().width > 0 };
  },
  get playback() { return playback.visible ? playback.status : null; },
  get alarmSounding() { return alarm.sounding; },
  /// The instructor faults in force as this console last heard (state message or a POST's answer).
  get faults() { return app.faults ?? null; },
};

window.addEventListener('error', (e) => app.errors.push(String(e.message)));
wire();
showLink();
showControl();
connect();
