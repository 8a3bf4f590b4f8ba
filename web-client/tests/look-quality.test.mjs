// Quality levels and the screenshots of every built-in scene, in real headless Chromium
// against the real `pourlab serve`. Each level draws what quality.js says: transmissive glass
// and water and shadow maps at high only. The screenshots (desktop 1280×720 and phone 390×844
// of each scene that GET /api/scenes lists) are saved as test artifacts, `scene-<name>-<size>.png`,
// linked from docs/viewer.md.

import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { api, countBlue, countDiffering, freePort, launch, pixel, poll, shot, snapshot, sleep, startServer, waitDrawing } from './helpers.mjs';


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

const SIZES = [
  ['desktop', { width: 1280, height: 720 }],
  ['phone', { width: 390, height: 844 }],
];

async function openAt(viewport, query = '') {
  const page = await browser.newPage({ viewport });
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(`${server.base}/${query}`);
  return { page, errors };
}

describe('quality levels', () => {
  test('each level draws its materials: transmission and shadow maps at high only', async () => {
    const pour = await api(server.base, 'GET', '/api/scenes/pour', undefined, null);
    await api(server.base, 'PUT', '/api/scene', pour);
    const expected = {
      high: { transmissive: true, shadowMaps: true },
      medium: { transmissive: false, shadowMaps: false },
      low: { transmissive: false, shadowMaps: false },
    };
    for (const [level, want] of Object.entries(expected)) {
      const { page, errors } = await openAt({ width: 640, height: 400 }, `?quality=${level}`);
      try {
        const s = await poll(`the page at ${level} quality to draw the jug's water`, async () => {
          const s = await waitDrawing(page, 3, START_MS);
          return s.lastFrame.containers.some((c) => c.id === 'jug' && c.volume_ml > 400) ? s : null;
        }, { timeout: START_MS, interval: 300 });
        assert.equal(s.quality, level);
        assert.equal(s.look.settings.transmission, want.transmissive);
        assert.equal(s.look.settings.shadowMaps, want.shadowMaps);
        for (const c of s.look.containers) {
          assert.deepEqual(c.transmissive, { glass: want.transmissive, liquid: want.transmissive }, `${c.id} at ${level}`);
        }
        // Whatever the level, the jug's water shows as water.
        const img = await shot(page, `look-quality-${level}`);
        const jug = s.lastFrame.containers.find((c) => c.id === 'jug');
        const blue = countBlue(img, jug.screen);
        assert.ok(blue > 0.1 * jug.screen.width * jug.screen.height, `${level}: ${blue} water pixels in the jug's box`);
        assert.deepEqual(errors, []);
      } finally {
        await page.close();
      }
    }
  });

  test('an unknown level is ignored: a software renderer gets low', async () => {
    const { page, errors } = await openAt({ width: 640, height: 400 }, '?quality=ultra');
    try {
      const s = await waitDrawing(page, 3, START_MS);
      assert.equal(s.quality, 'low');
      assert.deepEqual(errors, []);
    } finally {
      await page.close();
    }
  });
});

describe('screenshots', () => {
  test('every built-in scene at desktop and phone size', async () => {
    const scenes = await api(server.base, 'GET', '/api/scenes', undefined, null);
    assert.ok(scenes.length >= 5, `built-in scenes: ${scenes.map((s) => s.name)}`);
    for (const { name } of scenes) {
      const scene = await api(server.base, 'GET', `/api/scenes/${name}`, undefined, null);
      await api(server.base, 'PUT', '/api/scene', scene);
      const ids = scene.containers.map((c) => c.id).join();
      for (const [size, viewport] of SIZES) {
        const { page, errors } = await openAt(viewport);
        try {
          const s = await poll(`${name} at ${size} size`, async () => {
            const s = await waitDrawing(page, 3, START_MS);
            return s.lastFrame.containers.map((c) => c.id).join() === ids ? s : null;
          }, { timeout: START_MS, interval: 300 });
          await sleep(1000); // a second of the scene running: the stream, if any, has started
          const img = await shot(page, `scene-${name}-${size}`);
          const sky = pixel(img, img.width - 2, 2);
          const { n, total } = countDiffering(img, sky, 24);
          assert.ok(n > total * 0.2, `${name} at ${size}: only ${n} of ${total} pixels differ from the sky`);
          const onScreen = (await snapshot(page)).lastFrame.containers.filter(
            (c) => c.screen && c.screen.x + c.screen.width > 0 && c.screen.x < viewport.width && c.screen.y + c.screen.height > 0 && c.screen.y < viewport.height,
          );
          assert.equal(onScreen.length, s.lastFrame.containers.length, `${name} at ${size}: every container on screen`);
          assert.deepEqual(errors, []);
        } finally {
          await page.close();
        }
      }
    }
  });
});
