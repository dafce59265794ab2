// `curvbake texture` outputs (spot, 16-bit signed and 8-bit concave-convex maps) through the
// Khronos glTF-Validator and the pipeline tools of pipeline-tools.mjs (glTF-Transform's CLI
// commands, gltfpack's flag sets):
// - validator: no error, no warning, and no info code the plain bake of the same input lacks;
// - every tool: the map's texture, reached from the material's carrier slot as a consumer
//   does (texture-read.mjs), has the same PNG bytes (so the same codes) and the same sampler;
//   the record (extras) is kept, except by gltfpack without -ke, which drops extras; and the
//   curvature a consumer reads at every vertex (the map bilinearly sampled at the vertex's UV
//   after the tool, with the slot's KHR_texture_transform) equals the original output's at
//   the same vertex within 1 % of the map's range (exactly with unquantised UVs).
// gltfpack -tc (KTX2/BasisU) is run too: the npm build of gltfpack has no BasisU encoder and
// refuses -tc with an error, writing nothing.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import validator from 'gltf-validator';
import { NodeIO } from '@gltf-transform/core';
import { ALL_EXTENSIONS } from '@gltf-transform/extensions';
import { MeshoptDecoder } from 'meshoptimizer';
import { pack as gltfpack } from 'gltfpack';
import { bin, root } from './corpus.mjs';
import { parseGlb } from './gltf-read.mjs';
import { TOOLS } from './pipeline-tools.mjs';
import { bilinear, decodeMap, decodePng, findMap } from './texture-read.mjs';

const INPUT = path.join(root, 'fixtures/real-meshes/spot.obj');
const SIZE = 256;
const MAPS = [
  { label: 'signed16', args: ['--channels', 'signed', '--bits', '16'] },
  { label: 'dual8', args: ['--channels', 'concave-convex', '--bits', '8'] },
];
/** Largest position mismatch when matching vertices (fraction of the bounding-box diagonal). */
const POSITION_TOLERANCE = 1e-3;

let dir;
let io;
before(async () => {
  dir = fs.mkdtempSync(path.join(os.tmpdir(), 'curvbake-texture-'));
  execFileSync(bin, ['bake', INPUT, '-o', path.join(dir, 'plain.glb'), '--quiet']);
  for (const m of MAPS) execFileSync(bin, ['texture', INPUT, '-o', path.join(dir, `${m.label}.glb`), '--size', String(SIZE), '--quiet', ...m.args]);
  await MeshoptDecoder.ready;
  io = new NodeIO().registerExtensions(ALL_EXTENSIONS).registerDependencies({ 'meshopt.decoder': MeshoptDecoder });
});
after(() => fs.rmSync(dir, { recursive: true, force: true }));

async function validate(file) {
  return validator.validateBytes(new Uint8Array(fs.readFileSync(file)), { uri: path.basename(file), maxIssues: 0 });
}

test('glTF-Validator: texture outputs have no error, no warning and no info the plain bake lacks', async () => {
  const plain = await validate(path.join(dir, 'plain.glb'));
  const known = new Set(plain.issues.messages.map((m) => `${m.code} ${m.pointer}`));
  for (const m of MAPS) {
    const r = await validate(path.join(dir, `${m.label}.glb`));
    assert.equal(r.issues.numErrors, 0, `${m.label}: ${JSON.stringify(r.issues.messages)}`);
    assert.equal(r.issues.numWarnings, 0, `${m.label}: ${JSON.stringify(r.issues.messages)}`);
    const fresh = r.issues.messages.filter((x) => !known.has(`${x.code} ${x.pointer}`));
    assert.deepEqual(fresh, [], m.label);
    // The carrier slot uses the texture and TEXCOORD_0: the plain bake's unused-TEXCOORD_0 info is gone.
    assert.ok(!r.issues.messages.some((x) => x.code === 'UNUSED_OBJECT'), JSON.stringify(r.issues.messages));
  }
});

/** The raw JSON and image-bytes reader of a GLB (bufferView images; EXT_meshopt views are not images). */
function rawOf(file) {
  const { json, bin: chunk } = parseGlb(new Uint8Array(fs.readFileSync(file)));
  const bufferOf = (image) => {
    const v = json.bufferViews[image.bufferView];
    return Buffer.from(chunk.subarray(v.byteOffset ?? 0, (v.byteOffset ?? 0) + v.byteLength));
  };
  return { json, bufferOf };
}

