// The echogram: per-channel ping history and the panes that draw it, scrolling right to left at
// the ping rate (the newest ping at the right edge). Each pane draws one channel in one view:
//   normal       the device's window [shift, shift + range] below the transducer
//   zoom         a zoom_span window that follows the bottom in steps (re-centred when it leaves)
//   bottom_lock  each ping shifted so its own bottom sits on one line near the pane's foot
// Depth axis: metres below the transducer, the zero line is the transducer (acoustics.md §2.3).
// Older pings keep their own range and are re-mapped into the current window, so scroll-back and
// range changes never lose the picture. History: at least 15 minutes (IMO MSC.74(69)).
// The panel's picture settings (issue 20, docs/console.md): picture advance (pings per column, or
// stopped), white line, depth marker (VRM), event marks, the depth unit of the scale, and the
// A-scope (the current ping's level against depth) beside the first pane.

import { makeLut, palettes } from './palettes.js';

export const PX_PER_PING = 2; // per column: one ping at advance 1/1
/// Metres per display unit (core/sounder/device.hpp DepthUnit).
export const UNIT_M = { m: 1, ft: 0.3048, fm: 1.8288 };
/// The white line: the first WHITE_LINE_PX rows of the bottom echo from its detected leading edge
/// (our choice: 3 rows show on any range without hiding what lies just under the edge).
export const WHITE_LINE_PX = 3;
export const HISTORY_S = 20 * 60;
const MAX_PINGS = 20000; // per channel, a guard against a runaway ping rate

export class History {
  constructor() {
    this.channels = new Map(); // frequency_hz -> array of pings, oldest first
    this.seqs = new Map(); // frequency_hz -> pings received: each ping's seq, which the picture advance groups
  }
  add(ping) {
    let a = this.channels.get(ping.frequency_hz);
    if (!a) {
      a = [];
      this.channels.set(ping.frequency_hz, a);
    }
    const seq = this.seqs.get(ping.frequency_hz) ?? 0;
    this.seqs.set(ping.frequency_hz, seq + 1);
    ping.seq = seq;
    a.push(ping);
    const cutoff = ping.t_s - HISTORY_S;
    let drop = 0;
    while (drop < a.length && (a[drop].t_s < cutoff || a.length - drop > MAX_PINGS)) drop++;
    if (drop) a.splice(0, drop);
  }
  get(frequency_hz) {
    return this.channels.get(frequency_hz) ?? [];
  }
  span_s(frequency_hz) {
    const a = this.get(frequency_hz);
    return a.length ? a[a.length - 1].t_s - a[0].t_s : 0;
  }
}

/// The window a pane shows for one ping: [top, top + span] metres below the transducer.
function windowFor(pane, ping) {
  if (pane.view === 'bottom_lock') {
    if (ping.depth_below_transducer_m == null) return null;
    return { top: ping.depth_below_transducer_m - 0.85 * pane.span, span: pane.span };
  }
  return { top: pane.top, span: pane.span };
}

export class Pane {
  constructor(host, frequency_hz, view) {
    this.frequency_hz = frequency_hz;
    this.view = view;
    this.el = document.createElement('div');
    this.el.className = 'pane';
    this.el.dataset.frequency = String(frequency_hz);
    this.el.dataset.view = view;
    this.canvas = document.createElement('canvas');
    this.canvas.className = 'echogram';
    this.overlay = document.createElement('canvas');
    this.overlay.className = 'overlay';
    this.scale = document.createElement('div');
    this.scale.className = 'scale';
    this.title = document.createElement('div');
    this.title.className = 'pane-title';
    this.labels = document.createElement('div'); // VRM readout and event-mark labels (HTML: readable by tests)
    this.labels.className = 'labels';
    this.el.append(this.canvas, this.overlay, this.scale, this.labels, this.title);
    host.append(this.el);
    this.ctx = this.canvas.getContext('2d', { willReadFrequently: true });
    this.octx = this.overlay.getContext('2d');
    this.top = 0;
    this.span = 50;
    this.key = '';
    this.columns = 0; // pings currently drawn
  }

