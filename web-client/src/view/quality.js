// Picture quality: the levels a page can draw at and what each draws, which one a page starts
// at, when a guessed level steps down, and, at low quality, the resolution traded for frame
// rate. Owns the display-rate measure (frames a second over ~1 s windows). It changes only the
// renderer's pixel ratio; the stage, the materials and the views read a level's settings
// (`QUALITY_LEVELS`) and draw accordingly, and the view rebuilds when the level steps down.

/** A pixel ratio step when trading resolution for frame rate. */
const PIXEL_RATIO_STEP = 0.125;
const MIN_PIXEL_RATIO = 0.5;
const MAX_LOW_PIXEL_RATIO = 1;
/** Below this display rate a low-quality page lowers its resolution; above the next, raises it. */
const SLOW_FPS = 20;
const FAST_FPS = 45;
/** A guessed level drawing under this many frames a second for STEP_DOWN_WINDOWS windows in a row steps down. */
export const STEP_DOWN_FPS = 24;
export const STEP_DOWN_WINDOWS = 3;
/** The level below each (a guessed level steps down to it when too slow). */
const LOWER = { high: 'medium', medium: 'low' };

/** What a display frame's tick asks of the view. */
export const TICK_NONE = 0;
/** The pixel ratio changed: resize the stage. */
export const TICK_RESIZE = 1;
/** The level stepped down (`tuner.quality`): rebuild the picture at it. */
export const TICK_LOWER = 2;

/**
 * What each level draws. `transmission`: glass and liquid refract and absorb what is behind
 * them (MeshPhysicalMaterial transmission, an extra render pass); without it they are blended.
 * `shadowMaps`: the key light's shadow map (containers and taps); without it soft blobs under
 * the containers. Every level draws the droplets' shadows on the floor (projected, no map), the
 * landing marker, puddles and graduations: they are the depth cues and cost little.
 * `physical`: the physical (clearcoat, ior) shading of glass and liquid, else standard.
 * `maxPixelRatio`: the highest pixel ratio; `adaptive`: lower it while frames are slow.
 */
export const QUALITY_LEVELS = {
  high: { transmission: true, shadowMaps: true, antialias: true, fog: true, physical: true, maxPixelRatio: 2, adaptive: false },
  medium: { transmission: false, shadowMaps: false, antialias: true, fog: true, physical: true, maxPixelRatio: 1.5, adaptive: false },
  low: { transmission: false, shadowMaps: false, antialias: false, fog: false, physical: false, maxPixelRatio: 1, adaptive: true },
};

/**
 * {quality, forced}: 'high', 'medium' or 'low'. Software renderers (SwiftShader in headless
 * Chromium, llvmpipe) get 'low'; other GPUs 'high', which steps down while too slow.
 * `?quality=high|medium|low` forces a level (it never steps down); an unknown value is ignored.
 */
export function chooseQuality(search) {
  const asked = new URLSearchParams(search).get('quality');
  if (asked && Object.hasOwn(QUALITY_LEVELS, asked)) return { quality: asked, forced: true };
  return { quality: isSoftwareRenderer() ? 'low' : 'high', forced: false };
}

/** The settings of level `quality` (see QUALITY_LEVELS). */
export function qualitySettings(quality) {
  return QUALITY_LEVELS[quality] ?? QUALITY_LEVELS.low;
}

function isSoftwareRenderer() {
  try {
    const gl = document.createElement('canvas').getContext('webgl2');
    if (!gl) return true;
    const ext = gl.getExtension('WEBGL_debug_renderer_info');
    const name = ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
    gl.getExtension('WEBGL_lose_context')?.loseContext();
    return /swiftshader|llvmpipe|software/i.test(String(name));
  } catch {
    return true;
  }
}

export class QualityTuner {
  /** `forced`: the level was asked for (`?quality=`), so it never steps down. */
  constructor({ quality, forced, renderer }) {
    this.quality = quality;
    this.forced = forced;
    this.settings = qualitySettings(quality);
    this.renderer = renderer;
    /** Display frames a second, measured over the last full window (0 until then). */
    this.fps = 0;
    this.windowFrames = 0;
    this.windowStart = 0;
    this.slowWindows = 0;
  }

  /** Counts a display frame; returns what the view must do (TICK_NONE, TICK_RESIZE, TICK_LOWER). */
  tick(now) {
    if (this.windowStart === 0) this.windowStart = now;
    this.windowFrames++;
    const elapsed = now - this.windowStart;
    if (elapsed < 1000) return TICK_NONE;
    this.fps = (this.windowFrames * 1000) / elapsed;
    this.windowFrames = 0;
    this.windowStart = now;
    if (this.stepDown()) return TICK_LOWER;
    return this.adaptResolution() ? TICK_RESIZE : TICK_NONE;
  }

  /** A guessed level too slow for STEP_DOWN_WINDOWS windows in a row goes to the next lower one. */
  stepDown() {
    this.slowWindows = this.fps < STEP_DOWN_FPS ? this.slowWindows + 1 : 0;
    const lower = LOWER[this.quality];
    if (this.forced || !lower || this.slowWindows < STEP_DOWN_WINDOWS) return false;
    this.quality = lower;
    this.settings = qualitySettings(lower);
    this.slowWindows = 0;
    return true;
  }

  /** Adaptive levels trade resolution for frame rate (between 0.5 and their highest ratio). */
  adaptResolution() {
    if (!this.settings.adaptive) return false;
    const ratio = this.renderer.getPixelRatio();
    const top = Math.min(MAX_LOW_PIXEL_RATIO, this.settings.maxPixelRatio);
    let next = ratio;
    if (this.fps < SLOW_FPS && ratio > MIN_PIXEL_RATIO) next = Math.max(MIN_PIXEL_RATIO, ratio - PIXEL_RATIO_STEP);
    else if (this.fps > FAST_FPS && ratio < top) next = Math.min(top, ratio + PIXEL_RATIO_STEP);
    if (next === ratio) return false;
    this.renderer.setPixelRatio(next);
    return true;
  }
}