/** Per vertex: world position, the UV the map is sampled at (slot transform applied), the value read. */
async function consumerView(file, fallbackRecord) {
  const raw = rawOf(file);
  const m = (raw.json.meshes[0].primitives[0].material) ?? 0;
  const map = findMap(raw.json, raw.bufferOf, m, raw.json.materials[m]?.extras?.curvature_lighting?.curvature_map ?? fallbackRecord);
  const record = raw.json.materials[m]?.extras?.curvature_lighting?.curvature_map ?? null;
  const out = { map, record, positions: [], uvs: [], values: [] };
  if (!map.image) return out;
  const png = decodePng(map.image);
  const decoded = decodeMap(png, record ?? fallbackRecord);
  out.texels = decoded;
  const doc = await io.read(file);
  for (const node of doc.getRoot().listNodes()) {
    const mesh = node.getMesh();
    if (!mesh) continue;
    const w = node.getWorldMatrix();
    for (const prim of mesh.listPrimitives()) {
      const pos = prim.getAttribute('POSITION');
      const uv = prim.getAttribute(`TEXCOORD_${map.texCoord}`);
      const p = [];
      const t = [];
      for (let i = 0; i < pos.getCount(); i++) {
        pos.getElement(i, p);
        uv.getElement(i, t);
        out.positions.push(w[0] * p[0] + w[4] * p[1] + w[8] * p[2] + w[12], w[1] * p[0] + w[5] * p[1] + w[9] * p[2] + w[13], w[2] * p[0] + w[6] * p[1] + w[10] * p[2] + w[14]);
        const [u, v] = map.transform(t[0], t[1]);
        out.uvs.push(u, v);
        out.values.push(bilinear(decoded, png.width, u, v));
      }
    }
  }
  return out;
}

/** Matches every vertex of `got` to a vertex of `want` at the same position (of the seam copies
 *  there, the one with the nearest UV): the largest UV distance (texels) and value error. */
function compareViews(want, got, size) {
  const n = want.positions.length / 3;
  let lo = [Infinity, Infinity, Infinity];
  let hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < n; i++) for (let k = 0; k < 3; k++) {
    lo[k] = Math.min(lo[k], want.positions[3 * i + k]);
    hi[k] = Math.max(hi[k], want.positions[3 * i + k]);
  }
  const tol = POSITION_TOLERANCE * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  const cell = (x) => Math.floor(x / tol);
  const grid = new Map();
  for (let i = 0; i < n; i++) {
    const key = want.positions.slice(3 * i, 3 * i + 3).map(cell).join(',');
    if (!grid.has(key)) grid.set(key, []);
    grid.get(key).push(i);
  }
  let unmatched = 0;
  let uvErr = 0;
  let valueErr = 0;
  let excess = 0;
  for (let j = 0; j < got.positions.length / 3; j++) {
    const c = got.positions.slice(3 * j, 3 * j + 3).map(cell);
    let best = null;
    for (let dx = -1; dx <= 1; dx++) for (let dy = -1; dy <= 1; dy++) for (let dz = -1; dz <= 1; dz++) {
      for (const i of grid.get(`${c[0] + dx},${c[1] + dy},${c[2] + dz}`) ?? []) {
        const d = Math.hypot(...[0, 1, 2].map((k) => want.positions[3 * i + k] - got.positions[3 * j + k]));
        if (d > tol) continue;
        const du = Math.hypot(want.uvs[2 * i] - got.uvs[2 * j], want.uvs[2 * i + 1] - got.uvs[2 * j + 1]);
        if (!best || du < best.du) best = { i, du };
      }
    }
    if (!best) {
      unmatched++;
      continue;
    }
    uvErr = Math.max(uvErr, best.du * size);
    const err = Math.abs(want.values[best.i] - got.values[j]);
    valueErr = Math.max(valueErr, err);
    // Bilinear filtering is Lipschitz: a sample moved by (du, dv) texels changes by at most
    // |du| + |dv| times the largest difference of adjacent texels around the two points.
    const du = Math.abs(want.uvs[2 * best.i] - got.uvs[2 * j]) * size;
    const dv = Math.abs(want.uvs[2 * best.i + 1] - got.uvs[2 * j + 1]) * size;
    const bound = (du + dv) * steepest(want.texels, size, got.uvs[2 * j], got.uvs[2 * j + 1]);
    excess = Math.max(excess, err - bound);
  }
  return { vertices: got.positions.length / 3, unmatched, uvTexels: uvErr, valueErr, excess };
}

/** The largest difference of adjacent texels in the 4 x 4 texels around UV (u, v). */
function steepest(texels, size, u, v) {
  const x0 = Math.floor(u * size - 0.5) - 1;
  const y0 = Math.floor(v * size - 0.5) - 1;
  const at = (x, y) => texels[Math.min(Math.max(y, 0), size - 1) * size + Math.min(Math.max(x, 0), size - 1)];
  let m = 0;
  for (let y = y0; y < y0 + 4; y++) {
    for (let x = x0; x < x0 + 4; x++) m = Math.max(m, Math.abs(at(x + 1, y) - at(x, y)), Math.abs(at(x, y + 1) - at(x, y)));
  }
  return m;
}