  destroy() {
    this.el.remove();
  }

  resize() {
    const r = this.el.getBoundingClientRect();
    const w = Math.max(40, Math.floor(r.width));
    const h = Math.max(40, Math.floor(r.height));
    if (this.canvas.width !== w || this.canvas.height !== h) {
      for (const c of [this.canvas, this.overlay]) {
        c.width = w;
        c.height = h;
      }
      this.image = this.ctx.createImageData(w, h);
      this.pixels = new Uint32Array(this.image.data.buffer);
      this.key = '';
    }
  }

  /// Sets the fixed window for the normal and zoom views from the settings and the latest depth.
  updateWindow(settings, latestDepth) {
    if (this.view === 'normal') {
      this.top = settings.shift_m ?? 0;
      this.span = settings.range_m ?? 50;
    } else {
      this.span = settings.zoom_span_m ?? 10;
      if (this.view === 'zoom' && latestDepth != null) {
        const rel = (latestDepth - this.top) / this.span;
        // Re-centre only when the bottom leaves the middle of the window, as a zoom display steps.
        if (!(rel > 0.2 && rel < 0.9) || this.lastSpan !== this.span) this.top = Math.max(0, latestDepth - 0.7 * this.span);
      }
      this.lastSpan = this.span;
    }
  }

  /// Draws pings (oldest first) ending `offset` pings before the newest, `opt.advance` pings per
  /// column (0: stopped at the ping seq opt.frozenSeq), with opt.whiteLine, opt.vrm_m, opt.marks.
  draw(pings, offset, lutInfo, opt = {}) {
    this.resize();
    const w = this.canvas.width;
    const h = this.canvas.height;
    const cols = Math.floor(w / PX_PER_PING);
    const n = opt.advance >= 1 ? opt.advance : 1;
    let end = Math.max(0, pings.length - offset);
    if (opt.advance === 0 && opt.frozenSeq != null) while (end > 0 && pings[end - 1].seq > opt.frozenSeq) end--;
    // Columns back from the newest: consecutive pings of one group floor(seq / n) share a column.
    const groups = [];
    for (let i = end; i > 0 && groups.length < cols;) {
      const g = Math.floor(pings[i - 1].seq / n);
      let j = i - 1;
      while (j > 0 && Math.floor(pings[j - 1].seq / n) === g) j--;
      groups.push({ g, pings: pings.slice(j, i) });
      i = j;
    }
    groups.reverse();
    const newest = groups.length ? groups[groups.length - 1] : null;
    const key = [w, h, this.top, this.span, this.view, lutInfo.key, offset, n, !!opt.whiteLine].join('|');
    const px = this.pixels;
    const added = newest && this.newestGroup != null ? newest.g - this.newestGroup : -1;
    if (key === this.key && offset === 0 && added >= 0 && added < cols - 1) {
      // Incremental: shift by the new columns, redraw them and the one before (it may have grown).
      const shift = added * PX_PER_PING;
      if (shift > 0) {
        for (let y = 0; y < h; y++) {
          const row = y * w;
          px.copyWithin(row, row + shift, row + w);
        }
      }
      const k = Math.min(groups.length, added + 1);
      for (let i = groups.length - k; i < groups.length; i++) this.column(groups[i].pings, w - (groups.length - i) * PX_PER_PING, lutInfo, opt);
    } else {
      px.fill(lutInfo.background);
      for (let i = 0; i < groups.length; i++) this.column(groups[i].pings, w - (groups.length - i) * PX_PER_PING, lutInfo, opt);
    }
    this.key = key;
    this.newestGroup = newest ? newest.g : null;
    this.ctx.putImageData(this.image, 0, 0);
    this.columns = groups.length;
    this.pingsDrawn = groups.reduce((a, c) => a + c.pings.length, 0);
    this.pingsPerColumn = opt.advance;
    this.groups = groups;
    this.drawOverlay(groups, lutInfo, opt);
    this.drawScale(opt.unit ?? 'm');
  }

