// The three.js example in a real browser: Debian's chromium (headless, playwright-core), WebGL2
// through ANGLE on SwiftShader, so three's GLSL ES 3.00 programs with curvbake's snippet are
// compiled and executed by a real ES implementation. Everything is served from 127.0.0.1
// (browser.mjs); a request anywhere else fails the test.
//
// 1. Pixels against the f64 model: a flat quad under an orthographic camera whose baked H is
//    linear in x, so every pixel column has a known C; the rendered 8-bit sRGB colour must match
//    `curvbake shader --eval-grid` (the f64 model) within PIXEL_TOLERANCE, for the curvature
//    lighting and the standard model, and the two images must differ exactly where the model's
//    values differ.
// 2. The example page (examples/threejs/index.html) on spot baked with every pack mode: it takes
//    its scale from the record (raw bake: the bounding-box diagonal), every pack renders the
//    same image as the custom pack, and curvature lighting changes the image.
// CURVBAKE_WRITE_SCREENSHOT=1 also writes examples/threejs/screenshot.png.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { bin, root } from './corpus.mjs';
import { readAccessor, readAsset } from './gltf-read.mjs';
import { PACKS, bakePacks, slug } from './packs.mjs';
import { decodePixels, launch, serve, THREE_VERSION } from './browser.mjs';

/** Largest difference, in 8-bit sRGB steps, between a rendered pixel and the f64 model. */
const PIXEL_TOLERANCE = 1;

let baked;
let server;
let browser;
before(async () => {
  baked = bakePacks();
  server = await serve(baked.dir);
  browser = await launch(server.url);
});
after(async () => {
  await browser?.close();
  await server?.close();
  if (baked) fs.rmSync(baked.dir, { recursive: true, force: true });
});

function evalGrid(grid) {
  const file = path.join(baked.dir, 'grid.json');
  fs.writeFileSync(file, JSON.stringify(grid));
  return JSON.parse(execFileSync(bin, ['shader', '--eval-grid', file], { encoding: 'utf8' }));
}

/** three's sRGB output transfer (colorspace_pars_fragment), then 8-bit. */
const srgb8 = (v) => 255 * (v <= 0.0031308 ? v * 12.92 : 1.055 * v ** 0.41666 - 0.055);

const SNIPPET = fs.readFileSync(path.join(root, 'shader_snippets/curvature_lighting.glsl'), 'utf8');
const PARAMS = { alpha: 0.5, mu: -2.0, sigma: 4.0, lambda: 0.1, gamma: 1.0 };

