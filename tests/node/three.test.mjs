// three.js GLTFLoader (in Node) loads every output of the bake corpus and exposes the baked
// curvature under the name three gives it, with exactly the values in the file: compared
// element by element (float32-exact) with values decoded independently from the output's bytes
// (gltf-read.mjs). Also checks, on the decoded values, what makes them trustworthy to a user:
// finite, accessor min/max exact, the --report's range, the extras' recorded range, and no seam:
// vertices at one position in a mesh carry one value.

import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { assertCleanRefusal, bakeCorpus, mayRefuse, removeCorpus, THREE_NAMES } from './corpus.mjs';
import { readAsset, readAccessor } from './gltf-read.mjs';
import { loadWithThree } from './three-node.mjs';

const corpus = bakeCorpus();
after(() => removeCorpus(corpus.dir));

/** three's geometry attribute name for a glTF attribute name (GLTFLoader lowercases unknowns). */
function threeName(gltfName) {
  return THREE_NAMES[gltfName] ?? gltfName.toLowerCase();
}

/** The curvature channel of a packed attribute: custom -> the value, texcoord -> x, color -> r/g/b/a. */
function channelOf(record) {
  const pack = record.pack ?? 'custom';
  if (pack.startsWith('color:')) return 'rgba'.indexOf(pack.slice(6));
  return 0;
}

test('three.js names: _CURVATURE is exposed lowercased as _curvature', () => {
  assert.equal(threeName('_CURVATURE'), '_curvature');
  assert.equal(threeName('_CURVATURE_PRINCIPAL'), '_curvature_principal');
  assert.equal(threeName('TEXCOORD_1'), 'uv1');
  assert.equal(threeName('COLOR_0'), 'color');
});

