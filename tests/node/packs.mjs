// The pack modes the consumer tests (three.js, Babylon.js, the pipeline tools, the browser) run,
// one row per `--pack` mode, and the shared machinery to check a consumer's values against the
// bake: a reference bake (the custom float attribute) and a position index, so a consumer's
// vertices are matched to the reference by position (tools reorder, weld, simplify and quantise
// vertices), never by index.
//
// A new pack mode is one row of PACKS:
//   pack:      the --pack argument
//   semantic:  the glTF attribute it writes ('_CURVATURE' for custom)
//   label:     how tables name the row (default: pack); a mode that writes two attributes has
//              one row per attribute, same pack
//   args:      extra bake arguments (default none)
//   decode:    (element, record) -> the baked value (H times the record's normalisation
//              factor), from one vertex's components of that attribute as a consumer reads
//              them; `record` is the primitive's extras.curvbake (null when a tool dropped it);
//              throws when the value cannot be decoded without the record
//   needsRecord: true when decode needs the record (the colour packs' scale and offset)
//   bound:     (H) -> the decode error the mode allows by design at H, in 1/mesh units
//              (0: float storage, exact up to the f32 rounding of the decode)

import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { bake, bin, root } from './corpus.mjs';
import { readAccessor, readAsset } from './gltf-read.mjs';

const exact = () => 0;
const float = (pack, semantic) => ({ pack, semantic, needsRecord: false, decode: (e) => e[0], bound: exact });

const affine = (channel) => ({
  pack: `color:${channel}`,
  semantic: 'COLOR_0',
  needsRecord: true,
  decode: (element, record) => {
    const e = record?.encoding;
    if (!e || !Number.isFinite(e.scale) || !Number.isFinite(e.offset)) throw new Error('color pack: decode constants (extras.curvbake.encoding) missing');
    return element['rgba'.indexOf(channel)] * e.scale + e.offset;
  },
  bound: exact,
});

/** The fixed scale-free COLOR_1 code of `--pack color1` (docs/output-format.md), decoded
 *  from the channels as read: k = sinh((2 q / 65535 - 1) asinh(1e4)), q = 256 round(255 r) +
 *  round(255 g). Needs no record. */
export function color1Decode(element) {
  const byte = (c) => Math.round(Math.min(Math.max(c, 0), 1) * 255);
  const q = byte(element[0]) * 256 + byte(element[1]);
  return Math.sinh(((2 * q) / 65535 - 1) * Math.asinh(1e4));
}

/** The error bound of the COLOR_1 code at a scale-free value k (pack.rs `sf_encode`). */
export const color1Bound = (k) => (1.001 * Math.asinh(1e4) / 65535) * Math.sqrt(1 + k * k);

export const PACKS = [
  float('custom', '_CURVATURE'),
  float('texcoord:1', 'TEXCOORD_1'),
  affine('r'),
  affine('g'),
  affine('b'),
  affine('a'),
  // The scale-free modes: no record needed; values are k = H * factor (bbox diagonal).
  { pack: 'color1', semantic: 'COLOR_1', needsRecord: false, decode: color1Decode, bound: color1Bound },
  { ...float('portable', '_CURVATURE_SF'), label: 'portable (_CURVATURE_SF)' },
  { pack: 'portable', label: 'portable (COLOR_1)', semantic: 'COLOR_1', needsRecord: false, decode: color1Decode, bound: color1Bound },
];

/** A row's table label. */
export const labelOf = (row) => row.label ?? row.pack;

/** The mesh every pack-mode test bakes: spot (UV seams, TEXCOORD_0 present, 3225 split vertices). */
export const INPUT = path.join(root, 'fixtures/real-meshes/spot.obj');

/** A file-name-safe label of a pack mode. */
export const slug = (pack) => pack.replace(/[^a-z0-9]+/gi, '_');

