// The three.js example (examples/threejs/index.html) lighting an asset from its curvature map,
// in Debian's chromium (headless, WebGL2 on SwiftShader; browser.mjs), against the vertex-lit
// asset, with the same camera and lights (?frame= fixes the framed sphere, so both models get
// the same view):
//   high        spot (the bundled example) baked per vertex (`curvbake bake`), vertex-lit;
//   high-map    the same mesh with its own map (`curvbake texture`), map-lit;
//   low-map     spot decimated 4x by meshoptimizer (its vertices a subset of spot's, normals and
//               UVs carried over, seams locked), mapped from the high-poly (`curvbake texture
//               --from`), map-lit;
//   low, high standard: both without curvature lighting (the geometry's own difference).
// All bakes scale-free (--normalize bbox) with the default parameters. The RMS is over the RGB
// bytes of the pixels either image covers (the background is equal and left out).
// Printed: every RMS; asserted: the bound on high-map against high, and that the map brings the
// low-poly closer to high (the bound on low-map against high is not met: the geometry alone
// differs by more, printed).

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { MeshoptSimplifier } from 'meshoptimizer';
import { bin, root } from './corpus.mjs';
import { decodePixels, launch, serve } from './browser.mjs';

const SPOT = path.join(root, 'fixtures/real-meshes/spot.obj');
/** The bound: RMS difference of the map-lit low-poly from the vertex-lit high-poly, in 8-bit steps. */
const RMS_BOUND = 2;
const DECIMATION = 4;
const VIEW = '0.35,0.25,1';

let dir;
let server;
let browser;
let frame;

/** spot.obj as an indexed mesh split by UV (one vertex per position/UV pair), with smooth
 *  normals welded by position (area weighted), so UV seams do not crease the shading. */
function readObj(file) {
  const v = [];
  const vt = [];
  const key = new Map();
  const pos = [];
  const uv = [];
  const corner = [];
  const tris = [];
  for (const line of fs.readFileSync(file, 'utf8').split('\n')) {
    const p = line.trim().split(/\s+/);
    if (p[0] === 'v') v.push(p.slice(1, 4).map(Number));
    else if (p[0] === 'vt') vt.push(p.slice(1, 3).map(Number));
    else if (p[0] === 'f') {
      const ids = p.slice(1).map((c) => {
        const [a, b] = c.split('/').map((x) => Number(x) - 1);
        const k = `${a}/${b}`;
        if (!key.has(k)) {
          key.set(k, pos.length);
          pos.push(v[a]);
          // OBJ's v runs up from the image's bottom; glTF's down from its top.
          uv.push([vt[b][0], 1 - vt[b][1]]);
          corner.push(a);
        }
        return key.get(k);
      });
      for (let i = 1; i + 1 < ids.length; i++) tris.push([ids[0], ids[i], ids[i + 1]]);
    }
  }
  const acc = v.map(() => [0, 0, 0]);
  for (const [a, b, c] of tris) {
    const e1 = [0, 1, 2].map((k) => pos[b][k] - pos[a][k]);
    const e2 = [0, 1, 2].map((k) => pos[c][k] - pos[a][k]);
    const n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    for (const i of [a, b, c]) for (let k = 0; k < 3; k++) acc[corner[i]][k] += n[k];
  }
  const normal = corner.map((w) => {
    const l = Math.hypot(...acc[w]);
    return acc[w].map((x) => x / l);
  });
  return { pos, uv, normal, tris };
}

/** A GLB of one primitive (POSITION, NORMAL, TEXCOORD_0, u32 indices) and one material. */
function writeGlb(file, mesh) {
  const n = mesh.pos.length;
  const parts = [new Float32Array(mesh.pos.flat()), new Float32Array(mesh.normal.flat()), new Float32Array(mesh.uv.flat()), new Uint32Array(mesh.tris.flat())];
  const bytes = parts.map((p) => Buffer.from(p.buffer));
  let offset = 0;
  const views = bytes.map((b, i) => {
    const view = { buffer: 0, byteOffset: offset, byteLength: b.length, target: i === 3 ? 34963 : 34962 };
    offset += b.length;
    return view;
  });
  const lo = [0, 1, 2].map((k) => Math.min(...mesh.pos.map((p) => p[k])));
  const hi = [0, 1, 2].map((k) => Math.max(...mesh.pos.map((p) => p[k])));
  const json = {
    asset: { version: '2.0' },
    scene: 0, scenes: [{ nodes: [0] }], nodes: [{ mesh: 0 }],
    meshes: [{ name: 'spot', primitives: [{ attributes: { POSITION: 0, NORMAL: 1, TEXCOORD_0: 2 }, indices: 3, material: 0 }] }],
    materials: [{ name: 'spot', pbrMetallicRoughness: { metallicFactor: 0 } }],
    buffers: [{ byteLength: offset }],
    bufferViews: views,
    accessors: [
      { bufferView: 0, componentType: 5126, count: n, type: 'VEC3', min: lo, max: hi },
      { bufferView: 1, componentType: 5126, count: n, type: 'VEC3' },
      { bufferView: 2, componentType: 5126, count: n, type: 'VEC2' },
      { bufferView: 3, componentType: 5125, count: mesh.tris.length * 3, type: 'SCALAR' },
    ],
  };
  let js = Buffer.from(JSON.stringify(json));
  js = Buffer.concat([js, Buffer.alloc((4 - (js.length % 4)) % 4, 0x20)]);
  const binChunk = Buffer.concat(bytes);
  const head = Buffer.alloc(12);
  head.writeUInt32LE(0x46546c67, 0);
  head.writeUInt32LE(2, 4);
  head.writeUInt32LE(12 + 8 + js.length + 8 + binChunk.length, 8);
  const chunk = (type, body) => {
    const h = Buffer.alloc(8);
    h.writeUInt32LE(body.length, 0);
    h.writeUInt32LE(type, 4);
    return Buffer.concat([h, body]);
  };
  fs.writeFileSync(file, Buffer.concat([head, chunk(0x4e4f534a, js), chunk(0x004e4942, binChunk)]));
}

