// Shared by the browser tests: start the real `pourlab serve`, drive Debian's Chromium with
// playwright-core, decode screenshots, and poll with deadlines.

import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import path from 'node:path';
import zlib from 'node:zlib';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
export const ROOT = path.resolve(here, '..', '..');
export const BIN = process.env.POURLAB_BIN || path.join(ROOT, 'target', 'debug', 'pourlab');
export const WEB = process.env.POURLAB_WEB || path.join(ROOT, 'web-client', 'dist');
export const ARTIFACTS = process.env.POURLAB_ARTIFACTS || path.join(ROOT, 'test-artifacts', 'web');
export const TOKEN = 'TESTTOKEN';

export const CHROMIUM_ARGS = [
  '--headless',
  '--no-sandbox',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--disable-quic',
  '--enable-unsafe-swiftshader',
];

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/** Polls `fn` until it returns a truthy value; throws with `what` and the last value on timeout. */
export async function poll(what, fn, { timeout = 20000, interval = 100 } = {}) {
  const deadline = Date.now() + timeout;
  let last;
  let lastErr;
  for (;;) {
    try {
      last = await fn();
      if (last) return last;
    } catch (err) {
      lastErr = err;
    }
    if (Date.now() > deadline) {
      const detail = lastErr ? ` (last error: ${lastErr.message})` : ` (last value: ${JSON.stringify(last)})`;
      throw new Error(`timed out after ${timeout} ms waiting for ${what}${detail}`);
    }
    await sleep(interval);
  }
}

export function freePort() {
  return new Promise((resolve, reject) => {
    const srv = net.createServer();
    srv.unref();
    srv.on('error', reject);
    srv.listen(0, '127.0.0.1', () => {
      const { port } = srv.address();
      srv.close(() => resolve(port));
    });
  });
}

/** Starts `pourlab serve` on `port` and waits until it answers /healthz. */
export async function startServer(port, extraArgs = []) {
  if (!fs.existsSync(BIN)) throw new Error(`no server binary at ${BIN}: run cargo build -p pourlab`);
  if (!fs.existsSync(path.join(WEB, 'index.html'))) throw new Error(`no viewer build at ${WEB}: run scripts/build-web`);
  const args = ['serve', '--bind', `127.0.0.1:${port}`, '--web', WEB, '--token', TOKEN, ...extraArgs];
  const child = spawn(BIN, args, { stdio: ['ignore', 'pipe', 'pipe'], env: { ...process.env, RUST_LOG: process.env.RUST_LOG || 'warn' } });
  let log = '';
  child.stdout.on('data', (d) => (log += d));
  child.stderr.on('data', (d) => (log += d));
  let exited = null;
  child.on('exit', (code, signal) => (exited = { code, signal }));
  const base = `http://127.0.0.1:${port}`;
  await poll(`pourlab serve on ${base}`, async () => {
    if (exited) throw new Error(`server exited ${JSON.stringify(exited)}: ${log}`);
    const res = await fetch(`${base}/healthz`);
    return res.ok;
  }, { timeout: 30000, interval: 100 });
  return {
    child,
    base,
    port,
    log: () => log,
    async stop() {
      if (exited) return;
      const done = new Promise((r) => child.once('exit', r));
      child.kill('SIGTERM');
      const t = setTimeout(() => child.kill('SIGKILL'), 5000);
      await done;
      clearTimeout(t);
    },
  };
}

export async function api(base, method, p, body, token = TOKEN) {
  const headers = {};
  if (token) headers.Authorization = `Bearer ${token}`;
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  const res = await fetch(base + p, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await res.text();
  let data = text;
  try {
    data = JSON.parse(text);
  } catch {
    // not JSON
  }
  if (!res.ok) throw new Error(`${method} ${p}: ${res.status} ${text}`);
  return data;
}

export async function containerState(base, id) {
  const s = await api(base, 'GET', '/api/state', undefined, null);
  const c = s.containers.find((c) => c.id === id);
  if (!c) throw new Error(`no container ${id} in /api/state`);
  return c;
}

export async function launch() {
  return chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: CHROMIUM_ARGS });
}

