// Graduations on a container's glass: the scene's `graduations_ml` (a list of volumes or
// `{"every": step}`, docs/api.md) drawn as arcs on its +z side at the heights that hold those volumes when
// the container stands upright (its frame's +y up), each with its volume as a label. Heights
// come from the hello's meshes: the volume below a height is exact for a closed mesh (the
// divergence theorem over the faces clipped below it), and the height of a volume is found
// by bisection. Owns the marks and labels, which live in the container's group.

import * as THREE from 'three';

/** Most marks drawn on one container. */
export const MAX_MARKS = 100;
/** Marks span the part of the glass within this angle of its +z side (like a jug's scale). */
const ARC_COS = Math.cos((55 * Math.PI) / 180);
/** Marks stand this far (m) outside the glass, so the glass does not hide them. */
const OUTSET_M = 0.0006;
const LABEL_HEIGHT_M = 0.009;
const INK = '#2e3b47';

/**
 * The volumes to mark (mL, ascending, above 0 and at most `capacity`), from the scene's field:
 * a list, or `{every}` from `every` up. Anything else gives none.
 */
export function markVolumes(field, capacity) {
  let marks = [];
  if (Array.isArray(field)) marks = field.filter((v) => Number.isFinite(v) && v > 0);
  else if (field && Number.isFinite(field.every) && field.every > 0) {
    for (let k = 1; k * field.every <= capacity + 1e-9 && marks.length < MAX_MARKS; k++) marks.push(k * field.every);
  }
  return marks.filter((v) => v <= capacity + 1e-9).slice(0, MAX_MARKS);
}

/**
 * Volume (mL) of the closed meshes `meshes` ({vertices, triangles}, outward or inward
 * wound alike) below height `h`: Σ over faces clipped to y ≤ h of ∫(y − h) n_y dA, which is
 * the volume by the divergence theorem with F = (0, y − h, 0) (the cap at y = h adds nothing).
 */
export function volumeBelow(meshes, h) {
  let total = 0;
  for (const mesh of meshes) {
    let sum = 0;
    for (const t of mesh.triangles) sum += clippedFlux(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]], h);
    total += Math.abs(sum);
  }
  return total * 1e6;
}

/** ∫(y − h) n_y dA over the part of triangle (p, q, r) below y = h (area vector not normalised). */
function clippedFlux(p, q, r, h) {
  const below = [];
  const tri = [p, q, r];
  for (let i = 0; i < 3; i++) {
    const u = tri[i];
    const v = tri[(i + 1) % 3];
    if (u[1] <= h) below.push(u);
    if ((u[1] <= h) !== (v[1] <= h)) {
      const s = (h - u[1]) / (v[1] - u[1]);
      below.push([u[0] + s * (v[0] - u[0]), h, u[2] + s * (v[2] - u[2])]);
    }
  }
  let flux = 0;
  for (let i = 1; i + 1 < below.length; i++) {
    const a = below[0];
    const b = below[i];
    const c = below[i + 1];
    // y component of (b − a) × (c − a) / 2, times the mean of (y − h).
    const ny = 0.5 * ((b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]));
    flux += ny * ((a[1] + b[1] + c[1]) / 3 - h);
  }
  return flux;
}

