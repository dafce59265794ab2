// curvbake curvature lighting for three.js (MeshPhongMaterial / MeshLambertMaterial).
//
// The glTF written by `curvbake bake` carries the baked mean curvature H as the vertex attribute
// `_CURVATURE`; three's GLTFLoader exposes it as geometry attribute `_curvature`. This module
// patches a material's shaders with onBeforeCompile so that
//   directDiffuse   *= G_D(C)   (diffuse gain: the Lambert term of every light)
//   indirectDiffuse *= A_A(C)   (ambient attenuation: ambient, hemisphere and probe light)
// with C = curv_from_baked(h, scale) = -h * scale, and specular untouched: exactly the model
// shaded = ambient * A_A + diffuse * G_D * max(dot(N, L), 0) + specular.
//
// `snippet` is the text of curvature_lighting.glsl (shipped in shader_snippets/, or printed by
// `curvbake shader --lang glsl [--effects ...|--scene model.glb]`). Only the effects the snippet
// holds are applied, so a snippet generated for a scene that calls for one effect works too.
//
// Every `--pack` mode works: `useBakedCurvature(geometry, THREE.BufferAttribute)` reads the bake's record (GLTFLoader
// puts the primitive's extras.curvbake into geometry.userData), decodes H from wherever the pack
// put it (custom attribute, TEXCOORD_N's x, a COLOR_0 channel through the recorded scale and
// offset) into the float attribute `_curvature` the shader reads, and `curvatureScale` takes the
// scale from the record's normalisation.

/**
 * Patches `material` (a MeshPhongMaterial or MeshLambertMaterial) to use curvature lighting.
 * `params`: {alpha, mu, sigma} for the diffuse gain and/or {lambda, gamma} for the ambient
 * attenuation, as in the material's glTF extras.curvature_lighting; `scale` maps baked values
 * into the units the parameters were tuned in (1 if tuned on the baked values).
 * Returns the uniforms object (change `.value` fields at runtime; no recompile needed).
 */
export function useCurvatureLighting(material, snippet, params, scale = 1.0) {
  const uniforms = {
    curvParams: { value: curvParamsValue(snippet, params) },
    curvScale: { value: scale },
  };
  material.onBeforeCompile = (shader) => {
    Object.assign(shader.uniforms, uniforms);
    const patched = patchShaders(shader.vertexShader, shader.fragmentShader, snippet);
    shader.vertexShader = patched.vertexShader;
    shader.fragmentShader = patched.fragmentShader;
  };
  // Programs are cached by material type; ours differ, so they need their own key.
  material.customProgramCacheKey = () => `curvbake-${effectsOf(snippet).join('+')}`;
  material.needsUpdate = true;
  return uniforms;
}

/**
 * Like useCurvatureLighting, with the curvature read from a `curvbake texture` map: `snippet` is
 * the map variant (curvature_lighting_map.glsl or `curvbake shader --lang glsl --map`), `map`
 * what curvatureMapOf found plus `texture`, the map as a THREE.Texture holding linear data (e.g.
 * `await gltf.parser.getDependency('texture', map.textureIndex)`; GLTFLoader gives it no colour
 * space, as it should). Browsers decode PNGs to 8 bits per channel, so a 16-bit map is read at
 * 8-bit precision unless you decode it yourself into a float texture.
 */
export function useCurvatureMap(material, snippet, params, scale, map) {
  if (!map?.texture) throw new Error('curvature lighting: useCurvatureMap needs map.texture');
  const uniforms = {
    curvParams: { value: curvParamsValue(snippet, params) },
    curvScale: { value: scale },
    curvMap: { value: map.texture },
    curvMapK: { value: [...map.coefficients] },
    curvMapTransform: { value: map.transform },
  };
  material.onBeforeCompile = (shader) => {
    Object.assign(shader.uniforms, uniforms);
    const patched = patchShaders(shader.vertexShader, shader.fragmentShader, snippet, { texCoord: map.texCoord });
    shader.vertexShader = patched.vertexShader;
    shader.fragmentShader = patched.fragmentShader;
  };
  material.customProgramCacheKey = () => `curvbake-map${map.texCoord}-${effectsOf(snippet).join('+')}`;
  material.needsUpdate = true;
  return uniforms;
}

/**
 * The THREE.Texture of a map found by curvatureMapOf, as linear data. Browsers decode PNGs to 8
 * bits per channel, so a 16-bit PNG in the glTF's buffer is decoded here (decodePngRG) into a
 * float texture (32-bit where the GPU filters those, else half floats) with its own box-filtered
 * mip chain; anything else is GLTFLoader's texture (8 bits). Both filter anisotropically as far
 * as `renderer` allows. Pass `THREE` (this module imports nothing) and the GLTFLoader's parser.
 */
