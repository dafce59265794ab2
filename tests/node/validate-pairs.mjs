// Khronos glTF-Validator over (input, output) pairs, for tests/mutation.rs: prints one JSON line
// per pair, {output, fresh, kept, reexported}. `fresh` lists the errors (severity 0) of the output that the
// bake introduced: a code the input's report does not have, or a known code on an element the
// bake added (a pointer /accessors/K/... or /bufferViews/K/... with K at or past the input's
// count of that array: an inherited fault can only sit on an element the input had). `kept`
// lists the output's other errors (inherited from the input). A meshopt-compressed input is
// also judged by a plain re-export (see reexportErrors). An OBJ input has no report: all its
// output's errors are fresh. Usage: node validate-pairs.mjs pairs.json, with pairs.json =
// [{"input": path, "output": path}, ...].

import fs from 'node:fs';
import path from 'node:path';
import validator from 'gltf-validator';
import { NodeIO } from '@gltf-transform/core';
import { ALL_EXTENSIONS } from '@gltf-transform/extensions';
import { MeshoptDecoder } from 'meshoptimizer';

async function errors(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        const target = path.resolve(path.dirname(file), decodeURIComponent(uri));
        fs.readFile(target, (err, data) => (err ? reject(err.toString()) : resolve(new Uint8Array(data))));
      }),
  });
  return report.issues.messages.filter((m) => m.severity === 0);
}

/** The JSON of a .gltf/.glb, or null when it does not parse. */
function gltfJson(file) {
  try {
    let b = fs.readFileSync(file);
    if (b.length >= 20 && b.toString('latin1', 0, 4) === 'glTF') {
      b = b.subarray(20, 20 + b.readUInt32LE(12));
    }
    return JSON.parse(b.toString('utf8'));
  } catch {
    return null;
  }
}

const MESHOPT = ['EXT_meshopt_compression', 'KHR_meshopt_compression'];

/**
 * The errors of a plain re-export of a meshopt-compressed .glb: glTF-Transform decodes it
 * (meshoptimizer's reference decoder; KHR_meshopt_compression read under the EXT name, whose
 * JSON and bitstreams it shares, the names of equal length), drops the compression and writes
 * it out. glTF-Validator does not decode meshopt streams, so its report of the input misses
 * every fault of the compressed data (non-unit normals, out-of-range indices); the re-export
 * has them. null when glTF-Transform cannot read it.
 */
async function reexportErrors(file) {
  try {
    const latin = fs.readFileSync(file).toString('latin1').replaceAll(MESHOPT[1], MESHOPT[0]);
    await MeshoptDecoder.ready;
    const io = new NodeIO()
      .registerExtensions(ALL_EXTENSIONS)
      .registerDependencies({ 'meshopt.decoder': MeshoptDecoder });
    const doc = await io.readBinary(new Uint8Array(Buffer.from(latin, 'latin1')));
    for (const ext of doc.getRoot().listExtensionsUsed()) {
      if (ext.extensionName === MESHOPT[0]) ext.dispose();
    }
    const report = await validator.validateBytes(await io.writeBinary(doc), { maxIssues: 0 });
    return report.issues.messages.filter((m) => m.severity === 0);
  } catch {
    return null;
  }
}

const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

const pairs = JSON.parse(fs.readFileSync(process.argv[2], 'utf8'));
for (const { input, output } of pairs) {
  let known = new Set();
  let inJson = {};
  if (!input.endsWith('.obj')) {
    try {
      known = new Set((await errors(input)).map((m) => m.code));
    } catch {
      known = null; // an input the validator cannot read at all: nothing to compare against
    }
    inJson = gltfJson(input);
  }
  if (known === null) continue;
  const meshopt = MESHOPT.some((e) => (inJson?.extensionsUsed ?? []).includes(e));
  if (meshopt) {
    const again = input.endsWith('.glb') ? await reexportErrors(input) : null;
    if (again === null) continue; // its data cannot be checked: nothing to compare against
    for (const m of again) known.add(m.code);
  }
  const outJson = gltfJson(output);
  const added = (pointer) => {
    const m = /^\/(accessors|bufferViews)\/(\d+)/.exec(pointer ?? '');
    return m !== null && inJson !== null && Number(m[2]) >= (inJson[m[1]]?.length ?? 0);
  };
  // glTF-Transform recomputes bounds on write, so a decoded input's wrong min/max is judged
  // here: inherited when the accessor is the input's, its declared bounds unchanged.
  const inheritedBounds = (m) => {
    const b = /^\/accessors\/(\d+)\/(min|max)/.exec(m.pointer ?? '');
    if (!meshopt || b === null || added(m.pointer) || outJson === null) return false;
    const [k, key] = [Number(b[1]), b[2]];
    return same(inJson.accessors?.[k]?.[key], outJson.accessors?.[k]?.[key]);
  };
  const fresh = [];
  const kept = [];
  for (const m of await errors(output)) {
    const line = `${m.code} at ${m.pointer}: ${m.message}`;
    const inherited = (known.has(m.code) && !added(m.pointer)) || inheritedBounds(m);
    (inherited ? kept : fresh).push(line);
  }
  console.log(JSON.stringify({ output, fresh, kept, reexported: meshopt }));
}
