// The landing marker: where the mouth of the container being held would pour to. From the
// lowest point of its mouth (the model's outflow point F, 1 mm out from the mouth's centre, as
// the model starts outflow), a parabola with the mouth's displayed velocity and the scene's
// gravity (the model's outflow starts particles with the container's point velocity at F,
// docs/model.md, 2.19) is followed in 5 ms steps down to the first thing it meets: another
// container's wall (its mouth lets the path in), a liquid surface, or the floor. A marker for
// aiming, not the model: it ignores the held container itself and the spread of the jitter.
// Owns the ring, the dot and the path line; reads the container views and the state.
// `update` allocates nothing.

import * as THREE from 'three';

const STEP_S = 0.005;
const MAX_STEPS = 400;
/** How far out from the mouth's centre the path starts (m), as the model's outflow does. */
const START_OFFSET_M = 0.001;
/** The marker lies this far (m) off what it marks. */
const LIFT_M = 0.0015;
/** How much of a new velocity estimate each display frame takes (smooths the mouse's jitter). */
const VELOCITY_SMOOTHING = 0.25;
/** Velocities above this (m/s) are a jump (a teleport, a new pose from elsewhere): ignored. */
const MAX_SPEED = 5;
const MARKER_COLOR = 0xff7a1a;

// Temporaries, each written and read inside one method call; none carries a value between calls.
const local = new THREE.Vector3();
const mouthPoint = new THREE.Vector3();
const centroid = new THREE.Vector3();
const a = new THREE.Vector3();
const b = new THREE.Vector3();
const hitPoint = new THREE.Vector3();
const hitNormal = new THREE.Vector3();
const inverse = new THREE.Matrix4();
const edge1 = new THREE.Vector3();
const edge2 = new THREE.Vector3();
const pvec = new THREE.Vector3();
const tvec = new THREE.Vector3();
const qvec = new THREE.Vector3();
const dir = new THREE.Vector3();
const localA = new THREE.Vector3();
const localB = new THREE.Vector3();
const UP = new THREE.Vector3(0, 0, 1);

/** What the path can meet in one container, in its frame: wall triangles and their box. */
function collidable(spec) {
  const meshes = [];
  if (Array.isArray(spec.regions) && spec.regions.length > 1) {
    for (const r of spec.regions) {
      const skip = new Set(r.connection_faces || []);
      if (r.parent === null || r.parent === undefined) for (const f of r.mesh.mouth || []) skip.add(f);
      meshes.push({ mesh: r.mesh, skip, mouth: r.parent === null || r.parent === undefined });
    }
  } else if (spec.mesh) {
    meshes.push({ mesh: spec.mesh, skip: new Set(spec.mesh.mouth || []), mouth: true });
  }
  const walls = [];
  const mouth = [];
  const box = new THREE.Box3();
  for (const { mesh, skip, mouth: hasMouth } of meshes) {
    mesh.triangles.forEach((t, f) => {
      if (!skip.has(f)) for (const i of t) walls.push(...mesh.vertices[i]);
    });
    if (hasMouth) for (const f of mesh.mouth || []) for (const i of mesh.triangles[f]) mouth.push(...mesh.vertices[i]);
    for (const v of mesh.vertices) box.expandByPoint(local.fromArray(v));
  }
  box.expandByScalar(0.002);
  // What the marker says it lies on (made once: a display frame makes no strings).
  return { walls: new Float32Array(walls), mouth: new Float32Array(mouth), box, wallName: spec.id, liquidName: `${spec.id} liquid` };
}

export class LandingMarker {
  constructor() {
    this.group = new THREE.Group();
    const material = new THREE.MeshBasicMaterial({ color: MARKER_COLOR, transparent: true, opacity: 0.9, depthWrite: false, side: THREE.DoubleSide });
    this.ring = new THREE.Mesh(new THREE.RingGeometry(0.009, 0.013, 32), material);
    this.dot = new THREE.Mesh(new THREE.CircleGeometry(0.003, 16), material);
    this.ring.renderOrder = this.dot.renderOrder = 5;
    this.pathPositions = new Float32Array((MAX_STEPS + 1) * 3);
    const pathGeometry = new THREE.BufferGeometry();
    this.pathAttr = new THREE.BufferAttribute(this.pathPositions, 3);
    this.pathAttr.setUsage(THREE.DynamicDrawUsage);
    pathGeometry.setAttribute('position', this.pathAttr);
    pathGeometry.setDrawRange(0, 0);
    this.path = new THREE.Line(pathGeometry, new THREE.LineBasicMaterial({ color: MARKER_COLOR, transparent: true, opacity: 0.55, depthWrite: false }));
    this.path.frustumCulled = false;
    this.path.renderOrder = 5;
    this.group.add(this.ring, this.dot, this.path);
    this.group.visible = false;
    this.bodies = [];
    this.velocity = new THREE.Vector3();
    this.lastMouth = new THREE.Vector3();
    this.lastNow = 0;
    this.heldIndex = -1;
    /** What the last display frame showed (for the test snapshot). */
    this.shown = { container: null, mouth: new THREE.Vector3(), point: new THREE.Vector3(), on: null };
  }

