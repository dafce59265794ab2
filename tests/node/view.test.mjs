// `curvbake view`'s page in a real browser: Debian's chromium (headless, playwright-core), WebGL2
// through ANGLE on SwiftShader, the page opened from file:// with every network request aborted.
//
// 1. It opens offline: ready, WebGL2, no request but the file itself, no error.
// 2. Its pixels are the f64 model's: per mesh pixel, the page's G-buffer gives the C and unit normal
//    its shaders computed; `curvbake shader --eval-grid` (the f64 model) shades them with the page's
//    lights and parameters (f32 as uploaded); every rendered byte is within PIXEL_TOLERANCE (half
//    an 8-bit step) of it,
//    on both sides of the split, before and after sliders move (a parameter, the scale factor,
//    the rig, the albedo), and a moved parameter changes the curvature side exactly where the
//    model says and leaves the standard side byte-identical.
// 3. The G_D / A_A curves over the histogram are the model's.
// 4. "export profile" downloads JSON which, baked with `curvbake bake --profile`, gives the
//    material exactly the parameters and scale the page showed.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { bin, root } from './corpus.mjs';
import { readAsset } from './gltf-read.mjs';
import { decodePixels, launch } from './browser.mjs';

/** Largest difference, in 8-bit sRGB steps, between a rendered pixel and the f64 model: half a step
 *  (the byte is the model's value rounded to nearest), plus f32 rounding where the value is a tie. */
const PIXEL_TOLERANCE = 0.5 + 1e-3;
/** Every STRIDE-th mesh pixel in x and y is checked (the grid evaluation stays small). */
const STRIDE = 2;

let dir;
let pageUrl;
let browser;
let requests = [];
before(async () => {
  dir = fs.mkdtempSync(path.join(os.tmpdir(), 'curvbake-view-'));
  const lit = path.join(dir, 'spot.glb');
  execFileSync(bin, ['bake', path.join(root, 'fixtures/real-meshes/spot.obj'), '-o', lit, '--effects', 'diffuse-gain,ambient-attenuation', '-q']);
  execFileSync(bin, ['view', lit, '-o', path.join(dir, 'spot.html'), '--ao', 'on', '--rays', '16', '-q']);
  pageUrl = pathToFileURL(path.join(dir, 'spot.html')).href;
  browser = await launch('file://');
});
after(async () => {
  await browser?.close();
  if (dir) fs.rmSync(dir, { recursive: true, force: true });
});

async function openPage() {
  const page = await browser.context.newPage();
  await page.setViewportSize({ width: 900, height: 480 });
  page.on('request', (r) => requests.push(r.url()));
  await page.goto(pageUrl);
  const info = await page.evaluate(() => window.curvbakeView.ready);
  return { page, info };
}

function evalGrid(grid) {
  const file = path.join(dir, 'grid.json');
  fs.writeFileSync(file, JSON.stringify(grid));
  return JSON.parse(execFileSync(bin, ['shader', '--eval-grid', file], { encoding: 'utf8', maxBuffer: 1 << 28 }));
}

/** three's sRGB output transfer (the page's to_srgb), then 8-bit, clamped as the framebuffer does. */
const srgb8 = (v) => Math.min(255, Math.max(0, 255 * (v <= 0.0031308 ? v * 12.92 : 1.055 * v ** 0.41666 - 0.055)));
const f = Math.fround;