  /// One column of pings as a PX_PER_PING wide column at x0: per pixel row the strongest sample of
  /// its depth interval over every ping of the column (so a thin bottom echo is never lost between
  /// rows or pings), through the palette; the white line over the bottom echo's top when asked.
  column(group, x0, L, opt = {}) {
    const w = this.canvas.width;
    const h = this.canvas.height;
    const px = this.pixels;
    if (x0 + PX_PER_PING <= 0) return;
    const lut = L.lut;
    const floor = L.floorDb * 100;
    const scale = 1024 / (L.spanDb * 100);
    const levels = new Int32Array(h).fill(-1);
    let gap = false;
    const white = new Uint8Array(h);
    for (const p of group) {
      const win = windowFor(this, p);
      if (p.input_gap) gap = true;
      if (!win || !(p.range_step_m > 0) || p.input_gap) continue;
      const n = p.samples.length;
      for (let y = 0; y < h; y++) {
        const r0 = win.top + (y / h) * win.span;
        const r1 = win.top + ((y + 1) / h) * win.span;
        let i0 = Math.floor((r0 - p.range_start_m) / p.range_step_m);
        let i1 = Math.ceil((r1 - p.range_start_m) / p.range_step_m);
        if (i1 <= 0 || i0 >= n) continue;
        i0 = Math.max(0, i0);
        i1 = Math.min(n, Math.max(i1, i0 + 1));
        let m = -32768;
        for (let i = i0; i < i1; i++) if (p.samples[i] > m) m = p.samples[i];
        const k = Math.floor((m - floor) * scale);
        if (k > levels[y]) levels[y] = k;
      }
      if (opt.whiteLine && p.depth_below_transducer_m != null) {
        const y0 = Math.floor(((p.depth_below_transducer_m - win.top) / win.span) * h);
        for (let y = Math.max(0, y0); y < Math.min(h, y0 + WHITE_LINE_PX); y++) white[y] = 1;
      }
    }
    for (let y = 0; y < h; y++) {
      let c = L.background;
      if (levels[y] >= 0) c = lut[Math.min(1023, levels[y])];
      else if (gap && y < 6 && (x0 >> 2) % 2 === 0) c = lut[1023]; // an input gap: a dashed mark at the top
      if (white[y]) c = L.white;
      const row = y * w;
      for (let dx = 0; dx < PX_PER_PING; dx++) {
        const x = x0 + dx;
        if (x >= 0 && x < w) px[row + x] = c;
      }
    }
  }

  /// Depth (m below the transducer) of pixel row y's centre in the newest ping's window.
  depthOfRow(y) {
    const last = this.groups?.length ? this.groups[this.groups.length - 1].pings.at(-1) : null;
    const win = last ? windowFor(this, last) : { top: this.top, span: this.span };
    if (!win) return null;
    return win.top + ((y + 0.5) / this.canvas.height) * win.span;
  }

  rowOf(depth_m, ping) {
    const win = windowFor(this, ping);
    if (!win) return null;
    return ((depth_m - win.top) / win.span) * this.canvas.height;
  }

