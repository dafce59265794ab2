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

/**
 * How each `--pack` mode stores H, keyed by the mode's name before any ':'. Each entry turns the
 * record into { semantic, component, decode(stored) -> H }. A new pack mode is one entry.
 */
export const PACK_DECODERS = {
  custom: (r) => ({ semantic: r.attribute, component: 0, decode: (s) => s }),
  texcoord: (r) => ({ semantic: r.attribute, component: 0, decode: (s) => s }),
  color: (r) => {
    const e = r.encoding;
    if (!e || !Number.isFinite(e.scale) || !Number.isFinite(e.offset)) {
      throw new Error(`curvature lighting: pack '${r.pack}' needs extras.curvbake.encoding {scale, offset}`);
    }
    return { semantic: r.attribute, component: 'rgba'.indexOf(e.channel ?? r.pack.slice(6)), decode: (s) => s * e.scale + e.offset };
  },
};

/**
 * Gives `geometry` the float attribute `_curvature` (H per vertex) that the patched shaders read,
 * decoded from the bake's pack as its record says. Pass `THREE.BufferAttribute` (this module
 * imports nothing, so it works with whichever copy of three the page uses). `record` defaults to
 * geometry.userData.curvbake. Returns the record. Throws (naming the problem) when there is no
 * record or the data is missing.
 */
export function useBakedCurvature(geometry, BufferAttribute, record = geometry.userData.curvbake) {
  if (!record) throw new Error('curvature lighting: the primitive has no extras.curvbake record (not baked, or a tool dropped its extras)');
  const pack = record.pack ?? 'custom';
  const make = PACK_DECODERS[pack.split(':')[0]];
  if (!make) throw new Error(`curvature lighting: unknown pack '${pack}'`);
  const { semantic, component, decode } = make(record);
  const name = threeAttributeName(semantic);
  const attr = geometry.getAttribute(name);
  if (!attr || component < 0 || component >= attr.itemSize) {
    throw new Error(`curvature lighting: pack '${pack}' but the geometry has no '${name}' (component ${component})`);
  }
  if (name === '_curvature' && attr.itemSize === 1) return record;
  const h = new Float32Array(attr.count);
  for (let i = 0; i < attr.count; i++) h[i] = decode(attr.getComponent(i, component));
  geometry.setAttribute('_curvature', new BufferAttribute(h, 1));
  return record;
}

/**
 * The `scale` for parameters tuned on scale-free values (curvbake's defaults are, see README
 * *Shading*), from the record's normalisation: values baked with `--normalize bbox` or
 * `length=L` are scale-free already (1); a raw bake (`none`, 1/mesh units) is multiplied by the
 * mesh's bounding-box diagonal `diagonal` (in the units of the bake), as `--normalize bbox` would.
 */
export function curvatureScale(record, diagonal) {
  const mode = String(record?.normalization?.mode ?? '');
  if (mode === 'bbox' || mode.startsWith('length=')) return 1.0;
  if (mode === 'none') {
    if (!(diagonal > 0) || !Number.isFinite(diagonal)) throw new Error(`curvature lighting: raw bake needs the mesh's bounding-box diagonal, got ${diagonal}`);
    return diagonal;
  }
  throw new Error(`curvature lighting: unknown normalization mode '${mode}' in extras.curvbake`);
}
