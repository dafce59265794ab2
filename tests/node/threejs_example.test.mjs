// The three.js example (examples/threejs/curvature-lighting.mjs) patched into three's own
// MeshPhongMaterial and MeshLambertMaterial programs: three assembles the final GLSL ES 3.00
// shaders (through a recording stand-in for the WebGL2 context, as no GPU is here), and
// Khronos' glslangValidator must accept both stages, for the shipped snippet and for every
// effect subset `curvbake shader` prints. glslangValidator or the binary missing is a failure.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync, existsSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import * as THREE from 'three';
import { useCurvatureLighting, patchShaders, curvParamsValue, effectsOf } from '../../examples/threejs/curvature-lighting.mjs';

const REPO = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
const SHIPPED = readFileSync(join(REPO, 'shader_snippets', 'curvature_lighting.glsl'), 'utf8');
const BIN = process.env.CURVBAKE_BIN || join(REPO, 'target', 'release', 'curvbake');
const WORK = mkdtempSync(join(tmpdir(), 'curvbake-three-'));

function snippetFor(effects) {
  assert.ok(existsSync(BIN), `curvbake binary not found at ${BIN}; run cargo build --release`);
  const r = spawnSync(BIN, ['shader', '--lang', 'glsl', '--effects', effects], { encoding: 'utf8' });
  assert.equal(r.status, 0, r.stderr);
  return r.stdout;
}

/** A WebGL2 context stand-in: constants are their names, shaderSource calls are recorded. */
function recordingContext(sources) {
  const canvas = { width: 1, height: 1, style: {}, addEventListener() {}, removeEventListener() {} };
  return new Proxy({}, {
    get(_, key) {
      if (typeof key !== 'string') return undefined;
      if (/^[A-Z0-9_]+$/.test(key)) return key;
      switch (key) {
        case 'canvas': return canvas;
        case 'drawingBufferWidth': case 'drawingBufferHeight': return 1;
        case 'getContextAttributes': return () => ({ alpha: true, antialias: false, depth: true, stencil: false, premultipliedAlpha: true, preserveDrawingBuffer: false, powerPreference: 'default' });
        case 'getParameter': return (p) => {
          if (p === 'VERSION') return 'WebGL 2.0';
          if (p === 'SHADING_LANGUAGE_VERSION') return 'WebGL GLSL ES 3.00';
          if (p === 'SCISSOR_BOX' || p === 'VIEWPORT') return new Int32Array([0, 0, 1, 1]);
          return typeof p === 'string' && p.startsWith('MAX_') ? 16 : 0;
        };
        case 'getShaderPrecisionFormat': return () => ({ precision: 23, rangeMin: 127, rangeMax: 127 });
        case 'getExtension': return () => ({});
        case 'getSupportedExtensions': return () => [];
        case 'shaderSource': return (_s, src) => { sources.push(src); };
        case 'getShaderParameter': case 'getProgramParameter':
          return (_o, p) => (p === 'ACTIVE_UNIFORMS' || p === 'ACTIVE_ATTRIBUTES' ? 0 : true);
        case 'getShaderInfoLog': case 'getProgramInfoLog': return () => '';
        case 'getAttribLocation': case 'getUniformLocation': return () => -1;
        case 'isContextLost': return () => false;
        default: return () => ({});
      }
    },
  });
}

/** three's final [vertex, fragment] sources for `material` on a mesh with `_curvature`. */
function threeProgram(material) {
  const sources = [];
  const gl = recordingContext(sources);
  const renderer = new THREE.WebGLRenderer({ context: gl, canvas: gl.canvas });
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.Float32BufferAttribute([0, 0, 0, 1, 0, 0, 0, 1, 0], 3));
  geometry.setAttribute('normal', new THREE.Float32BufferAttribute([0, 0, 1, 0, 0, 1, 0, 0, 1], 3));
  geometry.setAttribute('_curvature', new THREE.Float32BufferAttribute([0.1, -0.2, 0.3], 1));
  const scene = new THREE.Scene();
  scene.add(new THREE.Mesh(geometry, material));
  scene.add(new THREE.AmbientLight(0xffffff, 0.5));
  scene.add(new THREE.DirectionalLight(0xffffff, 1.0));
  renderer.compile(scene, new THREE.PerspectiveCamera());
  assert.equal(sources.length, 2, 'expected one vertex and one fragment shader');
  return sources;
}

