#!/usr/bin/env node
// The Khronos glTF validator on one .glb/.gltf: prints the counts of errors, warnings, infos and
// hints and every error and warning; exits 1 when there is any error, 2 when it cannot run.
//   node tests/clients/validate.mjs FILE.glb
import { readFile } from 'node:fs/promises';
import path from 'node:path';

const SETUP = 'the Node packages of the client tests are missing: run `npm ci --prefix tests/clients` ' +
  '(or bash scripts/setup.sh)';

const file = process.argv[2];
if (!file || process.argv.length > 3) {
  console.error('usage: node validate.mjs FILE.glb|FILE.gltf');
  process.exit(2);
}

let validator;
try {
  const mod = await import('gltf-validator');
  validator = typeof mod.validateBytes === 'function' ? mod : mod.default;
} catch (e) {
  console.error(`validate.mjs: ${SETUP} (${e.code ?? e.message})`);
  process.exit(2);
}

let data;
try {
  data = new Uint8Array(await readFile(file));
} catch (e) {
  console.error(`validate.mjs: cannot read ${file}: ${e.message}`);
  process.exit(2);
}

const report = await validator.validateBytes(data, {
  uri: path.basename(file),
  maxIssues: 0, // report everything
  externalResourceFunction: (uri) =>
    readFile(path.resolve(path.dirname(file), decodeURIComponent(uri))).then((b) => new Uint8Array(b)),
});

const { numErrors, numWarnings, numInfos, numHints, messages } = report.issues;
console.log(`${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos, ${numHints} hints ` +
  `(glTF validator ${report.validatorVersion})`);
const severity = ['error', 'warning', 'info', 'hint'];
let shown = 0;
for (const m of messages) {
  if (m.severity > 1 && shown >= 20) continue; // all errors and warnings, the first 20 of the rest
  console.log(`  ${severity[m.severity]} ${m.code}${m.pointer ? ' at ' + m.pointer : ''}: ${m.message}`);
  shown++;
}
process.exit(numErrors > 0 ? 1 : 0);
