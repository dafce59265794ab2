// Khronos glTF-Validator over (input, output) pairs, for tests/mutation.rs: prints one JSON line
// per pair, {output, fresh}, where `fresh` lists the errors (severity 0) of the output whose code
// the input does not have (an OBJ input has none). Usage: node validate-pairs.mjs pairs.json,
// with pairs.json = [{"input": path, "output": path}, ...].

import fs from 'node:fs';
import path from 'node:path';
import validator from 'gltf-validator';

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

const pairs = JSON.parse(fs.readFileSync(process.argv[2], 'utf8'));
for (const { input, output } of pairs) {
  let known = new Set();
  if (!input.endsWith('.obj')) {
    try {
      known = new Set((await errors(input)).map((m) => m.code));
    } catch {
      known = null; // an input the validator cannot read at all: nothing to compare against
    }
  }
  if (known === null) continue;
  const fresh = (await errors(output)).filter((m) => !known.has(m.code)).map((m) => `${m.code} at ${m.pointer}: ${m.message}`);
  console.log(JSON.stringify({ output, fresh }));
}
