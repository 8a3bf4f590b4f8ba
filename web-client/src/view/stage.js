// The stage everything stands on: renderer, scene (background, fog, environment), lights,
// ground, camera and its orbit controls, sizing to the canvas, and framing a scene's contents.
// It knows nothing of containers, taps or droplets: the view adds their objects to `scene`.

import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { RoomEnvironment } from 'three/examples/jsm/environments/RoomEnvironment.js';

const SKY = 0xe4ebf2;
/** The key light's offset from what it lights (m): shadows fall back and to the left. */
const SUN_OFFSET = new THREE.Vector3(1.2, 2.4, 1.6);
/** The direction the camera looks from, towards the contents it frames. */
const FIT_DIRECTION = new THREE.Vector3(0.3, 0.34, 1).normalize();
/** Side of the square floor (m). */
const GROUND_SIZE = 8;
/** Windows narrower than this (CSS px) put the panel over the picture, not beside it. */
const SIDE_PANEL_MIN_WIDTH = 700;

export class Stage {
  /**
   * `settings`: the quality level's (quality.js). `panel`: the element whose width the picture
   * leaves free on the left (wide windows).
   */
  constructor({ canvas, settings, panel }) {
    this.canvas = canvas;
    this.panel = panel;
    const renderer = new THREE.WebGLRenderer({ canvas, antialias: settings.antialias, powerPreference: 'high-performance' });
    renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, settings.maxPixelRatio));
    renderer.localClippingEnabled = true;
    renderer.outputColorSpace = THREE.SRGBColorSpace;
    renderer.toneMapping = THREE.ACESFilmicToneMapping;
    renderer.toneMappingExposure = 1.05;
    renderer.shadowMap.enabled = settings.shadowMaps;
    renderer.shadowMap.type = THREE.PCFShadowMap;
    this.renderer = renderer;

    const scene = new THREE.Scene();
    scene.background = new THREE.Color(SKY);
    this.fog = new THREE.Fog(SKY, 4, 12);
    scene.fog = settings.fog ? this.fog : null;
    this.scene = scene;
    // A soft studio environment for reflections on glass, chrome and water.
    const pmrem = new THREE.PMREMGenerator(renderer);
    scene.environment = pmrem.fromScene(new RoomEnvironment(), 0.04).texture;
    scene.environmentIntensity = 0.35;
    pmrem.dispose();

    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 50);
    this.camera.position.set(0.6, 0.55, 1.1);

    this.sun = this.addLights();
    this.ground = makeGround(settings);
    scene.add(this.ground.group);

    /** Created by `createControls`, after the page's own pointer listeners (interaction.js). */
    this.controls = null;
    /** Pixels that one metre covers at one metre's distance (droplet sizes); set by `resize`. */
    this.pointScale = 500;
    /** The drawing buffer's size in pixels; set by `resize`. */
    this.drawingBufferSize = new THREE.Vector2(1, 1);
  }

  createControls() {
    const controls = new OrbitControls(this.camera, this.canvas);
    controls.enableDamping = true;
    controls.dampingFactor = 0.12;
    controls.maxPolarAngle = Math.PI * 0.495;
    controls.minDistance = 0.1;
    controls.maxDistance = 8;
    controls.target.set(0, 0.15, 0);
    this.controls = controls;
  }

  /** Adds the lights; returns the key light, whose shadow camera `fit` sizes. */
  addLights() {
    const hemi = new THREE.HemisphereLight(0xf2f6ff, 0x8a7f70, 0.9);
    this.scene.add(hemi);
    const sun = new THREE.DirectionalLight(0xffffff, 1.9);
    sun.position.copy(SUN_OFFSET);
    sun.castShadow = true;
    sun.shadow.mapSize.set(1024, 1024);
    sun.shadow.bias = -0.0005;
    const cam = sun.shadow.camera;
    cam.left = -1;
    cam.right = 1;
    cam.top = 1;
    cam.bottom = -1;
    cam.near = 0.5;
    cam.far = 6;
    this.scene.add(sun);
    this.scene.add(sun.target);
    const fill = new THREE.DirectionalLight(0xcfe3ff, 0.6);
    fill.position.set(-1.5, 1.0, -0.8);
    this.scene.add(fill);
    return sun;
  }

  /** Towards the key light from what it lights (shadows fall the other way). */
  get lightDirection() {
    return SUN_OFFSET;
  }

  get groundY() {
    return this.ground.group.position.y;
  }

  set groundY(y) {
    this.ground.group.position.y = y;
  }

  /**
   * A lower quality level after the start (quality.js steps a guessed level down): shadow
   * maps, fog, the floor's shading and the highest pixel ratio follow it; MSAA stays as the
   * WebGL context was made.
   */
  applySettings(settings) {
    this.renderer.shadowMap.enabled = settings.shadowMaps;
    this.scene.fog = settings.fog ? this.fog : null;
    const plane = this.ground.plane;
    plane.material.dispose();
    plane.material = groundMaterial(settings, this.ground.texture);
    if (this.renderer.getPixelRatio() > settings.maxPixelRatio) this.renderer.setPixelRatio(settings.maxPixelRatio);
  }

  /** Fits the drawing buffer and the camera to the canvas, centred right of a side panel. */
  resize() {
    const w = this.canvas.clientWidth || window.innerWidth;
    const h = this.canvas.clientHeight || window.innerHeight;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    // Centre the view in the part of the window the panel leaves free.
    const free = this.panel && w > SIDE_PANEL_MIN_WIDTH ? this.panel.offsetWidth + 12 : 0;
    this.camera.setViewOffset(w, h, -free / 2, 0, w, h);
    this.camera.updateProjectionMatrix();
    this.renderer.getDrawingBufferSize(this.drawingBufferSize);
    const px = h * this.renderer.getPixelRatio();
    this.pointScale = px / (2 * Math.tan((this.camera.fov * Math.PI) / 360));
  }

  /** Frames `box` (world space, not empty): camera, orbit target, fog and the key light's shadow. */
  fit(box) {
    const center = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3());
    const radius = Math.max(0.15, 0.5 * size.length());
    // Look a little below the middle (the containers matter more than the tap's column), then
    // pull back until every corner of the contents projects inside the frame with a margin.
    const target = center.clone();
    target.y = box.min.y + 0.42 * size.y;
    const cam = this.camera;
    const corner = new THREE.Vector3();
    let dist = radius * 0.5;
    for (let iter = 0; iter < 60; iter++) {
      cam.position.copy(target).addScaledVector(FIT_DIRECTION, dist);
      cam.lookAt(target);
      cam.updateMatrixWorld(true);
      let worst = 0;
      for (let i = 0; i < 8; i++) {
        corner.set(i & 1 ? box.max.x : box.min.x, i & 2 ? box.max.y : box.min.y, i & 4 ? box.max.z : box.min.z);
        corner.project(cam);
        worst = Math.max(worst, Math.abs(corner.x), Math.abs(corner.y));
      }
      if (worst < 0.9) break;
      dist *= 1.06;
    }
    cam.near = Math.max(0.005, dist / 100);
    cam.far = dist * 30;
    cam.updateProjectionMatrix();
    if (this.controls) {
      this.controls.target.copy(target);
      this.controls.update();
    } else {
      cam.lookAt(target);
    }
    this.fog.near = dist * 3;
    this.fog.far = dist * 12;
    const s = Math.max(0.6, radius * 2.5);
    const shadowCam = this.sun.shadow.camera;
    shadowCam.left = -s;
    shadowCam.right = s;
    shadowCam.top = s;
    shadowCam.bottom = -s;
    shadowCam.updateProjectionMatrix();
    this.sun.target.position.copy(center);
    this.sun.position.copy(center).add(SUN_OFFSET);
  }

  /** Moves the camera by the orbit controls' damped motion; first thing in a display frame. */
  updateControls() {
    if (this.controls) this.controls.update();
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }
}

