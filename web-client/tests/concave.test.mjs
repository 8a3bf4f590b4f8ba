// Concave containers in the viewer (section 4), in real headless Chromium against the real
// `pourlab serve --scene concave`: a tap over a fixed volumetric flask (region 0 the neck,
// region 1 the bulb), a movable bottle holding 250 mL, a fixed U-tube.

import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { api, containerState, countBlue, freePort, launch, openViewer, poll, shot, snapshot, startServer, waitDrawing } from './helpers.mjs';

let server;
let browser;

before(async () => {
  server = await startServer(await freePort(), ['--scene', 'concave']);
  browser = await launch();
});

after(async () => {
  if (browser) await browser.close();
  if (server) await server.stop();
});

const pageContainer = (snap, id) => {
  const c = snap.lastFrame.containers.find((c) => c.id === id);
  assert.ok(c, `container ${id} in the page's state`);
  return c;
};

describe('concave containers', () => {
  test('the tap fills the flask region by region and the page draws the liquid in them', async () => {
    await api(server.base, 'POST', '/api/sim/pause');
    await api(server.base, 'POST', '/api/sim/reset');
    const { page, errors } = await openViewer(browser, server.base);
    try {
      await waitDrawing(page);
      const s0 = await poll('the paused, empty flask', async () => {
        const s = await snapshot(page);
        return s.paused && pageContainer(s, 'flask').volume_ml < 1 ? s : null;
      });
      const flask0 = pageContainer(s0, 'flask');
      assert.equal(flask0.regions.length, 2, 'neck and bulb');
      assert.deepEqual(
        flask0.regions.map((r) => r.drawn),
        [
          { body: false, surface: false },
          { body: false, surface: false },
        ],
        'an empty flask draws no liquid',
      );
      // The bottle's 250 mL lie in its body (region 2): drawn with a surface; neck and
      // shoulder are empty.
      const bottle = pageContainer(s0, 'bottle');
      assert.equal(bottle.regions.length, 3);
      assert.ok(Math.abs(bottle.regions[2].volume_ml - 250) < 0.01, JSON.stringify(bottle.regions));
      assert.deepEqual(
        bottle.regions.map((r) => r.drawn),
        [
          { body: false, surface: false },
          { body: false, surface: false },
          { body: true, surface: true },
        ],
      );
      const img0 = await shot(page, 'concave-01-start');
      const blue0 = countBlue(img0, flask0.screen);

      await api(server.base, 'POST', '/api/sim/resume');
      const s1 = await poll('the flask bulb to hold 150 mL', async () => {
        const s = await snapshot(page);
        return pageContainer(s, 'flask').regions[1].volume_ml > 150 ? s : null;
      }, { timeout: 40000, interval: 200 });
      const flask1 = pageContainer(s1, 'flask');
      assert.ok(flask1.regions[0].volume_ml < 1e-6, 'the neck stays empty while the bulb fills');
      assert.deepEqual(flask1.regions[1].drawn, { body: true, surface: true });
      assert.ok(flask1.regions[1].surface_vertices >= 3);
      assert.ok(Math.abs(flask1.regions[1].volume_ml - flask1.volume_ml) < 0.01, 'the regions add up');
      const img1 = await shot(page, 'concave-02-bulb-filling');
      const blue1 = countBlue(img1, flask1.screen);
      assert.ok(blue1 > blue0 + 150, `water pixels in the flask grew: ${blue0} -> ${blue1}`);
      const server1 = await containerState(server.base, 'flask');
      assert.ok(server1.regions[1].volume_ml > 150, 'the server agrees the bulb filled');
      // The panel lists the flask's regions with their volumes.
      const text = await page.locator('#panel').innerText();
      assert.match(text, /region 0 · mouth/);
      assert.match(text, /region 1\s+surface/);
      assert.deepEqual(errors, []);
    } finally {
      await api(server.base, 'POST', '/api/sim/resume').catch(() => {});
      await page.close();
    }
  });

  test('a full bulb under liquid in the neck draws its body but no surface (3.8-3.13)', async () => {
    const original = await api(server.base, 'GET', '/api/scene', undefined, null);
    const { page, errors } = await openViewer(browser, server.base);
    try {
      await waitDrawing(page);
      const bulb = (await containerState(server.base, 'flask')).regions[1].capacity_ml;
      const scene = structuredClone(original);
      scene.sources[0].on = false;
      scene.containers[0].volume_ml = bulb + 10;
      await api(server.base, 'PUT', '/api/scene', scene);
      const s = await poll('the page to show the neck holding liquid', async () => {
        const s = await snapshot(page);
        const f = pageContainer(s, 'flask');
        // A display frame after the frame that brought the liquid draws it.
        return s.hellos >= 2 && f.regions[0].volume_ml > 5 && f.regions[0].drawn?.body ? s : null;
      });
      const flask = pageContainer(s, 'flask');
      assert.equal(flask.regions[0].level_group, flask.regions[1].level_group, 'one level (3.3-3.5)');
      assert.equal(flask.regions[1].has_surface, false);
      assert.deepEqual(
        flask.regions.map((r) => r.drawn),
        [
          { body: true, surface: true },
          { body: true, surface: false },
        ],
      );
      await shot(page, 'concave-03-neck');
      assert.deepEqual(errors, []);
    } finally {
      await api(server.base, 'PUT', '/api/scene', original).catch(() => {});
      await page.close();
    }
  });
});
