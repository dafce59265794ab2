// three.js GLTFLoader in Node: the minimal environment it needs, and a loader for local files.
//
// What three needs here (three 0.187, no images in the corpus):
// - `ProgressEvent`: FileLoader fires progress events while fetching buffers (browser-only global).
// - Buffer URIs resolved to bytes: Node's fetch has no file:// support, so the LoadingManager's URL
//   modifier turns each relative buffer URI into a data: URI of the file's bytes (data: URIs, as
//   in the Khronos samples, are fetched as they are).
// - Textures: Node has no image decoder (three would need `self.URL`, ImageBitmap or an <img>).
//   Textures cannot change vertex attributes, so a loader plugin answers every texture request
//   with an empty THREE.Texture; everything else (meshes, attributes, materials) loads as usual.

import fs from 'node:fs';
import path from 'node:path';
import { LoadingManager, Texture } from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

globalThis.ProgressEvent ??= class ProgressEvent extends Event {
  constructor(type, init = {}) {
    super(type);
    this.lengthComputable = init.lengthComputable ?? false;
    this.loaded = init.loaded ?? 0;
    this.total = init.total ?? 0;
  }
};

/** Loads a .glb or .gltf (with buffers beside it) with GLTFLoader.parse; resolves to the gltf. */
export function loadWithThree(file) {
  const dir = path.dirname(path.resolve(file));
  const manager = new LoadingManager();
  manager.setURLModifier((url) => {
    if (url.startsWith('data:')) return url;
    const local = path.resolve(dir, decodeURIComponent(url.startsWith(dir) ? path.relative(dir, url) : url));
    return `data:application/octet-stream;base64,${fs.readFileSync(local).toString('base64')}`;
  });
  const loader = new GLTFLoader(manager);
  // Plugins registered here are asked before the parser's own texture loading.
  loader.register(() => ({ name: 'curvbake_tests_no_image_decoding', loadTexture: () => Promise.resolve(new Texture()) }));
  const bytes = fs.readFileSync(file);
  const data = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  return new Promise((resolve, reject) => loader.parse(data, `${dir}/`, resolve, reject));
}
