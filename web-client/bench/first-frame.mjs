// First-frame time of the built viewer in headless Chromium against the real `pourlab serve`:
// milliseconds from navigation start until the page has drawn a display frame with a world in
// it, over fresh browser contexts (cold cache). Prints a table; asserts nothing.
//
//   node web-client/bench/first-frame.mjs [runs]     (after scripts/build-web, cargo build -p pourlab)

import { freePort, launch, startServer } from '../tests/helpers.mjs';

const runs = Number(process.argv[2] || 5);
const viewports = [
  { name: '1280×720', width: 1280, height: 720 },
  { name: '390×844', width: 390, height: 844 },
];

const median = (xs) => [...xs].sort((a, b) => a - b)[xs.length >> 1];

const server = await startServer(await freePort(), ['--scene', 'thesis']);
const browser = await launch();
try {
  console.log('| viewport | first frame, median (ms) | min | max | runs |');
  console.log('| --- | ---: | ---: | ---: | ---: |');
  for (const vp of viewports) {
    const times = [];
    for (let i = 0; i < runs; i++) {
      const context = await browser.newContext({ viewport: { width: vp.width, height: vp.height } });
      const page = await context.newPage();
      await page.goto(`${server.base}/`);
      await page.waitForFunction(() => window.pourlab && window.pourlab.framesDrawn >= 1, null, { polling: 'raf', timeout: 60000 });
      times.push(await page.evaluate(() => performance.now()));
      await context.close();
    }
    const f = (x) => x.toFixed(0);
    console.log(`| ${vp.name} | ${f(median(times))} | ${f(Math.min(...times))} | ${f(Math.max(...times))} | ${runs} |`);
  }
} finally {
  await browser.close();
  await server.stop();
}
