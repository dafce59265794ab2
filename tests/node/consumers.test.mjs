// Engines reading curvbake's output, for every pack mode (packs.mjs): three.js GLTFLoader and
// Babylon.js (NullEngine, @babylonjs/loaders). Each consumer's values are decoded the way an
// application would (three: geometry attribute + the record GLTFLoader puts in
// geometry.userData; Babylon: vertex data kind) and compared per vertex, matched by position,
// with the reference custom bake. The asserted facts are the engine table of docs/engines.md.

import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { THREE_NAMES } from './corpus.mjs';
import { PACKS, bakePacks, boundOf, compareByPosition, decodeSlack, decodedValues, labelOf } from './packs.mjs';
import { loadWithThree } from './three-node.mjs';

const baked = bakePacks();
after(() => fs.rmSync(baked.dir, { recursive: true, force: true }));

const threeName = (semantic) => THREE_NAMES[semantic] ?? semantic.toLowerCase();

/** Compares decoded baked values with the reference: within the pack's design bound plus f32 rounding. */
function check(values, positions, row, record) {
  const c = compareByPosition(baked.reference, positions, values, 0, record.normalization.factor, boundOf(row, record));
  assert.equal(c.unmatched, 0, 'every vertex at a reference position');
  assert.equal(c.count, baked.reference.values.length, 'as many vertices as the bake');
  assert.ok(c.excess <= decodeSlack(record, baked.reference), `max error ${c.maxAbs} beyond the pack's bound (${JSON.stringify(c.worst)})`);
  return c;
}

for (const row of PACKS) {
  test(`three.js GLTFLoader keeps --pack ${labelOf(row)} (matched by position, decoded with geometry.userData.curvbake)`, async () => {
    const gltf = await loadWithThree(baked.outputs.get(row.pack));
    const meshes = [];
    gltf.scene.traverse((o) => o.isMesh && meshes.push(o));
    assert.equal(meshes.length, 1);
    const g = meshes[0].geometry;
    const record = g.userData.curvbake;
    assert.equal(record?.pack, row.pack, 'GLTFLoader puts the primitive record in geometry.userData');
    const attr = g.getAttribute(threeName(row.semantic));
    assert.ok(attr, `three exposes ${threeName(row.semantic)} (has ${Object.keys(g.attributes)})`);
    check(decodedValues(attr.array, attr.itemSize, row, record), g.getAttribute('position').array, row, record);
    if (row.semantic === 'COLOR_0') assert.equal(meshes[0].material.vertexColors, true, 'COLOR_0 turns on vertexColors: the pack tints the material');
  });
}

// Babylon.js 9 in Node: the whole core is imported once (about 5 s).
let babylon = null;
async function babylonLoad(file) {
  if (!babylon) {
    const BABYLON = await import('@babylonjs/core');
    await import('@babylonjs/loaders/glTF/index.js');
    BABYLON.Logger.LogLevels = BABYLON.Logger.ErrorLogLevel;
    babylon = { BABYLON, engine: new BABYLON.NullEngine() };
  }
  const { BABYLON, engine } = babylon;
  const scene = new BABYLON.Scene(engine);
  const res = await BABYLON.ImportMeshAsync(new Uint8Array(fs.readFileSync(file)), scene, { pluginExtension: '.glb' });
  const meshes = res.meshes.filter((m) => m.getTotalVertices() > 0);
  return { scene, meshes };
}
after(() => babylon?.engine.dispose());

// Babylon's vertex-data kind for a glTF semantic (its glTF loader's table); custom
// underscore attributes have none: the loader does not load them.
const BABYLON_KIND = { TEXCOORD_0: 'uv', TEXCOORD_1: 'uv2', TEXCOORD_2: 'uv3', COLOR_0: 'color' }; // measured: COLOR_1 has none
const BABYLON_ITEM = { uv: 2, uv2: 2, uv3: 2, color: 4 };

for (const row of PACKS) {
  const kind = BABYLON_KIND[row.semantic];
  test(`Babylon.js NullEngine: --pack ${labelOf(row)} ${kind ? `survives as '${kind}', exactly` : 'is dropped'}`, async () => {
    const { scene, meshes } = await babylonLoad(baked.outputs.get(row.pack));
    try {
      assert.equal(meshes.length, 1);
      const m = meshes[0];
      const kinds = m.getVerticesDataKinds();
      // Primitive extras are invisible in Babylon: the record (and colour decode constants)
      // must come from elsewhere; here from the file itself.
      assert.equal(JSON.stringify(m.metadata ?? {}).includes('curvbake'), false, 'Babylon exposes no primitive extras');
      if (!kind) {
        assert.deepEqual(kinds.filter((k) => !['position', 'normal', 'uv', 'color'].includes(k)), [], `Babylon drops ${row.semantic}: kinds ${kinds}`);
        return;
      }
      assert.ok(kinds.includes(kind), `kinds ${kinds}`);
      const record = baked.records.get(row.pack);
      const data = m.getVerticesData(kind);
      assert.equal(data.length, BABYLON_ITEM[kind] * m.getTotalVertices());
      check(decodedValues(data, BABYLON_ITEM[kind], row, record), m.getVerticesData('position'), row, record);
      // COLOR_0 is VEC4, so Babylon turns on vertex alpha (blending) for every colour pack.
      if (kind === 'color') assert.equal(m.hasVertexAlpha, true, 'Babylon flags the mesh as having vertex alpha');
    } finally {
      scene.dispose();
    }
  });
}

// The three.js example's decoding (examples/threejs/curvature-lighting.mjs), in Node: every pack
// gives the same `_curvature` as the custom bake (matched by position), and the scale follows
// the record's normalisation.
import { BufferAttribute } from 'three';
import { useBakedCurvature, curvatureScale } from '../../examples/threejs/curvature-lighting.mjs';

for (const row of PACKS) {
  test(`three.js example: useBakedCurvature decodes --pack ${labelOf(row)} to the baked value`, async () => {
    const gltf = await loadWithThree(baked.outputs.get(row.pack));
    let g;
    gltf.scene.traverse((o) => o.isMesh && (g = o.geometry));
    const record = useBakedCurvature(g, BufferAttribute);
    assert.equal(record.pack, row.pack);
    const h = g.getAttribute('_curvature');
    assert.equal(h.itemSize, 1);
    check(h.array, g.getAttribute('position').array, row, record);
  });
}

test('three.js example: curvatureScale from the record; a missing record or unknown mode is a clear error', () => {
  assert.equal(curvatureScale({ normalization: { mode: 'none', factor: 1 } }, 2.5), 2.5);
  assert.equal(curvatureScale({ normalization: { mode: 'bbox', factor: 3.1 } }, 2.5), 1);
  assert.equal(curvatureScale({ normalization: { mode: 'length=2', factor: 2 } }, 2.5), 1);
  assert.throws(() => curvatureScale({ normalization: { mode: 'none' } }, NaN), /diagonal/);
  assert.throws(() => curvatureScale({ normalization: { mode: 'weird' } }, 1), /unknown normalization mode 'weird'/);
  const g = { userData: {} };
  assert.throws(() => useBakedCurvature(g, BufferAttribute), /no extras.curvbake record/);
});

test('three.js example: a raw bake in world units is scaled by the world-space diagonal', () => {
  const rec = { normalization: { mode: 'none', factor: 1 }, space: { mode: 'world', scale: 0.01, instances: 1 } };
  assert.equal(curvatureScale(rec, 200), 2);
  assert.equal(curvatureScale({ ...rec, space: { mode: 'mesh' } }, 200), 200);
});
