// Every pack mode (packs.mjs) through the asset-pipeline tools that come after curvbake, with
// the pinned npm packages: glTF-Transform's CLI (copy, weld, dedup, prune, quantize, meshopt,
// optimize; defaults) and gltfpack (defaults and the flags that matter). For each tool x pack:
// is the attribute still there, what is the decoded value's error against the bake (max over
// vertices matched by position, % of the value range), and is the primitive record
// (extras.curvbake, which holds the colour decode constants) kept, lost or pointing elsewhere.
//
// Outputs are read with glTF-Transform's NodeIO (KHR_mesh_quantization dequantised through
// normalized accessors and the node transforms; EXT_meshopt_compression decoded by
// meshoptimizer's reference decoder), as a consumer would; nothing is corrected afterwards (a
// TEXCOORD that gltfpack quantised against a texture transform no texture uses stays as read).
//
// Script: `node tests/node/pipeline-tools.mjs` prints the table of docs/engines.md; `--write-docs`
// replaces it there (between the pipeline-tools markers); `--json FILE` writes the raw results.
// pipeline-tools.test.mjs runs the same matrix and checks the document is current.

import { execFile } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { promisify } from 'node:util';
import { NodeIO } from '@gltf-transform/core';
import { ALL_EXTENSIONS } from '@gltf-transform/extensions';
import { pack as gltfpack } from 'gltfpack';
import { MeshoptDecoder } from 'meshoptimizer';
import { root } from './corpus.mjs';
import { parseGlb } from './gltf-read.mjs';
import { PACKS, bakePacks, boundOf, compareByPosition, decodeSlack, labelOf, slug } from './packs.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const GLTF_TRANSFORM = path.join(here, 'node_modules/@gltf-transform/cli/bin/cli.js');
const run = promisify(execFile);

// glTF-Transform: its CLI, one process per run. gltfpack: the npm package's library entry point
// (the same WebAssembly build and argument parser its cli.js calls), in this process.
const gt = (op) => ({
  tool: 'glTF-Transform',
  flags: op,
  run: (i, o) => run(process.execPath, [GLTF_TRANSFORM, op, i, o], { timeout: 120000 }),
});
const gp = (flags) => ({
  tool: 'gltfpack',
  flags: flags || '(defaults)',
  run: (i, o) => gltfpack(['-i', i, '-o', o, ...flags.split(' ').filter(Boolean)], { read: (f) => fs.readFileSync(f), write: (f, d) => fs.writeFileSync(f, d) }),
});

/** One row per tool run (the command's defaults apart from the listed flags). */
export const TOOLS = [
  gt('copy'), gt('weld'), gt('dedup'), gt('prune'), gt('quantize'), gt('meshopt'), gt('optimize'),
  gp(''), gp('-kv'), gp('-vtf'), gp('-noq'), gp('-ke'), gp('-kv -vtf'), gp('-kv -noq'), gp('-kv -vc 16'),
  gp('-kv -noq -ke'), gp('-c -kv -noq -ke'),
];

/** Largest position mismatch accepted when matching vertices (fraction of the bbox diagonal):
 *  14-bit position quantisation moves a vertex by at most 6e-5 of it. */
const POSITION_TOLERANCE = 1e-3;
/** The issue's bar for "survives": the decoded values within 1 % of the value range. */
export const SURVIVES_WITHIN = 0.01;

let io = null;
async function reader() {
  if (!io) {
    await MeshoptDecoder.ready;
    io = new NodeIO().registerExtensions(ALL_EXTENSIONS).registerDependencies({ 'meshopt.decoder': MeshoptDecoder });
  }
  return io;
}

/** The record state of every primitive in the raw JSON: 'kept', 'lost', or 'stale' (its
 *  accessor index is not the attribute's accessor, or the attribute is gone). */
function recordState(file, row) {
  const json = parseGlb(new Uint8Array(fs.readFileSync(file))).json;
  const states = new Set();
  for (const m of json.meshes ?? []) {
    for (const p of m.primitives) {
      const r = p.extras?.curvbake;
      if (!r) states.add('lost');
      else if (p.attributes[row.semantic] === undefined || p.attributes[r.attribute] !== r.accessor) states.add('stale');
      else states.add('kept');
    }
  }
  return ['stale', 'lost', 'kept'].find((s) => states.has(s)) ?? 'lost';
}

