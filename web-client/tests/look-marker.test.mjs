// The landing marker and the stream's depth cues in real headless Chromium against the real
// `pourlab serve`: a controller holds a cup and tilts it with the wheel; the marker lies where
// the droplets reach the floor, or in the glass the stream pours into; spilled liquid leaves
// a puddle mark.

import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { TOKEN, api, center, freePort, launch, openViewer, poll, shot, snapshot, startServer, waitDrawing } from './helpers.mjs';


/** How long a page may take to start: software rendering on a busy machine is slow. */
const START_MS = 120000;
let server;
let browser;

before(async () => {
  server = await startServer(await freePort(), ['--scene', 'pour']);
  browser = await launch();
});

after(async () => {
  if (browser) await browser.close();
  if (server) await server.stop();
});

/** A cup holding 1.2 L (a long pour) high above an empty floor, and a glass far to the side. */
const OVER_THE_FLOOR = {
  particles_per_ml: 10,
  ground_y: 0,
  sources: [],
  containers: [
    {
      id: 'cup',
      movable: true,
      shape: { cylinder: { radius: 0.05, height: 0.16, segments: 24 } },
      pose: { position: [0.05, 0.25, 0] },
      volume_ml: 1200,
    },
    { id: 'glass', shape: { cylinder: { radius: 0.04, height: 0.1, segments: 24 } }, pose: { position: [-0.25, 0, 0] } },
  ],
};

/** A jug holding 300 mL over the middle of a wide basin: it pours into the basin whichever way it tilts. */
const OVER_A_BASIN = {
  particles_per_ml: 10,
  ground_y: 0,
  sources: [],
  containers: [
    {
      id: 'jug',
      movable: true,
      shape: { cylinder: { radius: 0.035, height: 0.09, segments: 24 } },
      pose: { position: [0, 0.16, 0] },
      volume_ml: 300,
    },
    { id: 'basin', shape: { cylinder: { radius: 0.14, height: 0.06, segments: 32 } }, pose: { position: [0, 0, 0] } },
  ],
};

/** Grabs container `id` at its screen centre and tilts it with the wheel (about 84°). */
async function grabAndTilt(page, id) {
  const s = await snapshot(page);
  const c = s.lastFrame.containers.find((c) => c.id === id);
  const at = center(c.screen);
  await page.mouse.move(at.x, at.y);
  await page.mouse.down();
  await poll(`the page to hold ${id}`, async () => (await snapshot(page)).holding === id);
  for (let i = 0; i < 14; i++) await page.mouse.wheel(0, 100);
}

describe('landing marker', () => {
  test('no marker until a container is held; then it lies where the droplets reach the floor', async () => {
    await api(server.base, 'PUT', '/api/scene', OVER_THE_FLOOR);
    const { page, errors } = await openViewer(browser, server.base, { token: TOKEN });
    try {
      await poll('the page to show the cup over the floor', async () => {
        const s = await waitDrawing(page, 10, START_MS);
        return s.lastFrame.containers.some((c) => c.id === 'cup' && c.volume_ml > 1199);
      }, { timeout: START_MS });
      assert.equal((await snapshot(page)).look.marker, null, 'nothing held, no marker');
      await grabAndTilt(page, 'cup');
      const s = await poll('droplets to reach the floor under a marker', async () => {
        const s = await snapshot(page);
        return s.look.marker && s.look.floorDrops && s.look.floorDrops.count >= 3 ? s : null;
      }, { timeout: 60000, interval: 100 });
      await shot(page, 'look-marker-floor');
      const { marker, floorDrops } = s.look;
      assert.equal(marker.container, 'cup');
      assert.equal(marker.on, 'floor');
      assert.ok(Math.abs(marker.point[1]) < 1e-6, `on the floor: ${marker.point}`);
      assert.ok(marker.mouth[1] > 0.2, `the path starts at the tilted cup's mouth: ${marker.mouth}`);
      const miss = Math.hypot(marker.point[0] - floorDrops.x, marker.point[2] - floorDrops.z);
      assert.ok(miss < 0.02, `marker ${marker.point} is ${(miss * 100).toFixed(1)} cm from the droplets at the floor (${floorDrops.x}, ${floorDrops.z})`);
      const puddles = await poll('a puddle where the liquid spilled', async () => {
        const p = (await snapshot(page)).look.puddles;
        return p.length > 0 && p[0].ml > 5 ? p : null;
      }, { timeout: 60000, interval: 200 });
      const near = Math.hypot(puddles[0].x - floorDrops.x, puddles[0].z - floorDrops.z);
      assert.ok(near < 0.06, `the puddle lies where the droplets land (${near.toFixed(3)} m off)`);
      await page.mouse.up();
      await poll('the marker to go with the hold', async () => (await snapshot(page)).look.marker === null);
      assert.deepEqual(errors, []);
    } finally {
      await page.close();
    }
  });

  test('over a basin the marker lands in the basin, where the liquid goes', async () => {
    await api(server.base, 'PUT', '/api/scene', OVER_A_BASIN);
    const { page, errors } = await openViewer(browser, server.base, { token: TOKEN });
    try {
      await poll('the page to show the full jug', async () => {
        const s = await waitDrawing(page, 10, START_MS);
        return s.lastFrame.containers.some((c) => c.id === 'jug' && c.volume_ml > 299);
      }, { timeout: START_MS });
      await grabAndTilt(page, 'jug');
      const s = await poll('a marker in the glass', async () => {
        const s = await snapshot(page);
        return s.look.marker && /^basin/.test(s.look.marker.on) ? s : null;
      }, { timeout: 60000, interval: 100 });
      await shot(page, 'look-marker-basin');
      const basin = s.lastFrame.containers.find((c) => c.id === 'basin');
      const p = s.look.marker.point;
      assert.ok(Math.hypot(p[0] - basin.position[0], p[2] - basin.position[2]) < 0.13, `inside the basin's rim: ${p}`);
      assert.ok(p[1] < 0.06, `below the basin's rim: ${p}`);
      await poll('the basin to catch the stream', async () => {
        const g = (await snapshot(page)).lastFrame.containers.find((c) => c.id === 'basin');
        return g.volume_ml > 20;
      }, { timeout: 60000, interval: 200 });
      await page.mouse.up();
      assert.deepEqual(errors, []);
    } finally {
      await page.close();
    }
  });
});