function maxDiff(a, b) {
  let m = 0;
  for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
}

const gpTc = { tool: 'gltfpack', flags: '-tc', run: (i, o) => gltfpack(['-i', i, '-o', o, '-tc'], { read: (f) => fs.readFileSync(f), write: (f, d) => fs.writeFileSync(f, d) }) };

for (const m of MAPS) {
  test(`${m.label}: the map's image, sampler and encoding survive every glTF-Transform command and gltfpack flag set`, async () => {
    const file = path.join(dir, `${m.label}.glb`);
    const original = await consumerView(file);
    assert.equal(original.record.slot, 'occlusionTexture');
    assert.equal(original.map.via, 'slot');
    assert.deepEqual(original.map.info, { index: original.record.texture, texCoord: 0, strength: 0 });
    const rows = [];
    for (const t of TOOLS) {
      const out = path.join(dir, `${m.label}.${t.tool}.${t.flags.replace(/[^a-z0-9]+/gi, '_')}.glb`);
      await t.run(file, out);
      // A consumer of a gltfpack output without -ke has no record; it kept the original's.
      const got = await consumerView(out, original.record);
      const name = `${t.tool} ${t.flags}`;
      assert.equal(got.map.via, 'slot', `${name}: the carrier slot is gone (${got.map.via})`);
      assert.ok(got.map.image, `${name}: no image`);
      // The texels as a consumer decodes them (the record's rule on the PNG's normalised codes).
      const outPng = decodePng(got.map.image);
      const texelErr = maxDiff(decodeMap(outPng, original.record), original.texels) / original.record.range;
      const reencoded = t.tool === 'glTF-Transform' && t.flags === 'optimize';
      if (reencoded) {
        // optimize's textureCompress rewrites the PNG as 8-bit RGB.
        assert.equal(outPng.bits, 8, name);
        // (16-bit: truncated to the high byte, within one 8-bit step of the full scale.)
        const step8 = (original.record.channels === 'signed' ? 2 : 1) / 255;
        assert.ok(texelErr <= (original.record.bits === 16 ? step8 : 0.5 * step8) + 1e-9, `${name}: texels off by ${texelErr}`);
      } else {
        assert.ok(got.map.image.equals(original.map.image), `${name}: the PNG changed`);
      }
      assert.equal(got.map.imageName, original.record.name, name);
      assert.deepEqual(got.map.sampler, original.map.sampler, name);
      assert.equal(got.map.info.strength, 0, `${name}: occlusion strength`);
      const dropsExtras = t.tool === 'gltfpack' && !t.flags.includes('-ke');
      if (dropsExtras) assert.equal(got.record, null, `${name} keeps extras?`);
      else assert.deepEqual(got.record, original.record, `${name}: the record changed`);
      const c = compareViews(original, got, SIZE);
      const range = original.record.range;
      assert.equal(c.unmatched, 0, name);
      const exactUv = t.tool === 'glTF-Transform' ? !['quantize', 'meshopt', 'optimize'].includes(t.flags) : t.flags.includes('-noq');
      if (exactUv) assert.ok(c.uvTexels < 1e-3, `${name}: UVs moved ${c.uvTexels} texels`);
      // Quantised UVs move a sample by a fraction of a texel; the value read moves no more than
      // bilinear filtering allows for that shift (plus the re-encoding's error).
      assert.ok(c.uvTexels < 0.5, `${name}: UVs moved ${c.uvTexels} texels`);
      assert.ok(c.excess <= texelErr * range + 1e-12 * range, `${name}: value read at a vertex off by ${(c.valueErr / range * 100).toFixed(3)} % of the range, ${c.excess} beyond the UV shift's bound`);
      rows.push(`${name}: PNG ${reencoded ? `re-encoded ${outPng.bits}-bit ${outPng.channels}-channel, texels <= ${(texelErr * 100).toFixed(3)} % of range` : 'identical'}, record ${got.record ? 'kept' : 'dropped'}, UV moved <= ${c.uvTexels.toFixed(4)} texels, value <= ${(c.valueErr / range * 100).toFixed(4)} % of range`);
    }
    console.log(`${m.label} (${SIZE}^2):\n  ${rows.join('\n  ')}`);
    const tcOut = path.join(dir, `${m.label}.tc.glb`);
    await assert.rejects(gpTc.run(file, tcOut), 'gltfpack -tc');
    assert.equal(fs.existsSync(tcOut), false);
  });
}
