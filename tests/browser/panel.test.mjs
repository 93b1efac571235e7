// The operator's panel (issue 20) in a real browser: Debian's Chromium, headless, driven by
// playwright-core, against the echotwind that tests/integration/test_console_panel.py started.
// Each control is driven from the page (keys, panel buttons, the menu page, a click on the
// echogram) and checked on what is drawn: scale labels and the digital depth, the canvas pixels of
// the echogram, its overlay and the A-scope, the alarm banner; and on what the daemon puts out:
// DPT on its NMEA TCP port, ALR, the logbook (/api/logbook).
//
// Environment: ECHOTWIN_URL, ECHOTWIN_UDP_PORT, ECHOTWIN_NMEA_TCP_PORT, ECHOTWIN_SHOTS,
// ECHOTWIN_FIXTURE (positions and their depths, computed in Python from the documented synthetic
// world), ECHOTWIN_FIGURES (optional: docs/figures to update).

import fs from 'node:fs';
import net from 'node:net';

import { api as apiAt, check, failed, launch, shot as shotAt, sleep, startFeed, waitFor } from './common.mjs';

const url = process.env.ECHOTWIN_URL;
const udpPort = Number(process.env.ECHOTWIN_UDP_PORT);
const tcpPort = Number(process.env.ECHOTWIN_NMEA_TCP_PORT);
const shots = process.env.ECHOTWIN_SHOTS;
const fixture = JSON.parse(process.env.ECHOTWIN_FIXTURE);
const figures = process.env.ECHOTWIN_FIGURES || '';
fs.mkdirSync(shots, { recursive: true });

// --- the own-ship feed (GGA + HDT over UDP, 5 Hz, common.mjs) at the deep fixture position --

const stopFeed = startFeed(udpPort, () => fixture.deep.at);

// --- the daemon's NMEA output over TCP: every sentence, kept with its arrival time -------------

const nmea = [];
const tcp = net.createConnection({ host: '127.0.0.1', port: tcpPort });
let tcpBuf = '';
tcp.on('data', (b) => {
  tcpBuf += b.toString('ascii');
  let i;
  while ((i = tcpBuf.indexOf('\r\n')) >= 0) {
    nmea.push({ at: Date.now(), line: tcpBuf.slice(0, i) });
    tcpBuf = tcpBuf.slice(i + 2);
  }
});
tcp.on('error', (e) => console.log(`FAIL NMEA TCP: ${e.message}`));
const sentencesSince = (t, kind) => nmea.filter((s) => s.at >= t && s.line.slice(3, 6) === kind).map((s) => s.line.split('*')[0].split(','));
/// Waits (at most timeout ms) until a sentence of `kind` received after t satisfies pred; returns
/// the sentences of that kind since t.
async function sentencesUntil(t, kind, pred, timeout = 4000) {
  const end = Date.now() + timeout;
  while (Date.now() < end && !sentencesSince(t, kind).some(pred)) await new Promise((r) => setTimeout(r, 100));
  return sentencesSince(t, kind);
}

// --- helpers --------------------------------------------------------------------------------

const api = (pathname, init) => apiAt(url, pathname, init);
const put = (patch) => api('/api/settings', { method: 'PUT', body: JSON.stringify(patch) });
const shot = (page, name, figure) => shotAt(page, shots, name, figures, figure);
const scaleLabels = (page) => page.locator('.pane').first().locator('.scale span').allTextContents();
const digital = async (page) => Number(await page.locator('#depth').textContent());

const consoleErrors = [];
const browser = await launch();
const deadline = setTimeout(() => {
  console.log('FAIL the panel test ran over 140 s');
  process.exit(1);
}, 140000);

