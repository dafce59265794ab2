// A real browser for the tests: Debian's chromium (/usr/bin/chromium, installed by
// scripts/setup.sh) driven by playwright-core (no browser download), WebGL2 through ANGLE on
// SwiftShader (no GPU), and a static server on 127.0.0.1 that serves the three.js example,
// three itself from node_modules (the example's CDN import map is rewritten to it: nothing is
// fetched from the network; any request that is not to this server fails the test) and the
// test's models.

import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { root } from './corpus.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
export const CHROMIUM = process.env.CURVBAKE_CHROMIUM ?? '/usr/bin/chromium';
export const THREE_DIR = path.join(here, 'node_modules/three');
export const THREE_VERSION = JSON.parse(fs.readFileSync(path.join(THREE_DIR, 'package.json'), 'utf8')).version;
const CDN = `https://unpkg.com/three@${THREE_VERSION}/`;

const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.glsl': 'text/plain', '.glb': 'model/gltf-binary', '.gltf': 'model/gltf+json', '.bin': 'application/octet-stream', '.png': 'image/png' };

/**
 * Serves, on 127.0.0.1 (a free port):
 *   /example/...    examples/threejs/ (index.html with the import map pointed at /three/; its
 *                   CDN URL must name the installed three version, or the page is refused)
 *   /example/curvature_lighting.glsl   shader_snippets/curvature_lighting.glsl
 *   /three/...      node_modules/three/
 *   /tests/...      tests/node/browser/ (test pages)
 *   /models/...     files of `modelsDir`
 * Resolves to { url, close() }.
 */
export function serve(modelsDir) {
  const routes = [
    ['/example/curvature_lighting.glsl', path.join(root, 'shader_snippets/curvature_lighting.glsl')],
    ['/example/', path.join(root, 'examples/threejs/')],
    ['/three/', `${THREE_DIR}/`],
    ['/tests/', path.join(here, 'browser/')],
    ['/models/', `${modelsDir}/`],
  ];
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://127.0.0.1');
    const route = routes.find(([prefix]) => url.pathname.startsWith(prefix));
    const file = route && path.resolve(route[1] + decodeURIComponent(url.pathname.slice(route[0].length)));
    if (!file || !(file === route[1] || file.startsWith(path.resolve(route[1]))) || !fs.existsSync(file) || fs.statSync(file).isDirectory()) {
      res.writeHead(404).end(`not found: ${url.pathname}`);
      return;
    }
    let body = fs.readFileSync(file);
    if (file.endsWith('.html') && route[0] === '/example/') {
      const text = body.toString('utf8');
      if (!text.includes(CDN)) {
        res.writeHead(500).end(`the example's import map does not name three ${THREE_VERSION} (${CDN})`);
        return;
      }
      body = Buffer.from(text.replaceAll(CDN, '/three/'));
    }
    res.writeHead(200, { 'content-type': TYPES[path.extname(file)] ?? 'application/octet-stream', 'cache-control': 'no-store' });
    res.end(body);
  });
  return new Promise((resolve) => {
    server.listen(0, '127.0.0.1', () => {
      const { port } = server.address();
      resolve({ url: `http://127.0.0.1:${port}`, close: () => new Promise((r) => server.close(r)) });
    });
  });
}

/** The flags every launch uses: headless, no sandbox (root in CI), no GPU: WebGL2 on SwiftShader. */
export const CHROMIUM_ARGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
];

/**
 * Launches chromium with a fresh profile. Every request not to `allowedOrigin` is aborted and
 * recorded in `blocked`; page errors and console errors are recorded in `errors`.
 * Resolves to { context, blocked, errors, close() }.
 */
export async function launch(allowedOrigin) {
  if (!fs.existsSync(CHROMIUM)) throw new Error(`chromium not found at ${CHROMIUM} (scripts/setup.sh installs Debian's chromium)`);
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'curvbake-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    args: CHROMIUM_ARGS,
    viewport: { width: 480, height: 320 },
    deviceScaleFactor: 1,
  });
  const blocked = [];
  const errors = [];
  await context.route('**/*', (route) => {
    const u = route.request().url();
    if (u.startsWith(`${allowedOrigin}/`) || u.startsWith('data:') || u.startsWith('blob:')) return route.continue();
    blocked.push(u);
    return route.abort();
  });
  context.on('page', (page) => {
    page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
    page.on('console', (m) => m.type() === 'error' && errors.push(`console: ${m.text()}`));
  });
  return {
    context,
    blocked,
    errors,
    close: async () => {
      await context.close();
      fs.rmSync(profile, { recursive: true, force: true });
    },
  };
}

/** Decodes a page's { width, height, rgba: base64 } read-back into { width, height, rgba: Uint8Array }. */
export function decodePixels(p) {
  return { width: p.width, height: p.height, rgba: new Uint8Array(Buffer.from(p.rgba, 'base64')) };
}