  /** A new scene: what each container offers the path. */
  build(containerViews) {
    this.bodies = containerViews.map((c) => collidable(c.spec));
    this.hide();
  }

  hide() {
    this.group.visible = false;
    this.heldIndex = -1;
    this.shown.container = null;
  }

  /**
   * One display frame at wall time `now` (ms). `held`: the index of the container to mark
   * (held by this page, else by any client), or -1. Containers' groups are placed already.
   */
  update(now, held, containerViews, state) {
    if (held < 0 || held >= this.bodies.length || this.bodies[held].mouth.length === 0) {
      this.hide();
      return;
    }
    const view = containerViews[held];
    const matrix = view.group.matrixWorld;
    this.lowestMouthPoint(this.bodies[held].mouth, matrix, mouthPoint);
    this.trackVelocity(now, held, mouthPoint);

    const g = state.gravity;
    const pos = this.pathPositions;
    let n = 0;
    a.copy(mouthPoint);
    pos[0] = a.x;
    pos[1] = a.y;
    pos[2] = a.z;
    let on = null;
    for (let k = 1; k <= MAX_STEPS && on === null; k++) {
      const t = k * STEP_S;
      b.set(
        mouthPoint.x + this.velocity.x * t + 0.5 * g[0] * t * t,
        mouthPoint.y + this.velocity.y * t + 0.5 * g[1] * t * t,
        mouthPoint.z + this.velocity.z * t + 0.5 * g[2] * t * t,
      );
      on = this.firstHit(held, containerViews, state);
      if (on !== null) b.copy(hitPoint);
      n = k;
      pos[k * 3] = b.x;
      pos[k * 3 + 1] = b.y;
      pos[k * 3 + 2] = b.z;
      a.copy(b);
    }
    this.pathAttr.needsUpdate = true;
    this.path.geometry.setDrawRange(0, n + 1);
    if (on === null) {
      this.hide();
      return;
    }
    this.ring.position.copy(hitPoint).addScaledVector(hitNormal, LIFT_M);
    this.ring.quaternion.setFromUnitVectors(UP, hitNormal);
    this.dot.position.copy(this.ring.position);
    this.dot.quaternion.copy(this.ring.quaternion);
    this.group.visible = true;
    this.shown.container = view.spec.id;
    this.shown.mouth.copy(mouthPoint);
    this.shown.point.copy(hitPoint);
    this.shown.on = on;
  }

  /** F: the mouth's lowest vertex in the world, moved START_OFFSET_M away from its centre. */
  lowestMouthPoint(mouth, matrix, out) {
    let lowest = Infinity;
    centroid.set(0, 0, 0);
    const count = mouth.length / 3;
    for (let i = 0; i < mouth.length; i += 3) {
      local.set(mouth[i], mouth[i + 1], mouth[i + 2]).applyMatrix4(matrix);
      centroid.add(local);
      if (local.y < lowest - 1e-9) {
        lowest = local.y;
        out.copy(local);
      }
    }
    centroid.divideScalar(count);
    dir.copy(out).sub(centroid);
    if (dir.lengthSq() > 1e-12) out.addScaledVector(dir.normalize(), START_OFFSET_M);
  }

  /** The mouth's velocity from its displayed motion, smoothed; zero on a new hold. */
  trackVelocity(now, held, point) {
    const dt = (now - this.lastNow) / 1000;
    if (held !== this.heldIndex || !(dt > 0) || dt > 0.5) {
      this.velocity.set(0, 0, 0);
    } else {
      dir.copy(point).sub(this.lastMouth).divideScalar(dt);
      if (dir.length() < MAX_SPEED) this.velocity.lerp(dir, VELOCITY_SMOOTHING);
    }
    this.heldIndex = held;
    this.lastNow = now;
    this.lastMouth.copy(point);
  }