try {
  const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const page = await ctx.newPage();
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(e.message));
  await page.goto(url + '/', { waitUntil: 'load', timeout: 15000 });
  await waitFor(page, () => window.echotwin?.app.connected && window.echotwin.settings && window.echotwin.app.frames >= 2, null, 'connected, settings and frames');
  const reset = await put({ range_m: 50, shift_m: 0, gain: 3, frequency: 'low', mode: 'normal', palette: 'fe800',
    brightness: 'day', auto_range: false, depth_unit: 'm', advance: 1, a_scope: false, white_line: false, vrm: false,
    deep_alarm: false, bottom_lost_alarm: false, interference_rejection: 0, clutter: 0 });
  check(reset.status === 200, 'the panel keys are accepted by PUT /api/settings', JSON.stringify(reset.body));
  const deep = fixture.deep.depth_below_transducer_m;
  await waitFor(page, (d) => {
    const f = window.echotwin.lastFrame;
    return window.echotwin.settings.range_m === 50 && f && f.range_m === 50 && f.depth_below_transducer_m != null
      && Math.abs(f.depth_below_transducer_m - d) < 1.0;
  }, deep, `frames at 50 m report the known depth ${deep.toFixed(2)} m`);
  const hasSamples = await page.evaluate(() => window.echotwin.app.lastFrame.samples.length > 0);
  if (!hasSamples) {
    console.log('SKIP: the daemon sends pings without samples (no echo engine linked): the picture checks cannot run');
    process.exit(77);
  }
  await page.waitForTimeout(500);

  // 1. Depth units: feet, then fathoms, on the scale and the digital depth; DPT stays in metres.
  await page.keyboard.press('d');
  await waitFor(page, () => window.echotwin.settings.depth_unit === 'ft' && document.getElementById('depth-unit').textContent === 'ft', null, 'key D: feet');
  await page.waitForTimeout(600);
  const ft = await scaleLabels(page);
  // 50 m = 164 ft: a fifth of it rounds to 50 ft steps, 0 ... 150 (in metres: 10 m steps, 0 ... 50).
  check(JSON.stringify(ft) === JSON.stringify(['0', '50', '100', '150']), 'scale in feet: 0 50 100 150', JSON.stringify(ft));
  const dFt = await digital(page);
  const f1 = await page.evaluate(() => window.echotwin.lastFrame.depth_below_transducer_m);
  // The readout shows the newest frame's depth to 0.1 ft; the frame may have moved on by a ping.
  check(Math.abs(dFt - f1 / 0.3048) < 0.1 + 0.3 / 0.3048, 'digital depth in feet', `${dFt} ft for ${f1} m`);
  const tFt = Date.now();
  const dptFt = await sentencesUntil(tFt, 'DPT', () => true);
  check(dptFt.length >= 1 && dptFt.every((f) => Math.abs(Number(f[1]) - deep) < 1.0), 'DPT over TCP stays in metres while feet are shown',
    JSON.stringify(dptFt));
  await shot(page, '01-feet', 'console-units-feet');
  await page.keyboard.press('d');
  await waitFor(page, () => window.echotwin.settings.depth_unit === 'fm', null, 'key D again: fathoms');
  await page.waitForTimeout(600);
  const fm = await scaleLabels(page);
  // 50 m = 27.3 fm: 10 fm steps.
  check(JSON.stringify(fm) === JSON.stringify(['0', '10', '20']), 'scale in fathoms: 0 10 20', JSON.stringify(fm));
  const dFm = await digital(page);
  const f2 = await page.evaluate(() => window.echotwin.lastFrame.depth_below_transducer_m);
  check(Math.abs(dFm - f2 / 1.8288) < 0.1 + 0.3 / 1.8288, 'digital depth in fathoms', `${dFm} fm for ${f2} m`);
  const tFm = Date.now();
  const dptFm = await sentencesUntil(tFm, 'DPT', () => true);
  check(dptFm.length >= 1 && dptFm.every((f) => Math.abs(Number(f[1]) - deep) < 1.0), 'DPT stays in metres while fathoms are shown', JSON.stringify(dptFm));
  // The menu page (the device's menu: the settings used less often) sets metres back.
  await page.keyboard.press('6');
  await waitFor(page, () => document.getElementById('page-menu').classList.contains('active'), null, 'key 6: the menu page');
  await shot(page, '02-menu', 'console-menu');
  await page.click('[data-key="depth_unit"] button[data-v=\'"m"\']');
  await waitFor(page, () => window.echotwin.settings.depth_unit === 'm', null, 'menu: metres');
  await page.keyboard.press('1');

  // 2. Deep-water alarm: rises with its depth set above the bottom, clears with it set below; ALR 004.
  await page.keyboard.press('6');
  await page.click('[data-key="deep_alarm"] button[data-v="true"]');
  await waitFor(page, () => window.echotwin.settings.deep_alarm === true, null, 'menu: deep-water alarm on');
  await page.keyboard.press('1');
  check(!(await page.evaluate(() => window.echotwin.alarmShown)), 'deep alarm at 100 m: none over ' + deep.toFixed(1) + ' m');
  const tDeep = Date.now();
  await put({ deep_alarm_depth_m: Math.floor(deep - 5) });
  await waitFor(page, () => window.echotwin.alarmShown && /^DEEP > /.test(window.echotwin.alarmText) && window.echotwin.alarmSounding, null,
    'deep alarm shown and sounding with its depth above the bottom', 10000);
  await shot(page, '03-deep-alarm', 'console-deep-alarm');
  const alrA = await sentencesUntil(tDeep, 'ALR', (f) => f[2] === '004' && f[3] === 'A');
  check(alrA.some((f) => f[2] === '004' && f[3] === 'A'), 'ALR 004 active on NMEA TCP', JSON.stringify(alrA));
  const tClear = Date.now();
  await page.keyboard.press('}'); // a step deeper (a tenth of the 50 m scale)
  await waitFor(page, (v) => window.echotwin.settings.deep_alarm_depth_m === v, Math.floor(deep - 5) + 5, 'key }: deep alarm 5 m deeper');
  await put({ deep_alarm_depth_m: Math.ceil(deep + 20) });
  await waitFor(page, () => !window.echotwin.alarmShown && !window.echotwin.settings.alarms.deep.active, null, 'deep alarm clears with its depth below the bottom', 10000);
  const alrV = await sentencesUntil(tClear, 'ALR', (f) => f[2] === '004' && f[3] === 'V');
  check(alrV.some((f) => f[2] === '004' && f[3] === 'V'), 'ALR 004 cleared on NMEA TCP', JSON.stringify(alrV));
  // Bottom lost: on the 5 m scale the bottom (some 20 m down) is out of range: no bottom in the pings.
  await put({ deep_alarm: false, bottom_lost_alarm: true, range_m: 5 });
  await waitFor(page, () => window.echotwin.alarmShown && window.echotwin.alarmText === 'BOTTOM LOST', null, 'bottom-lost alarm on the 5 m scale', 10000);
  if (await page.locator('#ack').isVisible()) await page.click('#ack');
  await waitFor(page, () => !window.echotwin.alarmShown && window.echotwin.settings.alarms.bottom_lost.acknowledged, null, 'ACK: bottom-lost alarm acknowledged', 5000);
  await put({ range_m: 50 });
  await waitFor(page, () => !window.echotwin.settings.alarms.bottom_lost.active, null, 'bottom-lost alarm clears with the bottom back in range', 10000);
  await put({ bottom_lost_alarm: false });
  await waitFor(page, () => window.echotwin.lastFrame.range_m === 50, null, 'back on 50 m');
  await page.waitForTimeout(600);

  // 3. Depth marker (VRM): a click on the echogram puts it at the clicked row; its readout is the
  // depth of the row its line is drawn on. The cursor readout is the depth under the pointer.
  const g = await page.evaluate(() => window.echotwin.paneGeometry(0));
  const box = await page.locator('.pane').first().boundingBox();
  const yClick = Math.round(0.37 * g.height_px);
  await page.mouse.click(box.x + box.width / 2, box.y + yClick + 0.5);
  await waitFor(page, () => window.echotwin.settings.vrm === true, null, 'a click on the echogram sets the VRM');
  await page.waitForTimeout(300);
  const rowDepth = (row, geo) => geo.top_m + ((row + 0.5) / geo.height_px) * geo.span_m;
  const onePx = g.span_m / g.height_px;
  const vrmCheck = async (what) => {
    const v = await page.evaluate(() => ({
      rows: window.echotwin.overlayRows(0, window.echotwin.echogram.lut.vrmCss),
      label: document.querySelector('.pane .vrm-label')?.textContent ?? '',
      panel: document.getElementById('vrm-depth').textContent,
    }));
    const readout = Number((/VRM ([\d.]+) m/.exec(v.label) ?? [])[1]);
    // The line is one pixel row; the readout is rounded to 0.1 m: they agree to a row plus 0.05 m.
    check(v.rows.length === 1 && Math.abs(readout - rowDepth(v.rows[0], g)) <= onePx + 0.05 && v.panel === `${readout.toFixed(1)} m`,
      `${what}: VRM readout equals the depth of its row`, JSON.stringify(v));
    return v.rows[0];
  };
  const r1 = await vrmCheck('clicked');
  check(Math.abs(r1 - yClick) <= 1, 'the VRM line sits on the clicked row', `${r1} vs ${yClick}`);
  const before = await page.evaluate(() => window.echotwin.settings.vrm_depth_m);
  // One step at a time: the panel steps from the depth the daemon last answered (0.5 m at 50 m).
  for (let i = 1; i <= 4; i++) {
    await page.keyboard.press('.');
    if (!(await waitFor(page, ([b, k]) => Math.abs(window.echotwin.settings.vrm_depth_m - (b + 0.5 * k)) < 0.06, [before, i], `key . moves the VRM 0.5 m deeper (${i})`))) break;
  }
  await page.waitForTimeout(300);
  const r2 = await vrmCheck('moved');
  check(r2 > r1, 'the VRM line moved down', `${r1} -> ${r2}`);
  await page.mouse.move(box.x + box.width / 3, box.y + 200.5);
  const cur = await page.evaluate(() => ({ c: window.echotwin.cursor, text: document.getElementById('cursor-readout').textContent }));
  check(cur.c && cur.c.row === 200 && Math.abs(Number(/cursor ([\d.]+) m/.exec(cur.text)?.[1]) - rowDepth(200, g)) <= 0.005 + 1e-9,
    'cursor readout: the depth of the row under the pointer', JSON.stringify(cur));
  await shot(page, '04-vrm', 'console-vrm');
  await page.keyboard.press('v');
  await waitFor(page, () => window.echotwin.settings.vrm === false, null, 'key V: VRM off');
  await page.waitForTimeout(300);
  check((await page.evaluate(() => window.echotwin.overlayRows(0, window.echotwin.echogram.lut.vrmCss))).length === 0, 'VRM off: no marker line');

  // 4. A-scope: the current ping's level against depth, its peak at the bottom's depth.
  await page.keyboard.press('s');
  await waitFor(page, () => window.echotwin.settings.a_scope && window.echotwin.aScope?.visible && window.echotwin.aScope.peak_row != null, null, 'key S: A-scope shown');
  await page.waitForTimeout(400);
  const sc = await page.evaluate(() => ({ a: window.echotwin.aScope, g: window.echotwin.paneGeometry(0), bw: window.echotwin.app.scene?.transducer?.beam_width_deg }));
  sc.a = sc.a ?? { trace: [], peak_row: null, ping_depth_m: null };
  // The trace's strongest row below half the bottom's depth: above it the transmission line and
  // its ring-down (at the receiver's ceiling, gone within about 1.5 m at 50 kHz: docs/model.md
  // "Blanking") are the strongest thing a real A-scope shows.
  let peakRow = null;
  sc.a.trace.forEach((m, y) => {
    if (m != null && sc.a.ping_depth_m != null && rowDepth(y, sc.g) >= sc.a.ping_depth_m / 2 &&
        (peakRow == null || m > sc.a.trace[peakRow])) peakRow = y;
  });
  const peakDepth = peakRow == null ? NaN : rowDepth(peakRow, sc.g);
  // The peak lies behind the detected leading edge by at most the pulse (c tau / 2, 0.3 ms on the
  // 50 m scale: 0.225 m) plus the spread of a flat bottom's echo over the beam (R (1/cos(bw/2) - 1))
  // and the row's height either side.
  const spread = sc.a.ping_depth_m * (1 / Math.cos(((sc.bw ?? 12) / 2) * Math.PI / 180) - 1);
  const tol = 0.225 + spread + 2 * (sc.g.span_m / sc.g.height_px);
  check(sc.a.ping_depth_m != null && peakDepth >= sc.a.ping_depth_m - sc.g.span_m / sc.g.height_px && peakDepth <= sc.a.ping_depth_m + tol,
    'A-scope peak at the bottom\'s depth', `peak ${peakDepth.toFixed(2)} m, bottom ${sc.a.ping_depth_m} m, tolerance ${tol.toFixed(2)} m`);
  await shot(page, '05-a-scope', 'console-a-scope');
  await page.keyboard.press('s');
  await waitFor(page, () => !window.echotwin.settings.a_scope && window.echotwin.aScope === null, null, 'key S again: A-scope gone');

  // 5. Picture advance: how many pings a column holds, measured on the picture: the shift of the
  // drawn image between two moments against the pings that came (floor(seq / n) columns).
  const measureShift = async (n, pings) => {
    const f0 = await page.evaluate(() => {
      window.__pic0 = window.echotwin.picture(0);
      return window.echotwin.app.frames;
    });
    await page.waitForFunction((f) => window.echotwin.app.frames >= f, f0 + pings, { timeout: 20000, polling: 100 });
    await page.waitForTimeout(200); // the newest frame drawn
    return page.evaluate((n) => {
      const a = window.__pic0;
      const b = window.echotwin.picture(0);
      const expected = n === 0 ? 0 : Math.floor(b.seq / n) - Math.floor(a.seq / n);
      // The best match of the old picture moved left by c columns (2 px each), the newest
      // columns (still filling) left out.
      let best = null;
      for (let c = 0; c <= expected + 6; c++) {
        let diff = 0;
        let count = 0;
        const s = 2 * c;
        for (let y = 0; y < a.h; y += 2) {
          for (let x = 0; x + s < a.w - 4; x++) {
            count += 1;
            if (a.pixels[y * a.w + x + s] !== b.pixels[y * a.w + x]) diff += 1;
          }
        }
        if (!best || diff / count < best.frac) best = { c, frac: diff / count };
      }
      return { expected, measured: best.c, frac: best.frac, seq: [a.seq, b.seq] };
    }, n);
  };
  const m1 = await measureShift(1, 4);
  check(m1.measured === m1.expected && m1.frac === 0, 'advance 1/1: one column per ping', JSON.stringify(m1));
  await page.click('#advance-slower');
  await waitFor(page, () => window.echotwin.settings.advance === 2, null, 'panel: advance 1/2');
  await page.keyboard.press('<');
  await waitFor(page, () => window.echotwin.settings.advance === 4, null, 'key <: advance 1/4');
  await page.waitForTimeout(500);
  const m4 = await measureShift(4, 9);
  check(m4.measured === m4.expected && m4.frac === 0 && m4.expected >= 2 && m4.expected <= 3, 'advance 1/4: a column holds four pings', JSON.stringify(m4));
  await shot(page, '06-advance-4', 'console-advance');
  await page.keyboard.press(' ');
  await waitFor(page, () => window.echotwin.settings.advance === 0 && document.getElementById('advance').textContent === 'STOP', null, 'Space: picture stopped');
  await page.waitForTimeout(300);
  const m0 = await measureShift(0, 3);
  check(m0.measured === 0 && m0.frac === 0, 'stopped: pings come, the picture stands still', JSON.stringify(m0));
  await page.keyboard.press(' ');
  await waitFor(page, () => window.echotwin.settings.advance === 4, null, 'Space again: runs at 1/4');
  await put({ advance: 1 });
  await waitFor(page, () => window.echotwin.settings.advance === 1, null, 'advance 1/1 again');

  // 6. White line: the bottom echo's top rows drawn white, exactly from the detected edge down.
  const whiteRows = () => page.evaluate(() => {
    const p = window.echotwin.echogram.panes[0];
    const col = p.groups[p.groups.length - 2]; // the newest complete column
    const ping = col.pings[0];
    const x = p.canvas.width - 2 * 2 + 1;
    const d = ping.depth_below_transducer_m;
    return { rows: window.echotwin.pictureRows(0, window.echotwin.echogram.lut.white, x),
      edge: d == null ? null : Math.floor(((d - p.top) / p.span) * p.canvas.height) };
  });
  const w0 = await whiteRows();
  check(w0.edge != null && w0.rows.length === 0, 'white line off: no white in the picture', JSON.stringify(w0));
  await page.keyboard.press('w');
  await waitFor(page, () => window.echotwin.settings.white_line, null, 'key W: white line on');
  await page.waitForTimeout(700);
  const w1 = await whiteRows();
  check(w1.edge != null && JSON.stringify(w1.rows) === JSON.stringify([w1.edge, w1.edge + 1, w1.edge + 2]),
    'white line: the three rows from the bottom echo\'s leading edge are white', JSON.stringify(w1));
  await shot(page, '07-white-line', 'console-white-line');
  await page.keyboard.press('w');
  await waitFor(page, () => !window.echotwin.settings.white_line, null, 'white line off again');

  // 7. Event mark: a vertical line with number and time on the echogram, and a logbook row.
  const noMark = await page.evaluate(() => window.echotwin.overlayColumns(0, window.echotwin.echogram.lut.eventCss));
  check(noMark.length === 0, 'no event line before the mark', JSON.stringify(noMark));
  await page.keyboard.press('e');
  await waitFor(page, () => (window.echotwin.settings.event_marks ?? []).length === 1, null, 'key E: event mark 1 made');
  await page.waitForTimeout(1000);
  const ev = await page.evaluate(() => ({
    mark: window.echotwin.settings.event_marks[0],
    cols: window.echotwin.overlayColumns(0, window.echotwin.echogram.lut.eventCss),
    label: document.querySelector('.pane .event-label')?.textContent ?? '',
    w: window.echotwin.paneGeometry(0).width_px,
  }));
  const hms = new Date(ev.mark.t_s * 1000).toISOString().slice(11, 19);
  check(ev.mark.number === 1 && ev.cols.length === 1 && ev.cols[0] > ev.w - 40, 'event mark: one vertical line at the newest pings', JSON.stringify(ev));
  check(ev.label === `1 ${hms}`, 'event mark label: its number and UTC time', JSON.stringify(ev.label));
  await shot(page, '08-event-mark', 'console-event-mark');
  let row = null;
  for (let i = 0; i < 30 && !row; i++) {
    const lb = await api(`/api/logbook?from=${Math.floor(ev.mark.t_s) - 5}&to=${Math.ceil(ev.mark.t_s) + 5}`);
    row = (lb.body.rows ?? []).find((r) => r.event_mark === 1) ?? null;
    if (!row) await sleep(200);
  }
  check(row && row.t_s === Math.ceil(ev.mark.t_s), 'logbook: the row of the second after the mark carries event 1', JSON.stringify(row));
  await page.keyboard.press('3');
  await waitFor(page, () => [...document.querySelectorAll('#logbook-table tbody tr.event')].some((tr) => tr.textContent.includes('EVENT 1')), null, 'logbook page lists EVENT 1');
  await shot(page, '09-logbook-event', 'console-logbook-event');
  await page.keyboard.press('1');

  // 8. Draft entry and the digital depth's reference. A deeper transducer (2.5 -> 3.0 m) reads
  // 0.5 m less below it and DPT's offset (transducer to keel) follows; the reference (MENU) turns
  // the digital depth into depth below the keel or the surface with the entered offsets.
  const s0 = await page.evaluate(() => window.echotwin.settings);
  const d0 = await page.evaluate(() => window.echotwin.lastFrame.depth_below_transducer_m);
  const tDraft = Date.now();
  await put({ transducer_draft_m: s0.transducer_draft_m + 0.5 });
  await waitFor(page, (v) => Math.abs(window.echotwin.lastFrame.transducer_draft_m - v) < 1e-3 && window.echotwin.app.frames > 0, s0.transducer_draft_m + 0.5, 'frames carry the entered draft');
  await page.waitForTimeout(1200); // detection follows the new transducer depth within a ping or two
  const d1 = await page.evaluate(() => window.echotwin.lastFrame.depth_below_transducer_m);
  // The leading edge jitters by a sample or two from ping to ping (50 m / 1000 samples = 0.05 m
  // each): three samples either side of 0.5 m.
  check(Math.abs(d0 - d1 - 0.5) < 0.15, 'draft 0.5 m deeper: 0.5 m less below the transducer', `${d0} -> ${d1}`);
  const wantOffset = -(s0.keel_draft_m - (s0.transducer_draft_m + 0.5));
  const dptDraft = await sentencesUntil(tDraft + 1500, 'DPT', (f) => Math.abs(Number(f[2]) - wantOffset) < 0.005);
  check(dptDraft.length > 0 && dptDraft.every((f) => Math.abs(Number(f[2]) - wantOffset) < 0.005), `DPT offset follows the draft (${wantOffset.toFixed(2)} m)`, JSON.stringify(dptDraft));
  await page.keyboard.press('6');
  for (const [ref, label] of [['keel', 'KEEL'], ['surface', 'SURFACE']]) {
    await page.click(`[data-key="depth_reference"] button[data-v='"${ref}"']`);
    await waitFor(page, (r) => window.echotwin.settings.depth_reference === r, ref, `menu: digital depth below ${ref}`);
    await page.keyboard.press('1');
    await page.waitForTimeout(600);
    const v = await page.evaluate(() => ({ shown: Number(document.getElementById('depth').textContent), ref: document.getElementById('depth-ref').textContent, f: window.echotwin.lastFrame }));
    const want = ref === 'keel' ? v.f.depth_below_transducer_m - v.f.keel_below_transducer_m : v.f.depth_below_transducer_m + v.f.transducer_draft_m;
    check(v.ref === `below ${ref}` && Math.abs(v.shown - want) <= 0.05 + 0.1, `digital depth below the ${label.toLowerCase()}`, JSON.stringify({ shown: v.shown, want, ref: v.ref }));
    if (ref === 'surface') await shot(page, '10-depth-surface', 'console-depth-reference');
    await page.keyboard.press('6');
  }
  await page.click(`[data-key="depth_reference"] button[data-v='"transducer"']`);
  await page.keyboard.press('1');
  const bad = await put({ transducer_draft_m: 5, keel_draft_m: 4 });
  check(bad.status === 400 && /keel_draft_m: the keel \(4 m\) above the transducer \(5 m\)/.test(bad.body.error ?? ''), 'a keel above the transducer is refused', JSON.stringify(bad));
  await put({ transducer_draft_m: s0.transducer_draft_m });

  // 9. Instructor faults from the NAV page (POST /api/faults, the control rules of /api/settings):
  // a lost bottom set and cleared, then another ship's sounder switched on for the picture checks.
  await page.keyboard.press('2');
  await page.click('[data-fault="lost_bottom"] button[data-v="true"]');
  await waitFor(page, () => window.echotwin.faults?.lost_bottom === true && window.echotwin.lastFrame.depth_below_transducer_m == null
    && document.getElementById('faults-active').textContent === 'lost_bottom', null, 'NAV page: lost bottom set, the frames carry no depth', 8000);
  const fLost = await api('/api/faults');
  check(fLost.status === 200 && fLost.body.lost_bottom === true && fLost.body.active === 'lost_bottom', 'the daemon has the fault the console set', JSON.stringify(fLost.body));
  await page.click('[data-fault="lost_bottom"] button[data-v="false"]');
  await waitFor(page, () => window.echotwin.faults?.lost_bottom === false && window.echotwin.lastFrame.depth_below_transducer_m != null, null,
    'NAV page: lost bottom cleared, the depth is back', 8000);
  const errorsBefore = consoleErrors.length;
  await page.fill('[data-fault="depth_spikes"] input[data-arg="probability"]', '2');
  await page.click('[data-fault="depth_spikes"] button[data-apply]');
  await waitFor(page, () => /probability: must be a number in 0\.\.1/.test(document.getElementById('message').textContent), null,
    'a refused fault shows its reason under the panel', 5000);
  check((await api('/api/faults')).body.spike_probability === 0, 'the refused fault changed nothing');
  // The browser logs the refusal's 400 as a failed load: expected here, and only here.
  consoleErrors.push(...consoleErrors.splice(errorsBefore).filter((e) => !/status of 400/.test(e)));
  // Another sounder every 0.07 s (the row's interval): at most one of its pulses in each of our
  // 67 ms receive windows, moving some 22 m from one of our pings to the next (0.25 s apart below),
  // so each is a line in one ping only; the water above the 17.5 m floor (1 ... 16.5 m, 21 ms)
  // holds one in some 30 % of the pings.
  await page.fill('[data-fault="interference"] input[data-arg="interval_s"]', '0.07');
  await page.click('[data-fault="interference"] button[data-v="true"]');
  await waitFor(page, () => window.echotwin.faults?.interference === true, null, 'NAV page: interference on', 8000);
  await shot(page, '11-faults', 'console-faults');
  await page.keyboard.press('1');

  // 10. Interference rejection and clutter suppression on the picture. A line: a ping's column
  // holding, in the water (1 m below the transducer to 1 m above the bottom), a pixel 5 colours
  // (20 dB, 4 dB a colour) above the same rows +-0.5 m in both neighbouring columns: echoes are in
  // the pings either side, another sounder's pulse is not.
  // The water column is the fixture's (the chart's depth under the ship): a pulse that lands near
  // the bottom's range may lead detection astray in a ping, whatever the picture does.
  const picture = (cols) => page.evaluate(([cols, d]) => {
    const pane = window.echotwin.echogram.panes[0];
    const w = pane.canvas.width;
    const h = pane.canvas.height;
    const idx = window.echotwin.echogram.lut.index;
    const data = new Uint32Array(pane.ctx.getImageData(0, 0, w, h).data.buffer);
    const level = (x, y) => idx.get(data[Math.min(h - 1, Math.max(0, y)) * w + x] >>> 0) ?? 0;
    const row = (m) => Math.floor(((m - pane.top) / pane.span) * h);
    const y0 = row(1);
    const y1 = row(d - 1);
    const r = Math.max(1, Math.round((0.5 / pane.span) * h));
    let lines = 0;
    let water = 0;
    let weak = 0;
    let bottom = 0;  // the strongest colour within 1 m below the bottom's top
    for (let k = 2; k <= cols; k++) {  // ping columns are 2 px wide; the newest (k = 1) may be filling
      const x = w - 2 * k;
      let line = false;
      for (let y = y0; y < y1; y++) {
        const c = level(x, y);
        water += 1;
        if (c >= 1 && c <= 3) weak += 1;  // -70 ... -58 dB: the weakest 12 dB
        if (line) continue;
        let ref = 0;
        for (let dy = -r; dy <= r; dy++) ref = Math.max(ref, level(x - 2, y + dy), level(x + 2, y + dy));
        if (c >= ref + 5) line = true;
      }
      if (line) lines += 1;
      for (let y = row(d); y <= row(d + 1); y++) bottom = Math.max(bottom, level(x, y));
    }
    return { lines, weak: weak / Math.max(1, water), bottom, cols: cols - 1 };
  }, [cols, deep]);
  // Four pings a second keep this short; gain 6 lifts the noise floor into the colour scale's
  // weakest colours (at gain 3 it lies below them), for clutter suppression to act on.
  await put({ ping_interval_ms: 250, gain: 6 });
  const pingsFrom = async (n) => {
    const f0 = await page.evaluate(() => window.echotwin.app.frames);
    await page.waitForFunction((f) => window.echotwin.app.frames >= f, f0 + n, { timeout: 20000, polling: 100 });
    await page.waitForTimeout(150);
  };
  await pingsFrom(30);
  const irOff = await picture(28);
  // Some 8 of 27 columns; fewer than 3 means the source is not drawn.
  check(irOff.lines >= 3, 'interference on, IR off: lines in the picture', JSON.stringify(irOff));
  await shot(page, '12-interference-off', 'console-interference-off');
  await page.keyboard.press('i');
  await waitFor(page, () => window.echotwin.settings.interference_rejection === 1 && document.getElementById('ir').textContent === 'IR 1', null, 'key I: IR 1');
  await page.click('#ir');
  await waitFor(page, () => window.echotwin.settings.interference_rejection === 2, null, 'IR button: IR 2');
  await pingsFrom(30);
  const ir2 = await picture(28);
  check(ir2.lines === 0, 'IR 2: the interference lines are gone', JSON.stringify({ off: irOff, ir2 }));
  await shot(page, '13-interference-ir2', 'console-interference-ir2');
  await page.keyboard.press('c');
  await waitFor(page, () => window.echotwin.settings.clutter === 1, null, 'key C: clutter 1');
  await page.keyboard.press('6');
  await page.click('[data-key="clutter"] button[data-v="2"]');
  await waitFor(page, () => window.echotwin.settings.clutter === 2 && document.getElementById('clutter').textContent === 'CLUTTER 2', null, 'menu: clutter 2');
  await page.keyboard.press('1');
  await pingsFrom(8);
  const cl2 = await picture(6);
  check(ir2.weak > 0.01 && cl2.weak === 0, 'clutter 2: the noise floor\'s weakest colours are gone from the water', JSON.stringify({ before: ir2.weak, after: cl2.weak }));
  // The bottom's echo (tens of dB above any threshold) keeps its colours: index 8 is -42 dB.
  check(cl2.bottom >= 8, 'the bottom echo stays drawn with IR 2 and clutter 2', JSON.stringify(cl2));
  await put({ interference_rejection: 0, clutter: 0, ping_interval_ms: 0, gain: 3 });
  await api('/api/faults', { method: 'POST', body: JSON.stringify({ fault: 'clear' }) });

  check(consoleErrors.length === 0, 'no console errors', JSON.stringify(consoleErrors));
  await ctx.close();
} catch (e) {
  check(false, 'panel test', e.stack);
} finally {
  clearTimeout(deadline);
  stopFeed();
  tcp.destroy();
  await browser.close();
}
console.log(failed() ? `${failed()} check(s) failed` : 'all panel checks passed');
process.exit(failed() ? 1 : 0);
