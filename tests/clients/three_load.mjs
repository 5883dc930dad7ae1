#!/usr/bin/env node
// Loads a .glb/.gltf with three.js's GLTFLoader under Node (loader.parse on an ArrayBuffer, as a
// web page would after fetch) and prints, as JSON, the first mesh's vertex count and its morph
// targets: count, names by index, and how many vertices each moves; the meshes' materials and
// the texture images three.js decoded. Exits 1 when loading fails or an expectation below is not
// met, 2 when it cannot run.
//   node tests/clients/three_load.mjs FILE.glb [--expect-count N] [--expect-names a,b,c]
//                                              [--expect-moving] [--expect-materials a,b]
//                                              [--expect-textures N] [--expect-skinned N]
//   --expect-names      the names in target order (comma-separated)
//   --expect-moving     every target moves at least one vertex (an all-zero target in three.js
//                       means a sparse accessor was not understood)
//   --expect-materials  the materials of the scene's meshes, one per primitive, in order; every
//                       mesh has the morph targets
//   --expect-textures   that many base colour maps, each an image three.js handed to the
//                       browser's decoder as PNG or JPEG
//   --expect-skinned    the mesh with the morph targets (the first mesh when none has them) is a
//                       SkinnedMesh whose skeleton has that many bones
import { readFile } from 'node:fs/promises';
import path from 'node:path';

const SETUP = 'the Node packages of the client tests are missing: run `npm ci --prefix tests/clients` ' +
  '(or bash scripts/setup.sh)';

const args = process.argv.slice(2);
let file = null, expectCount = null, expectNames = null, expectMoving = false, expectMaterials = null,
  expectTextures = null, expectSkinned = null;
for (let i = 0; i < args.length; i++) {
  if (args[i] === '--expect-count') expectCount = Number(args[++i]);
  else if (args[i] === '--expect-names') expectNames = args[++i].split(',');
  else if (args[i] === '--expect-moving') expectMoving = true;
  else if (args[i] === '--expect-materials') expectMaterials = args[++i].split(',');
  else if (args[i] === '--expect-textures') expectTextures = Number(args[++i]);
  else if (args[i] === '--expect-skinned') expectSkinned = Number(args[++i]);
  else if (!file && !args[i].startsWith('--')) file = args[i];
  else { console.error(`three_load.mjs: unknown argument ${args[i]}`); process.exit(2); }
}
if (!file) {
  console.error('usage: node three_load.mjs FILE.glb [--expect-count N] [--expect-names a,b,c] [--expect-moving]');
  process.exit(2);
}

// three.js's FileLoader (used for a .gltf's data: URIs) reports progress with the browser's
// ProgressEvent, which Node 20 lacks.
if (typeof globalThis.ProgressEvent === 'undefined') {
  globalThis.ProgressEvent = class ProgressEvent extends Event {
    constructor(type, init = {}) {
      super(type);
      this.lengthComputable = Boolean(init.lengthComputable);
      this.loaded = init.loaded ?? 0;
      this.total = init.total ?? 0;
    }
  };
}

// Textures: three.js decodes images with the browser's createImageBitmap (and looks for `self`).
// Node has neither; this stand-in records what three.js hands over (the image's type and size)
// and returns a blank bitmap, which is what a test without a GPU can check.
if (typeof globalThis.self === 'undefined') globalThis.self = globalThis;
const decoded = [];
if (typeof globalThis.createImageBitmap === 'undefined') {
  globalThis.createImageBitmap = async (blob) => {
    decoded.push({ type: blob.type, bytes: blob.size });
    return { width: 1, height: 1, close() {} };
  };
}

let GLTFLoader;
try {
  await import('three');
  ({ GLTFLoader } = await import('three/addons/loaders/GLTFLoader.js'));
} catch (e) {
  console.error(`three_load.mjs: ${SETUP} (${e.code ?? e.message})`);
  process.exit(2);
}

const fail = (msg) => { console.error(`three_load.mjs: ${file}: ${msg}`); process.exit(1); };

