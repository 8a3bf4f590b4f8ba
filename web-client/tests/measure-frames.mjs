// Frame times of the viewer per quality level and window size in headless Chromium (software
// rendering: SwiftShader), against the real `pourlab serve` running the thesis scene (the tap
// pouring into the cup, so the stream is drawn). Run by hand, not by the tests:
//
//   scripts/build-web && cargo build -p pourlab && node web-client/tests/measure-frames.mjs [seconds] [levels]
//
// `levels`: a comma-separated list (default high,medium,low). POURLAB_WEB picks another build
// of the viewer (helpers.mjs), e.g. an older one to compare with.
// Chromium runs without its frame-rate limit, so requestAnimationFrame comes as fast as the
// page can draw; the interval between two callbacks is the frame time. After a warm-up of 3 s
// it samples for `seconds` (default 8) and prints a markdown table: median and 95th-percentile
// frame time, frames a second, the pixel ratio the page ended at (the low level lowers it while
// frames are slow) and the droplets drawn. Figures depend on the machine and its load: the
// table's header says the load average when the run began.

import os from 'node:os';
import { CHROMIUM_ARGS, freePort, poll, sleep, startServer } from './helpers.mjs';
import { chromium } from 'playwright-core';

const seconds = Number(process.argv[2] || 8);
const LEVELS = (process.argv[3] || 'high,medium,low').split(',');
const SIZES = [
  [1280, 720],
  [390, 844],
];

const loadAtStart = os.loadavg();
const server = await startServer(await freePort(), ['--scene', 'thesis']);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: [...CHROMIUM_ARGS, '--disable-gpu-vsync', '--disable-frame-rate-limit'],
});
const rows = [];
try {
  for (const level of LEVELS) {
    for (const [width, height] of SIZES) {
      const page = await browser.newPage({ viewport: { width, height } });
      await page.goto(`${server.base}/?quality=${level}`);
      await poll('the page to draw', async () => {
        const s = await page.evaluate(() => window.pourlab);
        return s && s.connected && s.framesDrawn >= 3;
      }, { timeout: 120000, interval: 250 });
      await sleep(3000);
      const intervals = await page.evaluate(
        (ms) =>
          new Promise((resolve) => {
            const out = [];
            let last = 0;
            const end = performance.now() + ms;
            const tick = (now) => {
              if (last) out.push(now - last);
              last = now;
              if (now < end) window.requestAnimationFrame(tick);
              else resolve(out);
            };
            window.requestAnimationFrame(tick);
          }),
        seconds * 1000,
      );
      const s = await page.evaluate(() => window.pourlab);
      intervals.sort((a, b) => a - b);
      const at = (q) => intervals[Math.min(intervals.length - 1, Math.floor(q * intervals.length))];
      const mean = intervals.reduce((a, b) => a + b, 0) / intervals.length;
      rows.push({ level, size: `${width}×${height}`, median: at(0.5), p95: at(0.95), fps: 1000 / mean, frames: intervals.length, pixelRatio: s.pixelRatio, droplets: s.particlesDrawn });
      await page.close();
    }
  }
} finally {
  await browser.close();
  await server.stop();
}

console.log(`load average at the start ${loadAtStart.map((l) => l.toFixed(1)).join(' ')} on ${os.cpus().length} cores, ${seconds} s per row`);
console.log('');
console.log('| level | window | median frame (ms) | 95th percentile (ms) | frames/s | frames | pixel ratio | droplets |');
console.log('| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |');
for (const r of rows) {
  console.log(`| ${r.level} | ${r.size} | ${r.median.toFixed(1)} | ${r.p95.toFixed(1)} | ${r.fps.toFixed(1)} | ${r.frames} | ${r.pixelRatio} | ${r.droplets} |`);
}
