// The keyboard does everything the mouse does (the list is shown in the page, KEY_HELP):
// 1-9 grab the n-th movable container, the arrows move it (Shift: up and down), Q and E tilt
// it so that it pours sideways across the view, W and S towards or away from the viewer,
// Escape releases. Keys typed into a form field or a dialog are theirs, not the world's.

import { TILT } from './interaction.js';

/** Metres per arrow press (key repeat makes a steady motion). */
const STEP_M = 0.01;
/** Degrees per tilt key press. */
const TILT_DEG = 5;

/** [keys, what they do], for the page's own list. */
export const KEY_HELP = [
  ['1 – 9', 'grab the 1st – 9th movable container'],
  ['← →', 'move it left, right'],
  ['↑ ↓', 'move it away, nearer'],
  ['Shift + ↑ ↓', 'move it up, down'],
  ['Q  E', 'tilt it to pour left, right'],
  ['W  S', 'tilt it away from you, towards you'],
  ['Esc', 'release it'],
];

/** [gesture, what it does]. */
export const GESTURE_HELP = [
  ['drag a glass', 'grab and move it (mouse: Shift for the horizontal plane)'],
  ['wheel while holding', 'tilt to pour sideways (Shift: towards you)'],
  ['right-drag a glass', 'tilt it both ways'],
  ['second finger while holding', 'twist to pour sideways, drag up or down to tilt towards you'],
  ['drag elsewhere', 'orbit (right-drag or two fingers: pan)'],
  ['wheel or pinch', 'zoom'],
];

const MOVES = {
  ArrowLeft: [-1, 0, 0],
  ArrowRight: [1, 0, 0],
  ArrowUp: [0, 0, 1],
  ArrowDown: [0, 0, -1],
};
const SHIFT_MOVES = { ArrowUp: [0, 1, 0], ArrowDown: [0, -1, 0] };
const TILTS = {
  q: [-TILT_DEG, TILT.pour],
  e: [TILT_DEG, TILT.pour],
  w: [-TILT_DEG, TILT.toward],
  s: [TILT_DEG, TILT.toward],
};

function typingInto(target) {
  if (!(target instanceof Element)) return false;
  return target.matches('input, select, textarea, [contenteditable]') || !!target.closest('dialog');
}

/** Listens on the window for the keys above and drives `interaction`. */
export function bindKeys(interaction) {
  window.addEventListener('keydown', (e) => {
    if (e.ctrlKey || e.metaKey || e.altKey || typingInto(e.target)) return;
    if (/^[1-9]$/.test(e.key)) {
      if (interaction.grabNth(Number(e.key))) e.preventDefault();
      return;
    }
    const h = interaction.hold;
    if (!h) return;
    if (e.key === 'Escape') {
      interaction.finish(true);
      e.preventDefault();
      return;
    }
    const move = (e.shiftKey && SHIFT_MOVES[e.key]) || MOVES[e.key];
    if (move) {
      interaction.nudge(move[0] * STEP_M, move[1] * STEP_M, move[2] * STEP_M);
      e.preventDefault();
      return;
    }
    const tilt = TILTS[e.key.toLowerCase()];
    if (tilt) {
      interaction.tilt(tilt[0], tilt[1]);
      e.preventDefault();
    }
  });
}
