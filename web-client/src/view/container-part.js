// One drawn convex piece of a container (the whole of a convex one, a region of a concave
// one): glass from its faces that are not open, its edges, a liquid body clipped at its level,
// and its surface polygon as a triangle fan in a preallocated buffer. Owns those objects; it
// is handed the frame's liquid and the container's pose, and reads no state of its own accord.

import * as THREE from 'three';
import { toCreasedNormals } from 'three/examples/jsm/utils/BufferGeometryUtils.js';
import { WATER, WATER_SURFACE } from './palette.js';

/** Faces meeting at a sharper angle than this keep their own normals (a crease). */
const CREASE_ANGLE = (35 * Math.PI) / 180;
/** Edges drawn where faces meet at more than this angle (degrees). */
const EDGE_ANGLE_DEG = 25;
/** The body's clip sits this far (m) above the surface so the fan covers the cut without a gap. */
const CLIP_LIFT_M = 0.0004;

// A temporary of `showLiquid`; it carries nothing from one call to the next.
const vertex = new THREE.Vector3();

export class ContainerPart {
  /**
   * `mesh`: {vertices, triangles} in the container's frame. `openFaces`: faces that are not
   * glass (the mouth, a region's joints to its neighbours). `innerFaces`: faces that are not the
   * liquid's skin (joints). `containerIndex` tags the glass for picking; `movable` tints it.
   */
  constructor({ containerIndex, movable, mesh, openFaces, innerFaces }) {
    const verts = new Float32Array(mesh.vertices.length * 3);
    mesh.vertices.forEach((v, i) => verts.set(v, i * 3));
    const wallIdx = [];
    const bodyIdx = [];
    mesh.triangles.forEach((t, f) => {
      if (!openFaces.has(f)) wallIdx.push(t[0], t[1], t[2]);
      if (!innerFaces.has(f)) bodyIdx.push(t[0], t[1], t[2]);
    });

    const wallGeom = new THREE.BufferGeometry();
    wallGeom.setAttribute('position', new THREE.BufferAttribute(verts, 3));
    wallGeom.setIndex(wallIdx);
    const glassGeom = toCreasedNormals(wallGeom, CREASE_ANGLE);
    const bodyGeomIndexed = new THREE.BufferGeometry();
    bodyGeomIndexed.setAttribute('position', new THREE.BufferAttribute(verts.slice(), 3));
    bodyGeomIndexed.setIndex(bodyIdx);
    const bodyGeom = toCreasedNormals(bodyGeomIndexed, CREASE_ANGLE);
    bodyGeomIndexed.dispose();

    this.glass = new THREE.Mesh(
      glassGeom,
      new THREE.MeshPhysicalMaterial({
        color: movable ? 0xf4fbff : 0xe9f2f7,
        metalness: 0,
        roughness: 0.06,
        transparent: true,
        opacity: 0.28,
        side: THREE.DoubleSide,
        depthWrite: false,
        clearcoat: 1,
        clearcoatRoughness: 0.05,
        specularIntensity: 1,
        envMapIntensity: 1,
      }),
    );
    this.glass.renderOrder = 2;
    this.glass.castShadow = true;
    this.glass.userData.container = containerIndex;

    // Edges of the glass; a region's open rim (its joint to a neighbour) shows as a seam.
    this.edges = new THREE.LineSegments(
      new THREE.EdgesGeometry(wallGeom, EDGE_ANGLE_DEG),
      new THREE.LineBasicMaterial({ color: movable ? 0x3d6f8f : 0x6b7c88, transparent: true, opacity: 0.85 }),
    );
    this.edges.renderOrder = 3;
    wallGeom.dispose();

    // The level as a clipping plane: in the container's frame as the frame gave it, and in the
    // world at the displayed pose.
    this.clipWorld = new THREE.Plane(new THREE.Vector3(0, -1, 0), 0);
    this.clipLocal = new THREE.Plane(new THREE.Vector3(0, -1, 0), 0);
    this.body = new THREE.Mesh(
      bodyGeom,
      new THREE.MeshPhysicalMaterial({
        color: WATER,
        roughness: 0.15,
        metalness: 0,
        clearcoat: 0.6,
        side: THREE.DoubleSide,
        clippingPlanes: [this.clipWorld],
        transparent: true,
        opacity: 0.88,
      }),
    );
    this.body.renderOrder = 1;
    this.body.visible = false;

    // A plane cuts a convex mesh in at most one polygon vertex per face.
    this.surface = makeSurfaceFan(Math.max(3, mesh.triangles.length));
    this.surfAttr = this.surface.geometry.getAttribute('position');
    this.normAttr = this.surface.geometry.getAttribute('normal');

    glassGeom.computeBoundingBox();
    /** The glass's bounding box in the container's frame. */
    this.box = glassGeom.boundingBox;
  }

