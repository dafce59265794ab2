// The pipeline-tool matrix (pipeline-tools.mjs) run with the pinned glTF-Transform and gltfpack:
// the facts docs/engines.md states about each tool are asserted here, and its generated
// table must equal what this run measures, so it cannot go stale (regenerate with
// `node tests/node/pipeline-tools.mjs --write-docs`).

import { test, before } from 'node:test';
import assert from 'node:assert/strict';
import { PACKS, labelOf } from './packs.mjs';
import { TOOLS, key, markdown, docSection, runMatrix } from './pipeline-tools.mjs';

let m;
before(async () => {
  m = await runMatrix();
});

const cell = (tool, flags, pack) => {
  const t = TOOLS.find((x) => x.tool === tool && x.flags === flags);
  assert.ok(t, `no TOOLS row ${tool} ${flags}`);
  const c = m.cells.get(key(t, pack));  // pack = a PACKS label
  assert.ok(!c.error, `${tool} ${flags} on --pack ${pack} failed: ${c.error}`);
  return c;
};
const colours = PACKS.filter((p) => p.semantic === 'COLOR_0').map(labelOf);
const GP = TOOLS.filter((t) => t.tool === 'gltfpack').map((t) => t.flags);
const GT = TOOLS.filter((t) => t.tool === 'glTF-Transform').map((t) => t.flags);
const packRowOf = (label) => PACKS.find((r) => labelOf(r) === label);

test('every tool ran on every pack, and every surviving attribute matched every vertex by position', () => {
  assert.equal(m.cells.size, TOOLS.length * PACKS.length);
  for (const [k, c] of m.cells) {
    assert.ok(!c.error, `${k}: ${c.error}`);
    if (c.present) assert.equal(c.unmatched, 0, `${k}: vertices moved beyond quantisation`);
  }
});

test('glTF-Transform keeps the custom attribute exactly through every command', () => {
  for (const op of GT) assert.equal(cell('glTF-Transform', op, 'custom').maxRel, 0, op);
});

test('glTF-Transform prune and optimize delete --pack texcoord:1 as unused; the other commands keep it exactly', () => {
  for (const op of GT) {
    const c = cell('glTF-Transform', op, 'texcoord:1');
    if (op === 'prune' || op === 'optimize') assert.equal(c.present, false, op);
    else assert.equal(c.maxRel, 0, op);
  }
});

test('gltfpack drops the custom attribute with every flag set, -kv included', () => {
  for (const flags of GP) assert.equal(cell('gltfpack', flags, 'custom').present, false, flags);
});

test('gltfpack keeps --pack texcoord:1 only with -kv: exact with -noq, within 0.01 % with -vtf, silently wrong (> 50 %) with 12-bit default quantisation', () => {
  for (const flags of GP) {
    const c = cell('gltfpack', flags, 'texcoord:1');
    if (!flags.includes('-kv')) assert.equal(c.present, false, flags);
  }
  assert.equal(cell('gltfpack', '-kv -noq', 'texcoord:1').maxRel, 0);
  assert.equal(cell('gltfpack', '-c -kv -noq -ke', 'texcoord:1').maxRel, 0, 'meshopt-compressed (-c) and decoded: still exact');
  assert.ok(cell('gltfpack', '-kv -vtf', 'texcoord:1').maxRel < 1e-4);
  assert.ok(cell('gltfpack', '-kv', 'texcoord:1').maxRel > 0.5);
  assert.ok(cell('gltfpack', '-kv -vc 16', 'texcoord:1').maxRel > 0.5, '-vc does not touch texcoords');
});

test('colour packs are quantised to 8 bits by glTF-Transform quantize/meshopt/optimize and gltfpack (0.2-0.4 % of the range), 16 bits with gltfpack -vc 16', () => {
  for (const pack of colours) {
    for (const op of ['copy', 'weld', 'dedup', 'prune']) assert.equal(cell('glTF-Transform', op, pack).maxRel, 0, `${op} ${pack}`);
    for (const op of ['quantize', 'meshopt', 'optimize']) {
      const e = cell('glTF-Transform', op, pack).maxRel;
      assert.ok(e > 0.5 / 255 / 2 && e <= 1 / 255, `${op} ${pack}: ${e}`);
    }
    for (const flags of GP.filter((f) => !f.includes('-vc'))) {
      const e = cell('gltfpack', flags, pack).maxRel;
      assert.ok(e > 0.5 / 255 / 2 && e <= 1 / 255, `gltfpack ${flags} ${pack}: ${e}`);
    }
    assert.ok(cell('gltfpack', '-kv -vc 16', pack).maxRel < 2 / 65535);
  }
});

test('gltfpack drops primitive extras (the colour decode constants) unless -ke', () => {
  for (const flags of GP) {
    for (const pack of colours) {
      const c = cell('gltfpack', flags, pack);
      assert.equal(c.record === 'lost', !flags.includes('-ke'), `${flags} ${pack}: record ${c.record}`);
      assert.equal(c.decodable, flags.includes('-ke'), `${flags} ${pack}`);
    }
  }
});

// The scale-free modes (--pack color1 / portable): made to survive the tools' default runs.
const FLOAT_SF = 'portable (_CURVATURE_SF)';
const CODE_SF = 'portable (COLOR_1)';

test('--pack portable survives every glTF-Transform command and every gltfpack flag set within 1 %, through one of its attributes, decodable without the record', () => {
  for (const t of TOOLS) {
    const f = cell(t.tool, t.flags, FLOAT_SF);
    const c = cell(t.tool, t.flags, CODE_SF);
    assert.ok(f.survives || c.survives, `${t.tool} ${t.flags}: _CURVATURE_SF ${JSON.stringify(f)}, COLOR_1 ${JSON.stringify(c)}`);
    assert.equal(packRowOf(FLOAT_SF).needsRecord || packRowOf(CODE_SF).needsRecord, false);
  }
  // Which one: glTF-Transform keeps the float exactly; gltfpack keeps the COLOR_1 code exactly.
  for (const op of GT) assert.equal(cell('glTF-Transform', op, FLOAT_SF).maxRel, 0, op);
  for (const flags of GP) assert.ok(cell('gltfpack', flags, CODE_SF).withinBound, flags);
});

test('--pack color1: gltfpack keeps the COLOR_1 code exactly with every flag set (8-bit exact); glTF-Transform prune and optimize delete COLOR_1', () => {
  for (const flags of GP) assert.ok(cell('gltfpack', flags, 'color1').withinBound, flags);
  for (const op of GT) {
    const c = cell('glTF-Transform', op, 'color1');
    if (op === 'prune' || op === 'optimize') assert.equal(c.present, false, op);
    else assert.ok(c.withinBound, op);
  }
  // The code's own error on spot (|k| <= 74): about 1e-4 of the value range.
  assert.ok(cell('glTF-Transform', 'copy', 'color1').maxRel < 2e-4);
});

test('the docs/engines.md table is what this run measured', () => {
  const section = docSection();
  assert.ok(section !== null, 'docs/engines.md has the pipeline-tools section markers');
  assert.equal(section, markdown(m), 'docs/engines.md table is stale: run `node tests/node/pipeline-tools.mjs --write-docs`');
});