/** The page's image now, and the f64 model's value for every STRIDE-th mesh pixel. */
async function renderAndModel(page) {
  const st = await page.evaluate(() => window.curvbakeView.state());
  const img = decodePixels(await page.evaluate(() => window.curvbakeView.pixels()));
  const g = await page.evaluate(() => window.curvbakeView.gbuffer());
  const gb = new Float32Array(new Uint8Array(Buffer.from(g.data, 'base64')).buffer);
  assert.equal(g.width, img.width);
  assert.equal(g.height, img.height);
  // The AO overlay on the left (st.left 1: ambient x AO, 2: the AO itself) needs each pixel's AO.
  let ao = null;
  if (st.left) {
    const a = await page.evaluate(() => window.curvbakeView.gbuffer('ao'));
    ao = new Float32Array(new Uint8Array(Buffer.from(a.data, 'base64')).buffer);
  }
  const p = st.params;
  // Effects the page does not tune take their neutral parameters (exactly the identity).
  const params = [p.alpha ?? 0, p.mu ?? 0, p.sigma ?? 1, p.lambda ?? 0, p.gamma ?? 1].map(f);
  const lights = st.lights.map((l, i) => ({ l: l.dir.map(f), a: f(i === 0 ? st.ambient : 0), d: f(l.diffuse) }));
  const pixels = [];
  const shade = [];
  const standard = [];
  for (let y = 0; y < g.height; y += STRIDE) {
    for (let x = 0; x < g.width; x += STRIDE) {
      const i = 4 * (y * g.width + x);
      const c = gb[i];
      const n = [gb[i + 1], gb[i + 2], gb[i + 3]];
      if (Math.hypot(...n) < 0.5) continue; // the background (cleared to 0); a mesh pixel has a unit normal
      const curved = x >= st.split;
      pixels.push({ i, curved, ao: ao && ao[i] });
      for (const L of lights) {
        // The standard side's ambient term with the overlay: times the pixel's AO (in f32, as the shader).
        const sa = !curved && st.left === 1 ? f(L.a * ao[i]) : L.a;
        shade.push([c, ...n, ...L.l, L.a, L.a, L.a, L.d, L.d, L.d, 0, 0, 0, ...params]);
        standard.push([...n, ...L.l, sa, sa, sa, L.d, L.d, L.d, 0, 0, 0]);
      }
    }
  }
  const m = evalGrid({ shade, standard });
  const k = lights.length;
  const want = pixels.map((px, j) => {
    let sum = 0;
    for (let q = 0; q < k; q++) sum += (px.curved ? m.shade : m.standard)[j * k + q][0];
    if (!px.curved && st.left === 2) sum = px.ao; // the AO itself, grey
    let plain = 0;
    for (let q = 0; q < k; q++) plain += m.standard[j * k + q][0];
    return { ...px, want: srgb8(sum), plain: srgb8(plain) };
  });
  return { st, img, want };
}

function worst(r) {
  let w = { curved: 0, standard: 0 };
  let within = 0;
  for (const px of r.want) {
    let e = 0;
    for (let c = 0; c < 3; c++) e = Math.max(e, Math.abs(r.img.rgba[px.i + c] - px.want));
    if (e <= 0.5) within++;
    const side = px.curved ? 'curved' : 'standard';
    w[side] = Math.max(w[side], e);
  }
  return { ...w, within: within / r.want.length, pixels: r.want.length, curvedPixels: r.want.filter((p) => p.curved).length };
}

function assertModel(r, label) {
  const w = worst(r);
  console.log(`${label}: ${w.pixels} mesh pixels checked (${w.curvedPixels} curvature-lit); worst |pixel - model| standard ${w.standard.toFixed(4)}/255, curvature ${w.curved.toFixed(4)}/255; ${(100 * w.within).toFixed(2)}% within 0.5/255`);
  assert.ok(w.pixels > 2000 && w.curvedPixels > 1000 && w.pixels - w.curvedPixels > 1000, `${label}: the cow covers both sides (${w.pixels}, ${w.curvedPixels})`);
  assert.ok(w.standard <= PIXEL_TOLERANCE, `${label}: standard side ${w.standard.toFixed(3)}/255 from the f64 model`);
  assert.ok(w.curved <= PIXEL_TOLERANCE, `${label}: curvature side ${w.curved.toFixed(3)}/255 from the f64 model`);
}

/** Ticks or unticks the checkbox `id` as a user does (a change event). */
async function tick(page, id, checked) {
  await page.evaluate(([id, checked]) => {
    const el = document.getElementById(id);
    el.checked = checked;
    el.dispatchEvent(new Event('change'));
  }, [id, checked]);
}

/** Moves the slider `id` to `value` as a user does (an input event), or picks `value` in a select. */
async function set(page, id, value) {
  await page.evaluate(([id, value]) => {
    const el = document.getElementById(id);
    el.value = String(value);
    el.dispatchEvent(new Event(el.tagName === 'SELECT' ? 'change' : 'input'));
  }, [id, value]);
}

test('the page opens from file:// offline: WebGL2, no request but the file itself, no error', async () => {
  requests = [];
  const { page, info } = await openPage();
  assert.match(info.version, /^WebGL 2\.0/);
  assert.equal(info.vertices, 2930);
  assert.ok(info.firstFrameMs > 0);
  const notes = await page.evaluate(() => document.getElementById('notes').textContent);
  assert.equal(notes, '', 'a baked asset with effects needs no note');
  await page.close();
  assert.deepEqual(requests, [pageUrl], 'the page requested nothing');
  assert.deepEqual(browser.blocked, [], 'no request was attempted off the machine');
  assert.deepEqual(browser.errors, []);
});

