// The echogram: per-channel ping history and the panes that draw it, scrolling right to left at
// the ping rate (the newest ping at the right edge). Each pane draws one channel in one view:
//   normal       the device's window [shift, shift + range] below the transducer
//   zoom         a zoom_span window that follows the bottom in steps (re-centred when it leaves)
//   bottom_lock  each ping shifted so its own bottom sits on one line near the pane's foot
// Depth axis: metres below the transducer, the zero line is the transducer (acoustics.md §2.3).
// Older pings keep their own range and are re-mapped into the current window, so scroll-back and
// range changes never lose the picture. History: at least 15 minutes (IMO MSC.74(69)).

import { makeLut, palettes } from './palettes.js';

export const PX_PER_PING = 2;
export const HISTORY_S = 20 * 60;
const MAX_PINGS = 20000; // per channel, a guard against a runaway ping rate

export class History {
  constructor() {
    this.channels = new Map(); // frequency_hz -> array of pings, oldest first
  }
  add(ping) {
    let a = this.channels.get(ping.frequency_hz);
    if (!a) {
      a = [];
      this.channels.set(ping.frequency_hz, a);
    }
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
    this.el.append(this.canvas, this.overlay, this.scale, this.title);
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

  /// Draws pings (oldest first) ending `offset` pings before the newest.
  draw(pings, offset, lutInfo) {
    this.resize();
    const w = this.canvas.width;
    const h = this.canvas.height;
    const cols = Math.floor(w / PX_PER_PING);
    const end = Math.max(0, pings.length - offset);
    const start = Math.max(0, end - cols);
    const newest = end > 0 ? pings[end - 1] : null;
    const key = [w, h, this.top, this.span, this.view, lutInfo.key, offset].join('|');
    const px = this.pixels;
    const bg = lutInfo.background;
    const incremental = key === this.key && this.newestDrawn && offset === 0 && newest &&
      pings.indexOf(this.newestDrawn, Math.max(0, end - 64)) >= 0;
    if (incremental) {
      const added = end - 1 - pings.indexOf(this.newestDrawn, Math.max(0, end - 64));
      if (added > 0) {
        const shift = Math.min(w, added * PX_PER_PING);
        for (let y = 0; y < h; y++) {
          const row = y * w;
          px.copyWithin(row, row + shift, row + w);
        }
        for (let i = 0; i < added; i++) {
          const p = pings[end - added + i];
          const x0 = w - (added - i) * PX_PER_PING;
          this.column(p, x0, lutInfo);
        }
      }
    } else {
      px.fill(bg);
      for (let i = start; i < end; i++) this.column(pings[i], w - (end - i) * PX_PER_PING, lutInfo);
    }
    this.key = key;
    this.newestDrawn = newest;
    this.ctx.putImageData(this.image, 0, 0);
    this.columns = end - start;
    this.drawOverlay(pings.slice(start, end), lutInfo);
    this.drawScale();
  }

  /// One ping as a PX_PER_PING wide column at x0: the strongest sample in each pixel's depth
  /// interval (so a thin bottom echo is never lost between rows), through the palette.
  column(p, x0, L) {
    const w = this.canvas.width;
    const h = this.canvas.height;
    const win = windowFor(this, p);
    const px = this.pixels;
    if (x0 + PX_PER_PING <= 0) return;
    const n = p.samples.length;
    const lut = L.lut;
    const floor = L.floorDb * 100;
    const scale = 1024 / (L.spanDb * 100);
    for (let y = 0; y < h; y++) {
      let c = L.background;
      if (p.input_gap) {
        // An input gap is shown, not papered over: a blank column with a dashed mark at the top.
        if (y < 6 && (x0 >> 2) % 2 === 0) c = lut[1023];
      } else if (win && p.range_step_m > 0) {
        const r0 = win.top + (y / h) * win.span;
        const r1 = win.top + ((y + 1) / h) * win.span;
        let i0 = Math.floor((r0 - p.range_start_m) / p.range_step_m);
        let i1 = Math.ceil((r1 - p.range_start_m) / p.range_step_m);
        if (i1 > 0 && i0 < n) {
          i0 = Math.max(0, i0);
          i1 = Math.min(n, Math.max(i1, i0 + 1));
          let m = -32768;
          for (let i = i0; i < i1; i++) if (p.samples[i] > m) m = p.samples[i];
          const k = Math.floor((m - floor) * scale);
          if (k >= 0) c = lut[Math.min(1023, k)];
        }
      }
      const row = y * w;
      for (let dx = 0; dx < PX_PER_PING; dx++) {
        const x = x0 + dx;
        if (x >= 0 && x < w) px[row + x] = c;
      }
    }
  }

  rowOf(depth_m, ping) {
    const win = windowFor(this, ping);
    if (!win) return null;
    return ((depth_m - win.top) / win.span) * this.canvas.height;
  }

  /// The bottom line, the transducer zero line and the keel line, drawn over the picture.
  drawOverlay(pings, L) {
    const ctx = this.octx;
    const w = this.overlay.width;
    const h = this.overlay.height;
    ctx.clearRect(0, 0, w, h);
    // Bottom line: the detected depth of each ping, one pixel high, in the palette's line colour.
    ctx.fillStyle = L.lineCss;
    const n = pings.length;
    for (let i = 0; i < n; i++) {
      const p = pings[i];
      if (p.depth_below_transducer_m == null) continue;
      const y = Math.floor(this.rowOf(p.depth_below_transducer_m, p));
      if (y < 0 || y >= h) continue;
      ctx.fillRect(w - (n - i) * PX_PER_PING, y, PX_PER_PING, 1);
    }
    if (this.view === 'bottom_lock') return;
    // Transducer zero line and keel line (dashed), when inside the window.
    ctx.strokeStyle = L.marks;
    ctx.lineWidth = 1;
    const last = pings[n - 1];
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
  }

  /// The depth scale: HTML labels (readable by tests and screen readers) at round steps.
  drawScale() {
    const h = this.canvas.height;
    const labels = [];
    if (this.view === 'bottom_lock') {
      labels.push([0.85 * h, 'B']);
      labels.push([0, `-${(0.85 * this.span).toFixed(1)}`]);
    } else {
      const step = niceStep(this.span / 5);
      const first = Math.ceil(this.top / step) * step;
      for (let d = first; d <= this.top + this.span + 1e-9; d += step) {
        labels.push([((d - this.top) / this.span) * h, fmt(d)]);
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
  }

  setDisplay(palette, brightness) {
    const key = `${palette}|${brightness}`;
    if (this.lut && this.lut.key === key) return;
    this.lut = makeLut(palettes[palette] ?? palettes.fe800, brightness);
    this.lut.key = key;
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
    const key = `${chans.join(',')}|${mode}`;
    if (key === this.layoutKey) return;
    this.layoutKey = key;
    for (const p of this.panes) p.destroy();
    this.panes = [];
    for (const f of chans) {
      this.panes.push(new Pane(this.host, f, 'normal'));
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
    for (const p of this.panes) {
      const pings = this.history.get(p.frequency_hz);
      const maxOffset = Math.max(0, pings.length - 1);
      if (this.offset > maxOffset) this.offset = maxOffset;
      p.updateWindow(this.settings, this.latestDepth(p.frequency_hz));
      p.draw(pings, this.offset, this.lut);
      const f = p.frequency_hz >= 1000 ? `${Math.round(p.frequency_hz / 1000)} kHz` : `${p.frequency_hz} Hz`;
      const views = { normal: '', zoom: ' ZOOM', bottom_lock: ' B-LOCK' };
      p.title.textContent = f + views[p.view];
    }
  }

  scroll(pings) {
    this.offset = Math.max(0, this.offset + pings);
  }
}