/**
 * Bakes INPUT once per pack mode (and once as the custom reference) into a fresh folder.
 * Returns { dir, reference, outputs: Map(pack -> file), records: Map(pack -> extras.curvbake) }.
 */
export function bakePacks(packs = PACKS, dir = fs.mkdtempSync(path.join(os.tmpdir(), 'curvbake-packs-'))) {
  if (!fs.existsSync(bin)) throw new Error(`curvbake binary not found at ${bin} (set CURVBAKE_BIN or cargo build --release)`);
  const outputs = new Map();
  const records = new Map();
  for (const row of packs) {
    if (outputs.has(row.pack)) continue;
    const out = path.join(dir, `spot.${slug(row.pack)}.glb`);
    const r = bake(INPUT, out, ['--pack', row.pack, ...(row.args ?? [])]);
    if (!r.ok) throw new Error(`bake --pack ${row.pack} failed: ${r.stderr}`);
    outputs.set(row.pack, out);
    records.set(row.pack, readAsset(out).json.meshes[0].primitives[0].extras.curvbake);
  }
  const refFile = path.join(dir, 'spot.reference.glb');
  const r = bake(INPUT, refFile, ['--pack', 'custom']);
  if (!r.ok) throw new Error(`reference bake failed: ${r.stderr}`);
  return { dir, reference: referenceOf(refFile), outputs, records };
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
 * position. `positions` (flat xyz) and `values` (baked values per vertex) are what the consumer
 * holds; `factor` is the bake's normalisation factor (values / factor = H in 1/mesh units, as
 * the reference). `tolerance` is the largest position mismatch accepted, as a fraction of the
 * bounding-box diagonal (0 = bit-equal positions). `bound(H)` is an error the pack allows by
 * design (in 1/mesh units); `excess` is the largest error beyond it. Returns { count,
 * unmatched, maxAbs, maxRel (of the value range), excess, worst: {vertex, got, want} }.
 */
export function compareByPosition(reference, positions, values, tolerance = 0, factor = 1, bound = () => 0) {
  const n = positions.length / 3;
  let unmatched = 0;
  let maxAbs = 0;
  let excess = 0;
  let worst = null;
  for (let i = 0; i < n; i++) {
    const m = reference.index.nearest(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
    if (!m || m.distance > tolerance * reference.index.diagonal) {
      unmatched++;
      continue;
    }
    const want = reference.values[m.index];
    const err = Math.abs(values[i] / factor - want);
    excess = Math.max(excess, err - bound(want));
    if (!(err <= maxAbs)) {
      maxAbs = Number.isFinite(err) ? err : Infinity;
      worst = { vertex: i, got: values[i], want };
    }
  }
  return { count: n, unmatched, maxAbs, maxRel: maxAbs / reference.range, excess, worst };
}

/** The f32 rounding allowed for a decoded value (1/mesh units): storage and the affine
 *  decode in f64 (colour packs), or the normalised float divided back. */
export function decodeSlack(record, reference) {
  const e = Number.isFinite(record?.encoding?.scale) ? record.encoding : { scale: 1, offset: 0 };
  return 2 ** -23 * (Math.abs(e.scale) + Math.abs(e.offset) + 2 * (Math.abs(reference.min) + Math.abs(reference.max)));
}

/** The row's bound in 1/mesh units for a bake with this record (scale-free codes are in k = H * factor). */
export function boundOf(row, record) {
  const f = record?.normalization?.factor ?? 1;
  return (h) => row.bound(h * f) / f;
}

/** The row's values for a consumer's flat attribute array of `itemSize` components per vertex. */
export function decodedValues(array, itemSize, row, record) {
  const n = array.length / itemSize;
  const out = new Float64Array(n);
  const e = new Array(itemSize);
  for (let i = 0; i < n; i++) {
    for (let k = 0; k < itemSize; k++) e[k] = array[i * itemSize + k];
    out[i] = row.decode(e, record);
  }
  return out;
}
