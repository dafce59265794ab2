// Khronos glTF-Validator over every output of the bake corpus (corpus.mjs): each output has
// 0 errors and no warning/info code that its input did not have, except the few that a packing
// mode necessarily creates (listed in EXPECTED_NEW with the reason). External resources (.bin
// beside a .gltf) are loaded, so a missing or short .bin is an error too.

import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import validator from 'gltf-validator';
import { assertCleanRefusal, bakeCorpus, mayRefuse, removeCorpus } from './corpus.mjs';
import { readAsset } from './gltf-read.mjs';

const corpus = bakeCorpus();
after(() => removeCorpus(corpus.dir));

/** Validates a .gltf/.glb file, resolving relative URIs against its folder. */
async function validate(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  return validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        const target = path.resolve(path.dirname(file), decodeURIComponent(uri));
        fs.readFile(target, (err, data) => (err ? reject(err.toString()) : resolve(new Uint8Array(data))));
      }),
  });
}

/**
 * The accessors that were COLOR_0 before the bake (color packing replaces them). Read from the
 * input for glTF, and for OBJ (whose glTF exists only in memory) from the same input's
 * custom-pack output, which keeps every imported accessor at its index.
 */
function replacedColorAccessors(entry) {
  const source = entry.input.endsWith('.obj')
    ? corpus.entries.find((e) => e.input === entry.input && e.variant.name === 'glb' && e.result.ok)?.output
    : entry.input;
  const out = new Set();
  if (!source) return out;
  for (const m of readAsset(source).json.meshes ?? []) {
    for (const p of m.primitives) if (p.attributes.COLOR_0 !== undefined) out.add(`/accessors/${p.attributes.COLOR_0}`);
  }
  return out;
}

/**
 * New issues a variant creates by design. Everything else new is a failure.
 * - texcoord:N: the packed TEXCOORD_N is sampled by no texture -> UNUSED_OBJECT (info).
 * - color:*: the input's COLOR_0 accessor is kept (lossless) but no longer referenced once the
 *   packed COLOR_0 replaces it -> UNUSED_OBJECT (info) on exactly that accessor.
 * - OBJ inputs (no glTF input to compare with): OBJ texcoords sampled by no texture (MTL maps
 *   are not converted) -> UNUSED_OBJECT on TEXCOORD_0.
 */
function expectedNew(entry, issue) {
  if (issue.code !== 'UNUSED_OBJECT' || issue.severity === 0 || issue.severity === 1) return false;
  const pack = entry.variant.args[entry.variant.args.indexOf('--pack') + 1] ?? 'custom';
  if (/^\/meshes\/\d+\/primitives\/\d+\/attributes\/TEXCOORD_1$/.test(issue.pointer) && pack === 'texcoord:1') return true;
  if (pack.startsWith('color:') && replacedColorAccessors(entry).has(issue.pointer)) return true;
  if (entry.input.endsWith('.obj') && /\/attributes\/TEXCOORD_0$/.test(issue.pointer)) return true;
  return false;
}

const inputIssues = new Map();
async function inputCodes(input) {
  if (input.endsWith('.obj')) return new Set();
  if (!inputIssues.has(input)) {
    const r = await validate(input);
    inputIssues.set(input, new Set(r.issues.messages.map((m) => m.code)));
  }
  return inputIssues.get(input);
}

test('corpus is not empty and covers every source and variant', () => {
  const labels = corpus.entries.map((e) => e.label);
  assert.ok(labels.some((l) => l.includes('gltf-samples/')), 'Khronos samples');
  assert.ok(labels.some((l) => l.includes('real-meshes/')), 'real OBJ meshes');
  assert.ok(labels.some((l) => l.includes('generated star_prism.obj')), 'generated OBJ case');
  for (const v of ['glb', 'gltf', 'texcoord1', 'color_r', 'principal', 'morph', 'color1', 'portable']) {
    assert.ok(
      corpus.entries.some((e) => e.variant.name === v && e.result.ok),
      `variant ${v} baked at least once`,
    );
  }
  // Refusals are only tolerated where glTF forbids the output; they must stay the exception.
  const refused = corpus.entries.filter((e) => !e.result.ok);
  assert.ok(refused.every((e) => mayRefuse(e)), `unexpected failures: ${refused.map((e) => e.label)}`);
});

for (const entry of corpus.entries) {
  test(`glTF-Validator: ${entry.label}`, async () => {
    if (!entry.result.ok && mayRefuse(entry)) return assertCleanRefusal(assert, entry);
    assert.ok(entry.result.ok, `bake failed (exit ${entry.result.status}): ${entry.result.stderr}`);
    const report = await validate(entry.output);
    const errors = report.issues.messages.filter((m) => m.severity === 0);
    assert.deepEqual(errors, [], `validator errors in ${entry.output}`);
    const known = await inputCodes(entry.input);
    const fresh = report.issues.messages.filter((m) => m.severity <= 2 && !known.has(m.code) && !expectedNew(entry, m));
    assert.deepEqual(fresh, [], 'warnings/infos the input did not have');
    // The validator saw what the bake added: an accessor per baked primitive.
    const asset = readAsset(entry.output);
    const baked = (asset.json.meshes ?? []).flatMap((m) => m.primitives).filter((p) => p.extras?.curvbake);
    assert.ok(baked.length > 0, 'at least one baked primitive');
    assert.ok(report.info.totalVertexCount > 0 || report.info.drawCallCount > 0);
  });
}
