// A picture compared with its golden PNG in crates/app/tests/snapshots/: not blank (over 1 % of
// pixels not white), and ≤ 1 % of pixels off by more than 16 in a channel (SwiftShader's
// rasterisation is deterministic but fonts and edges may shift slightly between Chromium builds).
// As the Rust snapshot tests: `UPDATE_SNAPSHOTS=1` (or --update) rewrites the failing goldens,
// `UPDATE_SNAPSHOTS=force` every one; a failing picture is written beside its golden as NAME.new.png.
import { PNG } from 'pngjs';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const goldens = path.resolve(here, '../../crates/app/tests/snapshots');
const force = process.env.UPDATE_SNAPSHOTS === 'force';
const update = force || process.argv.includes('--update') || ['1', 'true', 'yes', 'on'].includes(process.env.UPDATE_SNAPSHOTS);

/// Compares `img` ({width, height, data}) with golden `name`, reporting through `check(cond, what)`.
export function compareGolden(name, img, check) {
  const file = path.join(goldens, `${name}.png`);
  let ink = 0;
  for (let i = 0; i < img.data.length; i += 4) {
    if (img.data[i] < 200 || img.data[i + 1] < 200 || img.data[i + 2] < 200) ink++;
  }
  const inkShare = ink / (img.width * img.height);
  check(inkShare > 0.01, `${name}: the picture is drawn (${(inkShare * 100).toFixed(1)} % ink)`);
  if (force || !fs.existsSync(file)) {
    if (!update) {
      check(false, `${name}: golden ${file} is missing (UPDATE_SNAPSHOTS=1 writes it)`);
      return;
    }
    fs.writeFileSync(file, PNG.sync.write(img));
    console.log(`  wrote ${file}`);
    return;
  }
  const gold = PNG.sync.read(fs.readFileSync(file));
  if (gold.width !== img.width || gold.height !== img.height) {
    if (update) {
      fs.writeFileSync(file, PNG.sync.write(img));
      console.log(`  wrote ${file} (its size changed)`);
      return;
    }
    check(false, `${name}: size ${img.width}×${img.height} vs golden ${gold.width}×${gold.height}`);
    return;
  }
  let bad = 0;
  for (let i = 0; i < img.data.length; i += 4) {
    for (let c = 0; c < 3; c++) {
      if (Math.abs(img.data[i + c] - gold.data[i + c]) > 16) { bad++; break; }
    }
  }
  const share = bad / (img.width * img.height);
  if (share > 0.01 && update) {
    fs.writeFileSync(file, PNG.sync.write(img));
    console.log(`  wrote ${file} (${(share * 100).toFixed(3)} % of pixels differed)`);
    return;
  }
  if (share > 0.01) fs.writeFileSync(path.join(goldens, `${name}.new.png`), PNG.sync.write(img));
  check(share <= 0.01, `${name}: matches the golden (${(share * 100).toFixed(3)} % of pixels differ)`);
}