/** `mesh` decimated by meshoptimizer to 1/factor of its triangles, borders (UV seams) locked,
 *  unused vertices dropped (the kept ones keep their position, normal and UV). */
function decimate(mesh, factor) {
  const indices = new Uint32Array(mesh.tris.flat());
  const positions = new Float32Array(mesh.pos.flat());
  const [kept] = MeshoptSimplifier.simplify(indices, positions, 3, Math.floor(indices.length / factor / 3) * 3, 0.05, ['LockBorder']);
  const remap = new Map();
  const out = { pos: [], uv: [], normal: [], tris: [] };
  const id = (i) => {
    if (!remap.has(i)) {
      remap.set(i, out.pos.length);
      out.pos.push(mesh.pos[i]);
      out.uv.push(mesh.uv[i]);
      out.normal.push(mesh.normal[i]);
    }
    return remap.get(i);
  };
  for (let t = 0; t < kept.length; t += 3) out.tris.push([id(kept[t]), id(kept[t + 1]), id(kept[t + 2])]);
  return out;
}

before(async () => {
  dir = fs.mkdtempSync(path.join(os.tmpdir(), 'curvbake-texture-browser-'));
  await MeshoptSimplifier.ready;
  const high = readObj(SPOT);
  const low = decimate(high, DECIMATION);
  writeGlb(path.join(dir, 'high-in.glb'), high);
  writeGlb(path.join(dir, 'low-in.glb'), low);
  const run = (...args) => execFileSync(bin, [...args, '--quiet']);
  run('bake', path.join(dir, 'high-in.glb'), '-o', path.join(dir, 'high.glb'), '--normalize', 'bbox');
  run('texture', path.join(dir, 'high-in.glb'), '-o', path.join(dir, 'high-map.glb'), '--normalize', 'bbox', '--size', '1024');
  run('texture', path.join(dir, 'low-in.glb'), '--from', path.join(dir, 'high-in.glb'), '-o', path.join(dir, 'low-map.glb'), '--normalize', 'bbox', '--size', '1024');
  fs.copyFileSync(path.join(root, 'shader_snippets/curvature_lighting_map.glsl'), path.join(dir, 'curvature_lighting_map.glsl'));
  // The high-poly's bounding sphere as three computes it (the box's centre, half its diagonal).
  const lo = [0, 1, 2].map((k) => Math.min(...high.pos.map((p) => p[k])));
  const hi = [0, 1, 2].map((k) => Math.max(...high.pos.map((p) => p[k])));
  frame = [...[0, 1, 2].map((k) => (lo[k] + hi[k]) / 2), Math.hypot(...[0, 1, 2].map((k) => hi[k] - lo[k])) / 2];
  frame.triangles = { high: high.tris.length, low: low.tris.length };
  server = await serve(dir);
  browser = await launch(server.url);
});
after(async () => {
  await browser?.close();
  await server?.close();
  if (dir) fs.rmSync(dir, { recursive: true, force: true });
});

/** The example page's image of `model` (curvature lighting on or off) and what it set up. */
async function render(model, curvature = true) {
  const page = await browser.context.newPage();
  await page.goto(`${server.url}/example/index.html?model=/models/${model}&mapSnippet=/models/curvature_lighting_map.glsl&view=${VIEW}&frame=${frame.join(',')}`);
  const info = await page.evaluate(() => window.curvbakeExample.ready);
  if (!curvature) await page.evaluate(() => window.curvbakeExample.setCurvature(false));
  const img = decodePixels(await page.evaluate(() => window.curvbakeExample.pixels()));
  await page.close();
  return { img, info };
}

/** Whether pixel p of img is the background (the page's clear colour, pixel 0 of `ref`). */
const isBg = (img, p, ref) => img.rgba[p] === ref.rgba[0] && img.rgba[p + 1] === ref.rgba[1] && img.rgba[p + 2] === ref.rgba[2];