export async function loadCurvatureMapTexture(parser, map, THREE, renderer) {
  const json = parser.json;
  const image = json.images?.[json.textures[map.textureIndex].source];
  // Anisotropic filtering: at grazing angles an isotropic mip level averages the curvature over
  // far more than the pixel's footprint (on spot it doubles the difference from vertex lighting).
  const anisotropy = renderer?.capabilities?.getMaxAnisotropy?.() ?? 1;
  if (map.record.bits !== 16 || image?.bufferView === undefined || image.mimeType !== 'image/png') {
    const t = await parser.getDependency('texture', map.textureIndex);
    t.anisotropy = anisotropy;
    return t;
  }
  const png = await decodePngRG(new Uint8Array(await parser.getDependency('bufferView', image.bufferView)), inflateBrowser);
  const full = renderer?.extensions?.has('OES_texture_float_linear') === true;
  const levels = mipChain(png.data, png.width, png.height);
  const data = (d) => (full ? d : Uint16Array.from(d, (x) => THREE.DataUtils.toHalfFloat(x)));
  const t = new THREE.DataTexture(data(levels[0].data), png.width, png.height, THREE.RGFormat, full ? THREE.FloatType : THREE.HalfFloatType);
  t.mipmaps = levels.map((l) => ({ data: data(l.data), width: l.width, height: l.height }));
  t.generateMipmaps = false;
  t.minFilter = THREE.LinearMipmapLinearFilter;
  t.magFilter = THREE.LinearFilter;
  t.wrapS = THREE.ClampToEdgeWrapping;
  t.wrapT = THREE.ClampToEdgeWrapping;
  t.flipY = false;
  t.anisotropy = anisotropy;
  t.needsUpdate = true;
  return t;
}

/** zlib inflate with the browser's DecompressionStream. */
export async function inflateBrowser(bytes) {
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('deflate'));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}

/**
 * A non-interlaced grey or RGB PNG (8 or 16 bits) as { width, height, data }: per texel red and
 * green in [0, 1] (grey: green 0, as the record's rule reads a grey image), row 0 first.
 * `inflate(Uint8Array) -> Promise<Uint8Array>` (zlib).
 */
export async function decodePngRG(bytes, inflate) {
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (dv.getUint32(0) !== 0x89504e47) throw new Error('curvature lighting: the map is not a PNG');
  let at = 8;
  let head = null;
  const idat = [];
  while (at + 8 <= bytes.length) {
    const n = dv.getUint32(at);
    const kind = String.fromCharCode(...bytes.subarray(at + 4, at + 8));
    if (kind === 'IHDR') head = { width: dv.getUint32(at + 8), height: dv.getUint32(at + 12), bits: bytes[at + 16], colour: bytes[at + 17], interlace: bytes[at + 20] };
    if (kind === 'IDAT') idat.push(bytes.subarray(at + 8, at + 8 + n));
    at += 12 + n;
  }
  if (!head || head.interlace !== 0 || ![0, 2].includes(head.colour) || ![8, 16].includes(head.bits)) {
    throw new Error(`curvature lighting: unsupported map PNG ${JSON.stringify(head)}`);
  }
  const joined = new Uint8Array(idat.reduce((n, c) => n + c.length, 0));
  idat.reduce((o, c) => (joined.set(c, o), o + c.length), 0);
  const raw = await inflate(joined);
  const channels = head.colour === 0 ? 1 : 3;
  const bpp = (channels * head.bits) / 8;
  const stride = head.width * bpp;
  const line = new Uint8Array(stride);
  const prev = new Uint8Array(stride);
  const data = new Float32Array(head.width * head.height * 2);
  const max = 2 ** head.bits - 1;
  for (let y = 0; y < head.height; y++) {
    const f = raw[y * (stride + 1)];
    const src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= bpp ? line[x - bpp] : 0;
      const b = prev[x];
      const c = x >= bpp ? prev[x - bpp] : 0;
      let p = 0;
      if (f === 1) p = a;
      else if (f === 2) p = b;
      else if (f === 3) p = (a + b) >> 1;
      else if (f === 4) {
        const pa = Math.abs(b - c);
        const pb = Math.abs(a - c);
        const pc = Math.abs(a + b - 2 * c);
        p = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      line[x] = (src[x] + p) & 0xff;
    }
    const code = (i) => (head.bits === 16 ? line[2 * i] * 256 + line[2 * i + 1] : line[i]);
    for (let x = 0; x < head.width; x++) {
      const t = 2 * (y * head.width + x);
      data[t] = code(x * channels) / max;
      data[t + 1] = channels > 1 ? code(x * channels + 1) / max : 0;
    }
    prev.set(line);
  }
  return { width: head.width, height: head.height, data };
}

