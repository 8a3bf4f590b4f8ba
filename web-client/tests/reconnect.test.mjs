// The page survives a server restart: it shows that it is disconnected, retries with back-off,
// and draws again once a new server listens on the same port.

import { after, test } from 'node:test';
import assert from 'node:assert/strict';
import { countDiffering, freePort, launch, openViewer, pixel, poll, shot, snapshot, startServer, waitDrawing } from './helpers.mjs';

let server;
let browser;

after(async () => {
  if (browser) await browser.close();
  if (server) await server.stop();
});

test('the page survives a server restart', async () => {
  const port = await freePort();
  server = await startServer(port);
  browser = await launch();
  const { page, errors } = await openViewer(browser, server.base);
  const s0 = await waitDrawing(page);
  assert.equal(s0.hellos, 1);

  await server.stop();
  await poll('the page to notice the server is gone', async () => !(await snapshot(page)).connected);
  await poll('the banner to say it is retrying', async () => /disconnected.*retrying/i.test(await page.locator('#banner').innerText()));
  await shot(page, '06-disconnected');

  server = await startServer(port);
  const s1 = await poll('the page to reconnect and receive frames', async () => {
    const s = await snapshot(page);
    return s.connected && s.hellos >= 2 && s.frames >= 10 ? s : null;
  }, { timeout: 30000 });
  assert.equal(s1.lastFrame.containers.length, s0.lastFrame.containers.length);
  await poll('the banner to go away', async () => !(await page.locator('#banner').isVisible()));
  const img = await shot(page, '06-reconnected');
  const sky = pixel(img, img.width - 2, 2);
  const { n, total } = countDiffering(img, sky, 24);
  assert.ok(n > total * 0.2, `drawn again: ${n} of ${total} pixels differ from the background`);
  assert.deepEqual(errors, []);
  await page.close();
});
