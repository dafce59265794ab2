// Reading a `curvbake texture` map back as a consumer would: the material's record
// (extras.curvature_lighting.curvature_map), the texture through the record's carrier slot
// (occlusionTexture, with its KHR_texture_transform) or its index, the PNG decoded to codes
// (8/16-bit grey or RGB, any filter), the value at a UV by the GPU's bilinear filter
// (clamp-to-edge), decoded with the record's coefficients.

import zlib from 'node:zlib';

/** A non-interlaced grey or RGB PNG (8 or 16 bits) as { width, height, channels, bits, codes }. */
export function decodePng(bytes) {
  const b = Buffer.from(bytes);
  if (b.readUInt32BE(0) !== 0x89504e47) throw new Error('not a PNG');
  let at = 8;
  let head = null;
  const idat = [];
  while (at < b.length) {
    const n = b.readUInt32BE(at);
    const kind = b.toString('latin1', at + 4, at + 8);
    const body = b.subarray(at + 8, at + 8 + n);
    if (kind === 'IHDR') head = { width: body.readUInt32BE(0), height: body.readUInt32BE(4), bits: body[8], colour: body[9], interlace: body[12] };
    if (kind === 'IDAT') idat.push(body);
    at += 12 + n;
  }
  if (!head || head.interlace !== 0 || ![0, 2].includes(head.colour) || ![8, 16].includes(head.bits)) throw new Error(`unsupported PNG ${JSON.stringify(head)}`);
  const channels = head.colour === 0 ? 1 : 3;
  const bpp = (channels * head.bits) / 8;
  const stride = head.width * bpp;
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const out = new Uint8Array(stride * head.height);
  for (let y = 0; y < head.height; y++) {
    const f = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= bpp ? out[y * stride + x - bpp] : 0;
      const up = y > 0 ? out[(y - 1) * stride + x] : 0;
      const c = x >= bpp && y > 0 ? out[(y - 1) * stride + x - bpp] : 0;
      let p = 0;
      if (f === 1) p = a;
      else if (f === 2) p = up;
      else if (f === 3) p = (a + up) >> 1;
      else if (f === 4) {
        const pa = Math.abs(up - c);
        const pb = Math.abs(a - c);
        const pc = Math.abs(a + up - 2 * c);
        p = pa <= pb && pa <= pc ? a : pb <= pc ? up : c;
      }
      out[y * stride + x] = (line[x] + p) & 0xff;
    }
  }
  const n = head.width * head.height * channels;
  const codes = new Uint16Array(n);
  for (let i = 0; i < n; i++) codes[i] = head.bits === 16 ? out[2 * i] * 256 + out[2 * i + 1] : out[i];
  return { width: head.width, height: head.height, channels, bits: head.bits, codes };
}

/** The decoded H of every texel (row-major) by the record's rule H = r k0 + g k1 + k2. */
export function decodeMap(png, record) {
  if (record.decode !== 'H = r * k[0] + g * k[1] + k[2]') throw new Error(`unknown decode rule ${record.decode}`);
  const [k0, k1, k2] = record.coefficients;
  const max = 2 ** png.bits - 1;
  const out = new Float64Array(png.width * png.height);
  for (let t = 0; t < out.length; t++) {
    const r = png.codes[t * png.channels] / max;
    const g = png.channels > 1 ? png.codes[t * png.channels + 1] / max : 0;
    out[t] = r * k0 + g * k1 + k2;
  }
  return out;
}

/** Bilinear sample of `values` (size x size, texel centres at (i + 0.5) / size), clamp-to-edge. */
export function bilinear(values, size, u, v) {
  const x = Math.min(Math.max(u * size - 0.5, 0), size - 1);
  const y = Math.min(Math.max(v * size - 0.5, 0), size - 1);
  const x0 = Math.floor(x);
  const y0 = Math.floor(y);
  const x1 = Math.min(x0 + 1, size - 1);
  const y1 = Math.min(y0 + 1, size - 1);
  const fx = x - x0;
  const fy = y - y0;
  const at = (i, j) => values[j * size + i];
  return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x1, y0)) + fy * ((1 - fx) * at(x0, y1) + fx * at(x1, y1));
}

/** KHR_texture_transform of a textureInfo as (u, v) -> (u', v') (identity without it). */
export function uvTransform(info) {
  const t = info?.extensions?.KHR_texture_transform;
  if (!t) return (u, v) => [u, v];
  const [ou, ov] = t.offset ?? [0, 0];
  const [su, sv] = t.scale ?? [1, 1];
  const r = t.rotation ?? 0;
  const c = Math.cos(r);
  const s = Math.sin(r);
  return (u, v) => [c * su * u + s * sv * v + ou, -s * su * u + c * sv * v + ov];
}

/**
 * The map of material `m` in a parsed glTF ({ json, bin }): where the texture was found, its
 * image bytes, sampler, record and UV transform. `record` may come from elsewhere (the tool
 * dropped extras: the original output's record is what a consumer would have kept).
 */
export function findMap(json, bufferOf, m, record = json.materials?.[m]?.extras?.curvature_lighting?.curvature_map) {
  const mat = json.materials?.[m];
  const slot = record?.slot ?? 'occlusionTexture';
  let info = mat?.[slot];
  let via = 'slot';
  if (!info) {
    // The record's index, else by name (texture or image), as docs/texture.md says.
    const byName = (json.textures ?? []).findIndex((t) => t.name === record?.name || json.images?.[t.source]?.name === record?.name);
    info = record && json.textures?.[record.texture] ? { index: record.texture, texCoord: record.texCoord } : byName >= 0 ? { index: byName, texCoord: record?.texCoord ?? 0 } : null;
    via = info ? 'record' : 'none';
  }
  if (!info) {
    const image = (json.images ?? []).find((i) => i.name === record?.name);
    return { via: image ? 'image only' : 'none', image: image ? bufferOf(image) : null };
  }
  const tex = json.textures[info.index];
  const image = json.images?.[tex?.source];
  return { via, info, image: image ? bufferOf(image) : null, imageName: image?.name, sampler: json.samplers?.[tex.sampler] ?? null, transform: uvTransform(info), texCoord: info.texCoord ?? 0 };
}