/** A page on the viewer; page errors fail the test through `errors`. */
export async function openViewer(browser, base, { token } = {}) {
  const page = await browser.newPage({ viewport: { width: 1280, height: 720 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(token ? `${base}/?token=${token}` : `${base}/`);
  return { page, errors };
}

export const snapshot = (page) => page.evaluate(() => window.pourlab);

/** `timeout` (ms): how long a page may take to start (software rendering on a busy machine is slow). */
export async function waitDrawing(page, minFrames = 10, timeout = 30000) {
  return poll('the viewer to connect and draw frames', async () => {
    const s = await snapshot(page);
    return s && s.connected && s.frames >= minFrames && s.framesDrawn >= 3 ? s : null;
  }, { timeout });
}

export function artifactsDir() {
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  return ARTIFACTS;
}

let printed = false;
/** Saves a screenshot into the artifacts folder and returns its decoded pixels. */
export async function shot(page, name) {
  const dir = artifactsDir();
  if (!printed) {
    printed = true;
    console.log(`screenshots: ${dir}`);
  }
  const file = path.join(dir, `${name}.png`);
  const buf = await page.screenshot({ path: file });
  return decodePng(buf);
}

// --- pixels ---------------------------------------------------------------------------------

/** Decodes an 8-bit RGB or RGBA, non-interlaced PNG (what Chromium writes) to RGBA. */
export function decodePng(buf) {
  let o = 8;
  let width = 0;
  let height = 0;
  let colorType = 0;
  const idat = [];
  while (o < buf.length) {
    const len = buf.readUInt32BE(o);
    const type = buf.toString('latin1', o + 4, o + 8);
    const data = buf.subarray(o + 8, o + 8 + len);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      if (data[8] !== 8 || data[12] !== 0) throw new Error('unsupported PNG');
      colorType = data[9];
    } else if (type === 'IDAT') idat.push(data);
    else if (type === 'IEND') break;
    o += 12 + len;
  }
  const bpp = colorType === 6 ? 4 : colorType === 2 ? 3 : 0;
  if (!bpp) throw new Error(`unsupported PNG colour type ${colorType}`);
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * bpp;
  const out = Buffer.alloc(width * height * 4);
  let prev = Buffer.alloc(stride);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)];
    const line = Buffer.from(raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1)));
    for (let x = 0; x < stride; x++) {
      const a = x >= bpp ? line[x - bpp] : 0;
      const b = prev[x];
      const c = x >= bpp ? prev[x - bpp] : 0;
      let v = line[x];
      if (f === 1) v += a;
      else if (f === 2) v += b;
      else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) {
        const p = a + b - c;
        const pa = Math.abs(p - a);
        const pb = Math.abs(p - b);
        const pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      line[x] = v & 255;
    }
    for (let x = 0; x < width; x++) {
      const i = (y * width + x) * 4;
      out[i] = line[x * bpp];
      out[i + 1] = line[x * bpp + 1];
      out[i + 2] = line[x * bpp + 2];
      out[i + 3] = bpp === 4 ? line[x * bpp + 3] : 255;
    }
    prev = line;
  }
  return { width, height, data: out };
}

function clampBox(img, box) {
  const x0 = Math.max(0, Math.floor(box.x));
  const y0 = Math.max(0, Math.floor(box.y));
  const x1 = Math.min(img.width, Math.ceil(box.x + box.width));
  const y1 = Math.min(img.height, Math.ceil(box.y + box.height));
  return { x0, y0, x1, y1 };
}

/** Pixels that differ from `rgb` by more than `tol` in any channel, within `box` (or all). */
export function countDiffering(img, rgb, tol = 24, box = null) {
  const { x0, y0, x1, y1 } = box ? clampBox(img, box) : { x0: 0, y0: 0, x1: img.width, y1: img.height };
  let n = 0;
  for (let y = y0; y < y1; y++) {
    for (let x = x0; x < x1; x++) {
      const i = (y * img.width + x) * 4;
      const d = Math.max(Math.abs(img.data[i] - rgb[0]), Math.abs(img.data[i + 1] - rgb[1]), Math.abs(img.data[i + 2] - rgb[2]));
      if (d > tol) n++;
    }
  }
  return { n, total: (x1 - x0) * (y1 - y0) };
}

