// The control token leaves the address bar once the page has connected (issue 16): it is not
// left in history, bookmarks or a shared screen, and the page stays a controller, also after
// reconnecting, since it keeps the token in memory.

import { after, test } from 'node:test';
import assert from 'node:assert/strict';
import { freePort, launch, openViewer, poll, snapshot, startServer, TOKEN } from './helpers.mjs';

let server;
let browser;

after(async () => {
  if (browser) await browser.close();
  if (server) await server.stop();
});

test('the token leaves the address bar once connected', async () => {
  const port = await freePort();
  server = await startServer(port);
  browser = await launch();
  const { page, errors } = await openViewer(browser, server.base, { token: TOKEN });
  const s0 = await poll('the page to connect', async () => {
    const s = await snapshot(page);
    return s && s.connected && s.hellos >= 1 ? s : null;
  }, { timeout: 30000 });
  assert.equal(s0.role, 'controller');
  const url = new URL(page.url());
  assert.equal(url.searchParams.get('token'), null, page.url());
  assert.equal(url.pathname, '/');

  await server.stop();
  await poll('the page to notice the server is gone', async () => !(await snapshot(page)).connected);
  server = await startServer(port);
  const s1 = await poll('the page to reconnect', async () => {
    const s = await snapshot(page);
    return s.connected && s.hellos >= 2 ? s : null;
  }, { timeout: 30000 });
  assert.equal(s1.role, 'controller', 'still a controller after reconnecting');
  assert.deepEqual(errors, []);
  await page.close();
});