test('rendered pixels are the f64 model within 0.5/255 on both sides, before and after sliders move; a parameter changes the curvature side exactly where the model does', async () => {
  const { page } = await openPage();
  const first = await renderAndModel(page);
  assertModel(first, 'initial (sun-sky, the materials\' parameters)');
  assert.equal(first.st.rig, 'sun-sky');

  await set(page, 'alpha', 1.25);
  await set(page, 'lambda', 0.25);
  const moved = await renderAndModel(page);
  assert.equal(moved.st.params.alpha, 1.25);
  assert.equal(moved.st.params.lambda, 0.25);
  assertModel(moved, 'alpha 1.25, lambda 0.25');
  let changed = 0;
  let predicted = 0;
  for (let j = 0; j < moved.want.length; j++) {
    const px = moved.want[j];
    const diff = Math.max(...[0, 1, 2].map((c) => Math.abs(moved.img.rgba[px.i + c] - first.img.rgba[px.i + c])));
    if (!px.curved) {
      assert.equal(diff, 0, 'the standard side does not depend on the parameters');
      continue;
    }
    const gap = Math.abs(px.want - first.want[j].want);
    if (gap >= 2) {
      predicted++;
      assert.ok(diff >= 1, `pixel ${px.i / 4}: model moved ${gap.toFixed(2)}/255, image ${diff}`);
    }
    if (Math.round(px.want) === Math.round(first.want[j].want) && gap < 0.5) assert.ok(diff <= 1, `pixel ${px.i / 4}: model unmoved, image by ${diff}`);
    if (diff) changed++;
  }
  console.log(`moving alpha and lambda: the model moves ${predicted} checked pixels by >= 2/255, the image changes ${changed}`);
  assert.ok(predicted > 100, `${predicted} pixels predicted to change`);

  await set(page, 'rig', 'studio');
  await set(page, 'factor', 1.7);
  await set(page, 'albedo', 0.65);
  await set(page, 'azimuth', -60);
  const studio = await renderAndModel(page);
  assert.equal(studio.st.lights.length, 2, 'studio: key and fill');
  const [key, fill] = studio.st.lights;
  assert.deepEqual([key.role, key.diffuse, fill.role, fill.diffuse], ['key', 0.65 * 0.6, 'fill', 0.65 * 0.25]);
  assert.ok(Math.abs(key.dir.reduce((s, x, k) => s + x * fill.dir[k], 0)) < 1e-12, 'the fill is 90 degrees from the key');
  assertModel(studio, 'studio rig, scale x1.7, albedo 0.65, light azimuth -60');

  // Overcast: no directional light, the ambient term is all the light; A_A is what shows.
  await set(page, 'rig', 'overcast');
  const sky = await renderAndModel(page);
  assert.equal(sky.st.ambient, 0.65 * 0.8);
  assert.deepEqual(sky.st.lights.map((l) => l.diffuse), [0]);
  assertModel(sky, 'overcast rig');
  await tick(page, 'on-ambient_attenuation', false);
  const flat = await renderAndModel(page);
  assert.equal(flat.st.params.lambda, 0, 'an effect turned off takes its neutral parameters');
  assert.equal(flat.st.effects.ambient_attenuation, undefined);
  assertModel(flat, 'overcast rig, ambient attenuation off');
  let darker = 0;
  sky.want.forEach((px, j) => {
    if (px.curved && flat.want[j].want - px.want >= 2) darker++;
  });
  console.log(`overcast: A_A darkens ${darker} checked pixels by >= 2/255`);
  assert.ok(darker > 100, `A_A darkens ${darker} pixels under the overcast sky`);
  await tick(page, 'on-diffuse_gain', false);
  const none = await renderAndModel(page);
  assertModel(none, 'overcast rig, both effects off');
  // Both effects off: the curvature side is the standard model (the snippet's neutral parameters).
  let offBy = 0;
  for (const px of none.want) {
    if (px.curved) for (let c = 0; c < 3; c++) offBy = Math.max(offBy, Math.abs(none.img.rgba[px.i + c] - px.plain));
  }
  assert.ok(offBy <= PIXEL_TOLERANCE, `both effects off: the curvature side is ${offBy}/255 from the standard model`);
  await page.close();
  assert.deepEqual(browser.blocked, []);
  assert.deepEqual(browser.errors, []);
});

test('the ray-traced AO overlay: the left side is the standard model with ambient x AO, or the AO itself', async () => {
  const { page } = await openPage();
  const modes = await page.evaluate(() => [...document.getElementById('left').options].map((o) => o.value));
  assert.deepEqual(modes, ['0', '1', '2'], 'a page with AO offers the overlay');
  const base = await renderAndModel(page);
  await set(page, 'left', 1);
  const times = await renderAndModel(page);
  assert.equal(times.st.left, 1);
  assertModel(times, 'left side: standard, ambient x AO');
  let darker = 0;
  times.want.forEach((px, j) => {
    if (!px.curved && base.want[j].want - px.want >= 2) darker++;
  });
  console.log(`AO overlay: darkens ${darker} checked standard-side pixels by >= 2/255`);
  assert.ok(darker > 100, `the AO darkens ${darker} pixels`);
  await set(page, 'left', 2);
  const grey = await renderAndModel(page);
  assertModel(grey, 'left side: the ray-traced AO');
  assert.equal(await page.evaluate(() => document.getElementById('label-left').textContent), 'ray-traced AO');
  await page.close();
  assert.deepEqual(browser.blocked, []);
  assert.deepEqual(browser.errors, []);
});

