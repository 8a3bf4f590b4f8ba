// The viewer's picture of the world, decoded from the wire (docs/wire.md) into preallocated
// storage. The socket handler writes it; the animation loop only reads it.

import { ParticleStore } from './particles.js';

/** Most surface-polygon vertices kept per container or region (the wire allows 65 535). */
export const MAX_SURFACE = 1024;
/** The wire protocol this viewer decodes (docs/wire.md). */
export const PROTOCOL = 2;
/** A region's surface group when it has no surface. */
export const NO_GROUP = 0xffff;
/** A container's holder when no client holds it. */
export const NO_HOLDER = 0xffff;

export const FLAG_PAUSED = 1;
export const FLAG_RESYNC = 2;
/** A region record's flag bit: the region shows a surface of its own. */
const REGION_HAS_SURFACE = 1;

/** Why a world was (re)built, as the hello's `reset.reason` says. */
export const RESET_REASONS = ['start', 'scene', 'reset'];

export const LEDGER_FIELDS = ['initial', 'emitted', 'in_containers', 'in_flight', 'spilled', 'drift'];

// Temporaries of `applyFrame`, one emission at a time; they carry nothing between calls.
const emittedFrom = new Float32Array(3);
const emittedVelocity = new Float32Array(3);

/** One convex region's liquid (concave containers, section 4), filled by each frame. */
function makeRegion(spec) {
  return {
    parent: spec.parent ?? null,
    capacity_ml: spec.capacity_ml,
    volume_ml: 0,
    level: NaN,
    hasSurface: false,
    levelGroup: 0,
    surfaceGroup: NO_GROUP,
    surfaceCount: 0,
    surface: new Float32Array(MAX_SURFACE * 3),
  };
}

function makeContainer(spec) {
  const regionSpecs = Array.isArray(spec.regions) ? spec.regions : [];
  return {
    index: spec.index,
    id: spec.id,
    movable: !!spec.movable,
    capacity_ml: spec.capacity_ml,
    // Pose of the latest frame and of the one before it (for interpolation).
    pos: new Float32Array(3),
    quat: new Float32Array([0, 0, 0, 1]),
    prevPos: new Float32Array(3),
    prevQuat: new Float32Array([0, 0, 0, 1]),
    hasPose: false,
    volume_ml: 0,
    max_volume_ml: 0,
    surface_y: NaN,
    surfaceCount: 0,
    surface: new Float32Array(MAX_SURFACE * 3),
    holder: NO_HOLDER,
    // A concave container's regions, in the hello's order; frames fill the first
    // `regionCount` (0 for a convex container, whose record says it all).
    concave: regionSpecs.length > 1,
    regions: regionSpecs.length > 1 ? regionSpecs.map(makeRegion) : [],
    regionCount: 0,
  };
}

export function createState() {
  return {
    connected: false,
    connectionState: 'connecting',
    retryAt: 0,
    attempts: 0,
    role: 'none',
    slot: -1,
    hello: null,
    helloCount: 0,
    // Where the world came from (the hello; docs/wire.md "Where the world came from"):
    // its scene's name, the server's boot id, why it was (re)built ('start' | 'scene' |
    // 'reset') and by whom ('server' | 'api' | 'replay'); null before a hello says.
    sceneName: '',
    bootId: '',
    resetReason: null,
    resetBy: null,
    // The server's own rates from its heartbeat: null while it is measuring, 0 while paused.
    serverRates: { stepsPerSecond: null, framesPerSecond: null },
    containers: [],
    sources: [],
    gravity: new Float64Array([0, -9.81, 0]),
    groundY: 0,
    frames: 0,
    time: 0,
    step: 0,
    flags: 0,
    ledger: new Float64Array(6),
    // Wall-clock (performance.now(), ms) arrival of the latest frame and of the one before.
    frameWall: 0,
    prevFrameWall: 0,
    particles: new ParticleStore(),
    // Rates measured over ~1 s windows.
    helloWall: 0,
    rateWindowStart: 0,
    rateWindowFrames: 0,
    rateWindowStep: 0,
    rateWindowTime: 0,
    // NaN (shown as –) until measured; simSpeed (used to extrapolate) starts at real time.
    streamRate: NaN,
    simRate: NaN,
    simSpeedMeasured: NaN,
    simSpeed: 1,
    badFrames: 0,
    lastError: '',
  };
}