test('WebGL2 quad: rendered pixels match the f64 model within 1/255 (curvature and standard), and differ exactly where the model does', async () => {
  const page = await browser.context.newPage();
  await page.goto(`${server.url}/tests/quad.html`);
  await page.waitForFunction(() => window.quadReady === true);
  // C = -h * scale runs over [-6, 12] across the view: G_D ~ 1 at the left (C < -4), peaks at
  // C = -mu = 2, A_A falls to 0 at C = 1/lambda = 10 on the right.
  const scale = 1.5;
  const cOf = (x) => 3 + 9 * x;
  const q = { width: 240, height: 6, x0: -1.25, x1: 1.25, albedo: 0.6, ambient: 0.3, direct: 0.7, light: [0, 0.6, 0.8], params: PARAMS, scale };
  q.h0 = -cOf(q.x0) / scale;
  q.h1 = -cOf(q.x1) / scale;
  const curved = decodePixels(await page.evaluate((o) => window.renderQuad(o), { ...q, snippet: SNIPPET }));
  const plain = decodePixels(await page.evaluate((o) => window.renderQuad(o), { ...q, snippet: null }));
  const info = (await page.evaluate((o) => window.renderQuad(o), { ...q, width: 2, height: 2, snippet: null })).info;
  await page.close();
  assert.match(info.version, /^WebGL 2\.0/);
  assert.match(info.glsl, /GLSL ES 3\.00/);
  assert.match(info.renderer, /SwiftShader/);
  assert.equal(info.highp, 23, 'highp float is IEEE single precision');

  // The model at every pixel column's centre (x in [-1, 1] across the width).
  const xs = [...Array(q.width).keys()].map((i) => -1 + ((i + 0.5) * 2) / q.width);
  const a = [q.albedo * q.ambient, q.albedo * q.ambient, q.albedo * q.ambient];
  const d = [q.albedo * q.direct, q.albedo * q.direct, q.albedo * q.direct];
  const n = [0, 0, 1];
  const l = [0, 0.6, 0.8];
  const model = evalGrid({
    shade: xs.map((x) => {
      const h = Math.fround(q.h0 + ((x - q.x0) / (q.x1 - q.x0)) * (q.h1 - q.h0));
      return [-h * scale, ...n, ...l, ...a, ...d, 0, 0, 0, PARAMS.alpha, PARAMS.mu, PARAMS.sigma, PARAMS.lambda, PARAMS.gamma];
    }),
    standard: xs.map(() => [...n, ...l, ...a, ...d, 0, 0, 0]),
  });
  let worstCurved = 0;
  let worstPlain = 0;
  let modelDiffers = 0;
  let imageDiffers = 0;
  for (let row = 0; row < q.height; row++) {
    for (let i = 0; i < q.width; i++) {
      const p = 4 * (row * q.width + i);
      const wantC = srgb8(model.shade[i][0]);
      const wantS = srgb8(model.standard[i][0]);
      for (let k = 0; k < 3; k++) {
        worstCurved = Math.max(worstCurved, Math.abs(curved.rgba[p + k] - wantC));
        worstPlain = Math.max(worstPlain, Math.abs(plain.rgba[p + k] - wantS));
      }
      // Where the model's values are two 8-bit steps apart or more, the images must differ;
      // where they round to the same byte, they must be equal.
      const gap = Math.abs(wantC - wantS);
      const diff = Math.abs(curved.rgba[p] - plain.rgba[p]);
      if (gap >= 2) {
        modelDiffers++;
        assert.ok(diff >= 1, `column ${i} (C = ${cOf(xs[i]).toFixed(2)}): model differs by ${gap.toFixed(2)}/255, image by ${diff}`);
      }
      if (Math.round(wantC) === Math.round(wantS) && gap < 0.5) assert.equal(diff, 0, `column ${i}: model equal, image differs by ${diff}`);
      if (diff) imageDiffers++;
    }
  }
  console.log(`quad ${q.width}x${q.height}: worst |pixel - model| curvature ${worstCurved.toFixed(3)}/255, standard ${worstPlain.toFixed(3)}/255; model differs in ${modelDiffers / q.height} columns, image in ${imageDiffers / q.height}`);
  assert.ok(worstCurved <= PIXEL_TOLERANCE, `curvature lighting: worst pixel ${worstCurved.toFixed(3)}/255 from the f64 model`);
  assert.ok(worstPlain <= PIXEL_TOLERANCE, `standard: worst pixel ${worstPlain.toFixed(3)}/255 from the f64 model`);
  // The left columns (C < -4.5) are where the model says curvature lighting changes nothing.
  assert.ok(modelDiffers > q.height * q.width * 0.5 && modelDiffers < q.height * q.width * 0.95, `${modelDiffers} differing pixels`);
  assert.deepEqual(browser.blocked, []);
  assert.deepEqual(browser.errors, []);
});

/** The record's raw-bake scale: the bounding-box diagonal of spot's positions (mesh units). */
function spotDiagonal() {
  const asset = readAsset(baked.outputs.get('custom'));
  const acc = asset.json.accessors[asset.json.meshes[0].primitives[0].attributes.POSITION];
  const pos = readAccessor(asset, asset.json.meshes[0].primitives[0].attributes.POSITION).values;
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < acc.count; i++) {
    for (let k = 0; k < 3; k++) {
      lo[k] = Math.min(lo[k], pos[3 * i + k]);
      hi[k] = Math.max(hi[k], pos[3 * i + k]);
    }
  }
  return Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
}

