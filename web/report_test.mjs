// Opens a page of `cager report` in headless Chromium and checks it as a
// person would see it: no console error and no network request, a canvas
// with pixels drawn, and scrubbing to a frame shows that frame's positions
// (read back from the page and compared with a PC2 that `cager decode`
// wrote). Saves a screenshot.
//
//   node web/report_test.mjs --page report.html [--decoded decoded.pc2]
//        [--screenshot shot.png] [--shot-frame worst|last|K] [--layout side|overlay]
//
// Exit 0: passed; 1: failed; 77: no Chromium or no puppeteer-core (skipped).
// CAGER_CHROMIUM names the browser (default: chromium on the PATH).
import fs from 'node:fs';
import path from 'node:path';
import { execFileSync } from 'node:child_process';

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
if (!args.page) {
  console.error('usage: node report_test.mjs --page PAGE.html [--decoded X.pc2] [--screenshot X.png]');
  process.exit(2);
}

function findChromium() {
  if (process.env.CAGER_CHROMIUM) return process.env.CAGER_CHROMIUM;
  for (const name of ['chromium', 'chromium-browser', 'google-chrome']) {
    try {
      return execFileSync('sh', ['-c', `command -v ${name}`]).toString().trim();
    } catch { /* next */ }
  }
  return null;
}
const chromium = findChromium();
if (!chromium || !fs.existsSync(chromium)) {
  console.log('SKIP: no Chromium (apt-get install chromium, or set CAGER_CHROMIUM)');
  process.exit(77);
}
let puppeteer;
try {
  puppeteer = (await import('puppeteer-core')).default;
} catch {
  console.log('SKIP: no puppeteer-core (npm ci --prefix web)');
  process.exit(77);
}

function readPc2(file) {
  const b = fs.readFileSync(file);
  if (b.toString('latin1', 0, 11) !== 'POINTCACHE2') throw new Error(`${file}: not a PC2 file`);
  const points = b.readInt32LE(16), samples = b.readInt32LE(28);
  const data = new Float32Array(b.buffer.slice(b.byteOffset + 32, b.byteOffset + 32 + points * samples * 12));
  return { points, samples, frame: (t) => data.subarray(t * points * 3, (t + 1) * points * 3) };
}

const failures = [];
const fail = (what) => { failures.push(what); console.log('FAIL: ' + what); };
const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
    '--allow-file-access-from-files'],
});
const result = {};
try {
  const page = await browser.newPage();
  await page.setViewport({ width: Number(args.width || 1400), height: Number(args.height || 1000) });
  page.on('console', (m) => { if (m.type() === 'error') fail('console error: ' + m.text()); });
  page.on('pageerror', (e) => fail('page error: ' + e.message));
  page.on('request', (r) => {
    const u = r.url();
    if (!u.startsWith('file:') && !u.startsWith('data:') && !u.startsWith('blob:')) fail('network request: ' + u);
  });
  const url = 'file://' + path.resolve(args.page);
  const t0 = Date.now();
  await page.goto(url, { waitUntil: 'load', timeout: 120000 });
  await page.waitForFunction(() => window.cagerReport && window.cagerReport.ready, { timeout: 120000 });
  result.load_ms = Date.now() - t0;

  const px = await page.evaluate(() => window.cagerReport.pixelStats());
  result.pixels = px;
  if (!(px.nonBackground > 0.01 * px.width * px.height))
    fail(`the canvas is blank: ${px.nonBackground} of ${px.width}x${px.height} pixels drawn`);

  const info = await page.evaluate(() => ({ frames: window.cagerReport.frames, shown: window.cagerReport.shown,
    tolerance: window.cagerReport.positionTolerance }));
  result.frames_in_page = info.frames;
  if (args.decoded) {
    const pc2 = readPc2(args.decoded);
    const first = pc2.frame(0);
    let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < first.length; ++i) { lo[i % 3] = Math.min(lo[i % 3], first[i]); hi[i % 3] = Math.max(hi[i % 3], first[i]); }
    const diag = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    const tol = info.tolerance + 2e-5 * diag;
    // Scrub as a user does: move the slider and let its input event fire.
    // Each frame checked must differ from the one before (else the check
    // could not tell a viewer stuck on one frame).
    let previous = first, checked = 0;
    for (const s of [Math.floor(info.frames / 2), Math.floor(info.frames / 4), info.frames - 1, 0]) {
      await page.evaluate((v) => {
        const el = document.getElementById('scrub');
        el.value = String(v);
        el.dispatchEvent(new Event('input', { bubbles: true }));
      }, s);
      const got = await page.evaluate(() => ({ t: window.cagerReport.sequenceFrame(), p: window.cagerReport.decodedPositions() }));
      const want = pc2.frame(got.t);
      if (got.t !== info.shown[s]) fail(`slider at ${s}: the viewer shows frame ${got.t}, not ${info.shown[s]}`);
      if (got.p.length !== want.length) { fail(`frame ${got.t}: ${got.p.length / 3} points drawn, ${pc2.points} decoded`); continue; }
      let worst = 0, moved = 0;
      for (let i = 0; i < want.length; ++i) {
        worst = Math.max(worst, Math.abs(got.p[i] - want[i]));
        moved = Math.max(moved, Math.abs(want[i] - previous[i]));
      }
      result[`frame_${got.t}_max_deviation`] = worst;
      if (!(worst <= tol)) fail(`frame ${got.t}: drawn positions differ from the decode by ${worst} (tolerance ${tol})`);
      if (moved > 10 * tol) ++checked;
      previous = want;
    }
    result.frames_told_apart = checked;
    if (info.frames > 2 && checked < 2) fail('the frames checked barely move: scrubbing was not tested');
  }
  if (args.layout) await page.select('#layout', args.layout);
  if (args.screenshot) {
    const shot = args['shot-frame'] || 'worst';
    await page.evaluate((which) => {
      const r = window.cagerReport;
      if (which === 'worst') document.getElementById('go-worst')?.click();
      else if (which === 'last') r.setFrame(r.frames - 1);
      else r.setFrame(Number(which));
    }, shot);
    await new Promise((ok) => setTimeout(ok, 300));
    await page.screenshot({ path: args.screenshot, fullPage: args['full-page'] === 'yes' });
    result.screenshot = args.screenshot;
  }
} finally {
  await browser.close();
}
console.log(JSON.stringify(result));
console.log(failures.length ? `${failures.length} failed` : 'report page: all checks passed');
process.exit(failures.length ? 1 : 0);