/** The height (m, container frame) below which `meshes` hold `ml`, by bisection in [y0, y1]. */
export function heightOf(meshes, ml, y0, y1) {
  let lo = y0;
  let hi = y1;
  for (let i = 0; i < 50; i++) {
    const mid = 0.5 * (lo + hi);
    if (volumeBelow(meshes, mid) < ml) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

/**
 * The marks and labels for one container: `meshes` its cavity (one per region), `field` the
 * scene's `graduations_ml`. Returns {group, marks: [{ml, y}]}, or null with nothing to mark.
 */
export function makeGraduations(meshes, field) {
  if (!field || meshes.length === 0) return null;
  let y0 = Infinity;
  let y1 = -Infinity;
  for (const m of meshes) for (const v of m.vertices) (y0 = Math.min(y0, v[1])), (y1 = Math.max(y1, v[1]));
  const capacity = volumeBelow(meshes, y1);
  const volumes = markVolumes(field, capacity);
  if (volumes.length === 0) return null;
  const marks = volumes.map((ml) => ({ ml, y: heightOf(meshes, ml, y0, y1) }));
  const group = new THREE.Group();
  const points = [];
  for (const { ml, y } of marks) {
    const front = markAt(meshes, y, points);
    if (front) group.add(label(ml, front));
  }
  const lines = new THREE.LineSegments(
    new THREE.BufferGeometry().setAttribute('position', new THREE.Float32BufferAttribute(points, 3)),
    new THREE.LineBasicMaterial({ color: INK, transparent: true, opacity: 0.75, depthWrite: false }),
  );
  lines.renderOrder = 4;
  group.add(lines);
  return { group, marks };
}

/**
 * Pushes onto `out` the segments where the meshes' faces cross y = h, moved OUTSET_M out from
 * the section's centre; returns the mark's end nearest +x (where the label goes), or null.
 */
function markAt(meshes, h, out) {
  const segments = [];
  for (const mesh of meshes) {
    for (const t of mesh.triangles) {
      const cut = [];
      for (let i = 0; i < 3; i++) {
        const u = mesh.vertices[t[i]];
        const v = mesh.vertices[t[(i + 1) % 3]];
        if ((u[1] < h) !== (v[1] < h)) {
          const s = (h - u[1]) / (v[1] - u[1]);
          cut.push([u[0] + s * (v[0] - u[0]), u[2] + s * (v[2] - u[2])]);
        }
      }
      if (cut.length === 2) segments.push(cut);
    }
  }
  if (segments.length === 0) return null;
  let cx = 0;
  let cz = 0;
  for (const [p, q] of segments) (cx += p[0] + q[0]), (cz += p[1] + q[1]);
  cx /= 2 * segments.length;
  cz /= 2 * segments.length;
  const outward = ([x, z]) => {
    const d = Math.hypot(x - cx, z - cz) || 1;
    return [x + ((x - cx) / d) * OUTSET_M, z + ((z - cz) / d) * OUTSET_M];
  };
  let front = null;
  for (const [p, q] of segments) {
    const mx = 0.5 * (p[0] + q[0]) - cx;
    const mz = 0.5 * (p[1] + q[1]) - cz;
    if (mz < ARC_COS * Math.hypot(mx, mz)) continue;
    const a = outward(p);
    const b = outward(q);
    out.push(a[0], h, a[1], b[0], h, b[1]);
    for (const e of [a, b]) if (!front || e[0] > front.x) front = new THREE.Vector3(e[0], h, e[1]);
  }
  return front;
}

/** A sprite reading `ml`, just right of `at`. */
function label(ml, at) {
  const c = document.createElement('canvas');
  c.width = 128;
  c.height = 48;
  const g = c.getContext('2d');
  g.font = 'bold 30px sans-serif';
  g.textBaseline = 'middle';
  const text = `${Math.round(ml * 10) / 10}`;
  // A light halo keeps the figure legible over water and over the floor alike.
  g.lineWidth = 6;
  g.strokeStyle = 'rgba(255,255,255,0.85)';
  g.strokeText(text, 6, 24);
  g.fillStyle = INK;
  g.fillText(text, 6, 24);
  const texture = new THREE.CanvasTexture(c);
  texture.colorSpace = THREE.SRGBColorSpace;
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: texture, transparent: true, depthWrite: false }));
  sprite.scale.set((LABEL_HEIGHT_M * c.width) / c.height, LABEL_HEIGHT_M, 1);
  sprite.center.set(0, 0.5);
  sprite.position.copy(at).add(new THREE.Vector3(0.001, 0, 0));
  sprite.renderOrder = 4;
  return sprite;
}
