// The wire decoder and the particle store, without a browser: frames built by hand to the
// layout of docs/wire.md.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { applyFrame, applyHello, createState, FLAG_RESYNC, NO_GROUP, PROTOCOL } from '../src/state.js';
import { ParticleStore } from '../src/particles.js';

const HELLO = {
  type: 'hello',
  protocol: 2,
  role: 'controller',
  slot: 2,
  gravity: [0, -9.81, 0],
  ground_y: 0,
  containers: [{ index: 0, id: 'cup', movable: true, capacity_ml: 500, mesh: { vertices: [], triangles: [], mouth: [] } }],
  sources: [],
};

const region = (parent) => ({ parent, capacity_ml: 100, mesh: { vertices: [], triangles: [], mouth: [] }, connection_faces: [] });
const CONCAVE_HELLO = {
  ...HELLO,
  containers: [
    HELLO.containers[0],
    { index: 1, id: 'flask', movable: false, capacity_ml: 300, mesh: { vertices: [], triangles: [], mouth: [] }, regions: [region(null), region(0), region(0)] },
  ],
};

const regionBytes = (c) => (c.regions || []).reduce((s, r) => s + 16 + r.poly.length * 12, 0);

/**
 * Encodes one frame: containers [{pos, quat, vol, max, sy, poly, holder, regions: [{vol, level,
 * group, surfaceGroup, has, poly}]}], emissions, ends.
 */
function frame({ t = 1, step = 1000, flags = 0, containers = [], emissions = [], ends = [] }) {
  const size =
    72 + containers.reduce((s, c) => s + 48 + c.poly.length * 12 + regionBytes(c), 0) + 4 + emissions.length * 36 + 4 + ends.length * 8;
  const buf = new ArrayBuffer(size);
  const dv = new DataView(buf);
  dv.setUint8(0, PROTOCOL);
  dv.setUint8(1, 1);
  dv.setUint16(2, containers.length, true);
  dv.setUint32(4, flags, true);
  dv.setFloat64(8, t, true);
  dv.setBigUint64(16, BigInt(step), true);
  [10, 20, 25, 1, 4, 0].forEach((v, i) => dv.setFloat64(24 + 8 * i, v, true));
  let o = 72;
  for (const c of containers) {
    [...c.pos, ...c.quat, c.vol, c.max, c.sy].forEach((v, i) => dv.setFloat32(o + 4 * i, v, true));
    dv.setUint16(o + 40, c.poly.length, true);
    dv.setUint16(o + 42, c.holder ?? 0xffff, true);
    o += 44;
    for (const p of c.poly) for (const v of p) dv.setFloat32(o, v, true), (o += 4);
    const regions = c.regions || [];
    dv.setUint16(o, regions.length, true);
    o += 4;
    for (const r of regions) {
      dv.setFloat32(o, r.vol, true);
      dv.setFloat32(o + 4, r.level, true);
      dv.setUint16(o + 8, r.group, true);
      dv.setUint16(o + 10, r.surfaceGroup, true);
      dv.setUint8(o + 12, r.has ? 1 : 0);
      dv.setUint16(o + 14, r.poly.length, true);
      o += 16;
      for (const p of r.poly) for (const v of p) dv.setFloat32(o, v, true), (o += 4);
    }
  }
  dv.setUint32(o, emissions.length, true);
  o += 4;
  for (const e of emissions) {
    dv.setUint32(o, e.id, true);
    [...e.p0, ...e.v0].forEach((v, i) => dv.setFloat32(o + 4 + 4 * i, v, true));
    dv.setFloat64(o + 28, e.t0, true);
    o += 36;
  }
  dv.setUint32(o, ends.length, true);
  o += 4;
  for (const e of ends) {
    dv.setUint32(o, e.id, true);
    dv.setUint8(o + 4, e.reason ?? 0, true);
    dv.setUint16(o + 6, e.container ?? 0, true);
    o += 8;
  }
  return buf;
}

const cup = (over = {}) => ({ pos: [0.1, 0, 0], quat: [0, 0, 0, 1], vol: 42, max: 480, sy: 0.02, poly: [[0, 0.02, 0], [1, 0.02, 0], [1, 0.02, 1]], holder: 2, ...over });

test('a frame decodes into the state', () => {
  const s = createState();
  applyHello(s, HELLO);
  assert.equal(s.slot, 2);
  const emissions = [{ id: 7, p0: [0, 1, 0], v0: [0, -1, 0], t0: 0.5 }];
  assert.ok(applyFrame(s, frame({ t: 1.25, step: 1250, containers: [cup()], emissions }), 100));
  assert.equal(s.time, 1.25);
  assert.equal(s.step, 1250);
  assert.equal(s.ledger[2], 25);
  const c = s.containers[0];
  assert.ok(Math.abs(c.pos[0] - 0.1) < 1e-6);
  assert.equal(c.volume_ml, 42);
  assert.equal(c.surfaceCount, 3);
  assert.equal(c.holder, 2);
  assert.equal(s.particles.count, 1);
  assert.equal(s.particles.t0[0], 0.5);
});

test('the hello says where the world came from', () => {
  const s = createState();
  assert.equal(s.resetReason, null);
  assert.deepEqual(s.serverRates, { stepsPerSecond: null, framesPerSecond: null });
  applyHello(s, { ...HELLO, scene_name: 'thesis', boot_id: '00ff', reset: { reason: 'scene', by: 'api' }, some_later_field: 1 });
  assert.deepEqual([s.sceneName, s.bootId, s.resetReason, s.resetBy], ['thesis', '00ff', 'scene', 'api']);
  applyHello(s, { ...HELLO, reset: { reason: 'teleport' } });
  assert.equal(s.resetReason, null, 'an unknown reason is not passed on');
});

