// The pack modes the consumer tests (three.js, Babylon.js, the pipeline tools, the browser) run,
// one row per `--pack` mode, and the shared machinery to check a consumer's values against the
// bake: a reference bake (the custom float attribute) and a position index, so a consumer's
// vertices are matched to the reference by position (tools reorder, weld, simplify and quantise
// vertices), never by index.
//
// A new pack mode is one row of PACKS:
//   pack:      the --pack argument
//   semantic:  the glTF attribute it writes ('_CURVATURE' for custom)
//   component: which component of that attribute holds the value
//   decode:    (stored, record) -> H; `record` is the primitive's extras.curvbake (null when a
//              tool dropped it); throws when the value cannot be decoded without the record
//   bound:     the decode error the mode allows by design, as a fraction of the value range
//              (0: float storage, exact up to the f32 rounding of the decode)

import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { bake, bin, root } from './corpus.mjs';
import { readAccessor, readAsset } from './gltf-read.mjs';

const affine = (channel) => ({
  pack: `color:${channel}`,
  semantic: 'COLOR_0',
  component: 'rgba'.indexOf(channel),
  needsRecord: true,
  decode: (stored, record) => {
    const e = record?.encoding;
    if (!e || !Number.isFinite(e.scale) || !Number.isFinite(e.offset)) throw new Error('color pack: decode constants (extras.curvbake.encoding) missing');
    return stored * e.scale + e.offset;
  },
  bound: 0,
});

export const PACKS = [
  { pack: 'custom', semantic: '_CURVATURE', component: 0, needsRecord: false, decode: (s) => s, bound: 0 },
  { pack: 'texcoord:1', semantic: 'TEXCOORD_1', component: 0, needsRecord: false, decode: (s) => s, bound: 0 },
  affine('r'),
  affine('g'),
  affine('b'),
  affine('a'),
];

/** The PACKS row of a --pack value. */
export function packRow(pack) {
  const row = PACKS.find((p) => p.pack === pack);
  if (!row) throw new Error(`no PACKS row for --pack ${pack}`);
  return row;
}

/** The mesh every pack-mode test bakes: spot (UV seams, TEXCOORD_0 present, 3225 split vertices). */
export const INPUT = path.join(root, 'fixtures/real-meshes/spot.obj');

/** A file-name-safe label of a pack mode. */
export const slug = (pack) => pack.replace(/[^a-z0-9]+/gi, '_');

/**
 * Bakes INPUT once per pack mode (and once as the custom reference) into a fresh folder.
 * Returns { dir, reference, outputs: Map(pack -> file) }.
 */
export function bakePacks(packs = PACKS, dir = fs.mkdtempSync(path.join(os.tmpdir(), 'curvbake-packs-'))) {
  if (!fs.existsSync(bin)) throw new Error(`curvbake binary not found at ${bin} (set CURVBAKE_BIN or cargo build --release)`);
  const outputs = new Map();
  for (const row of packs) {
    const out = path.join(dir, `spot.${slug(row.pack)}.glb`);
    const r = bake(INPUT, out, ['--pack', row.pack]);
    if (!r.ok) throw new Error(`bake --pack ${row.pack} failed: ${r.stderr}`);
    outputs.set(row.pack, out);
  }
  const refFile = path.join(dir, 'spot.reference.glb');
  const r = bake(INPUT, refFile, ['--pack', 'custom']);
  if (!r.ok) throw new Error(`reference bake failed: ${r.stderr}`);
  return { dir, reference: referenceOf(refFile), outputs };
}

/** The reference: positions and custom-attribute values of a custom bake, with a position index. */
export function referenceOf(file) {
  const asset = readAsset(file);
  const prim = asset.json.meshes[0].primitives[0];
  const record = prim.extras.curvbake;
  const pos = readAccessor(asset, prim.attributes.POSITION).values;
  const values = readAccessor(asset, prim.attributes[record.attribute]).values;
  let lo = Infinity;
  let hi = -Infinity;
  for (const v of values) {
    lo = Math.min(lo, v);
    hi = Math.max(hi, v);
  }
  return { file, record, positions: pos, values, min: lo, max: hi, range: hi - lo, index: new PositionIndex(pos) };
}

/** A hash grid over 3D points: nearest stored point to a query, within a search radius. */
export class PositionIndex {
  constructor(positions) {
    this.positions = positions;
    const n = positions.length / 3;
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < n; i++) {
      for (let k = 0; k < 3; k++) {
        lo[k] = Math.min(lo[k], positions[3 * i + k]);
        hi[k] = Math.max(hi[k], positions[3 * i + k]);
      }
    }
    this.diagonal = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    this.cell = this.diagonal / 64;
    this.grid = new Map();
    for (let i = 0; i < n; i++) {
      const key = this.key(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
      if (!this.grid.has(key)) this.grid.set(key, []);
      this.grid.get(key).push(i);
    }
  }

  key(x, y, z) {
    return `${Math.floor(x / this.cell)},${Math.floor(y / this.cell)},${Math.floor(z / this.cell)}`;
  }

  /** { index, distance } of the stored point nearest to p within one cell (null if none). */
  nearest(x, y, z) {
    const [cx, cy, cz] = [Math.floor(x / this.cell), Math.floor(y / this.cell), Math.floor(z / this.cell)];
    let best = null;
    for (let dx = -1; dx <= 1; dx++) {
      for (let dy = -1; dy <= 1; dy++) {
        for (let dz = -1; dz <= 1; dz++) {
          for (const i of this.grid.get(`${cx + dx},${cy + dy},${cz + dz}`) ?? []) {
            const d = Math.hypot(this.positions[3 * i] - x, this.positions[3 * i + 1] - y, this.positions[3 * i + 2] - z);
            if (!best || d < best.distance) best = { index: i, distance: d };
          }
        }
      }
    }
    return best;
  }
}

/**
 * Compares a consumer's decoded values with the reference, vertex by vertex, matched by
 * position. `positions` (flat xyz) and `values` (H per vertex) are what the consumer holds.
 * `tolerance` is the largest position mismatch accepted, as a fraction of the bounding-box
 * diagonal (0 = bit-equal positions). Returns { count, unmatched, maxAbs, maxRel (of the value
 * range), worst: {vertex, got, want} }.
 */
export function compareByPosition(reference, positions, values, tolerance = 0) {
  const n = positions.length / 3;
  let unmatched = 0;
  let maxAbs = 0;
  let worst = null;
  for (let i = 0; i < n; i++) {
    const m = reference.index.nearest(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
    if (!m || m.distance > tolerance * reference.index.diagonal) {
      unmatched++;
      continue;
    }
    const want = reference.values[m.index];
    const err = Math.abs(values[i] - want);
    if (!(err <= maxAbs)) {
      maxAbs = Number.isFinite(err) ? err : Infinity;
      worst = { vertex: i, got: values[i], want };
    }
  }
  return { count: n, unmatched, maxAbs, maxRel: maxAbs / reference.range, worst };
}

/** The f32 rounding allowed for a decoded value: storage and the affine decode in f64. */
export function decodeSlack(record, reference) {
  const e = record?.encoding ?? { scale: 1, offset: 0 };
  return 2 ** -23 * (Math.abs(e.scale) + Math.abs(e.offset) + Math.abs(reference.min) + Math.abs(reference.max));
}