  /// The bottom line, the transducer zero line, the keel line, the depth marker (VRM) and the event
  /// marks, drawn over the picture.
  drawOverlay(groups, L, opt = {}) {
    const ctx = this.octx;
    const w = this.overlay.width;
    const h = this.overlay.height;
    ctx.clearRect(0, 0, w, h);
    const labels = [];
    // Bottom line: the detected depth of each ping, one pixel high, in the palette's line colour.
    ctx.fillStyle = L.lineCss;
    const n = groups.length;
    for (let i = 0; i < n; i++) {
      for (const p of groups[i].pings) {
        if (p.depth_below_transducer_m == null) continue;
        const y = Math.floor(this.rowOf(p.depth_below_transducer_m, p));
        if (y < 0 || y >= h) continue;
        ctx.fillRect(w - (n - i) * PX_PER_PING, y, PX_PER_PING, 1);
      }
    }
    // Event marks: a vertical line at the column of the first ping after the mark, number and time.
    for (const m of opt.marks ?? []) {
      let i = groups.findIndex((c) => c.pings.some((p) => p.number > m.after_ping));
      if (i < 0) {
        if (!n) continue;
        i = n; // after the newest ping drawn: at the right edge
      }
      if (i === 0 && groups[0].pings[0].number > m.after_ping + 1) continue; // older than the picture
      const x = Math.min(w - 1, w - (n - i) * PX_PER_PING);
      ctx.fillStyle = L.eventCss;
      ctx.fillRect(x, 0, 1, h);
      const t = new Date(m.t_s * 1000).toISOString().slice(11, 19);
      labels.push(label('event-label', `${m.number} ${t}`, { left: `${Math.max(0, x - 70)}px`, top: '18px' }, { number: m.number, x }));
    }
    if (this.view !== 'bottom_lock') {
      // Transducer zero line and keel line (dashed), when inside the window.
      ctx.strokeStyle = L.marks;
      ctx.lineWidth = 1;
      const last = n ? groups[n - 1].pings.at(-1) : null;
      const keel = last ? last.keel_below_transducer_m : null;
      const zeroY = ((0 - this.top) / this.span) * h;
      if (zeroY >= 0 && zeroY < h) {
        ctx.setLineDash([]);
        ctx.beginPath();
        ctx.moveTo(0, zeroY + 0.5);
        ctx.lineTo(w, zeroY + 0.5);
        ctx.stroke();
      }
      if (keel != null) {
        const ky = ((keel - this.top) / this.span) * h;
        if (ky >= 0 && ky < h) {
          ctx.setLineDash([6, 4]);
          ctx.beginPath();
          ctx.moveTo(0, ky + 0.5);
          ctx.lineTo(w, ky + 0.5);
          ctx.stroke();
          ctx.setLineDash([]);
        }
      }
      // The depth marker: a line one pixel high at its row, and its depth in the display unit.
      if (opt.vrm_m != null) {
        const y = Math.floor(((opt.vrm_m - this.top) / this.span) * h);
        if (y >= 0 && y < h) {
          ctx.fillStyle = L.vrmCss;
          ctx.fillRect(0, y, w - 46, 1);
          const u = opt.unit ?? 'm';
          labels.push(label('vrm-label', `VRM ${(opt.vrm_m / UNIT_M[u]).toFixed(1)} ${u}`,
            { right: '48px', top: `${Math.max(0, y - 16)}px`, color: L.vrmCss }, { row: y }));
        }
      }
    }
    this.labels.replaceChildren(...labels);
  }

  /// The depth scale: HTML labels (readable by tests and screen readers) at round steps.
  drawScale(unit = 'm') {
    const h = this.canvas.height;
    const labels = [];
    const k = UNIT_M[unit] ?? 1; // metres per unit: the scale steps round in the display unit
    if (this.view === 'bottom_lock') {
      labels.push([0.85 * h, 'B']);
      labels.push([0, `-${(0.85 * this.span / k).toFixed(1)}`]);
    } else {
      const top = this.top / k;
      const span = this.span / k;
      const step = niceStep(span / 5);
      const first = Math.ceil(top / step - 1e-9) * step;
      for (let d = first; d <= top + span + 1e-9; d += step) {
        labels.push([((d - top) / span) * h, fmt(d)]);
      }
    }
    this.scale.replaceChildren(
      ...labels.map(([y, t]) => {
        const s = document.createElement('span');
        s.style.top = `${Math.min(h - 14, Math.max(0, y - 7))}px`;
        s.textContent = t;
        return s;
      }),
    );
    this.scale.dataset.top = String(this.top);
    this.scale.dataset.span = String(this.span);
    this.scale.dataset.unit = unit;
  }
}

function label(cls, text, style, data = {}) {
  const el = document.createElement('span');
  el.className = cls;
  el.textContent = text;
  Object.assign(el.style, style);
  for (const [k, v] of Object.entries(data)) el.dataset[k] = String(v);
  return el;
}