/** A `hello`: everything the client had is dropped and rebuilt from it. */
export function applyHello(state, hello) {
  state.hello = hello;
  state.helloCount++;
  state.role = hello.role || 'observer';
  state.sceneName = typeof hello.scene_name === 'string' ? hello.scene_name : '';
  state.bootId = typeof hello.boot_id === 'string' ? hello.boot_id : '';
  const reset = hello.reset || {};
  state.resetReason = RESET_REASONS.includes(reset.reason) ? reset.reason : null;
  state.resetBy = typeof reset.by === 'string' ? reset.by : null;
  state.slot = Number.isInteger(hello.slot) ? hello.slot : -1;
  state.containers = (hello.containers || []).map(makeContainer);
  state.sources = (hello.sources || []).map((s) => ({ ...s }));
  const g = hello.gravity || [0, -9.81, 0];
  state.gravity[0] = g[0];
  state.gravity[1] = g[1];
  state.gravity[2] = g[2];
  state.groundY = hello.ground_y ?? 0;
  state.frames = 0;
  state.helloWall = performance.now();
  state.streamRate = NaN;
  state.simRate = NaN;
  state.simSpeedMeasured = NaN;
  state.frameWall = 0;
  state.prevFrameWall = 0;
  state.particles.clear();
}

/**
 * Decodes one binary frame into `state`. Returns false (and counts it) when the frame is
 * malformed; a malformed frame changes nothing the renderer reads as a pose.
 */
export function applyFrame(state, buffer, now) {
  const bytes = buffer.byteLength;
  if (bytes < 72 || !state.hello) {
    state.badFrames++;
    return false;
  }
  const dv = new DataView(buffer);
  if (dv.getUint8(0) !== PROTOCOL || dv.getUint8(1) !== 1 || !layoutOk(dv, bytes)) {
    state.badFrames++;
    return false;
  }
  const count = dv.getUint16(2, true);
  const flags = dv.getUint32(4, true);
  const time = dv.getFloat64(8, true);
  const step = dv.getUint32(16, true) + dv.getUint32(20, true) * 4294967296;
  const first = state.frames === 0;

  state.prevFrameWall = first ? now : state.frameWall;
  state.frameWall = now;
  state.time = time;
  state.step = step;
  state.flags = flags;
  for (let i = 0; i < 6; i++) state.ledger[i] = dv.getFloat64(24 + 8 * i, true);

  let o = 72;
  const containers = state.containers;
  for (let c = 0; c < count; c++) {
    // Record: position 0..12, orientation 12..28, volume 28, max volume 32, surface_y 36,
    // S at 40, holder at 42, polygon from 44.
    const rec = c < containers.length ? containers[c] : null;
    const S = dv.getUint16(o + 40, true);
    if (rec) {
      const fresh = !rec.hasPose || first;
      for (let k = 0; k < 3; k++) {
        rec.prevPos[k] = fresh ? dv.getFloat32(o + 4 * k, true) : rec.pos[k];
        rec.pos[k] = dv.getFloat32(o + 4 * k, true);
      }
      for (let k = 0; k < 4; k++) {
        rec.prevQuat[k] = fresh ? dv.getFloat32(o + 12 + 4 * k, true) : rec.quat[k];
        rec.quat[k] = dv.getFloat32(o + 12 + 4 * k, true);
      }
      rec.hasPose = true;
      rec.volume_ml = dv.getFloat32(o + 28, true);
      rec.max_volume_ml = dv.getFloat32(o + 32, true);
      rec.surface_y = dv.getFloat32(o + 36, true);
      rec.holder = dv.getUint16(o + 42, true);
      rec.surfaceCount = readPolygon(dv, o + 44, S, rec.surface);
    }
    o += 44 + S * 12;
    o = readRegions(dv, o, rec);
  }

  const particles = state.particles;
  if (flags & FLAG_RESYNC) particles.clear();
  const E = dv.getUint32(o, true);
  o += 4;
  // Emission: id 0, p0 4..16, v0 16..28, t0 at 28.
  for (let e = 0; e < E; e++, o += 36) {
    readVector(dv, o + 4, emittedFrom);
    readVector(dv, o + 16, emittedVelocity);
    particles.emit(dv.getUint32(o, true), emittedFrom, emittedVelocity, dv.getFloat64(o + 28, true));
  }
  const K = dv.getUint32(o, true);
  o += 4;
  // Ends after emissions: ids are never reused after an end, so an end always refers to the
  // id's latest parabola, even when it was emitted in this same frame (docs/wire.md, viewer notes).
  for (let k = 0; k < K; k++, o += 8) particles.end(dv.getUint32(o, true));

  state.frames++;
  measureRates(state, now);
  return true;
}

