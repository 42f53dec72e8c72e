// End-to-end test of the web sketcher in Debian's headless Chromium, driven by playwright-core.
//
//   node e2e.mjs BUNDLE_DIR [--update]
//
// For each rendering path (WebGL2 through ANGLE/SwiftShader, and WebGPU on SwiftShader's Vulkan):
// the page loads without console errors and says which renderer it uses; the four-bar is drawn (the
// canvas compared with a golden PNG in crates/app/tests/snapshots/, ≤ 1 % of pixels off by more than 16 in a
// channel — SwiftShader's rasterisation is deterministic but fonts and edges may shift slightly
// between Chromium builds; a blank canvas fails by far); a four-bar sketched by real mouse clicks
// and drags on the canvas solves; the share link round-trips exactly; a bad uploaded file gives a
// clear error and leaves the sketch. Prints the timings for docs/BENCHMARKS.md.
import { chromium } from 'playwright-core';
import { PNG } from 'pngjs';
import { compareGolden } from './golden.mjs';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import net from 'node:net';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../..');
const bundle = path.resolve(process.argv[2] ?? path.join(root, 'target/web'));

const BASE_FLAGS = [
  '--headless', '--no-sandbox', '--no-first-run', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--disable-quic',
];
const MODES = {
  webgl: { flags: [], backend: 'WebGL2' },
  webgpu: {
    flags: ['--enable-unsafe-webgpu', '--enable-features=Vulkan', '--use-vulkan=swiftshader', '--use-angle=vulkan'],
    backend: 'WebGPU',
  },
};

let failures = 0;
/// The frames of a GIF and whether it loops (a NETSCAPE2.0 extension): its blocks walked one by one.
function gifFrames(b) {
  let frames = 0, loops = false;
  let i = 13 + ((b[10] & 0x80) ? 3 * (2 << (b[10] & 7)) : 0);
  const skipBlocks = () => { while (b[i] !== 0) i += b[i] + 1; i += 1; };
  while (i < b.length && b[i] !== 0x3b) {
    if (b[i] === 0x21) {
      if (b[i + 1] === 0xff && b.subarray(i + 3, i + 14).toString() === 'NETSCAPE2.0') loops = true;
      i += 2;
      skipBlocks();
    } else if (b[i] === 0x2c) {
      frames++;
      const flags = b[i + 9];
      i += 10 + ((flags & 0x80) ? 3 * (2 << (flags & 7)) : 0) + 1;
      skipBlocks();
    } else {
      throw new Error(`GIF: unexpected block 0x${b[i].toString(16)} at ${i}`);
    }
  }
  return { frames, loops };
}

/// A canvas screenshot against its golden (see golden.mjs).
function compare(name, img) {
  compareGolden(name, img, check);
}

function check(cond, what) {
  if (cond) {
    console.log(`  ok   ${what}`);
  } else {
    console.log(`  FAIL ${what}`);
    failures++;
  }
}

