// The droplets: one point cloud over a preallocated buffer for every particle the store can
// hold, each placed on its parabola at the displayed simulated time. Reads the particle store,
// gravity and ground height from the state; owns only its buffer and its upload range.
// The buffer follows the store's capacity (it grows with it); otherwise `draw` allocates
// nothing.

import * as THREE from 'three';
import { WATER } from './palette.js';

/** Drawn droplet diameter limits (m): too small to see, too large to read as a stream. */
const MIN_DROPLET_M = 0.003;
const MAX_DROPLET_M = 0.02;

export class ParticleView {
  constructor() {
    const geometry = new THREE.BufferGeometry();
    geometry.setDrawRange(0, 0);
    geometry.boundingSphere = new THREE.Sphere(new THREE.Vector3(), 1e6); // never culled
    this.geometry = geometry;
    this.allocate(16_384);
    this.uploadRange = { start: 0, count: 0 };
    const material = new THREE.ShaderMaterial({
      uniforms: {
        uSize: { value: 0.006 },
        uScale: { value: 500 },
        uColor: { value: WATER.clone() },
      },
      vertexShader: /* glsl */ `
        uniform float uSize;
        uniform float uScale;
        void main() {
          vec4 mv = modelViewMatrix * vec4(position, 1.0);
          gl_Position = projectionMatrix * mv;
          gl_PointSize = max(2.0, uSize * uScale / -mv.z);
        }`,
      fragmentShader: /* glsl */ `
        uniform vec3 uColor;
        void main() {
          vec2 c = gl_PointCoord * 2.0 - 1.0;
          c.y = -c.y;
          float r2 = dot(c, c);
          if (r2 > 1.0) discard;
          vec3 n = vec3(c, sqrt(1.0 - r2));
          vec3 l = normalize(vec3(0.35, 0.75, 0.55));
          float diffuse = max(dot(n, l), 0.0);
          float spec = pow(max(dot(reflect(-l, n), vec3(0.0, 0.0, 1.0)), 0.0), 20.0);
          gl_FragColor = vec4(uColor * (0.45 + 0.7 * diffuse) + vec3(0.7) * spec, 1.0);
          #include <colorspace_fragment>
        }`,
    });
    this.uniforms = material.uniforms;
    this.points = new THREE.Points(geometry, material);
    this.points.frustumCulled = false;
    /** Droplets drawn by the last display frame. */
    this.drawn = 0;
  }

  /** A position buffer for `capacity` droplets (three.js buffers cannot grow in place). */
  allocate(capacity) {
    this.positions = new Float32Array(capacity * 3);
    const attr = new THREE.BufferAttribute(this.positions, 3);
    attr.setUsage(THREE.DynamicDrawUsage);
    this.geometry.setAttribute('position', attr);
    this.attr = attr;
  }

  /** The drawn droplet size from the scene's particles per mL: a sphere of a droplet's volume. */
  setDropletSize(particlesPerMl) {
    const dropletM3 = 1e-6 / Math.max(particlesPerMl, 1e-3);
    const diameter = Math.cbrt((6 * dropletM3) / Math.PI);
    this.uniforms.uSize.value = Math.min(Math.max(diameter, MIN_DROPLET_M), MAX_DROPLET_M);
  }

  /** Pixels that one metre covers at one metre's distance (the stage's `pointScale`). */
  setPointScale(pixels) {
    this.uniforms.uScale.value = pixels;
  }

  hide() {
    this.points.geometry.setDrawRange(0, 0);
    this.drawn = 0;
  }

  /** Places every particle of `state.particles` above the ground at simulated time `t`. */
  draw(state, t) {
    const store = state.particles;
    if (store.capacity * 3 > this.positions.length) {
      // The old buffer goes with its attribute: the geometry uploads the new one.
      this.geometry.dispose();
      this.allocate(store.capacity);
    }
    const gx = state.gravity[0] * 0.5;
    const gy = state.gravity[1] * 0.5;
    const gz = state.gravity[2] * 0.5;
    const groundY = state.groundY;
    const out = this.positions;
    const p0 = store.p0;
    const v0 = store.v0;
    const t0 = store.t0;
    const n = store.count;
    let drawn = 0;
    for (let i = 0; i < n; i++) {
      let age = t - t0[i];
      if (age < 0) age = 0;
      const k = i * 3;
      const y = p0[k + 1] + v0[k + 1] * age + gy * age * age;
      if (y < groundY) continue;
      const d = drawn * 3;
      out[d] = p0[k] + v0[k] * age + gx * age * age;
      out[d + 1] = y;
      out[d + 2] = p0[k + 2] + v0[k + 2] * age + gz * age * age;
      drawn++;
    }
    this.drawn = drawn;
    // Upload only the drawn part, through one reused range object (three.js empties the list
    // after each upload; pushing the same object back allocates nothing).
    const attr = this.attr;
    this.uploadRange.count = drawn * 3;
    attr.updateRanges.length = 0;
    attr.updateRanges.push(this.uploadRange);
    attr.needsUpdate = true;
    this.points.geometry.setDrawRange(0, drawn);
  }
}
