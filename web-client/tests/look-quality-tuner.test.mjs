// The quality tuner (src/view/quality.js), without a browser: a guessed level steps down one
// level at a time while it draws too slowly, a forced level never does, and the low level trades
// resolution for frame rate.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { QUALITY_LEVELS, QualityTuner, STEP_DOWN_FPS, STEP_DOWN_WINDOWS, TICK_LOWER, TICK_NONE, TICK_RESIZE } from '../src/view/quality.js';

/** A renderer as far as the tuner sees one: a pixel ratio. */
const renderer = (ratio) => ({ ratio, getPixelRatio() { return this.ratio; }, setPixelRatio(r) { this.ratio = r; } });

/** Ticks `tuner` at `fps` for `seconds`, from `start` (ms); returns the ticks' answers and the end. */
function run(tuner, fps, seconds, start = 1) {
  const answers = [];
  let now = start;
  for (let i = 0; i < fps * seconds; i++, now += 1000 / fps) answers.push(tuner.tick(now));
  return { answers: answers.filter((a) => a !== TICK_NONE), end: now };
}

test('a guessed high level steps down to medium, then to low, while too slow', () => {
  const tuner = new QualityTuner({ quality: 'high', forced: false, renderer: renderer(2) });
  const slow = STEP_DOWN_FPS / 2;
  const first = run(tuner, slow, STEP_DOWN_WINDOWS + 1.5);
  assert.deepEqual(first.answers, [TICK_LOWER]);
  assert.equal(tuner.quality, 'medium');
  assert.deepEqual(tuner.settings, QUALITY_LEVELS.medium);
  run(tuner, slow, STEP_DOWN_WINDOWS + 1.5, first.end);
  assert.equal(tuner.quality, 'low');
});

test('a fast enough level stays, and one fast window in a run of slow ones starts the count again', () => {
  const tuner = new QualityTuner({ quality: 'high', forced: false, renderer: renderer(2) });
  let end = run(tuner, STEP_DOWN_FPS + 30, 10).end;
  assert.equal(tuner.quality, 'high');
  end = run(tuner, STEP_DOWN_FPS / 2, STEP_DOWN_WINDOWS - 0.5, end).end;
  end = run(tuner, STEP_DOWN_FPS + 30, 1.2, end).end;
  run(tuner, STEP_DOWN_FPS / 2, STEP_DOWN_WINDOWS - 0.5, end);
  assert.equal(tuner.quality, 'high');
});

test('a forced level never steps down', () => {
  const tuner = new QualityTuner({ quality: 'high', forced: true, renderer: renderer(2) });
  assert.deepEqual(run(tuner, 2, 20).answers, []);
  assert.equal(tuner.quality, 'high');
});

test('the low level lowers its resolution while slow and raises it again when fast', () => {
  const r = renderer(1);
  const tuner = new QualityTuner({ quality: 'low', forced: false, renderer: r });
  const slow = run(tuner, 10, 6);
  assert.ok(slow.answers.length > 0 && slow.answers.every((a) => a === TICK_RESIZE), JSON.stringify(slow.answers));
  assert.equal(r.ratio, 0.5);
  run(tuner, 60, 6, slow.end);
  assert.equal(r.ratio, 1);
  assert.equal(tuner.quality, 'low');
});