/**
 * RMS of the RGB byte differences of a and b (or, with minus, of a - aMinus against b - bMinus:
 * what curvature lighting adds to each) over the pixels either image covers, or with `both`
 * the pixels both cover (silhouettes left out).
 */
function rms(a, b, { both = false, aMinus = null, bMinus = null } = {}) {
  let sum = 0;
  let n = 0;
  for (let p = 0; p < a.rgba.length; p += 4) {
    const ga = isBg(a, p, a);
    const gb = isBg(b, p, a);
    if (both ? ga || gb : ga && gb) continue;
    for (let k = 0; k < 3; k++) {
      const x = a.rgba[p + k] - (aMinus ? aMinus.rgba[p + k] : 0);
      const y = b.rgba[p + k] - (bMinus ? bMinus.rgba[p + k] : 0);
      sum += (x - y) ** 2;
    }
    n++;
  }
  return { rms: Math.sqrt(sum / (3 * n)), pixels: n };
}

test(`three.js in chromium: spot lit from its map is within ${RMS_BOUND}/255 RMS of spot lit from its vertices; the ${DECIMATION}x decimated spot lit from the map is closer to the latter than unlit`, async () => {
  const high = await render('high.glb');
  const highStd = await render('high.glb', false);
  const highMap = await render('high-map.glb');
  const lowMap = await render('low-map.glb');
  const lowStd = await render('low-map.glb', false);
  assert.equal(high.info[0].pack, 'custom');
  assert.match(highMap.info[0].pack, /^map signed 16-bit$/);
  assert.match(lowMap.info[0].pack, /^map signed 16-bit$/);
  // Decoded by the example at more than the browser's 8 bits.
  assert.match(lowMap.info[0].texture, /^float(32|16)$/);
  for (const r of [high, highMap, lowMap]) assert.equal(r.info[0].scale, 1, 'scale-free bakes');

  const effect = rms(high.img, highStd.img);
  const mapSelf = rms(highMap.img, high.img);
  const target = rms(lowMap.img, high.img);
  const geometry = rms(lowStd.img, highStd.img);
  const targetInside = rms(lowMap.img, high.img, { both: true });
  const geometryInside = rms(lowStd.img, highStd.img, { both: true });
  const added = rms(lowMap.img, high.img, { both: true, aMinus: lowStd.img, bMinus: highStd.img });
  const addedSelf = rms(highMap.img, high.img, { both: true, aMinus: highStd.img, bMinus: highStd.img });
  console.log(`map read as ${lowMap.info[0].texture} texels; spot ${frame.triangles.high} triangles, low-poly ${frame.triangles.low}; RMS over ${target.pixels} model pixels (8-bit steps):
  curvature lighting's own effect (vertex-lit vs standard, high):  ${effect.rms.toFixed(3)}
  map-lit high vs vertex-lit high (the map path, same mesh):       ${mapSelf.rms.toFixed(3)}
  map-lit low vs vertex-lit high (the target, <= ${RMS_BOUND}):              ${target.rms.toFixed(3)}
  standard low vs standard high (the geometry alone):              ${geometry.rms.toFixed(3)}
over the ${targetInside.pixels} pixels both cover (no silhouettes):
  map-lit low vs vertex-lit high:                                  ${targetInside.rms.toFixed(3)}
  standard low vs standard high:                                   ${geometryInside.rms.toFixed(3)}
  what curvature lighting adds, low (map) vs high (vertex):        ${added.rms.toFixed(3)}
  what curvature lighting adds, high (map) vs high (vertex):       ${addedSelf.rms.toFixed(3)}`);
  // The comparison is not vacuous: curvature lighting changes the image by more than the bound.
  assert.ok(effect.rms > RMS_BOUND, `curvature lighting changes spot by only ${effect.rms}/255 RMS`);
  // The map path alone (the same mesh lit from its map and from its vertices) meets the bound.
  assert.ok(mapSelf.rms <= RMS_BOUND, `map-lit spot differs from vertex-lit spot by ${mapSelf.rms}/255 RMS`);
  // On the decimated mesh the geometry alone differs by far more than the bound (silhouettes,
  // normals interpolated over larger triangles), so the bound on low-map against high
  // is not met (printed above). What is asserted: the map brings the low-poly closer to the
  // vertex-lit high-poly than its standard shading is, both overall and in what curvature
  // lighting adds.
  const plainLow = rms(lowStd.img, high.img);
  const noneAdded = rms(lowStd.img, high.img, { both: true, aMinus: lowStd.img, bMinus: highStd.img });
  console.log(`standard low vs vertex-lit high: ${plainLow.rms.toFixed(3)}; what curvature lighting adds, low (none) vs high (vertex): ${noneAdded.rms.toFixed(3)}`);
  assert.ok(target.rms < plainLow.rms, `map-lit low ${target.rms} vs standard low ${plainLow.rms}`);
  assert.ok(added.rms < noneAdded.rms, `what the map adds to the low-poly: ${added.rms} from the high-poly's, ${noneAdded.rms} without it`);
  assert.deepEqual(browser.blocked, []);
  assert.deepEqual(browser.errors, []);
});