/** Mip levels of a two-channel float image down to 1 x 1, each the 2 x 2 box mean of the one above
 *  (an odd edge repeats its last texel). */
function mipChain(data, width, height) {
  const levels = [{ data, width, height }];
  while (width > 1 || height > 1) {
    const w = Math.max(1, width >> 1);
    const h = Math.max(1, height >> 1);
    const src = levels[levels.length - 1].data;
    const out = new Float32Array(w * h * 2);
    for (let y = 0; y < h; y++) {
      for (let x = 0; x < w; x++) {
        for (let k = 0; k < 2; k++) {
          let sum = 0;
          for (const [dx, dy] of [[0, 0], [1, 0], [0, 1], [1, 1]]) {
            const sx = Math.min(2 * x + dx, width - 1);
            const sy = Math.min(2 * y + dy, height - 1);
            sum += src[2 * (sy * width + sx) + k];
          }
          out[2 * (y * w + x) + k] = sum / 4;
        }
      }
    }
    levels.push({ data: out, width: w, height: h });
    width = w;
    height = h;
  }
  return levels;
}

/** Whether `snippet` is the map variant (it defines curv_sample_map). */
export function isMapSnippet(snippet) {
  return /#define curv_sample_map\b/.test(snippet);
}

/**
 * The curvature map of material `index` in the glTF JSON (`gltf.parser.json`), or null when it
 * records none: { record, textureIndex, texCoord, transform, coefficients }. The texture comes
 * from the record's carrier slot (`slot`, the material's occlusionTexture with strength 0: tools
 * keep and renumber that reference, and gltfpack's UV quantisation puts its
 * KHR_texture_transform there), else from the record's `texture` index, else by name.
 * `transform`: the slot's KHR_texture_transform as a column-major 3x3 matrix (a mat3 uniform).
 */
export function curvatureMapOf(json, index) {
  const mat = json.materials?.[index];
  const record = mat?.extras?.curvature_lighting?.curvature_map;
  if (!record) return null;
  const k = record.coefficients;
  if (!Array.isArray(k) || k.length !== 3 || !k.every(Number.isFinite)) {
    throw new Error(`curvature lighting: material ${index}: the curvature map record has no coefficients [k0, k1, k2]`);
  }
  const textures = json.textures ?? [];
  let info = record.slot ? mat[record.slot] : null;
  if (!info && textures[record.texture]) info = { index: record.texture, texCoord: record.texCoord };
  if (!info) {
    const byName = textures.findIndex((t) => t.name === record.name || json.images?.[t.source]?.name === record.name);
    if (byName >= 0) info = { index: byName, texCoord: record.texCoord };
  }
  if (!info || !textures[info.index]) {
    throw new Error(`curvature lighting: material ${index}: the curvature map's texture '${record.name}' is gone (a tool dropped it?)`);
  }
  return { record, textureIndex: info.index, texCoord: info.texCoord ?? 0, transform: uvTransformMatrix(info), coefficients: k };
}

/** A textureInfo's KHR_texture_transform (offset, rotation, scale) as a column-major mat3. */
export function uvTransformMatrix(info) {
  const t = info?.extensions?.KHR_texture_transform ?? {};
  const [ou, ov] = t.offset ?? [0, 0];
  const [su, sv] = t.scale ?? [1, 1];
  const c = Math.cos(t.rotation ?? 0);
  const s = Math.sin(t.rotation ?? 0);
  // u' = c su u + s sv v + ou, v' = -s su u + c sv v + ov (the extension's T * R * S).
  return [c * su, -s * su, 0, s * sv, c * sv, 0, ou, ov, 1];
}

/** The shader scale of a map, from its record's normalisation, as curvatureScale does for a bake. */
export function mapCurvatureScale(record, diagonal) {
  const mode = String(record?.normalize ?? '');
  return curvatureScale({ normalization: { mode } }, diagonal);
}

/** Which effects the snippet holds: a subset of ['diffuse-gain', 'ambient-attenuation']. */
export function effectsOf(snippet) {
  const e = [];
  if (snippet.includes('float curv_diffuse_gain(')) e.push('diffuse-gain');
  if (snippet.includes('float curv_ambient_attenuation(')) e.push('ambient-attenuation');
  return e;
}