/**
 * The region records after a container record at `o` (into `rec` when it is known and
 * concave); returns the offset after them. Region record: volume 0, level 4, level group 8,
 * surface group 10, flags 12 (bit 0: has a surface), S at 14, polygon from 16.
 */
function readRegions(dv, o, rec) {
  const R = dv.getUint16(o, true);
  o += 4;
  const regions = rec ? rec.regions : null;
  const kept = regions ? Math.min(R, regions.length) : 0;
  if (rec) rec.regionCount = kept;
  for (let r = 0; r < R; r++) {
    const S = dv.getUint16(o + 14, true);
    if (r < kept) {
      const reg = regions[r];
      reg.volume_ml = dv.getFloat32(o, true);
      reg.level = dv.getFloat32(o + 4, true);
      reg.levelGroup = dv.getUint16(o + 8, true);
      reg.surfaceGroup = dv.getUint16(o + 10, true);
      reg.hasSurface = (dv.getUint8(o + 12) & REGION_HAS_SURFACE) !== 0;
      reg.surfaceCount = readPolygon(dv, o + 16, S, reg.surface);
    }
    o += 16 + S * 12;
  }
  return o;
}

/** Walks the frame's variable-length parts: true when every part fits in `bytes`. */
function layoutOk(dv, bytes) {
  const count = dv.getUint16(2, true);
  let o = 72;
  for (let c = 0; c < count; c++) {
    if (o + 44 > bytes) return false;
    o += 44 + dv.getUint16(o + 40, true) * 12;
    if (o + 4 > bytes) return false;
    const R = dv.getUint16(o, true);
    o += 4;
    for (let r = 0; r < R; r++) {
      if (o + 16 > bytes) return false;
      o += 16 + dv.getUint16(o + 14, true) * 12;
    }
  }
  if (o + 4 > bytes) return false;
  o += 4 + dv.getUint32(o, true) * 36;
  if (o + 4 > bytes) return false;
  o += 4 + dv.getUint32(o, true) * 8;
  return o <= bytes;
}

function measureRates(state, now) {
  if (state.rateWindowStart === 0 || now - state.helloWall < 3000) {
    // The first frames after a connect may arrive in a burst (page start-up): measure after.
    state.rateWindowStart = now;
    state.rateWindowFrames = 0;
    state.rateWindowStep = state.step;
    state.rateWindowTime = state.time;
    return;
  }
  state.rateWindowFrames++;
  const elapsed = now - state.rateWindowStart;
  if (elapsed >= 2000) {
    state.streamRate = (state.rateWindowFrames * 1000) / elapsed;
    state.simRate = ((state.step - state.rateWindowStep) * 1000) / elapsed;
    state.simSpeed = (state.time - state.rateWindowTime) / (elapsed / 1000);
    state.simSpeedMeasured = state.simSpeed;
    state.rateWindowStart = now;
    state.rateWindowFrames = 0;
    state.rateWindowStep = state.step;
    state.rateWindowTime = state.time;
  }
}

export function ledgerObject(state) {
  const out = {};
  for (let i = 0; i < 6; i++) out[LEDGER_FIELDS[i]] = state.ledger[i];
  return out;
}

/** Reads one float32 vector (x, y, z) at `o` into `out`. */
function readVector(dv, o, out) {
  out[0] = dv.getFloat32(o, true);
  out[1] = dv.getFloat32(o + 4, true);
  out[2] = dv.getFloat32(o + 8, true);
}

/** Reads `count` vertices (x, y, z float32) at `o` into `out`, at most MAX_SURFACE; returns how many. */
function readPolygon(dv, o, count, out) {
  const n = count < MAX_SURFACE ? count : MAX_SURFACE;
  for (let i = 0, p = o; i < n * 3; i++, p += 4) out[i] = dv.getFloat32(p, true);
  return n;
}