async function freePort() {
  return new Promise((resolve) => {
    const s = net.createServer();
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

async function serve(dir) {
  const port = await freePort();
  const proc = spawn('python3', ['-m', 'http.server', String(port), '--bind', '127.0.0.1', '--directory', dir], {
    stdio: 'ignore',
  });
  for (let i = 0; i < 100; i++) {
    try {
      const r = await fetch(`http://127.0.0.1:${port}/index.html`);
      if (r.ok) return { proc, url: `http://127.0.0.1:${port}/` };
    } catch { /* not up yet */ }
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error('the static server did not start');
}

const status = (page) => page.evaluate(() => JSON.parse(window.nbar.status_json()));
const sketch = (page) => page.evaluate(() => JSON.parse(window.nbar.sketch_json()));

/// The status once `done(status)` holds, polled every 100 ms for up to 20 s (the app handles page
/// commands at its next frame and reads files asynchronously, so a fixed wait is a race on a busy
/// machine); the last status when it never holds, for the check to report.
async function until(page, done) {
  let s = await status(page);
  for (let t = 0; t < 200 && !done(s); t++) {
    await page.waitForTimeout(100);
    s = await status(page);
  }
  return s;
}

async function waitForApp(page) {
  await page.waitForFunction(() => {
    try {
      const s = JSON.parse(window.nbar.status_json());
      return s.frames >= 3 && s.backend;
    } catch { return false; }
  }, null, { timeout: 60000 });
}

/// Canvas pixels as {width, height, data} from a screenshot of the canvas element.
async function canvasShot(page) {
  const buf = await page.locator('#nbar').screenshot();
  return PNG.sync.read(buf);
}

async function clickWorld(page, x, y) {
  const box = await page.locator('#nbar').boundingBox();
  const [sx, sy] = await page.evaluate(([x, y]) => Array.from(window.nbar.screen_of(x, y)), [x, y]);
  // As a hand would: move there, press, release, each seen by a frame of its own.
  await page.mouse.move(box.x + sx, box.y + sy);
  await page.waitForTimeout(150);
  await page.mouse.down();
  await page.waitForTimeout(80);
  await page.mouse.up();
  await page.waitForTimeout(250);
}

async function dragWorld(page, a, b) {
  const box = await page.locator('#nbar').boundingBox();
  const [ax, ay] = await page.evaluate(([x, y]) => Array.from(window.nbar.screen_of(x, y)), a);
  const [bx, by] = await page.evaluate(([x, y]) => Array.from(window.nbar.screen_of(x, y)), b);
  await page.mouse.move(box.x + ax, box.y + ay);
  await page.waitForTimeout(150);
  await page.mouse.down();
  await page.waitForTimeout(80);
  await page.mouse.move(box.x + bx, box.y + by, { steps: 10 });
  await page.waitForTimeout(80);
  await page.mouse.up();
  await page.waitForTimeout(250);
}

async function press(page, key) {
  await page.keyboard.press(key);
  await page.waitForTimeout(200);
}

async function runMode(mode, url) {
  console.log(`== ${mode}`);
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'nbar-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium',
    headless: true,
    args: [...BASE_FLAGS, ...MODES[mode].flags],
    viewport: { width: 1280, height: 830 },
  });
  const timings = {};
  try {
    const page = context.pages()[0] ?? await context.newPage();
    const errors = [];
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(url);
    await waitForApp(page);
    timings.firstFrameMs = await page.evaluate(() => window.nbarFirstFrameMs ?? performance.now());
    Object.assign(timings, await page.evaluate(() => window.nbarTimes ?? {}));
    await page.waitForTimeout(500);
    let s = await status(page);
    check(s.backend === MODES[mode].backend, `renders with ${MODES[mode].backend} (page says ${s.backend})`);
    const shown = await page.locator('#backend').textContent();
    check(shown.includes(MODES[mode].backend), `the page shows the renderer: "${shown}"`);
    check(s.solved && s.joints === 4, 'the default four-bar is open and solves');
    // Move the pointer away so no hover highlight differs between runs.
    await page.mouse.move(1270, 820);
    await page.waitForTimeout(300);
    compare(`web-${mode}-default`, await canvasShot(page));

    // Sketch a four-bar by real clicks and drags, from an empty sketch.
    await page.evaluate(() => window.nbar.open_text('empty.json', '{"joints": [], "links": []}'));
    s = await until(page, (s) => s.joints === 0);
    check(s.joints === 0 && !s.solved, 'an empty sketch opens (and does not solve yet)');
    await page.locator('#nbar').click({ position: { x: 640, y: 300 } }); // focus the canvas
    await page.waitForTimeout(200);
    const pts = [[-0.6, -0.4], [-0.4, 0.0], [0.4, 0.4], [0.6, -0.4]];
    await press(page, 'j');
    for (const [x, y] of pts) await clickWorld(page, x, y);
    await press(page, 'l');
    // The ground link too (J4–J1), as the paper draws the frame: it is part of the ground.
    for (let i = 0; i < 4; i++) await dragWorld(page, pts[i], pts[(i + 1) % 4]);
    await press(page, 'g');
    await clickWorld(page, ...pts[0]);
    const first = await until(page, (s) => s.ground === 1);
    await clickWorld(page, ...pts[3]);
    s = await until(page, (s) => s.ground === 2 && s.solved);
    const drawn = await sketch(page);
    check(drawn.joints.length === 4 && drawn.links.length === 4, `4 joints and 4 links, the ground link too, drawn (${drawn.joints.length}, ${drawn.links.length})`);
    check(drawn.joints.filter((j) => j.ground).length === 2, `two ground pivots (after the first click ${JSON.stringify(first)}; now ${drawn.joints.filter((j) => j.ground).map((j) => j.id).join(', ')} of ${JSON.stringify(drawn.joints)})`);
    const near = drawn.joints.every((j, k) => Math.hypot(j.x - pts[k][0], j.y - pts[k][1]) < 1e-9);
    check(near, 'joints where clicked (snapped to the grid)');
    check(s.solved && s.drivers === 1, `the drawn four-bar solves with one driver (${JSON.stringify(s)})`);

    // The autosave: a reload brings the drawn sketch back.
    await page.reload();
    await waitForApp(page);
    const reloaded = await sketch(page);
    check(JSON.stringify(reloaded) === JSON.stringify(drawn), 'a reload restores the sketch (autosave in browser storage)');

    // The share link round-trips exactly.
    const fragment = await page.evaluate(() => window.nbar.share_fragment());
    const page2 = await context.newPage();
    await page2.goto(`${url}#${fragment}`);
    await waitForApp(page2);
    const back = await sketch(page2);
    check(JSON.stringify(back) === JSON.stringify(drawn), `the share link (${fragment.length} characters) restores the sketch exactly`);
    await page2.close();

    // A bad file: a clear error, and the sketch stays.
    await page.setInputFiles('#open', {
      name: 'broken.json',
      mimeType: 'application/json',
      buffer: Buffer.from('{"joints": [{"id": "A", "x": 1}], "links": []}'),
    });
    s = await until(page, (s) => /broken\.json/.test(s.status));
    check(/broken\.json/.test(s.status) && /missing field `y`/.test(s.status), `a bad file says why: "${s.status}"`);
    const after = await sketch(page);
    check(JSON.stringify(after) === JSON.stringify(drawn), 'the previous sketch stays');

    // A good file through the same picker.
    const example = fs.readFileSync(path.join(root, 'assets/examples/jansen.json'));
    await page.setInputFiles('#open', { name: 'jansen.json', mimeType: 'application/json', buffer: example });
    s = await until(page, (s) => s.joints === 8);
    check(s.solved && s.joints === 8, `a good file opens and solves (${JSON.stringify(s)})`);

    // Downloads: the picture (rendered off-screen and read back asynchronously), the run, the sketch.
    const download = async (kind, timeout = 30000) => {
      const [dl] = await Promise.all([
        page.waitForEvent('download', { timeout }),
        page.evaluate((k) => window.nbar.export_file(k), kind),
      ]);
      return { name: dl.suggestedFilename(), bytes: fs.readFileSync(await dl.path()) };
    };
    const png = await download('png');
    const pic = PNG.sync.read(png.bytes);
    let inked = 0;
    for (let i = 0; i < pic.data.length; i += 4) if (pic.data[i] < 200) inked++;
    check(pic.width === 1280 && pic.height === 800 && inked > 1000, `PNG download: ${png.name}, ${pic.width}×${pic.height}, ${inked} dark pixels`);
    const csv = (await download('csv')).bytes.toString();
    const rows = csv.trim().split('\n');
    check(rows[0].startsWith('step,t,') && !csv.includes('#') && rows.length === 362 && rows.every((r) => r.split(',').length === rows[0].split(',').length), `CSV download of the run: plain, a header and ${rows.length - 1} rows`);
    const mcap = (await download('mcap')).bytes;
    check(mcap.subarray(0, 8).equals(Buffer.from([0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a])), `MCAP download (${mcap.length} bytes)`);
    // The animation: drawn a frame at a time on the page's GPU and read back asynchronously.
    const started = Date.now();
    const gif = (await download('gif', 300000)).bytes;
    const film = gifFrames(gif);
    const expected = (await status(page)).animation_frames;
    check(film.frames === expected && film.loops && expected > 10, `GIF download: ${film.frames} frames (${expected} expected), looping, ${gif.length} bytes in ${Date.now() - started} ms`);
    const dxf = (await download('dxf')).bytes.toString();
    check(dxf.includes('AC1009') && dxf.endsWith('  0\nEOF\n') && (dxf.match(/\nHOLES\n/g) || []).length === 1 + 8, 'DXF download: an R12 drawing with a hole at each of the 8 joints');
    const saved = JSON.parse((await download('json')).bytes.toString());
    check(saved.joints.length === 8 && saved.form === 'sketch', 'sketch download (Save)');

    // A file dropped on the canvas opens.
    const four = fs.readFileSync(path.join(root, 'assets/examples/fourbar-crank-rocker.json'), 'utf8');
    const transfer = await page.evaluateHandle((text) => {
      const dt = new DataTransfer();
      dt.items.add(new File([text], 'dropped.json', { type: 'application/json' }));
      return dt;
    }, four);
    await page.dispatchEvent('#nbar', 'dragover', { dataTransfer: transfer });
    await page.dispatchEvent('#nbar', 'drop', { dataTransfer: transfer });
    s = await until(page, (s) => s.joints === 4);
    check(s.solved && s.joints === 4 && s.links === 3, `a file dropped on the canvas opens (${JSON.stringify(s)})`);

    // Synthesis in the page: the search runs a few generations a frame, so frames keep coming
    // while it runs; the best design is re-checked and made the document.
    await page.evaluate(() => window.nbar.synthesize('3, 3\n2.759, 3.363\n2.372, 3.663\n1.890, 3.862\n1.355, 3.943\n'));
    s = await until(page, (s) => s.synthesis.running || s.synthesis.found > 0);
    const frames0 = s.frames;
    const t0 = Date.now();
    let longest = 0;
    let seen = s.frames;
    for (let t = 0; t < 600 && (s.synthesis.running || s.synthesis.found === 0); t++) {
      await page.waitForTimeout(50);
      s = await status(page);
      if (s.frames === seen) longest += 50; else { seen = s.frames; longest = 0; }
    }
    const took = Date.now() - t0;
    check(!s.synthesis.running && s.synthesis.found > 0 && s.synthesis.best < 1e-6, `synthesis in the page: ${s.synthesis.found} design(s), best ${s.synthesis.best} in ${took} ms (${s.synthesis.message})`);
    check(s.frames - frames0 > 10 && longest < 1000, `the page kept drawing while it searched (${s.frames - frames0} frames)`);
    await page.evaluate(() => window.nbar.use_design(0));
    let designed = await sketch(page);
    for (let t = 0; t < 200 && !/synthesized/.test(designed.name ?? ''); t++) {
      await page.waitForTimeout(100);
      designed = await sketch(page);
    }
    check(designed.points && designed.points.some((p) => p.id === 'C') || designed.joints.some((j) => j.id === 'C'), `the design is the document (${designed.name})`);

    // An open chain in the browser: the 2R arm whose end draws a line (inverse kinematics), its
    // two elbows switched by key C, the end on the line y = 3 in both.
    const arm = fs.readFileSync(path.join(root, 'assets/examples/arm-2r-line.json'));
    await page.setInputFiles('#open', { name: 'arm-2r-line.json', mimeType: 'application/json', buffer: arm });
    s = await until(page, (s) => s.joints === 3 && s.solved);
    check(s.solved && s.drivers === 1 && s.configuration, `the 2R arm drawing a line opens and solves, its end driven (${JSON.stringify(s)})`);
    const elbow = s.configuration;
    const endOnLine = (sk) => Math.abs(sk.joints.find((j) => j.id === 'E').y - 3) < 1e-9;
    check(endOnLine(await sketch(page)), 'the end is on its line');
    await page.mouse.move(1270, 820);
    await page.locator('#nbar').focus();
    await press(page, 'c');
    s = await until(page, (s) => s.configuration && s.configuration !== elbow);
    check(s.solved && s.configuration !== elbow, `key C switches the elbow (${elbow} → ${s.configuration})`);
    await press(page, 'c');
    s = await until(page, (s) => s.configuration === elbow);
    check(s.configuration === elbow, `and back (${s.configuration})`);

    // Solve time of the 360-step Jansen sweep in WASM.
    // The best of fifteen rounds of the same call the native benchmark times (`jansen_sweeps(20)`),
    // once the page is idle (the browser's GPU process shares the machine's two cores).
    await page.waitForTimeout(500);
    timings.jansenSweepMs = await page.evaluate(() => {
      window.nbar.jansen_sweeps(3);
      let best = Infinity;
      for (let round = 0; round < 15; round++) {
        const t = performance.now();
        window.nbar.jansen_sweeps(20);
        best = Math.min(best, (performance.now() - t) / 20);
      }
      return best;
    });
    // The first drawn frame over ten more loads of the default four-bar (the autosave cleared
    // first, the bundle from the browser's cache): the median, and the first, cold load above.
    const frames = [];
    for (let k = 0; k < 10; k++) {
      await page.evaluate(() => localStorage.clear());
      await page.reload();
      await waitForApp(page);
      frames.push(await page.evaluate(() => window.nbarFirstFrameMs ?? performance.now()));
    }
    frames.sort((a, b) => a - b);
    timings.firstFrameMedianMs = (frames[4] + frames[5]) / 2;
    check(frames.length === 10, `first frame over ten loads: median ${timings.firstFrameMedianMs.toFixed(0)} ms (${frames.map((f) => f.toFixed(0)).join(', ')})`);
    check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
  } finally {
    await context.close();
    fs.rmSync(profile, { recursive: true, force: true });
  }
  return timings;
}

const { proc, url } = await serve(bundle);
const results = {};
try {
  for (const mode of Object.keys(MODES)) results[mode] = await runMode(mode, url);
} finally {
  proc.kill();
}
const wasm = fs.statSync(path.join(bundle, 'nbar_bg.wasm')).size;
console.log(`timings: ${JSON.stringify(results)}; wasm ${wasm} bytes`);
if (failures) {
  console.log(`${failures} check(s) failed`);
  process.exit(1);
}
console.log('web e2e: all checks passed');