/** The uniform value for `CurvLightingParams`: only the fields the snippet's struct holds. */
export function curvParamsValue(snippet, params) {
  const v = {};
  const e = effectsOf(snippet);
  const need = (name) => {
    if (typeof params[name] !== 'number' || !Number.isFinite(params[name])) {
      throw new Error(`curvature lighting: parameter '${name}' must be a finite number`);
    }
    v[name] = params[name];
  };
  if (e.includes('diffuse-gain')) ['alpha', 'mu', 'sigma'].forEach(need);
  if (e.includes('ambient-attenuation')) ['lambda', 'gamma'].forEach(need);
  return v;
}

function replaceOnce(source, anchor, replacement, which) {
  if (!source.includes(anchor)) {
    throw new Error(`curvature lighting: '${anchor}' not found in the ${which} shader (three.js changed?)`);
  }
  return source.replace(anchor, replacement);
}

/**
 * The material's vertex and fragment shader text with the snippet and the `_curvature` varying;
 * with `map` ({ texCoord }) and the map variant of the snippet, the curvature is sampled from
 * the uniform `curvMap` at the UV set `texCoord` (transformed by `curvMapTransform`) and decoded
 * with `curvMapK` instead.
 */
export function patchShaders(vertexShader, fragmentShader, snippet, map = null) {
  const e = effectsOf(snippet);
  if (e.length === 0) {
    // A standard-model snippet: the material shades as it always did.
    return { vertexShader, fragmentShader };
  }
  if (map && !isMapSnippet(snippet)) throw new Error('curvature lighting: a curvature map needs the map snippet (curvature_lighting_map.glsl, `curvbake shader --map`)');
  if (!map && isMapSnippet(snippet)) throw new Error('curvature lighting: the map snippet needs a curvature map (useCurvatureMap)');
  let vsDecl = 'attribute float _curvature;\nvarying float vCurvature;';
  let vsSet = '\tvCurvature = _curvature;';
  let fsDecl = 'varying float vCurvature;';
  let apply = '\tfloat curvC = curv_from_baked( vCurvature, curvScale );\n';
  if (map) {
    const n = map.texCoord ?? 0;
    if (!Number.isInteger(n) || n < 0 || n > 3) throw new Error(`curvature lighting: three has UV sets 0 to 3, the map uses TEXCOORD_${n}`);
    // three declares `uv` always and `uvN` only when a map of its own uses it.
    const attr = n === 0 ? 'uv' : `uv${n}`;
    vsDecl = `${n === 0 ? '' : `#ifndef USE_UV${n}\nattribute vec2 ${attr};\n#endif\n`}uniform mat3 curvMapTransform;\nvarying vec2 vCurvUv;`;
    vsSet = `\tvCurvUv = ( curvMapTransform * vec3( ${attr}, 1.0 ) ).xy;`;
    fsDecl = 'uniform sampler2D curvMap;\nuniform vec3 curvMapK;\nvarying vec2 vCurvUv;';
    apply = '\tfloat curvC = curv_from_baked( curv_sample_map( curvMap, vCurvUv, curvMapK ), curvScale );\n';
  }
  const vs = replaceOnce(
    replaceOnce(vertexShader, '#include <common>', `#include <common>\n${vsDecl}`, 'vertex'),
    '#include <begin_vertex>', `#include <begin_vertex>\n${vsSet}`, 'vertex');
  if (e.includes('diffuse-gain')) {
    apply += '\treflectedLight.directDiffuse *= curv_diffuse_gain( curvC, curvParams.alpha, curvParams.mu, curvParams.sigma );\n';
  }
  if (e.includes('ambient-attenuation')) {
    apply += '\treflectedLight.indirectDiffuse *= curv_ambient_attenuation( curvC, curvParams.lambda, curvParams.gamma );\n';
  }
  const fs = replaceOnce(
    replaceOnce(fragmentShader, '#include <common>',
      `#include <common>\n${snippet}\nuniform CurvLightingParams curvParams;\nuniform float curvScale;\n${fsDecl}`,
      'fragment'),
    '#include <lights_fragment_end>', `#include <lights_fragment_end>\n${apply}`, 'fragment');
  return { vertexShader: vs, fragmentShader: fs };
}

/** three's geometry attribute name for a glTF attribute (GLTFLoader's table; others lowercased). */
export function threeAttributeName(semantic) {
  const m = /^TEXCOORD_(\d+)$/.exec(semantic);
  if (m) return m[1] === '0' ? 'uv' : `uv${m[1]}`;
  return { POSITION: 'position', NORMAL: 'normal', COLOR_0: 'color' }[semantic] ?? semantic.toLowerCase();
}

