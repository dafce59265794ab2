// A deliberately small, independent glTF reader for the tests: parses .glb / .gltf (data URIs and
// relative .bin files) and decodes accessors straight from the bytes, per the glTF 2.0 spec.
// It shares no code with curvbake or three.js, so agreement between them means something.

import fs from 'node:fs';
import path from 'node:path';

const COMPONENT = {
  5120: { size: 1, get: (v, o) => v.getInt8(o), norm: (x) => Math.max(x / 127, -1) },
  5121: { size: 1, get: (v, o) => v.getUint8(o), norm: (x) => x / 255 },
  5122: { size: 2, get: (v, o) => v.getInt16(o, true), norm: (x) => Math.max(x / 32767, -1) },
  5123: { size: 2, get: (v, o) => v.getUint16(o, true), norm: (x) => x / 65535 },
  5125: { size: 4, get: (v, o) => v.getUint32(o, true), norm: (x) => x },
  5126: { size: 4, get: (v, o) => v.getFloat32(o, true), norm: (x) => x },
};
const WIDTH = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4, MAT2: 4, MAT3: 9, MAT4: 16 };

/** Splits a GLB into its JSON and BIN chunks (header and chunk lengths checked). */
export function parseGlb(bytes) {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (view.getUint32(0, true) !== 0x46546c67) throw new Error('not a GLB (magic)');
  if (view.getUint32(4, true) !== 2) throw new Error('GLB version is not 2');
  const total = view.getUint32(8, true);
  if (total !== bytes.byteLength) throw new Error(`GLB length ${total} != file ${bytes.byteLength}`);
  let offset = 12;
  let json = null;
  let bin = null;
  while (offset < total) {
    const len = view.getUint32(offset, true);
    const type = view.getUint32(offset + 4, true);
    const data = bytes.subarray(offset + 8, offset + 8 + len);
    if (type === 0x4e4f534a) json = JSON.parse(new TextDecoder().decode(data));
    else if (type === 0x004e4942) bin = data;
    offset += 8 + len;
  }
  if (!json) throw new Error('GLB without JSON chunk');
  return { json, bin };
}

/** Reads a .glb or .gltf with all its buffers: { json, buffers: Uint8Array[] }. */
export function readAsset(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  let json;
  let bin = null;
  if (file.endsWith('.glb')) ({ json, bin } = parseGlb(bytes));
  else json = JSON.parse(new TextDecoder().decode(bytes));
  const buffers = (json.buffers ?? []).map((b, i) => {
    if (b.uri === undefined) {
      if (i !== 0 || !bin) throw new Error(`buffer ${i} has no uri and no GLB BIN chunk`);
      return bin;
    }
    if (b.uri.startsWith('data:')) {
      const comma = b.uri.indexOf(',');
      return new Uint8Array(Buffer.from(b.uri.slice(comma + 1), 'base64'));
    }
    return new Uint8Array(fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(b.uri))));
  });
  return { json, buffers };
}

/** Element `i`'s components of a non-sparse accessor view (spec: offset + stride * i). */
function readDense(asset, acc, count, width, comp) {
  const out = new Float64Array(count * width);
  if (acc.bufferView === undefined) return out; // all zeros, per the spec
  const bv = asset.json.bufferViews[acc.bufferView];
  const buf = asset.buffers[bv.buffer];
  const base = (bv.byteOffset ?? 0) + (acc.byteOffset ?? 0);
  const stride = bv.byteStride ?? width * comp.size;
  const view = new DataView(buf.buffer, buf.byteOffset, buf.byteLength);
  const last = base + stride * (count - 1) + width * comp.size;
  if (count > 0 && last > (bv.byteOffset ?? 0) + bv.byteLength) throw new Error('accessor exceeds its bufferView');
  for (let i = 0; i < count; i++) {
    for (let k = 0; k < width; k++) {
      const raw = comp.get(view, base + stride * i + k * comp.size);
      out[i * width + k] = acc.normalized ? comp.norm(raw) : raw;
    }
  }
  return out;
}

/** Decodes accessor `index` (sparse included) into { values: Float64Array, width, count }. */
export function readAccessor(asset, index) {
  const acc = asset.json.accessors[index];
  const comp = COMPONENT[acc.componentType];
  const width = WIDTH[acc.type];
  const values = readDense(asset, acc, acc.count, width, comp);
  if (acc.sparse) {
    const s = acc.sparse;
    const idx = readDense(asset, { ...s.indices, type: 'SCALAR' }, s.count, 1, COMPONENT[s.indices.componentType]);
    const sub = readDense(asset, { ...s.values, normalized: acc.normalized }, s.count, width, comp);
    for (let j = 0; j < s.count; j++) {
      for (let k = 0; k < width; k++) values[idx[j] * width + k] = sub[j * width + k];
    }
  }
  return { values, width, count: acc.count };
}

/** Every (mesh, primitive) of the asset with its curvbake record, if baked. */
export function bakedPrimitives(asset) {
  const out = [];
  (asset.json.meshes ?? []).forEach((m, mi) => {
    m.primitives.forEach((p, pi) => {
      out.push({ mesh: mi, primitive: pi, prim: p, record: p.extras?.curvbake ?? null });
    });
  });
  return out;
}