/** Reads a tool's output: world positions, decoded values, record state, for one pack. */
export async function measure(file, row, reference, bakeRecord) {
  const doc = await (await reader()).read(file);
  const positions = [];
  const values = [];
  let present = true;
  let record = null;
  for (const node of doc.getRoot().listNodes()) {
    const mesh = node.getMesh();
    if (!mesh) continue;
    const m = node.getWorldMatrix();
    for (const prim of mesh.listPrimitives()) {
      record ??= prim.getExtras()?.curvbake ?? null;
      const pos = prim.getAttribute('POSITION');
      const attr = prim.getAttribute(row.semantic);
      if (!attr) {
        present = false;
        continue;
      }
      const p = [];
      const a = [];
      for (let i = 0; i < pos.getCount(); i++) {
        pos.getElement(i, p);
        attr.getElement(i, a);
        positions.push(m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12], m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13], m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14]);
        // Decoded with the output's own record when it has one, else with the bake's (which
        // an application would no longer have: `decodable` says so).
        values.push(row.decode(a, record ?? bakeRecord));
      }
    }
  }
  const state = recordState(file, row);
  if (!present) return { present: false, record: state };
  const c = compareByPosition(reference, Float64Array.from(positions), Float64Array.from(values), POSITION_TOLERANCE, bakeRecord.normalization.factor, boundOf(row, bakeRecord));
  // Colour packs need the record's decode constants; a stale accessor index does not lose them.
  const decodable = !row.needsRecord || (state !== 'lost' && Number.isFinite(record?.encoding?.scale));
  return {
    present: true,
    vertices: c.count,
    unmatched: c.unmatched,
    maxRel: c.maxAbs <= decodeSlack(bakeRecord, reference) ? 0 : c.maxRel,
    // No error beyond what the pack's own encoding allows: the tool kept the stored data.
    withinBound: c.unmatched === 0 && c.excess <= decodeSlack(bakeRecord, reference),
    record: state,
    decodable,
    survives: c.unmatched === 0 && c.maxRel <= SURVIVES_WITHIN && decodable,
  };
}

/** Runs a promise-returning job for every item, `workers` at a time. */
async function pool(items, workers, job) {
  let next = 0;
  await Promise.all(Array.from({ length: workers }, async () => {
    while (next < items.length) await job(items[next++]);
  }));
}

/**
 * Bakes every pack, runs every tool on every bake (2 at a time) and measures the results.
 * Returns { packs, tools, cells: Map("tool|flags|pack" -> result), versions }.
 */
export async function runMatrix({ packs = PACKS, tools = TOOLS, workers = 2 } = {}) {
  const baked = bakePacks(packs);
  // One tool run per (tool, pack); every row of that pack (a mode may write two attributes) is
  // measured on the same output.
  const jobs = [];
  for (const t of tools) for (const pack of new Set(packs.map((r) => r.pack))) jobs.push({ t, pack });
  const cells = new Map();
  try {
    await pool(jobs, workers, async ({ t, pack }) => {
      const out = path.join(baked.dir, `${slug(t.tool)}.${slug(t.flags)}.${slug(pack)}.glb`);
      let error = null;
      try {
        await t.run(baked.outputs.get(pack), out);
      } catch (e) {
        error = String(e.stderr || e.message).trim().split('\n').pop();
      }
      for (const row of packs.filter((r) => r.pack === pack)) {
        cells.set(key(t, labelOf(row)), error ? { error } : await measure(out, row, baked.reference, baked.records.get(pack)));
      }
    });
  } finally {
    fs.rmSync(baked.dir, { recursive: true, force: true });
  }
  return { packs, tools, cells, versions: versions() };
}

/** The cell key of a tool run and a PACKS row label. */
export const key = (t, label) => `${t.tool}|${t.flags}|${label}`;

function versions() {
  const v = (p) => JSON.parse(fs.readFileSync(path.join(here, 'node_modules', p, 'package.json'), 'utf8')).version;
  return { 'glTF-Transform': v('@gltf-transform/cli'), gltfpack: v('gltfpack'), meshoptimizer: v('meshoptimizer') };
}