/// The A-scope: the current ping's level against depth, on the depth axis of the pane beside it
/// (the same window and rows), the level growing to the right over the palette's window.
export class AScope {
  constructor(host) {
    this.el = document.createElement('div');
    this.el.className = 'ascope';
    this.canvas = document.createElement('canvas');
    this.title = document.createElement('div');
    this.title.className = 'pane-title';
    this.title.textContent = 'A-SCOPE';
    this.el.append(this.canvas, this.title);
    host.append(this.el);
    this.ctx = this.canvas.getContext('2d', { willReadFrequently: true });
    this.trace = []; // per row: the strongest sample's level (0.01 dB), or null
  }

  destroy() {
    this.el.remove();
  }

  draw(pane, ping, L) {
    const r = this.el.getBoundingClientRect();
    const w = Math.max(20, Math.floor(r.width));
    const h = pane.canvas.height;
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
    const ctx = this.ctx;
    ctx.fillStyle = `rgb(${L.backgroundRgb.join(',')})`;
    ctx.fillRect(0, 0, w, h);
    this.trace = new Array(h).fill(null);
    this.ping = ping ?? null;
    if (!ping || !(ping.range_step_m > 0)) return;
    const win = windowFor(pane, ping);
    if (!win) return;
    const floor = L.floorDb * 100;
    const scale = 1024 / (L.spanDb * 100);
    const n = ping.samples.length;
    for (let y = 0; y < h; y++) {
      let i0 = Math.floor((win.top + (y / h) * win.span - ping.range_start_m) / ping.range_step_m);
      let i1 = Math.ceil((win.top + ((y + 1) / h) * win.span - ping.range_start_m) / ping.range_step_m);
      if (i1 <= 0 || i0 >= n) continue;
      i0 = Math.max(0, i0);
      i1 = Math.min(n, Math.max(i1, i0 + 1));
      let m = -32768;
      for (let i = i0; i < i1; i++) if (ping.samples[i] > m) m = ping.samples[i];
      this.trace[y] = m; // the row's level (0.01 dB), unclamped: the peak is the strongest sample
      const k = Math.min(1023, Math.floor((m - floor) * scale));
      if (k < 0) continue;
      const c = L.lut[k];
      ctx.fillStyle = `rgb(${c & 255},${(c >> 8) & 255},${(c >> 16) & 255})`;
      ctx.fillRect(0, y, Math.max(1, Math.round(((k + 1) / 1024) * w)), 1);
    }
  }

  /// The row of the strongest level (the first of equals), or null.
  peakRow() {
    let best = null;
    let row = null;
    this.trace.forEach((m, y) => { if (m != null && (best == null || m > best)) { best = m; row = y; } });
    return row;
  }
}

function niceStep(x) {
  const p = Math.pow(10, Math.floor(Math.log10(x)));
  for (const m of [1, 2, 2.5, 5, 10]) if (m * p >= x) return m * p;
  return 10 * p;
}

function fmt(d) {
  return Math.abs(d - Math.round(d)) < 1e-6 ? String(Math.round(d)) : d.toFixed(1);
}

/// Owns the panes for the current frequency and mode and redraws them.
export class Echogram {
  constructor(host) {
    this.host = host;
    this.history = new History();
    this.panes = [];
    this.layoutKey = '';
    this.offset = 0; // pings back from live (0 = live)
    this.settings = {};
    this.display = { palette: 'fe800', brightness: 'day' };
    this.lut = null;
    this.ascope = null;
    this.frozen = new Map(); // frequency_hz -> the newest ping seq when the picture was stopped
  }

