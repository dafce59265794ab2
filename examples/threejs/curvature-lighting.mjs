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

/** The material's vertex and fragment shader text with the snippet and the `_curvature` varying. */
export function patchShaders(vertexShader, fragmentShader, snippet) {
  const e = effectsOf(snippet);
  if (e.length === 0) {
    // A standard-model snippet: the material shades as it always did.
    return { vertexShader, fragmentShader };
  }
  const vs = replaceOnce(
    replaceOnce(vertexShader, '#include <common>',
      '#include <common>\nattribute float _curvature;\nvarying float vCurvature;', 'vertex'),
    '#include <begin_vertex>', '#include <begin_vertex>\n\tvCurvature = _curvature;', 'vertex');
  let apply = '\tfloat curvC = curv_from_baked( vCurvature, curvScale );\n';
  if (e.includes('diffuse-gain')) {
    apply += '\treflectedLight.directDiffuse *= curv_diffuse_gain( curvC, curvParams.alpha, curvParams.mu, curvParams.sigma );\n';
  }
  if (e.includes('ambient-attenuation')) {
    apply += '\treflectedLight.indirectDiffuse *= curv_ambient_attenuation( curvC, curvParams.lambda, curvParams.gamma );\n';
  }
  const fs = replaceOnce(
    replaceOnce(fragmentShader, '#include <common>',
      `#include <common>\n${snippet}\nuniform CurvLightingParams curvParams;\nuniform float curvScale;\nvarying float vCurvature;`,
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
