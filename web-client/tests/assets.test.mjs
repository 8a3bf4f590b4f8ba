// The viewer's files as a class's browsers load them (issue 15): the script and style sheet
// come compressed under content-hashed names cached as immutable, and the page itself is
// revalidated (no-cache, then 304 when it has not changed).

import { after, test } from 'node:test';
import assert from 'node:assert/strict';
import { freePort, launch, startServer, waitDrawing } from './helpers.mjs';

let server;
let browser;

after(async () => {
  if (browser) await browser.close();
  if (server) await server.stop();
});

test('assets arrive compressed, hashed ones immutable, the page revalidated', async () => {
  server = await startServer(await freePort());
  browser = await launch();
  const page = await browser.newPage({ viewport: { width: 1280, height: 720 } });
  const responses = [];
  page.on('response', (r) => responses.push(r));
  await page.goto(`${server.base}/`);
  await waitDrawing(page, 3, 90000);

  const ours = responses.filter((r) => new URL(r.url()).origin === server.base);
  const html = ours.find((r) => new URL(r.url()).pathname === '/');
  assert.ok(html, 'the page itself was fetched');
  assert.equal(html.headers()['cache-control'], 'no-cache');
  const assets = ours.filter((r) => /^\/assets\/.+\.(js|css)$/.test(new URL(r.url()).pathname));
  assert.ok(assets.some((r) => r.url().endsWith('.js')), 'a script asset');
  assert.ok(assets.some((r) => r.url().endsWith('.css')), 'a style asset');
  for (const r of assets) {
    const h = r.headers();
    assert.equal(r.status(), 200, r.url());
    // Chromium asks for brotli only over HTTPS, so over loopback HTTP it gets gzip.
    assert.ok(['gzip', 'br'].includes(h['content-encoding']), `${r.url()} came ${h['content-encoding'] ?? 'uncompressed'}`);
    assert.match(h['cache-control'] ?? '', /immutable/, r.url());
    assert.match(new URL(r.url()).pathname, /-[A-Za-z0-9_-]{6,}\.(js|css)$/, 'a content-hashed name');
  }

  // The page is revalidated: asked again with the date it was served with, it answers 304.
  const lastModified = html.headers()['last-modified'];
  assert.ok(lastModified, 'the page says when it changed');
  const status = await page.evaluate(
    async (since) => (await fetch('/', { headers: { 'If-Modified-Since': since } })).status,
    lastModified,
  );
  assert.equal(status, 304);
  await page.close();
});