  setDisplay(palette, brightness) {
    const key = `${palette}|${brightness}`;
    if (this.lut && this.lut.key === key) return;
    this.lut = makeLut(palettes[palette] ?? palettes.fe800, brightness);
    this.lut.key = key;
    const pal = palettes[palette] ?? palettes.fe800;
    const k = { day: 1.0, dusk: 0.7, night: 0.4 }[brightness] ?? 1.0;
    const rgb = (c) => c.map((v) => Math.round(v * k));
    this.lut.white = ((255 << 24) | (rgb([255, 255, 255])[2] << 16) | (rgb([255, 255, 255])[1] << 8) | rgb([255, 255, 255])[0]) >>> 0;
    this.lut.vrmCss = `rgb(${rgb(pal.vrm ?? [255, 255, 0]).join(',')})`;
    this.lut.eventCss = `rgb(${rgb(pal.event ?? [255, 0, 255]).join(',')})`;
    this.lut.backgroundRgb = rgb(pal.background);
  }

  /// Frequencies to show for the frequency setting ("low", "high", "dual").
  channels() {
    const f = (this.settings.frequencies_hz ?? [50000, 200000]).slice().sort((a, b) => a - b);
    const lo = f[0];
    const hi = f[f.length - 1];
    if (this.settings.frequency === 'dual' && f.length > 1) return [lo, hi];
    return [this.settings.frequency === 'high' ? hi : lo];
  }

  layout() {
    const mode = this.settings.mode ?? 'normal';
    const chans = this.channels();
    const key = `${chans.join(',')}|${mode}|${!!this.settings.a_scope}`;
    if (key === this.layoutKey) return;
    this.layoutKey = key;
    for (const p of this.panes) p.destroy();
    this.ascope?.destroy();
    this.ascope = null;
    this.panes = [];
    for (const f of chans) {
      this.panes.push(new Pane(this.host, f, 'normal'));
      if (this.settings.a_scope && this.panes.length === 1) this.ascope = new AScope(this.host);
      if (mode !== 'normal') this.panes.push(new Pane(this.host, f, mode));
    }
    this.host.dataset.panes = String(this.panes.length);
  }

  add(ping) {
    this.history.add(ping);
    if (this.offset > 0) this.offset += 1; // hold the picture still while scrolled back
  }

  latestDepth(f) {
    const a = this.history.get(f);
    for (let i = a.length - 1; i >= Math.max(0, a.length - 8); i--) if (a[i].depth_below_transducer_m != null) return a[i].depth_below_transducer_m;
    return null;
  }

  draw() {
    if (!this.lut) this.setDisplay('fe800', 'day');
    this.layout();
    const s = this.settings;
    const advance = Number.isInteger(s.advance) ? s.advance : 1;
    for (const p of this.panes) {
      const pings = this.history.get(p.frequency_hz);
      const maxOffset = Math.max(0, pings.length - 1);
      if (this.offset > maxOffset) this.offset = maxOffset;
      // Stopped: the picture holds at the newest ping it had when the advance was set to stop.
      if (advance !== 0) this.frozen.delete(p.frequency_hz);
      else if (!this.frozen.has(p.frequency_hz) && pings.length) this.frozen.set(p.frequency_hz, pings[pings.length - 1].seq);
      p.updateWindow(s, this.latestDepth(p.frequency_hz));
      p.draw(pings, this.offset, this.lut, {
        advance,
        frozenSeq: this.frozen.get(p.frequency_hz),
        whiteLine: !!s.white_line,
        vrm_m: s.vrm ? s.vrm_depth_m : null,
        marks: s.event_marks ?? [],
        unit: s.depth_unit ?? 'm',
      });
      if (this.ascope && p === this.panes[0]) {
        const last = p.groups.length ? p.groups[p.groups.length - 1].pings.at(-1) : null;
        this.ascope.draw(p, last, this.lut);
      }
      const f = p.frequency_hz >= 1000 ? `${Math.round(p.frequency_hz / 1000)} kHz` : `${p.frequency_hz} Hz`;
      const views = { normal: '', zoom: ' ZOOM', bottom_lock: ' B-LOCK' };
      p.title.textContent = f + views[p.view];
    }
  }

  scroll(pings) {
    this.offset = Math.max(0, this.offset + pings);
  }
}
