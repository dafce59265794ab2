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