/** "0.39 %" with two significant digits, "exact" for 0 (equal up to the f32 rounding of the decode). */
function pct(rel) {
  if (rel === 0) return 'exact';
  const p = rel * 100;
  return `${p >= 10 ? p.toFixed(0) : p.toPrecision(2)} %`;
}

function cellText(c) {
  if (c.error) return `tool error`;
  if (!c.present) return '**dropped**';
  let s = pct(c.maxRel);
  if (c.unmatched) s += ` (${c.unmatched} vertices moved)`;
  if (!c.survives) s = `**${s}**`;
  if (!c.decodable) s += ', record lost';
  return s;
}

function recordSummary(cells, t, packs) {
  const by = new Map();
  for (const row of packs) {
    const c = cells.get(key(t, labelOf(row)));
    const s = c.error ? 'tool error' : c.record;
    if (!by.has(s)) by.set(s, []);
    if (!by.get(s).includes(row.pack)) by.get(s).push(row.pack);
  }
  if (by.size === 1) return [...by.keys()][0];
  return [...by].map(([s, p]) => `${s}: ${p.join(', ')}`).join('; ');
}

/** The docs/engines.md table: one row per tool run, one column per pack, plus the record column. */
export function markdown({ packs, tools, cells, versions: v }) {
  const lines = [];
  lines.push(`| tool (${Object.entries(v).map(([k, x]) => `${k} ${x}`).join(', ')}) | ${packs.map((p) => `\`${labelOf(p)}\``).join(' | ')} | record (\`extras.curvbake\`) |`);
  lines.push(`| --- | ${packs.map(() => '---').join(' | ')} | --- |`);
  for (const t of tools) {
    lines.push(`| ${t.tool} \`${t.flags}\` | ${packs.map((row) => cellText(cells.get(key(t, labelOf(row))))).join(' | ')} | ${recordSummary(cells, t, packs)} |`);
  }
  lines.push('');
  lines.push('Survives (within 1 % of the value range, every vertex, decodable from the file alone):');
  lines.push('');
  for (const tool of [...new Set(tools.map((t) => t.tool))]) {
    const keep = packs.map((row) => {
      const ok = tools.filter((t) => t.tool === tool && cells.get(key(t, labelOf(row))).survives).map((t) => `\`${t.flags}\``);
      return `\`${labelOf(row)}\`: ${ok.length ? ok.join(', ') : 'none'}`;
    });
    lines.push(`- ${tool}: ${keep.join('; ')}`);
  }
  return lines.join('\n');
}

export const DOC = path.join(root, 'docs', 'engines.md');
export const BEGIN = '<!-- pipeline-tools:begin (generated by `node tests/node/pipeline-tools.mjs --write-docs`) -->';
export const END = '<!-- pipeline-tools:end -->';

/** The generated section currently in docs/engines.md (null when the markers are missing). */
export function docSection() {
  const text = fs.readFileSync(DOC, 'utf8');
  const a = text.indexOf(BEGIN);
  const b = text.indexOf(END);
  if (a < 0 || b < a) return null;
  return text.slice(a + BEGIN.length, b).trim();
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const args = process.argv.slice(2);
  const t0 = Date.now();
  const m = await runMatrix({ workers: Math.max(1, Math.min(2, os.cpus().length)) });
  const table = markdown(m);
  console.log(table);
  console.error(`(${m.tools.length} tool runs x ${m.packs.length} packs in ${((Date.now() - t0) / 1000).toFixed(1)} s)`);
  const j = args.indexOf('--json');
  if (j >= 0) fs.writeFileSync(args[j + 1], JSON.stringify(Object.fromEntries(m.cells), null, 1));
  if (args.includes('--write-docs')) {
    const text = fs.readFileSync(DOC, 'utf8');
    const a = text.indexOf(BEGIN);
    const b = text.indexOf(END);
    if (a < 0 || b < a) throw new Error(`docs/engines.md has no ${BEGIN} ... ${END} section`);
    fs.writeFileSync(DOC, `${text.slice(0, a + BEGIN.length)}\n${table}\n${text.slice(b)}`);
  }
}