test('an emission and its end in one frame leave nothing; resync drops the old particles', () => {
  const s = createState();
  applyHello(s, HELLO);
  const e = (id) => ({ id, p0: [0, 1, 0], v0: [0, 0, 0], t0: 0 });
  applyFrame(s, frame({ containers: [cup()], emissions: [e(1), e(2), e(3)] }), 0);
  applyFrame(s, frame({ containers: [cup()], emissions: [e(4)], ends: [{ id: 4 }, { id: 2, reason: 1, container: 0xffff }] }), 16);
  assert.equal(s.particles.count, 2);
  applyFrame(s, frame({ flags: FLAG_RESYNC, containers: [cup()], emissions: [e(9)] }), 32);
  assert.equal(s.particles.count, 1);
  assert.equal(s.particles.id[0], 9);
});

test('a frame whose lengths do not add up changes nothing', () => {
  const s = createState();
  applyHello(s, HELLO);
  applyFrame(s, frame({ t: 1, containers: [cup()] }), 0);
  const good = frame({ t: 2, containers: [cup({ vol: 99 })], emissions: [{ id: 1, p0: [0, 0, 0], v0: [0, 0, 0], t0: 0 }] });
  const cut = good.slice(0, good.byteLength - 10);
  assert.equal(applyFrame(s, cut, 16), false);
  assert.equal(s.time, 1);
  assert.equal(s.containers[0].volume_ml, 42);
  assert.equal(s.badFrames, 1);
});

const tri = (y) => [[0, y, 0], [1, y, 0], [1, y, 1]];
const flask = (over = {}) => ({
  pos: [0.3, 0, 0],
  quat: [0, 0, 0, 1],
  vol: 150,
  max: 300,
  sy: 0.05,
  poly: [],
  regions: [
    { vol: 0, level: NaN, group: 0, surfaceGroup: NO_GROUP, has: false, poly: [] },
    { vol: 100, level: 0.05, group: 1, surfaceGroup: 1, has: true, poly: tri(0.05) },
    { vol: 50, level: 0.07, group: 2, surfaceGroup: 2, has: true, poly: [...tri(0.07), [0, 0.07, 1]] },
  ],
  ...over,
});

test('a concave container decodes its region records after a convex one', () => {
  const s = createState();
  applyHello(s, CONCAVE_HELLO);
  assert.equal(s.containers[0].concave, false);
  assert.equal(s.containers[1].concave, true);
  const emissions = [{ id: 3, p0: [0, 1, 0], v0: [0, 0, 0], t0: 0 }];
  assert.ok(applyFrame(s, frame({ containers: [cup(), flask()], emissions }), 0));
  assert.equal(s.containers[0].regionCount, 0);
  const f = s.containers[1];
  assert.equal(f.regionCount, 3);
  assert.deepEqual(
    f.regions.map((r) => [r.volume_ml, r.hasSurface, r.surfaceCount, r.levelGroup, r.surfaceGroup]),
    [
      [0, false, 0, 0, NO_GROUP],
      [100, true, 3, 1, 1],
      [50, true, 4, 2, 2],
    ],
  );
  assert.ok(Number.isNaN(f.regions[0].level));
  assert.ok(Math.abs(f.regions[2].level - 0.07) < 1e-6);
  assert.ok(Math.abs(f.regions[2].surface[10] - 0.07) < 1e-6, 'the fourth vertex of the third region');
  // The emission after the region records decodes: the offsets add up.
  assert.equal(s.particles.count, 1);
  assert.equal(s.particles.id[0], 3);
});

test('a frame cut inside a region record changes nothing', () => {
  const s = createState();
  applyHello(s, CONCAVE_HELLO);
  applyFrame(s, frame({ containers: [cup(), flask()] }), 0);
  const good = frame({ t: 2, containers: [cup(), flask({ regions: flask().regions.map((r) => ({ ...r, vol: 7 })) })] });
  assert.equal(applyFrame(s, good.slice(0, good.byteLength - 8 - 4 - 20), 16), false);
  assert.equal(s.containers[1].regions[1].volume_ml, 100);
  assert.equal(s.time, 1);
});

test('a frame of another protocol version is refused', () => {
  const s = createState();
  applyHello(s, HELLO);
  const old = frame({ containers: [cup()] });
  new DataView(old).setUint8(0, 1);
  assert.equal(applyFrame(s, old, 0), false);
  assert.equal(s.frames, 0);
});

test('the particle store stays consistent under churn', () => {
  const store = new ParticleStore(5000);
  const live = new Map();
  let seed = 12345;
  const rnd = () => ((seed = (Math.imul(seed, 1103515245) + 12345) >>> 0) / 2 ** 32);
  for (let i = 0; i < 200000; i++) {
    const id = Math.floor(rnd() * 8000);
    if (rnd() < 0.55 && live.size < 5000) {
      store.emit(id, [id, 0, 0], [0, 0, 0], i);
      live.set(id, i);
    } else {
      store.end(id);
      live.delete(id);
    }
  }
  assert.equal(store.count, live.size);
  for (let s = 0; s < store.count; s++) {
    const id = store.id[s];
    assert.equal(store.p0[s * 3], id);
    assert.equal(store.t0[s], live.get(id));
  }
});