let buf;
try {
  buf = await readFile(file);
} catch (e) {
  fail(`cannot read: ${e.message}`);
}
const arrayBuffer = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
let gltf;
try {
  gltf = await new Promise((resolve, reject) =>
    new GLTFLoader().parse(arrayBuffer, path.dirname(path.resolve(file)) + '/', resolve, reject));
} catch (e) {
  fail(`GLTFLoader failed: ${e?.message ?? e}`);
}

let mesh = null;
const meshes = [];
gltf.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
// The mesh with the morph targets (a character's head beside its body), else the first.
mesh = meshes.find((m) => (m.geometry.morphAttributes.position ?? []).length > 0) ?? meshes[0] ?? null;
if (!mesh) fail('no mesh in the scene');
const materials = meshes.map((m) => m.material?.name ?? '');
const maps = meshes.map((m) => m.material?.map ?? null).filter((t) => t !== null);
const uniqueMaps = [...new Set(maps.map((t) => t.source ?? t))];
const geometry = mesh.geometry;
const targets = geometry.morphAttributes.position ?? [];
const dict = mesh.morphTargetDictionary ?? {};
const names = Object.entries(dict).sort((a, b) => a[1] - b[1]).map(([name]) => name);
const moving = targets.map((attr) => {
  let n = 0;
  for (let i = 0; i < attr.count; i++)
    if (attr.getX(i) !== 0 || attr.getY(i) !== 0 || attr.getZ(i) !== 0) n++;
  return n;
});
const out = {
  file,
  vertices: geometry.attributes.position.count,
  indexed: geometry.index !== null,
  morphTargets: targets.length,
  names,
  movingVertices: moving,
  materials,
  textures: uniqueMaps.length,
  decodedImages: decoded,
  meshes: meshes.length,
  skinned: mesh.isSkinnedMesh ? { bones: mesh.skeleton?.bones.length ?? 0 } : null,
};
console.log(JSON.stringify(out, null, 1));

if (expectCount !== null && targets.length !== expectCount)
  fail(`three.js sees ${targets.length} morph targets, expected ${expectCount}`);
if (expectNames !== null) {
  if (names.length !== expectNames.length) fail(`three.js sees ${names.length} names, expected ${expectNames.length}`);
  for (let i = 0; i < names.length; i++)
    if (names[i] !== expectNames[i]) fail(`morph target ${i} is named '${names[i]}', expected '${expectNames[i]}'`);
}
if (expectMaterials !== null) {
  if (materials.join(',') !== expectMaterials.join(','))
    fail(`three.js sees meshes with materials [${materials}], expected [${expectMaterials}]`);
  const without = meshes.filter((m) => (m.geometry.morphAttributes.position ?? []).length !== targets.length);
  if (without.length) fail(`${without.length} of the ${meshes.length} meshes lack the morph targets`);
}
if (expectTextures !== null) {
  if (uniqueMaps.length !== expectTextures) fail(`three.js sees ${uniqueMaps.length} base colour maps, expected ${expectTextures}`);
  const bad = decoded.filter((d) => d.type !== 'image/png' && d.type !== 'image/jpeg');
  if (decoded.length < expectTextures || bad.length)
    fail(`images handed to the decoder: ${JSON.stringify(decoded)} (expected ${expectTextures}, PNG or JPEG)`);
}
if (expectSkinned !== null) {
  if (!mesh.isSkinnedMesh) fail('the mesh with the morph targets is not a SkinnedMesh');
  if ((mesh.skeleton?.bones.length ?? 0) !== expectSkinned)
    fail(`its skeleton has ${mesh.skeleton?.bones.length ?? 0} bones, expected ${expectSkinned}`);
}
if (expectMoving) {
  const still = moving.map((n, i) => (n === 0 ? names[i] ?? String(i) : null)).filter((x) => x !== null);
  if (still.length) fail(`morph targets that move no vertex in three.js: ${still.join(', ')}`);
}
