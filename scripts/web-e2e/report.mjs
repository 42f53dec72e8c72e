// The design report (`nbar report FILE --html OUT`) in Debian's headless Chromium:
//
//   node report.mjs PAGE.html [--update]
//
// The page loads from the file alone (no request leaves it, no console error); every section and
// picture is there and drawn (each SVG has a size on the page); the motion's frames are animated by
// the page's own CSS, and stand still for a reader who asks for less motion; the top of the page,
// still, matches a golden PNG (golden.mjs).
import { chromium } from 'playwright-core';
import { PNG } from 'pngjs';
import path from 'node:path';
import { compareGolden } from './golden.mjs';

const page_file = path.resolve(process.argv[2]);
let failures = 0;
function check(cond, what) {
  console.log(`  ${cond ? 'ok  ' : 'FAIL'} ${what}`);
  if (!cond) failures++;
}

const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-background-networking', '--disable-component-update'],
});
for (const motion of ['reduce', 'no-preference']) {
  const context = await browser.newContext({ viewport: { width: 1000, height: 1400 }, reducedMotion: motion });
  const page = await context.newPage();
  const errors = [];
  const requests = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('request', (r) => { if (r.url() !== `file://${page_file}`) requests.push(r.url()); });
  await page.goto(`file://${page_file}`);
  await page.waitForLoadState('load');
  check(errors.length === 0, `${motion}: no console errors ${JSON.stringify(errors)}`);
  check(requests.length === 0, `${motion}: nothing fetched beyond the page ${JSON.stringify(requests)}`);
  const facts = await page.evaluate(() => {
    const ids = ['mechanism', 'drawing', 'facts', 'motion', 'frames', 'limits', 'forces', 'interference', 'tolerances', 'input'];
    const missing = ids.filter((id) => !document.getElementById(id));
    const figures = [...document.querySelectorAll('figure > svg, .motion > svg:first-child')];
    const drawn = figures.filter((s) => { const b = s.getBoundingClientRect(); return b.width > 100 && b.height > 50; });
    const frames = [...document.querySelectorAll('.motion > svg')];
    const style = frames.length > 1 ? getComputedStyle(frames[1]) : null;
    return {
      missing, figures: figures.length, drawn: drawn.length, frames: frames.length,
      animation: style ? style.animationName : '', delay: style ? style.animationDelay : '',
      title: document.title,
    };
  });
  check(facts.missing.length === 0, `${motion}: every section is there ${JSON.stringify(facts.missing)}`);
  check(facts.figures >= 4 && facts.drawn === facts.figures, `${motion}: ${facts.drawn} of ${facts.figures} pictures drawn`);
  check(facts.frames >= 24, `${motion}: ${facts.frames} frames of the motion`);
  if (motion === 'reduce') {
    check(facts.animation === 'none', `reduce: the frames stand still (${facts.animation})`);
    const buf = await page.screenshot({ clip: { x: 0, y: 0, width: 1000, height: 1400 } });
    compareGolden('report-jansen-gravity', PNG.sync.read(buf), check);
  } else {
    check(facts.animation === 'nbar-frame' && facts.delay !== '0s', `no-preference: the frames are animated (${facts.animation}, delay ${facts.delay})`);
  }
  check(facts.title.includes('design report'), `${motion}: titled "${facts.title}"`);
  await context.close();
}
await browser.close();
if (failures) {
  console.log(`${failures} check(s) failed`);
  process.exit(1);
}
console.log('report in the browser: all checks passed');
