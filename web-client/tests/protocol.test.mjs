// A viewer that meets a server of another wire protocol reloads once (to fetch the viewer that
// server serves), then says so instead of reloading again. The server's socket is replaced by
// one that speaks protocol 99 (playwright's WebSocket routing); the page comes from the real
// server.

import { after, test } from 'node:test';
import assert from 'node:assert/strict';
import { freePort, launch, poll, sleep, snapshot, startServer } from './helpers.mjs';

let server;
let browser;

after(async () => {
  if (browser) await browser.close();
  if (server) await server.stop();
});

test('a viewer that meets another protocol reloads once', async () => {
  server = await startServer(await freePort());
  browser = await launch();
  const page = await browser.newPage({ viewport: { width: 800, height: 600 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  // Navigations, not load events: the reload may come before the first load event fires.
  let loads = 0;
  page.on('framenavigated', (frame) => {
    if (frame === page.mainFrame()) loads++;
  });
  let sockets = 0;
  await page.routeWebSocket(/\/ws/, (ws) => {
    sockets++;
    ws.send(JSON.stringify({ type: 'welcome', protocol: 99, role: 'observer' }));
    ws.send(JSON.stringify({ type: 'hello', protocol: 99, containers: [], sources: [] }));
  });
  await page.goto(`${server.base}/`);
  const s = await poll('the viewer to say it cannot speak protocol 99', async () => {
    const s = await snapshot(page);
    return s && /protocol 99/.test(s.lastError) ? s : null;
  });
  // Give a second reload the time it would take to happen.
  await sleep(1500);
  assert.equal(loads, 2, 'the first load and one reload');
  assert.equal(sockets, 2, 'one socket per load: no reload loop');
  assert.equal(s.hellos, 0, 'a hello of another protocol is not applied');
  assert.deepEqual(errors, []);
  await page.close();
});
