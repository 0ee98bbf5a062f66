// Serves the built demo site (web/dist by default) on 127.0.0.1: static files only, the page's
// Content-Security-Policy as a header too (it covers the worker, which a <meta> tag does not), and
// the gzip file beside each asset when the browser accepts gzip.
//
//   node web/serve.mjs [site folder] [--port N]      (port 8080 by default; 0 picks a free one)
import { createServer } from 'node:http';
import { readFile, stat } from 'node:fs/promises';
import { realpathSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import { extname, join, normalize, resolve, sep } from 'node:path';

const TYPES = {
  '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.css': 'text/css; charset=utf-8',
  '.json': 'application/json', '.wasm': 'application/wasm', '.zip': 'application/zip', '.svg': 'image/svg+xml',
  '.png': 'image/png', '.safetensors': 'application/octet-stream', '.md': 'text/markdown; charset=utf-8',
};
export const CSP = "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'; worker-src 'self'; connect-src 'self'; "
  + "img-src 'self' data: blob:; style-src 'self'; object-src 'none'; base-uri 'none'; form-action 'none'";

async function fileStat(path) {
  try {
    const s = await stat(path);
    return s.isFile() ? s : null;
  } catch {
    return null;
  }
}

export function serve(root, port = 8080) {
  const base = resolve(root);
  const server = createServer((request, response) => {
    answer(request, response).catch((error) => {
      if (!response.headersSent) response.writeHead(400, { 'Content-Type': 'text/plain' });
      response.end(`bad request: ${error.message}`);
    });
  });
  async function answer(request, response) {
    const url = new URL(request.url, 'http://localhost');
    let path = normalize(join(base, decodeURIComponent(url.pathname)));
    if (path !== base && !path.startsWith(base + sep)) {
      response.writeHead(403).end('outside the site');
      return;
    }
    if (url.pathname.endsWith('/')) path = join(path, 'index.html');
    const found = await fileStat(path);
    if (!found) {
      response.writeHead(404, { 'Content-Type': 'text/plain' }).end(`${url.pathname}: not found`);
      return;
    }
    const modified = found.mtime.toUTCString();
    const headers = {
      'Content-Type': TYPES[extname(path)] || 'application/octet-stream',
      'Content-Security-Policy': CSP,
      'Cache-Control': 'no-cache',
      'Vary': 'Accept-Encoding',
      'Last-Modified': modified,
    };
    if (request.headers['if-modified-since'] === modified) {
      response.writeHead(304, headers).end();
      return;
    }
    const gzip = `${path}.gz`;
    const accepts = /\bgzip\b/.test(request.headers['accept-encoding'] || '');
    const send = accepts && (await fileStat(gzip)) ? gzip : path;
    if (send === gzip) headers['Content-Encoding'] = 'gzip';
    const body = await readFile(send);
    headers['Content-Length'] = body.length;
    response.writeHead(200, headers);
    response.end(request.method === 'HEAD' ? undefined : body);
  }
  return new Promise((resolvePromise, reject) => {
    server.once('error', reject);
    server.listen(port, '127.0.0.1', () => resolvePromise(server));
  });
}

const isMain = process.argv[1] && import.meta.url === pathToFileURL(realpathSync(process.argv[1])).href;
if (isMain) {
  const args = process.argv.slice(2);
  const portAt = args.indexOf('--port');
  const port = portAt >= 0 ? Number(args[portAt + 1]) : Number(process.env.PORT || 8080);
  const root = args.find((a, i) => !a.startsWith('--') && i !== portAt + 1) || new URL('./dist', import.meta.url).pathname;
  serve(root, port).then((server) => {
    const { port: actual } = server.address();
    console.log(`serving ${root} at http://127.0.0.1:${actual}/ (Ctrl-C to stop)`);
  }).catch((error) => {
    console.error(`cannot serve on 127.0.0.1:${port}: ${error.message}${error.code === 'EADDRINUSE' ? ' (the port is taken: try --port 0 or PORT=8081)' : ''}`);
    process.exit(1);
  });
}
