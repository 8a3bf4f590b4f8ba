// Spilled liquid on the floor: glossy water marks where the stream reached it, each as large
// as a thin film of the volume spilled there. Reads the ledger's spilled volume and where
// droplets reached the floor (particle-view.js); owns its marks. `update` allocates nothing.

import * as THREE from 'three';
import { WATER } from './palette.js';

/** At most this many separate marks; more spills join the nearest. */
const MAX_PUDDLES = 12;
/** The film's thickness (m): a mark's area is its volume over this. */
const FILM_M = 0.005;
/** Spills this close (m) to a mark join it. */
const JOIN_M = 0.06;
const MAX_RADIUS_M = 0.25;
/** The marks lie this far (m) above the floor, above the shadow blobs. */
const LIFT_M = 0.0008;
/** The spilled index in the state's ledger (state.js LEDGER_FIELDS). */
const SPILLED = 4;

export class Puddles {
  constructor(settings) {
    this.group = new THREE.Group();
    const texture = makeMarkTexture();
    this.marks = [];
    for (let i = 0; i < MAX_PUDDLES; i++) {
      const params = { map: texture, color: WATER, transparent: true, opacity: 0.75, depthWrite: false, roughness: 0.05, metalness: 0 };
      const material = settings.physical ? new THREE.MeshPhysicalMaterial({ ...params, clearcoat: 1 }) : new THREE.MeshStandardMaterial(params);
      const mesh = new THREE.Mesh(new THREE.CircleGeometry(1, 40), material);
      mesh.rotation.x = -Math.PI / 2;
      mesh.visible = false;
      mesh.renderOrder = 0;
      this.group.add(mesh);
      this.marks.push({ mesh, ml: 0, x: 0, z: 0 });
    }
    this.used = 0;
    /** The ledger's spilled volume already laid down as marks (mL). */
    this.laid = 0;
    this.groundY = 0;
  }

  /** A new scene: no marks. */
  clear(groundY) {
    this.groundY = groundY;
    for (const m of this.marks) m.mesh.visible = false;
    this.used = 0;
    this.laid = 0;
  }

  /** Marks drawn now, as {x, z, radius, ml} (for the test snapshot). */
  get shown() {
    return this.marks.slice(0, this.used).map((m) => ({ x: m.mesh.position.x, z: m.mesh.position.z, radius: m.mesh.scale.x, ml: m.ml }));
  }

  /**
   * One display frame: lays what the ledger spilled since the last frame at `floor` (where
   * droplets reached the floor: {seen, x, z}, the last place seen; until one is seen, the
   * spill waits). A world whose spilled volume went down was reset: its marks go.
   */
  update(state, floor) {
    const spilled = state.ledger[SPILLED];
    if (spilled < this.laid - 1e-6) this.clear(this.groundY);
    const fresh = spilled - this.laid;
    if (!(fresh > 1e-6) || !floor.seen) return;
    this.laid = spilled;
    const mark = this.nearest(floor.x, floor.z);
    mark.ml += fresh;
    const radius = Math.min(MAX_RADIUS_M, Math.sqrt((mark.ml * 1e-6) / FILM_M / Math.PI));
    mark.mesh.scale.set(radius, radius, 1);
    mark.mesh.visible = true;
  }

  /** The mark within JOIN_M of (x, z), else a new one there (else the nearest when all are used). */
  nearest(x, z) {
    let best = null;
    let bestD = Infinity;
    for (let i = 0; i < this.used; i++) {
      const m = this.marks[i];
      const d = Math.hypot(m.x - x, m.z - z);
      if (d < bestD) {
        bestD = d;
        best = m;
      }
    }
    if (best && (bestD < JOIN_M || this.used === MAX_PUDDLES)) return best;
    const m = this.marks[this.used++];
    m.ml = 0;
    m.x = x;
    m.z = z;
    m.mesh.position.set(x, this.groundY + LIFT_M, z);
    return m;
  }
}

/** A wet mark: even in the middle, a soft uneven edge. */
function makeMarkTexture() {
  const c = document.createElement('canvas');
  c.width = c.height = 128;
  const g = c.getContext('2d');
  const grad = g.createRadialGradient(64, 64, 0, 64, 64, 64);
  grad.addColorStop(0, 'rgba(255,255,255,0.9)');
  grad.addColorStop(0.75, 'rgba(255,255,255,0.75)');
  grad.addColorStop(1, 'rgba(255,255,255,0)');
  g.fillStyle = grad;
  g.fillRect(0, 0, 128, 128);
  return new THREE.CanvasTexture(c);
}
