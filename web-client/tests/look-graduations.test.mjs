// Graduations in real headless Chromium against the real `pourlab serve`: a scene's
// `graduations_ml` comes back from GET /api/scene as given, reaches the page in the hello, and
// the page marks each volume at the height the server's own level puts that volume.

import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { api, freePort, launch, openViewer, poll, shot, startServer, waitDrawing } from './helpers.mjs';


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

/** Three glasses with 150 mL each, marked in the three ways a scene can ask (or not). */
function glasses(marks) {
  const frustum = { frustum: { bottom_radius: 0.03, top_radius: 0.042, height: 0.11, segments: 24 } };
  return {
    sources: [],
    containers: marks.map((graduations_ml, i) => ({
      id: `g${i}`,
      shape: frustum,
      pose: { position: [-0.12 + 0.12 * i, 0, 0] },
      volume_ml: 150,
      ...(graduations_ml === undefined ? {} : { graduations_ml }),
    })),
  };
}

describe('graduations', () => {
  test('the pour scene marks its glass every 100 mL, as GET /api/scene says', async () => {
    const pour = await api(server.base, 'GET', '/api/scenes/pour', undefined, null);
    await api(server.base, 'PUT', '/api/scene', pour);
    const scene = await api(server.base, 'GET', '/api/scene', undefined, null);
    assert.deepEqual(scene.containers.find((c) => c.id === 'glass').graduations_ml, { every: 100 });
    const { page, errors } = await openViewer(browser, server.base);
    try {
      const s = await poll('the page to mark the glass', async () => {
        const s = await waitDrawing(page, 10, START_MS);
        return s.look.containers.some((c) => c.id === 'glass' && c.graduations.length > 0) ? s : null;
      }, { timeout: START_MS });
      const glass = s.look.containers.find((c) => c.id === 'glass');
      // 446.9 mL: marks at 100 to 400.
      assert.deepEqual(glass.graduations.map((m) => m.ml), [100, 200, 300, 400]);
      assert.deepEqual(s.look.containers.find((c) => c.id === 'jug').graduations, []);
      await shot(page, 'look-graduations-pour');
      assert.deepEqual(errors, []);
    } finally {
      await page.close();
    }
  });

  test("each mark stands where the server's level puts its volume", async () => {
    const scene = glasses([[50, 150, 400], { every: 75 }, undefined]);
    await api(server.base, 'PUT', '/api/scene', scene);
    const back = await api(server.base, 'GET', '/api/scene', undefined, null);
    assert.deepEqual(back.containers.map((c) => c.graduations_ml), [[50, 150, 400], { every: 75 }, undefined]);
    const { page, errors } = await openViewer(browser, server.base);
    try {
      const s = await poll('the page to draw the three glasses with 150 mL', async () => {
        const s = await waitDrawing(page, 10, START_MS);
        const ids = s.look.containers.map((c) => c.id).join();
        return ids === 'g0,g1,g2' && s.lastFrame.containers.every((c) => Number.isFinite(c.surface_y)) ? s : null;
      }, { timeout: START_MS });
      const [g0, g1, g2] = s.look.containers;
      assert.deepEqual(g0.graduations.map((m) => m.ml), [50, 150, 400]);
      assert.deepEqual(g1.graduations.map((m) => m.ml), [75, 150, 225, 300, 375]);
      assert.deepEqual(g2.graduations, []);
      // Upright, the liquid's level is the height of its 150 mL mark (to the model's budget).
      for (const [marks, i] of [[g0, 0], [g1, 1]]) {
        const mark = marks.graduations.find((m) => m.ml === 150);
        const level = s.lastFrame.containers[i].surface_y - s.lastFrame.containers[i].position[1];
        assert.ok(Math.abs(mark.y - level) < 0.0005, `g${i}: the 150 mL mark at ${mark.y} m, the level at ${level} m`);
      }
      await shot(page, 'look-graduations-marks');
      assert.deepEqual(errors, []);
    } finally {
      await page.close();
    }
  });

  test('bad graduations are refused with the field named, and the scene stays', async () => {
    const before = await api(server.base, 'GET', '/api/scene', undefined, null);
    const res = await fetch(`${server.base}/api/scene`, {
      method: 'PUT',
      headers: { Authorization: 'Bearer TESTTOKEN', 'Content-Type': 'application/json' },
      body: JSON.stringify(glasses([[200, 100]])),
    });
    assert.equal(res.status, 422);
    const body = await res.json();
    assert.match(body.message, /containers\[0\]\.graduations_ml: marks must ascend/);
    assert.deepEqual(await api(server.base, 'GET', '/api/scene', undefined, null), before);
  });
});
