// The console's playback bar in a real browser (Debian's Chromium, headless, playwright-core),
// against a real echotwind playing a recording (--play), started by
// tests/integration/test_console_playback.py. The bar's buttons go to the daemon over /ws; what
// is checked is the daemon's own /api/playback answer, and that the bar shows it.
//
// Environment: ECHOTWIN_URL (http://127.0.0.1:PORT), ECHOTWIN_SHOTS (folder for screenshots),
// ECHOTWIN_RECORDING (JSON: start_s, end_s of the recording). Any failure exits non-zero.

import { chromium } from 'playwright-core';
import fs from 'node:fs';
import path from 'node:path';

const url = process.env.ECHOTWIN_URL;
const shots = process.env.ECHOTWIN_SHOTS;
const rec = JSON.parse(process.env.ECHOTWIN_RECORDING);
fs.mkdirSync(shots, { recursive: true });

let failures = 0;
function check(cond, what, detail = '') {
  console.log(`${cond ? 'ok  ' : 'FAIL'} ${what} ${cond ? '' : detail}`);
  if (!cond) failures += 1;
}
const status = async () => (await fetch(`${url}/api/playback`)).json();
async function until(fn, what, timeout = 10000) {
  const end = Date.now() + timeout;
  let last;
  while (Date.now() < end) {
    last = await fn();
    if (last.ok) return last;
    await new Promise((r) => setTimeout(r, 100));
  }
  check(false, what, `(timed out; last ${JSON.stringify(last?.detail)})`);
  return last;
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync'],
  timeout: 30000,
});
const deadline = setTimeout(() => {
  console.log('FAIL the playback browser test ran over 120 s');
  process.exit(1);
}, 120000);
const errors = [];
try {
  const page = await (await browser.newContext({ viewport: { width: 1280, height: 800 } })).newPage();
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  await page.goto(`${url}/`, { waitUntil: 'load', timeout: 15000 });
  await page.waitForFunction(() => window.echotwin?.app.connected && window.echotwin.playback, null, { timeout: 15000 });

  // 1. The bar is there, says paused (the daemon started with --play-paused) and names the file.
  check(await page.locator('#playback').isVisible(), 'the playback bar is shown while a recording plays');
  check((await page.locator('#pb-play').textContent()).includes('PLAY'), 'paused: the button offers PLAY');
  check((await page.locator('#pb-file').textContent()).endsWith('.rec'), 'the bar names the recording');
  const s0 = await status();
  check(s0.paused && s0.position_s === rec.start_s, 'the daemon is paused at the start', JSON.stringify(s0));

  // 2. PLAY: the daemon runs and the bar follows the position.
  await page.click('#pb-play');
  await until(async () => { const s = await status(); return { ok: !s.paused && s.position_s > rec.start_s + 1, detail: s }; },
    'PLAY resumes the daemon\'s clock');
  await page.waitForFunction(() => window.echotwin.app.frames >= 2, null, { timeout: 10000 })
    .then(() => check(true, 'ping frames arrive while playing'), () => check(false, 'ping frames arrive while playing'));
  check((await page.locator('#pb-play').textContent()).includes('PAUSE'), 'playing: the button offers PAUSE');

  // 3. Speed: 10x from the menu.
  await page.selectOption('#pb-speed', '10');
  await until(async () => { const s = await status(); return { ok: s.speed === 10, detail: s }; }, 'the speed menu sets 10x');

  // 4. PAUSE: the clock stops.
  await page.click('#pb-play');
  const p = await until(async () => { const s = await status(); return { ok: s.paused, detail: s }; }, 'PAUSE stops the daemon');
  await new Promise((r) => setTimeout(r, 800));
  check((await status()).position_s === p.detail.position_s, 'paused: the position stays');

  // 5. Seek with the slider to three quarters of the recording.
  await page.locator('#pb-pos').evaluate((el) => {
    el.value = '750';
    el.dispatchEvent(new Event('input'));
    el.dispatchEvent(new Event('change'));
  });
  const want = rec.start_s + 0.75 * (rec.end_s - rec.start_s);
  const sk = await until(async () => { const s = await status(); return { ok: Math.abs(s.position_s - want) < 0.01, detail: s }; },
    'the slider seeks the daemon');
  check(sk.detail.seeks === 1, 'one seek counted');
  await page.waitForFunction((w) => {
    const st = window.echotwin.playback;
    return st && Math.abs(st.position_s - w) < 0.01;
  }, want, { timeout: 5000 }).then(() => check(true, 'the bar shows the new position'),
    () => check(false, 'the bar shows the new position'));

  // 6. Back 60 s (clamped to the start of a 40 s recording).
  await page.click('#pb-back');
  await until(async () => { const s = await status(); return { ok: Math.abs(s.position_s - rec.start_s) < 0.01, detail: s }; },
    'back 60 s clamps to the start');
  await page.screenshot({ path: path.join(shots, 'console-playback.png') });
  check(errors.length === 0, 'no console errors', errors.join('; '));
} catch (e) {
  check(false, 'the playback browser test ran', String(e));
} finally {
  clearTimeout(deadline);
  await browser.close();
}
process.exit(failures ? 1 : 0);