let counter = 0;
/** glslangValidator's verdict; three's `average` helper is renamed first because glslang 12
 *  wrongly treats `average` as a built-in in ES profiles (it is not one in GLSL ES 3.00). */
function glslang(source, stage) {
  const file = join(WORK, `s${counter++}.${stage}`);
  writeFileSync(file, source.replace(/\baverage\b/g, 'three_average'));
  const r = spawnSync('glslangValidator', [file], { encoding: 'utf8' });
  assert.ok(!r.error, `glslangValidator could not be run (${r.error}); install glslang-tools`);
  return { ok: r.status === 0, log: r.stdout + r.stderr };
}

const PARAMS = { alpha: 0.5, mu: -2.0, sigma: 4.0, lambda: 0.1, gamma: 1.0 };

for (const [label, snippet] of [
  ['shipped', () => SHIPPED],
  ['diffuse-gain', () => snippetFor('diffuse-gain')],
  ['ambient-attenuation', () => snippetFor('ambient-attenuation')],
]) {
  for (const Material of [THREE.MeshPhongMaterial, THREE.MeshLambertMaterial]) {
    test(`three.js ${Material.name} with the ${label} snippet compiles as GLSL ES 3.00`, () => {
      const src = snippet();
      const material = new Material({ color: 0xdddddd });
      const uniforms = useCurvatureLighting(material, src, PARAMS, 1.0);
      const [vs, fs] = threeProgram(material);
      assert.match(vs, /^#version 300 es/);
      assert.match(vs, /vCurvature = _curvature;/);
      const e = effectsOf(src);
      assert.equal(fs.includes('reflectedLight.directDiffuse *= curv_diffuse_gain('), e.includes('diffuse-gain'));
      assert.equal(fs.includes('reflectedLight.indirectDiffuse *= curv_ambient_attenuation('), e.includes('ambient-attenuation'));
      assert.deepEqual(Object.keys(uniforms.curvParams.value).sort(),
        [...(e.includes('diffuse-gain') ? ['alpha', 'mu', 'sigma'] : []), ...(e.includes('ambient-attenuation') ? ['gamma', 'lambda'] : [])].sort());
      for (const [source, stage] of [[vs, 'vert'], [fs, 'frag']]) {
        const r = glslang(source, stage);
        assert.ok(r.ok, `${Material.name} ${label} ${stage} rejected:\n${r.log}`);
      }
    });
  }
}

test('a broken snippet is rejected (the check can fail)', () => {
  const broken = SHIPPED.replace('return 1.0 + alpha', 'return vec2(1.0) + alpha');
  assert.notEqual(broken, SHIPPED);
  const material = new THREE.MeshPhongMaterial();
  useCurvatureLighting(material, broken, PARAMS);
  const [, fs] = threeProgram(material);
  assert.equal(glslang(fs, 'frag').ok, false);
});

test('a standard-model snippet leaves the shaders unchanged; bad parameters are refused', () => {
  const none = snippetFor('none');
  assert.deepEqual(effectsOf(none), []);
  const p = patchShaders(THREE.ShaderLib.phong.vertexShader, THREE.ShaderLib.phong.fragmentShader, none);
  assert.equal(p.fragmentShader, THREE.ShaderLib.phong.fragmentShader);
  assert.throws(() => curvParamsValue(SHIPPED, { alpha: 1, mu: 0, sigma: 1, lambda: 0.1 }), /'gamma'/);
  assert.throws(() => curvParamsValue(SHIPPED, { ...PARAMS, sigma: NaN }), /'sigma'/);
});