/** A floor of 40 cm tiles with lines every 10 cm: {group, plane, texture}. */
function makeGround(settings) {
  const group = new THREE.Group();
  const c = document.createElement('canvas');
  c.width = c.height = 256;
  const g = c.getContext('2d');
  g.fillStyle = '#c9c1b3';
  g.fillRect(0, 0, 256, 256);
  g.strokeStyle = 'rgba(90,80,60,0.22)';
  g.lineWidth = 2;
  g.strokeRect(0, 0, 256, 256);
  g.strokeStyle = 'rgba(90,80,60,0.10)';
  g.lineWidth = 1;
  for (let i = 1; i < 4; i++) {
    g.beginPath();
    g.moveTo(i * 64, 0);
    g.lineTo(i * 64, 256);
    g.moveTo(0, i * 64);
    g.lineTo(256, i * 64);
    g.stroke();
  }
  const tex = new THREE.CanvasTexture(c);
  tex.colorSpace = THREE.SRGBColorSpace;
  tex.wrapS = tex.wrapT = THREE.RepeatWrapping;
  tex.repeat.set(GROUND_SIZE / 0.4, GROUND_SIZE / 0.4); // one tile = 40 cm, lines every 10 cm
  tex.anisotropy = 4;
  const plane = new THREE.Mesh(new THREE.PlaneGeometry(GROUND_SIZE, GROUND_SIZE), groundMaterial(settings, tex));
  plane.rotation.x = -Math.PI / 2;
  plane.receiveShadow = true;
  group.add(plane);
  return { group, plane, texture: tex };
}

/**
 * The floor fills most of the screen: on a software renderer its shading is most of the
 * frame's cost, so the low level gives it the cheap Lambert model.
 */
function groundMaterial(settings, map) {
  return settings.physical
    ? new THREE.MeshStandardMaterial({ map, roughness: 0.92, metalness: 0 })
    : new THREE.MeshLambertMaterial({ map });
}