  /**
   * The first thing the segment a→b meets: 'floor', a container's id, or `id liquid`; its
   * point and normal in hitPoint, hitNormal. Null when it meets nothing.
   */
  firstHit(held, containerViews, state) {
    let best = Infinity;
    let on = null;
    if (b.y <= state.groundY && a.y > state.groundY) {
      best = (a.y - state.groundY) / (a.y - b.y);
      hitPoint.lerpVectors(a, b, best);
      hitNormal.set(0, 1, 0);
      on = 'floor';
    }
    for (let c = 0; c < containerViews.length; c++) {
      if (c === held) continue;
      const view = containerViews[c];
      const record = state.containers[c];
      const body = this.bodies[c];
      // Liquid surfaces come in the world at the latest frame's pose.
      if (record && record.concave) {
        for (let r = 0; r < record.regionCount; r++) {
          const region = record.regions[r];
          if (!region.hasSurface || !(region.volume_ml > 0)) continue;
          const f = hitFan(region.surface, region.surfaceCount, best);
          if (f !== null) {
            best = f;
            on = body.liquidName;
          }
        }
      } else if (record && record.volume_ml > 0) {
        const f = hitFan(record.surface, record.surfaceCount, best);
        if (f !== null) {
          best = f;
          on = body.liquidName;
        }
      }
      // Walls in the container's frame.
      inverse.copy(view.group.matrixWorld).invert();
      localA.copy(a).applyMatrix4(inverse);
      localB.copy(b).applyMatrix4(inverse);
      if (!segmentMeetsBox(localA, localB, body.box)) continue;
      const walls = body.walls;
      let wall = false;
      for (let i = 0; i < walls.length; i += 9) {
        const s = segmentTriangle(localA, localB, walls, i);
        if (s >= 0 && s < best) {
          best = s;
          wall = true;
          hitNormal.copy(edge1).cross(edge2).transformDirection(view.group.matrixWorld);
        }
      }
      if (wall) {
        on = body.wallName;
        hitPoint.lerpVectors(a, b, best);
        // Face the normal back along the path (a wall seen from either side).
        dir.copy(b).sub(a);
        if (hitNormal.dot(dir) > 0) hitNormal.negate();
      }
    }
    return on;
  }
}

/**
 * The segment a→b against a fan polygon of `count` world vertices: its fraction along the
 * segment when it is before `best`, else null. Sets hitPoint and hitNormal (up) on a hit.
 */
function hitFan(polygon, count, best) {
  let found = null;
  for (let i = 1; i + 1 < count; i++) {
    const s = segmentFanTriangle(polygon, i);
    if (s >= 0 && s < (found ?? best)) found = s;
  }
  if (found === null) return null;
  hitPoint.lerpVectors(a, b, found);
  hitNormal.set(0, 1, 0);
  return found;
}

/** Whether the segment p→q can meet `box` (its own bounding box overlaps it). */
function segmentMeetsBox(p, q, box) {
  return !(
    Math.max(p.x, q.x) < box.min.x ||
    Math.min(p.x, q.x) > box.max.x ||
    Math.max(p.y, q.y) < box.min.y ||
    Math.min(p.y, q.y) > box.max.y ||
    Math.max(p.z, q.z) < box.min.z ||
    Math.min(p.z, q.z) > box.max.z
  );
}

/**
 * Möller-Trumbore: the fraction along p→q at which it crosses the triangle at `tri[i..i+9]`, or
 * -1. Leaves the triangle's edges in edge1, edge2 (its normal is their cross product).
 */
function segmentTriangle(p, q, tri, i) {
  edge1.set(tri[i + 3] - tri[i], tri[i + 4] - tri[i + 1], tri[i + 5] - tri[i + 2]);
  edge2.set(tri[i + 6] - tri[i], tri[i + 7] - tri[i + 1], tri[i + 8] - tri[i + 2]);
  return crossing(p, q, tri[i], tri[i + 1], tri[i + 2]);
}

/** The fan triangle (0, i, i + 1) of a world polygon against the segment a→b (see above). */
function segmentFanTriangle(poly, i) {
  const j = i * 3;
  const k = (i + 1) * 3;
  edge1.set(poly[j] - poly[0], poly[j + 1] - poly[1], poly[j + 2] - poly[2]);
  edge2.set(poly[k] - poly[0], poly[k + 1] - poly[1], poly[k + 2] - poly[2]);
  return crossing(a, b, poly[0], poly[1], poly[2]);
}

function crossing(p, q, x0, y0, z0) {
  dir.copy(q).sub(p);
  pvec.copy(dir).cross(edge2);
  const det = edge1.dot(pvec);
  if (Math.abs(det) < 1e-14) return -1;
  const inv = 1 / det;
  tvec.set(p.x - x0, p.y - y0, p.z - z0);
  const u = tvec.dot(pvec) * inv;
  if (u < 0 || u > 1) return -1;
  qvec.copy(tvec).cross(edge1);
  const v = dir.dot(qvec) * inv;
  if (v < 0 || u + v > 1) return -1;
  const s = edge2.dot(qvec) * inv;
  return s >= 0 && s <= 1 ? s : -1;
}
