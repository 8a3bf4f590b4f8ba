// How fast the built viewer starts, in headless Chromium against the real `pourlab serve`, over
// fresh browser contexts (cold cache): "scripts run" is when the page's module scripts have
// been fetched and run (DOMContentLoaded: the bundle downloaded, parsed and executed, the
// renderer made), "first frame" when it has drawn a display frame with a world in it (`–` for a
// build that cannot speak this server's wire protocol). Prints a table; asserts nothing.
//
//   node web-client/bench/first-frame.mjs [runs]     (after scripts/build-web, cargo build -p pourlab;
//   POURLAB_WEB=DIR measures another build)

import { WEB, freePort, launch, startServer } from '../tests/helpers.mjs';

const runs = Number(process.argv[2] || 5);
const FRAME_TIMEOUT_MS = 30000;
const viewports = [
  { name: '1280×720', width: 1280, height: 720 },
  { name: '390×844', width: 390, height: 844 },
];

const median = (xs) => [...xs].sort((a, b) => a - b)[xs.length >> 1];
const ms = (xs) => (xs.every(Number.isFinite) ? median(xs).toFixed(0) : '–');

const server = await startServer(await freePort(), ['--scene', 'thesis']);
const browser = await launch();
try {
  console.log(`${WEB}, median of ${runs} runs`);
  console.log('| viewport | scripts run (ms) | first frame (ms) |');
  console.log('| --- | ---: | ---: |');
  for (const vp of viewports) {
    const scripts = [];
    const frames = [];
    for (let i = 0; i < runs; i++) {
      const context = await browser.newContext({ viewport: { width: vp.width, height: vp.height } });
      const page = await context.newPage();
      await page.goto(`${server.base}/`, { waitUntil: 'domcontentloaded', timeout: 60000 });
      scripts.push(await page.evaluate(() => performance.getEntriesByType('navigation')[0].domContentLoadedEventEnd));
      try {
        await page.waitForFunction(() => window.pourlab && window.pourlab.framesDrawn >= 1, null, { polling: 'raf', timeout: FRAME_TIMEOUT_MS });
        frames.push(await page.evaluate(() => performance.now()));
      } catch {
        frames.push(NaN);
      }
      await context.close();
    }
    console.log(`| ${vp.name} | ${ms(scripts)} | ${ms(frames)} |`);
  }
} finally {
  await browser.close();
  await server.stop();
}