for (const entry of corpus.entries) {
  test(`three.js GLTFLoader: ${entry.label}`, async () => {
    if (!entry.result.ok && mayRefuse(entry)) return assertCleanRefusal(assert, entry);
    assert.ok(entry.result.ok, `bake failed (exit ${entry.result.status}): ${entry.result.stderr}`);
    const asset = readAsset(entry.output);
    const gltf = await loadWithThree(entry.output);
    const report = JSON.parse(fs.readFileSync(entry.report, 'utf8'));

    // Every three.js mesh that comes from a baked primitive.
    const meshes = [];
    gltf.scene.traverse((o) => {
      if (o.isMesh) meshes.push(o);
    });
    let checked = 0;
    const seen = new Set();
    for (const mesh of meshes) {
      const assoc = gltf.parser.associations.get(mesh);
      assert.ok(assoc && assoc.meshes !== undefined, `three mesh ${mesh.name} has a glTF association`);
      const key = `${assoc.meshes}/${assoc.primitives}`;
      const prim = asset.json.meshes[assoc.meshes].primitives[assoc.primitives];
      const record = prim.extras?.curvbake;
      if (!record) continue;
      if (seen.has(key)) continue; // one glTF mesh instanced by several nodes
      seen.add(key);

      // The record points at the attribute, and the attribute at the record's accessor.
      assert.equal(prim.attributes[record.attribute], record.accessor, `${key}: extras.curvbake.accessor`);
      const expected = readAccessor(asset, record.accessor);
      const attr = mesh.geometry.getAttribute(threeName(record.attribute));
      assert.ok(attr, `${key}: three exposes '${threeName(record.attribute)}' (attributes: ${Object.keys(mesh.geometry.attributes)})`);
      assert.equal(attr.count, expected.count, `${key}: count`);
      assert.equal(attr.itemSize, expected.width, `${key}: item size`);
      for (let i = 0; i < attr.count; i++) {
        for (let k = 0; k < attr.itemSize; k++) {
          const got = attr.getComponent(i, k);
          const want = Math.fround(expected.values[i * expected.width + k]);
          if (got !== want) assert.fail(`${key}: vertex ${i} component ${k}: three ${got} != file ${want}`);
        }
      }
      // three turns on vertexColors whenever COLOR_0 exists: with --pack color:* the curvature
      // tints the material unless the app turns it off (docs/engines.md).
      if (record.attribute === 'COLOR_0') assert.equal(mesh.material.vertexColors, true, `${key}: vertexColors`);
      // Principal curvatures too, when written.
      const principalName = Object.keys(prim.attributes).find((n) => n.endsWith('_PRINCIPAL'));
      if (principalName) {
        const p = readAccessor(asset, prim.attributes[principalName]);
        const pa = mesh.geometry.getAttribute(threeName(principalName));
        assert.ok(pa, `${key}: three exposes ${threeName(principalName)}`);
        assert.equal(pa.itemSize, 2);
        for (let i = 0; i < pa.count; i++) {
          assert.equal(pa.getComponent(i, 0), Math.fround(p.values[2 * i]));
          assert.equal(pa.getComponent(i, 1), Math.fround(p.values[2 * i + 1]));
          assert.ok(p.values[2 * i] >= p.values[2 * i + 1], `${key}: k1 >= k2 at vertex ${i}`);
        }
      }

      // Morph deltas (--morph-targets): in the file per target, but three.js only loads
      // POSITION/NORMAL/COLOR_0 morph attributes, so it drops them (docs/engines.md).
      for (const [t, target] of (prim.targets ?? []).entries()) {
        if (target[record.attribute] === undefined) continue;
        const delta = readAccessor(asset, target[record.attribute]);
        assert.equal(delta.count, expected.count, `${key}: target ${t} delta count`);
        assert.ok(delta.values.every(Number.isFinite), `${key}: target ${t} delta finite`);
        const morphNames = Object.keys(mesh.geometry.morphAttributes);
        assert.ok(morphNames.every((n) => ['position', 'normal', 'color'].includes(n)), `three morph attributes: ${morphNames}`);
      }

      // The values themselves: finite, and the accessor's min/max exact (spec requirement for
      // engines that use them for quantisation or culling).
      const ch = channelOf(record);
      const values = [];
      for (let i = 0; i < expected.count; i++) values.push(expected.values[i * expected.width + ch]);
      assert.ok(values.every(Number.isFinite), `${key}: finite`);
      const acc = asset.json.accessors[record.accessor];
      if (acc.min) {
        for (let k = 0; k < expected.width; k++) {
          let lo = Infinity;
          let hi = -Infinity;
          for (let i = 0; i < expected.count; i++) {
            lo = Math.min(lo, expected.values[i * expected.width + k]);
            hi = Math.max(hi, expected.values[i * expected.width + k]);
          }
          // === (not Object.is): a stored -0 may be summarised as 0.
          assert.ok(acc.min[k] === lo, `${key}: accessor min[${k}] ${acc.min[k]} vs data ${lo}`);
          assert.ok(acc.max[k] === hi, `${key}: accessor max[${k}] ${acc.max[k]} vs data ${hi}`);
        }
      }
      // The curvature range recorded in extras, through the recorded decoding (color packing
      // stores H affinely remapped into [0, 1]: H = stored * scale + offset).
      // The fixed scale-free code of color1/portable (record.code) decodes from r and g alone
      // (docs/output-format.md), within its quantisation bound.
      const enc = record.encoding ?? { scale: 1, offset: 0 };
      const fixed = record.code !== undefined;
      const w = expected.width;
      const curv = fixed
        ? Array.from({ length: expected.count }, (_, i) => {
            const q = Math.round(255 * expected.values[i * w]) * 256 + Math.round(255 * expected.values[i * w + 1]);
            return Math.sinh(((2 * q) / 65535 - 1) * Math.asinh(1e4));
          })
        : values.map((v) => v * enc.scale + enc.offset);
      const lo = Math.min(...curv);
      const hi = Math.max(...curv);
      const big = Math.max(Math.abs(record.range.min), Math.abs(record.range.max));
      // float32 storage: relative 2^-24 of the stored magnitude, times the scale; the fixed
      // code: its documented step bound.
      const tol = fixed
        ? (1.001 * Math.asinh(1e4)) / 65535 * Math.sqrt(1 + big * big)
        : 1e-6 * (Math.abs(enc.scale) + Math.abs(enc.offset) + Math.abs(record.range.min) + Math.abs(record.range.max));
      assert.ok(Math.abs(lo - record.range.min) <= tol, `${key}: range.min ${record.range.min} vs decoded ${lo}`);
      assert.ok(Math.abs(hi - record.range.max) <= tol, `${key}: range.max ${record.range.max} vs decoded ${hi}`);
      // And the --report agrees with the file for this primitive.
      const rp = report.primitives.find((r) => r.mesh === assoc.meshes && r.primitive === assoc.primitives);
      assert.ok(rp, `${key}: primitive in --report`);
      assert.equal(rp.vertices, expected.count, `${key}: report vertex count`);
      checked++;
    }
    assert.ok(checked > 0, 'at least one baked primitive checked');

    // No seam: within a glTF mesh, vertices at one position (split for UVs/normals/materials)
    // carry one curvature. Decoded from the file, over all primitives of each mesh.
    asset.json.meshes.forEach((m, mi) => {
      const at = new Map();
      m.primitives.forEach((p, pi) => {
        const record = p.extras?.curvbake;
        if (!record) return;
        const pos = readAccessor(asset, p.attributes.POSITION);
        const val = readAccessor(asset, record.accessor);
        const ch = channelOf(record);
        for (let i = 0; i < pos.count; i++) {
          const k = `${pos.values[3 * i]},${pos.values[3 * i + 1]},${pos.values[3 * i + 2]}`;
          const v = val.values[i * val.width + ch];
          if (!at.has(k)) at.set(k, { v, where: `${pi}:${i}` });
          else assert.equal(v, at.get(k).v, `mesh ${mi}: seam at ${k} (${at.get(k).where} vs ${pi}:${i})`);
        }
      });
    });
  });
}

test('OBJ seams: spot bakes split vertices to equal curvature (non-trivial check)', async () => {
  const entry = corpus.entries.find((e) => e.label === 'fixtures/real-meshes/spot.obj [glb]');
  assert.ok(entry?.result.ok, 'spot baked');
  const asset = readAsset(entry.output);
  const p = asset.json.meshes[0].primitives[0];
  const pos = readAccessor(asset, p.attributes.POSITION);
  const distinct = new Set();
  for (let i = 0; i < pos.count; i++) distinct.add(`${pos.values[3 * i]},${pos.values[3 * i + 1]},${pos.values[3 * i + 2]}`);
  // The seam check above only means something if there are split vertices.
  assert.ok(pos.count - distinct.size > 100, `${pos.count} vertices, ${distinct.size} positions`);
  const gltf = await loadWithThree(entry.output);
  let mesh;
  gltf.scene.traverse((o) => {
    if (o.isMesh) mesh = o;
  });
  const c = mesh.geometry.getAttribute('_curvature').array;
  const spread = Math.max(...c) - Math.min(...c);
  assert.ok(spread > 0, 'curvature varies over the cow');
  assert.equal(path.extname(entry.output), '.glb');
});
