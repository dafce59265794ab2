// Benchmark (not a test): how long `curvbake view`'s page takes to open a ~100k-vertex asset and
// draw its first frame in headless chromium (SwiftShader, as the tests), from file://, offline.
//
//   node tests/node/view-bench.mjs [VERTICES] [RUNS]
//
// The asset: a bumpy sphere (a latitude-longitude grid displaced by a few low-frequency waves, so
// C spans concave and convex values), written as OBJ, then `curvbake view` (which bakes it in
// memory). Each run is a fresh page: the time from navigation start to the first frame drawn
// (the page's `firstFrameMs`: performance.now() once the first frame's pixels were read back) and
// to `ready`; the median of RUNS is printed with the page size and the `view` command's time.

import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { bin } from './corpus.mjs';
import { launch } from './browser.mjs';

const target = Number(process.argv[2] ?? 100000);
const runs = Number(process.argv[3] ?? 5);
const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'curvbake-view-bench-'));
const nlat = Math.round(Math.sqrt(target / 2));
const nlon = 2 * nlat;
const lines = [];
const r = (th, ph) => 1 + 0.08 * Math.sin(5 * th) * Math.cos(4 * ph) + 0.04 * Math.sin(11 * ph + 2 * th);
for (let i = 1; i < nlat; i++) {
  const th = (Math.PI * i) / nlat;
  for (let j = 0; j < nlon; j++) {
    const ph = (2 * Math.PI * j) / nlon;
    const s = r(th, ph);
    lines.push(`v ${s * Math.sin(th) * Math.cos(ph)} ${s * Math.cos(th)} ${s * Math.sin(th) * Math.sin(ph)}`);
  }
}
lines.push(`v 0 ${r(0, 0)} 0`, `v 0 ${-r(Math.PI, 0)} 0`);
const north = (nlat - 1) * nlon + 1;
const south = north + 1;
const id = (i, j) => (i - 1) * nlon + (j % nlon) + 1;
for (let j = 0; j < nlon; j++) {
  lines.push(`f ${north} ${id(1, j + 1)} ${id(1, j)}`);
  lines.push(`f ${south} ${id(nlat - 1, j)} ${id(nlat - 1, j + 1)}`);
  for (let i = 1; i < nlat - 1; i++) {
    lines.push(`f ${id(i, j)} ${id(i, j + 1)} ${id(i + 1, j + 1)}`);
    lines.push(`f ${id(i, j)} ${id(i + 1, j + 1)} ${id(i + 1, j)}`);
  }
}
const obj = path.join(dir, 'bumpy.obj');
fs.writeFileSync(obj, `${lines.join('\n')}\n`);
const html = path.join(dir, 'bumpy.html');
const t0 = process.hrtime.bigint();
execFileSync(bin, ['view', obj, '-o', html, '-q']);
const viewSeconds = Number(process.hrtime.bigint() - t0) / 1e9;

const browser = await launch('file://');
const frames = [];
const stages = [];
let info;
for (let k = 0; k < runs; k++) {
  const page = await browser.context.newPage();
  await page.setViewportSize({ width: 1280, height: 720 });
  await page.goto(pathToFileURL(html).href);
  info = await page.evaluate(() => window.curvbakeView.ready);
  frames.push(info.firstFrameMs);
  stages.push(await page.evaluate(() => window.curvbakeView.timings));
  await page.close();
}
if (browser.blocked.length || browser.errors.length) throw new Error(`blocked ${browser.blocked}, errors ${browser.errors}`);
await browser.close();
const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)];
console.log(JSON.stringify({
  vertices: info.vertices,
  triangles: info.triangles,
  page_bytes: fs.statSync(html).size,
  view_seconds: Number(viewSeconds.toFixed(3)),
  runs,
  first_frame_ms_median: Math.round(median(frames)),
  first_frame_ms: frames.map(Math.round),
  stages_ms: stages.map((t) => Object.fromEntries(Object.entries(t).map(([k, v]) => [k, Math.round(v)]))),
  load: os.loadavg().map((x) => Number(x.toFixed(2))),
}));
fs.rmSync(dir, { recursive: true, force: true });