/** Pixels in `box` that look like water (clearly blue). */
export function countBlue(img, box) {
  const { x0, y0, x1, y1 } = clampBox(img, box);
  let n = 0;
  for (let y = y0; y < y1; y++) {
    for (let x = x0; x < x1; x++) {
      const i = (y * img.width + x) * 4;
      const r = img.data[i];
      const g = img.data[i + 1];
      const b = img.data[i + 2];
      if (b > r + 45 && b > g + 10) n++;
    }
  }
  return n;
}

/** The median colour of a box (per channel). */
export function medianColor(img, box) {
  const { x0, y0, x1, y1 } = clampBox(img, box);
  const ch = [[], [], []];
  for (let y = y0; y < y1; y++) {
    for (let x = x0; x < x1; x++) {
      const i = (y * img.width + x) * 4;
      ch[0].push(img.data[i]);
      ch[1].push(img.data[i + 1]);
      ch[2].push(img.data[i + 2]);
    }
  }
  return ch.map((a) => a.sort((p, q) => p - q)[a.length >> 1] ?? 0);
}

export function pixel(img, x, y) {
  const i = (y * img.width + x) * 4;
  return [img.data[i], img.data[i + 1], img.data[i + 2]];
}

export const center = (box) => ({ x: box.x + box.width / 2, y: box.y + box.height / 2 });

// --- phones, touch and pose arithmetic (the page-*.test.mjs files) ----------------------------

export const PHONE = { width: 390, height: 844 };

/**
 * How long the page-*.test.mjs files give a page to start and draw: on a shared machine
 * SwiftShader's first frames can take tens of seconds (docs/viewer.md, "Bundle and start-up").
 */
export const START_MS = 90000;

/**
 * A page on the viewer in a context of its own (`viewport`, 1280×720 unless said; `phone`: 390×844 with touch
 * and a coarse pointer), waited for until its scripts have run, not for every resource.
 */
export async function openPage(browser, base, { token, query = '', phone = false, viewport = { width: 1280, height: 720 } } = {}) {
  const options = phone ? { viewport: PHONE, hasTouch: true, isMobile: true, deviceScaleFactor: 1 } : { viewport };
  const context = await browser.newContext(options);
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  const q = [token ? `token=${token}` : '', query].filter(Boolean).join('&');
  await page.goto(q ? `${base}/?${q}` : `${base}/`, { waitUntil: 'domcontentloaded', timeout: START_MS });
  return { page, errors, close: () => context.close() };
}

/** A page on the viewer as a phone shows it: 390×844, touch, a coarse pointer. */
export const openPhone = (browser, base, options = {}) => openPage(browser, base, { ...options, phone: true });

/**
 * Touch input through the DevTools protocol (`Input.dispatchTouchEvent`), which Chromium turns
 * into touch pointer events. `fingers` holds the points that are down, by id.
 */
export async function touchscreen(page) {
  const cdp = await page.context().newCDPSession(page);
  const fingers = new Map();
  const points = () => [...fingers.entries()].map(([id, p]) => ({ id, x: p.x, y: p.y, radiusX: 4, radiusY: 4, force: 1 }));
  return {
    async down(id, x, y) {
      fingers.set(id, { x, y });
      await cdp.send('Input.dispatchTouchEvent', { type: 'touchStart', touchPoints: points() });
    },
    async move(id, x, y) {
      fingers.set(id, { x, y });
      await cdp.send('Input.dispatchTouchEvent', { type: 'touchMove', touchPoints: points() });
    },
    async up(id) {
      fingers.delete(id);
      await cdp.send('Input.dispatchTouchEvent', { type: 'touchEnd', touchPoints: points() });
    },
  };
}

/** The world's up (0, 1, 0) turned by quaternion [x, y, z, w]. */
export function upOf([x, y, z, w]) {
  return [2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)];
}

/** The angle (degrees) between a pose's up and the world's up. */
export function tiltDeg(q) {
  return (Math.acos(Math.max(-1, Math.min(1, upOf(q)[1]))) * 180) / Math.PI;
}

/**
 * The camera's horizontal axes from the page's snapshot: `forward` (the view direction on the
 * ground) and `right`; a glass that pours sideways across the view has its up along `right`.
 */
export function cameraAxes(snap) {
  const [fx, , fz] = snap.camera.forward;
  const n = Math.hypot(fx, fz);
  return { forward: [fx / n, 0, fz / n], right: [-fz / n, 0, fx / n] };
}

export const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