/** The fixed scale-free COLOR_1 code of `--pack color1` / `portable` (docs/output-format.md):
 *  q = 256 round(255 r) + round(255 g), k = sinh((2 q / 65535 - 1) asinh(1e4)). Exact after any
 *  8-bit (or finer) quantisation of the colour; needs no record. */
export function decodeColor1(r, g) {
  const byte = (c) => Math.round(Math.min(Math.max(c, 0), 1) * 255);
  return Math.sinh(((2 * (byte(r) * 256 + byte(g))) / 65535 - 1) * Math.asinh(1e4));
}

const color1 = { semantic: 'COLOR_1', decode: (e) => decodeColor1(e[0], e[1]) };

/**
 * Where each `--pack` mode stores the baked value, keyed by the mode's name before any ':'. Each
 * entry turns the record into the attributes to try, in order: { semantic, decode(element) },
 * `element` being one vertex's components as three holds them. A new pack mode is one entry.
 */
export const PACK_DECODERS = {
  custom: (r) => [{ semantic: r.attribute, decode: (e) => e[0] }],
  texcoord: (r) => [{ semantic: r.attribute, decode: (e) => e[0] }],
  color: (r) => {
    const c = r.encoding;
    if (!c || !Number.isFinite(c.scale) || !Number.isFinite(c.offset)) {
      throw new Error(`curvature lighting: pack '${r.pack}' needs extras.curvbake.encoding {scale, offset}`);
    }
    const k = 'rgba'.indexOf(c.channel ?? r.pack.slice(6));
    return [{ semantic: r.attribute, decode: (e) => e[k] * c.scale + c.offset }];
  },
  color1: () => [color1],
  // The float copy when it survived (exact), else the COLOR_1 code (gltfpack drops `_` attributes).
  portable: (r) => [{ semantic: r.attribute ?? '_CURVATURE_SF', decode: (e) => e[0] }, color1],
};

/**
 * Gives `geometry` the float attribute `_curvature` (the baked value per vertex) that the patched
 * shaders read, decoded from the bake's pack as its record says. Pass `THREE.BufferAttribute`
 * (this module imports nothing, so it works with whichever copy of three the page uses).
 * `record` defaults to geometry.userData.curvbake. Returns the record. Throws (naming the
 * problem) when there is no record or the data is missing.
 */
export function useBakedCurvature(geometry, BufferAttribute, record = geometry.userData.curvbake) {
  if (!record) throw new Error('curvature lighting: the primitive has no extras.curvbake record (not baked, or a tool dropped its extras)');
  const pack = record.pack ?? 'custom';
  const make = PACK_DECODERS[pack.split(':')[0]];
  if (!make) throw new Error(`curvature lighting: unknown pack '${pack}'`);
  const tried = [];
  for (const { semantic, decode } of make(record)) {
    const name = threeAttributeName(semantic);
    const attr = geometry.getAttribute(name);
    tried.push(name);
    if (!attr) continue;
    if (name === '_curvature' && attr.itemSize === 1) return record;
    const h = new Float32Array(attr.count);
    const e = new Array(attr.itemSize);
    for (let i = 0; i < attr.count; i++) {
      for (let k = 0; k < attr.itemSize; k++) e[k] = attr.getComponent(i, k);
      h[i] = decode(e);
    }
    geometry.setAttribute('_curvature', new BufferAttribute(h, 1));
    return record;
  }
  throw new Error(`curvature lighting: pack '${pack}' but the geometry has none of ${tried.map((t) => `'${t}'`).join(', ')}`);
}

/**
 * The `scale` for parameters tuned on scale-free values (curvbake's defaults are, see
 * docs/shading.md), from the record's normalisation: values baked with `--normalize bbox` or
 * `length=L` are scale-free already (1); a raw bake (`none`, 1/mesh units) is multiplied by the
 * mesh's bounding-box diagonal `diagonal` (mesh units), as `--normalize bbox` would, times the
 * recorded world scale when the bake was in world units (`space.mode` 'world', 1/world units).
 */
export function curvatureScale(record, diagonal) {
  const mode = String(record?.normalization?.mode ?? '');
  if (mode === 'bbox' || mode.startsWith('length=')) return 1.0;
  if (mode === 'none') {
    if (!(diagonal > 0) || !Number.isFinite(diagonal)) throw new Error(`curvature lighting: raw bake needs the mesh's bounding-box diagonal, got ${diagonal}`);
    const space = record.space;
    const world = space?.mode === 'world' && Number.isFinite(space.scale) && space.scale > 0 ? space.scale : 1;
    return diagonal * world;
  }
  throw new Error(`curvature lighting: unknown normalization mode '${mode}' in extras.curvbake`);
}