  /** Its objects, in the order they are added to the container's group. */
  get objects() {
    return [this.glass, this.edges, this.body, this.surface];
  }

  /** What it draws now: body and surface shown. */
  get drawn() {
    return { body: this.body.visible, surface: this.surface.visible };
  }

  hideLiquid() {
    this.body.visible = false;
    this.surface.visible = false;
  }

  /**
   * A new frame's liquid: the body clipped at world height `level`, and the surface polygon
   * `polygon` (`vertexCount` world vertices, drawn when 3 or more) as a fan. `frameToLocal`
   * ({matrix, up}) maps the frame's world into the container's frame at the frame's pose.
   */
  showLiquid(level, polygon, vertexCount, frameToLocal) {
    this.body.visible = true;
    this.surface.visible = vertexCount >= 3;
    this.clipLocal.normal.set(0, -1, 0);
    this.clipLocal.constant = level;
    this.clipLocal.applyMatrix4(frameToLocal.matrix);
    const n = vertexCount;
    const up = frameToLocal.up;
    const arr = this.surfAttr.array;
    const nrm = this.normAttr.array;
    // Wind the fan counter-clockwise seen from above (its front face up): the sign of the
    // polygon's area about world up (Newell's formula, y component).
    let area = 0;
    for (let i = 0, j = n - 1; i < n; j = i++) area += (polygon[j * 3 + 2] + polygon[i * 3 + 2]) * (polygon[j * 3] - polygon[i * 3]);
    const reverse = area > 0;
    for (let i = 0; i < n; i++) {
      const k = i * 3;
      const sk = (reverse ? n - 1 - i : i) * 3;
      vertex.set(polygon[sk], polygon[sk + 1], polygon[sk + 2]).applyMatrix4(frameToLocal.matrix);
      arr[k] = vertex.x;
      arr[k + 1] = vertex.y;
      arr[k + 2] = vertex.z;
      nrm[k] = up.x;
      nrm[k + 1] = up.y;
      nrm[k + 2] = up.z;
    }
    this.surfAttr.needsUpdate = true;
    this.normAttr.needsUpdate = true;
    this.surface.geometry.setDrawRange(0, n >= 3 ? (n - 2) * 3 : 0);
  }

  /** Every display frame: the body's clip follows the container's displayed pose. */
  followPose(matrixWorld) {
    if (!this.body.visible) return;
    this.clipWorld.copy(this.clipLocal).applyMatrix4(matrixWorld);
    this.clipWorld.constant += CLIP_LIFT_M;
  }
}

/** A surface of up to `capacity` vertices as a fan (0, i, i + 1), empty until a frame fills it. */
function makeSurfaceFan(capacity) {
  const geometry = new THREE.BufferGeometry();
  const positions = new THREE.BufferAttribute(new Float32Array(capacity * 3), 3);
  positions.setUsage(THREE.DynamicDrawUsage);
  geometry.setAttribute('position', positions);
  const fan = capacity > 65535 ? new Uint32Array((capacity - 2) * 3) : new Uint16Array((capacity - 2) * 3);
  for (let i = 0; i < capacity - 2; i++) {
    fan[i * 3] = 0;
    fan[i * 3 + 1] = i + 1;
    fan[i * 3 + 2] = i + 2;
  }
  geometry.setIndex(new THREE.BufferAttribute(fan, 1));
  geometry.setDrawRange(0, 0);
  const normals = new THREE.BufferAttribute(new Float32Array(capacity * 3), 3);
  normals.setUsage(THREE.DynamicDrawUsage);
  geometry.setAttribute('normal', normals);
  const surface = new THREE.Mesh(
    geometry,
    new THREE.MeshPhysicalMaterial({
      color: WATER_SURFACE,
      roughness: 0.05,
      metalness: 0,
      clearcoat: 1,
      side: THREE.DoubleSide,
      transparent: true,
      opacity: 0.92,
      polygonOffset: true,
      polygonOffsetFactor: -1,
      polygonOffsetUnits: -1,
    }),
  );
  surface.frustumCulled = false;
  surface.renderOrder = 1;
  surface.visible = false;
  return surface;
}