test('the G_D and A_A curves drawn over the histogram are the model\'s', async () => {
  const { page } = await openPage();
  const st = await page.evaluate(() => window.curvbakeView.state());
  const curves = await page.evaluate(() => window.curvbakeView.curves(-12, 14));
  await page.close();
  const p = [st.params.alpha, st.params.mu, st.params.sigma, st.params.lambda, st.params.gamma].map(f);
  const m = evalGrid({
    diffuse_gain: curves.map(([c]) => [c, p[0], p[1], p[2]]),
    ambient_attenuation: curves.map(([c]) => [c, p[3], p[4]]),
  });
  let worstCurve = 0;
  curves.forEach(([c, gd, aa], i) => {
    assert.ok(Math.abs(c - (-12 + (26 * i) / 255)) < 1e-4, `sample ${i} at C = ${c}`);
    worstCurve = Math.max(worstCurve, Math.abs(gd - m.diffuse_gain[i]), Math.abs(aa - m.ambient_attenuation[i]));
  });
  console.log(`curves: worst |GPU - f64 model| ${worstCurve.toExponential(2)} over 256 values of C`);
  assert.ok(worstCurve < 1e-5, `curves ${worstCurve} from the model`);
  assert.ok(Math.max(...curves.map((x) => x[1])) > 1.4, 'G_D peaks near 1 + alpha');
  assert.ok(Math.min(...curves.map((x) => x[2])) === 0, 'A_A reaches 0 from C = 1 / lambda');
});

test('an exported profile, baked with --profile, gives the material exactly the parameters and scale the page showed', async () => {
  const { page } = await openPage();
  await set(page, 'alpha', 0.8125);
  await set(page, 'mu', -3.3);
  await set(page, 'sigma', 2.75);
  await set(page, 'gamma', 1.6);
  await set(page, 'factor', 0.45);
  const st = await page.evaluate(() => window.curvbakeView.state());
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#export')]);
  assert.equal(download.suggestedFilename(), 'spot.profile.json');
  const file = path.join(dir, 'exported.profile.json');
  await download.saveAs(file);
  const shown = JSON.parse(await page.evaluate(() => document.getElementById('profile').textContent));
  assert.deepEqual(JSON.parse(fs.readFileSync(file, 'utf8')), shown, 'the file is the profile the page shows');
  // An effect turned off is left out of the profile (and so out of the baked material).
  await tick(page, 'on-diffuse_gain', false);
  const stOff = await page.evaluate(() => window.curvbakeView.state());
  const [download2] = await Promise.all([page.waitForEvent('download'), page.click('#export')]);
  const fileOff = path.join(dir, 'exported-off.profile.json');
  await download2.saveAs(fileOff);
  await page.close();
  const out = path.join(dir, 'tuned.glb');
  execFileSync(bin, ['bake', path.join(dir, 'spot.glb'), '-o', out, '--profile', file, '-q']);
  const lighting = readAsset(out).json.materials[0].extras.curvature_lighting;
  assert.deepEqual(lighting, { ...st.effects, scale: st.scale });
  assert.deepEqual(lighting, shown.materials['0']);
  const outOff = path.join(dir, 'tuned-off.glb');
  execFileSync(bin, ['bake', path.join(dir, 'spot.glb'), '-o', outOff, '--profile', fileOff, '-q']);
  const lightingOff = readAsset(outOff).json.materials[0].extras.curvature_lighting;
  assert.deepEqual(lightingOff, { ambient_attenuation: st.effects.ambient_attenuation, scale: st.scale });
  assert.deepEqual(lightingOff, { ...stOff.effects, scale: stOff.scale });
  assert.deepEqual(st.effects.diffuse_gain, { alpha: 0.8125, mu: -3.3, sigma: 2.75 });
  assert.equal(st.effects.ambient_attenuation.gamma, 1.6);
  // The page of the tuned asset starts where the first one was left.
  execFileSync(bin, ['view', out, '-o', path.join(dir, 'tuned.html'), '-q']);
  const again = await browser.context.newPage();
  await again.goto(pathToFileURL(path.join(dir, 'tuned.html')).href);
  await again.evaluate(() => window.curvbakeView.ready);
  const st2 = await again.evaluate(() => window.curvbakeView.state());
  const modes = await again.evaluate(() => document.getElementById('left').options.length);
  await again.close();
  assert.equal(modes, 1, 'no calibration, no --ao: no overlay to offer');
  assert.deepEqual(st2.effects, st.effects);
  assert.equal(st2.scale, st.scale);
  assert.deepEqual(browser.blocked, []);
  assert.deepEqual(browser.errors, []);
});
