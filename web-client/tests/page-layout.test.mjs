// The page on every device, in real headless Chromium against the real `pourlab serve`
// (thesis scene): on a phone the panel is a sheet that leaves the picture most of the screen
// and opens and closes; the share dialog shows the observer URL, never the token, with a QR
// code of it; the projector view shows big readouts and no controls.

import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import qrcode from 'qrcode-generator';
import { PHONE, TOKEN, freePort, launch, openPhone, openPage, START_MS, poll, shot, snapshot, startServer, waitDrawing } from './helpers.mjs';

let server;
let browser;

before(async () => {
  server = await startServer(await freePort(), ['--scene', 'thesis']);
  browser = await launch();
});

after(async () => {
  if (browser) await browser.close();
  if (server) await server.stop();
});

/** Where `selector` is on the page (CSS px), or null when it is not shown. */
async function boxOf(page, selector) {
  return page.locator(selector).first().boundingBox();
}

describe('layout', () => {
  test('on a phone the panel is a sheet that opens and closes, and the picture keeps the screen', async () => {
    const { page, errors, close } = await openPhone(browser, server.base, { token: TOKEN });
    try {
      await waitDrawing(page, 10, START_MS);
      const screen = PHONE.width * PHONE.height;
      const canvas = await boxOf(page, '#view');
      assert.ok(canvas.width * canvas.height >= 0.99 * screen, `the canvas fills the screen: ${JSON.stringify(canvas)}`);
      const closed = await boxOf(page, '#panel');
      assert.equal((await snapshot(page)).panel.sheetOpen, false, 'the sheet starts closed');
      assert.ok(closed.height * closed.width < 0.12 * screen, `closed, the sheet covers under 12% of the screen: ${JSON.stringify(closed)}`);
      assert.ok(closed.y + closed.height >= PHONE.height - 1, 'at the bottom');
      assert.equal(await page.locator('#help').isVisible(), false, 'no help line over the sheet');
      const toggle = await boxOf(page, '.sheet-toggle');
      assert.ok(toggle.width >= 44 && toggle.height >= 44, `the toggle is big enough for a finger: ${JSON.stringify(toggle)}`);
      await shot(page, 'page-phone-closed');

      await page.locator('.sheet-toggle').tap();
      await poll('the sheet to open', async () => (await snapshot(page)).panel.sheetOpen);
      const open = await boxOf(page, '#panel');
      assert.ok(open.height > closed.height + 100, `open, it shows more: ${JSON.stringify(open)}`);
      assert.ok(open.height <= 0.6 * PHONE.height + 1, `and leaves the picture at least 40%: ${JSON.stringify(open)}`);
      assert.match(await page.locator('#panel').innerText(), /cup/);
      const reset = await boxOf(page, 'button:text("Reset")');
      assert.ok(reset && reset.height >= 44, `buttons are big enough for a finger: ${JSON.stringify(reset)}`);
      await shot(page, 'page-phone-open');

      await page.locator('.sheet-toggle').tap();
      await poll('the sheet to close', async () => !(await snapshot(page)).panel.sheetOpen);
      const again = await boxOf(page, '#panel');
      assert.ok(Math.abs(again.height - closed.height) < 2, 'closed again');
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  test('on a small desktop window the help line stays clear of the panel', async () => {
    const { page, close } = await openPage(browser, server.base, { token: TOKEN, viewport: { width: 800, height: 600 } });
    try {
      await waitDrawing(page, 10, START_MS);
      const panel = await boxOf(page, '#panel');
      const help = await boxOf(page, '#help');
      assert.ok(help && help.width > 200, `a readable help line: ${JSON.stringify(help)}`);
      assert.ok(help.x >= panel.x + panel.width, `beside the panel, not over it: help ${JSON.stringify(help)}, panel ${JSON.stringify(panel)}`);
    } finally {
      await close();
    }
  });

  test('the share dialog shows the observer URL without the token, and a QR code of it', async () => {
    const { page, errors, close } = await openPage(browser, server.base, { token: TOKEN });
    try {
      await waitDrawing(page, 10, START_MS);
      await page.getByRole('button', { name: 'Share' }).click();
      const dialog = page.locator('dialog#share');
      await poll('the share dialog with its QR code', async () => (await dialog.isVisible()) && (await dialog.locator('.qr svg').count()) === 1);
      const url = `${server.base}/`;
      const text = await dialog.innerText();
      assert.ok(text.includes(url), `the observer URL ${url} is shown: ${text}`);
      assert.ok(text.includes(`${url}?presenter`), 'and the projector URL');
      assert.ok(!text.includes(TOKEN) && !(await dialog.innerHTML()).includes(TOKEN), 'never the token');
      // The code is the one qrcode-generator makes for the observer URL, cell for cell.
      const qr = qrcode(0, 'M');
      qr.addData(url);
      qr.make();
      const want = /<path[^>]* d="([^"]+)"/.exec(qr.createSvgTag({ cellSize: 4, margin: 4, scalable: true }))[1];
      const got = await dialog.locator('.qr svg path').getAttribute('d');
      assert.equal(got, want, 'the QR code encodes the observer URL');
      await shot(page, 'page-share');
      await dialog.getByRole('button', { name: 'Close' }).click();
      await poll('the dialog to close', async () => !(await dialog.isVisible()));
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });

  test('the projector view shows big readouts and no controls', async () => {
    const { page, errors, close } = await openPage(browser, server.base, { query: 'presenter' });
    try {
      await waitDrawing(page, 10, START_MS);
      await poll('the projector view', async () => (await snapshot(page)).presenter);
      assert.equal(await page.locator('#panel').isVisible(), false, 'no panel');
      const view = page.locator('#presenter');
      await poll('the readouts to show volumes', async () => /cup\s*\d+ \/ \d+ mL/.test(await view.innerText()));
      const size = await view.locator('.p-vol').first().evaluate((e) => parseFloat(window.getComputedStyle(e).fontSize));
      assert.ok(size >= 32, `big readouts: ${size} px`);
      const buttons = await page.locator('button:visible, input:visible, select:visible').count();
      assert.equal(buttons, 1, 'no controls but the way out');
      await shot(page, 'page-presenter');
      await page.keyboard.press('Escape');
      await poll('the panel back', async () => page.locator('#panel').isVisible());
      assert.deepEqual(errors, []);
    } finally {
      await close();
    }
  });
});