async function openExample(pack) {
  const page = await browser.context.newPage();
  await page.goto(`${server.url}/example/index.html?model=/models/spot.${slug(pack)}.glb`);
  const info = await page.evaluate(() => window.curvbakeExample.ready);
  return { page, info };
}

test(`the example page serves three ${THREE_VERSION} locally, takes its scale from the record, and renders every pack mode like the custom pack`, async () => {
  const { page, info } = await openExample('custom');
  assert.equal(info.length, 1);
  assert.equal(info[0].pack, 'custom');
  assert.equal(info[0].normalization.mode, 'none');
  assert.ok(Math.abs(info[0].scale - spotDiagonal()) <= 1e-6 * info[0].scale, `scale ${info[0].scale} = bbox diagonal ${spotDiagonal()}`);
  const reference = decodePixels(await page.evaluate(() => window.curvbakeExample.pixels()));
  await page.evaluate(() => window.curvbakeExample.setCurvature(false));
  const standard = decodePixels(await page.evaluate(() => window.curvbakeExample.pixels()));
  await page.close();
  if (process.env.CURVBAKE_WRITE_SCREENSHOT === '1') {
    const shot = await browser.context.newPage();
    await shot.goto(`${server.url}/example/index.html?model=/models/spot.custom.glb&split=1&view=0.8,0.3,-1`);
    await shot.evaluate(() => window.curvbakeExample.ready);
    await shot.screenshot({ path: path.join(root, 'examples/threejs/screenshot.png') });
    await shot.close();
  }
  // Curvature lighting changes a good part of the cow, and nothing of the background.
  const bg = [reference.rgba[0], reference.rgba[1], reference.rgba[2]];
  let cow = 0;
  let changed = 0;
  for (let p = 0; p < reference.rgba.length; p += 4) {
    const isBg = standard.rgba[p] === bg[0] && standard.rgba[p + 1] === bg[1] && standard.rgba[p + 2] === bg[2];
    if (!isBg) cow++;
    const d = Math.abs(reference.rgba[p] - standard.rgba[p]);
    if (isBg) assert.equal(d, 0, 'background unchanged');
    else if (d >= 2) changed++;
  }
  console.log(`example, spot: ${cow} model pixels, ${changed} changed by >= 2/255 by curvature lighting`);
  assert.ok(cow > 0.1 * reference.rgba.length / 4, `the model covers ${cow} pixels`);
  // (Default parameters on a raw bake scaled to the bbox: the gain shows in the concave creases.)
  assert.ok(changed > 0.01 * cow, `curvature lighting changes ${changed} of ${cow} model pixels`);

  const packs = [...new Set(PACKS.map((r) => r.pack))].filter((p) => p !== 'custom');
  for (const pack of packs) {
    const rows = PACKS.filter((r) => r.pack === pack);
    const ex = await openExample(pack);
    assert.equal(ex.info[0].pack, pack);
    // Scale-free bakes are scaled by 1, raw ones by the diagonal: the shader's C is the same.
    const cOf = (i) => i.scale * i.normalization.factor;
    assert.ok(Math.abs(cOf(ex.info[0]) - cOf(info[0])) <= 1e-6 * cOf(info[0]), `${pack}: scale ${ex.info[0].scale} for factor ${ex.info[0].normalization.factor}`);
    const img = decodePixels(await ex.page.evaluate(() => window.curvbakeExample.pixels()));
    await ex.page.close();
    let worst = 0;
    for (let p = 0; p < img.rgba.length; p++) worst = Math.max(worst, Math.abs(img.rgba[p] - reference.rgba[p]));
    // Float packs give the custom image exactly; colour packs decode c * scale + offset in f32
    // and codes are quantised: a last-bit difference may flip a byte.
    const lossy = rows.some((r) => r.needsRecord || r.bound(1) > 0);
    assert.ok(worst <= (lossy ? 1 : 0), `--pack ${pack}: worst pixel ${worst}/255 from the custom pack's image`);
  }
  assert.deepEqual(browser.blocked, [], 'no request left 127.0.0.1');
  assert.deepEqual(browser.errors, []);
});
