// Says so when the world this page shows was started afresh by something it did not do: the
// server restarted (a new boot id in the hello, docs/wire.md), or another controller loaded a
// scene or reset the world (a new hello on the same connection that gives `scene` or `reset` as
// its reason while this page asked for neither; a hello after a reconnect to the same server
// tells where its world came from, not that it just changed, so it says nothing). The page's
// own Reset and Load arm `expect` for a few seconds, so they pass silently.

import { setText } from './dom.js';

/** How long the page's own request may take to come back as a hello. */
const EXPECT_MS = 10000;
/** How long a notice stays up unless dismissed. */
const SHOW_MS = 20000;

export class ResetNotice {
  /** `root`: the notice's element, with a text span and a dismiss button. */
  constructor(root) {
    this.root = root;
    this.text = root.querySelector('.notice-text');
    root.querySelector('button').addEventListener('click', () => this.hide());
    this.bootId = null;
    this.hellos = 0;
    /** `state.attempts` (connections opened) at the last hello. */
    this.attempts = 0;
    this.expectUntil = 0;
    this.timer = 0;
  }

  /** The page itself is about to reset the world or load a scene. */
  expect() {
    this.expectUntil = performance.now() + EXPECT_MS;
  }

  /** Each hello: compares it with the last one this page saw. */
  onHello(state) {
    const first = this.hellos++ === 0;
    const reconnected = state.attempts !== this.attempts;
    this.attempts = state.attempts;
    const boot = typeof state.bootId === 'string' && state.bootId ? state.bootId : null;
    const restarted = !!(boot && this.bootId && boot !== this.bootId);
    if (boot) this.bootId = boot;
    if (first) return;
    if (restarted) {
      this.show('The server restarted: the world started again from its scene.');
      return;
    }
    if (reconnected) return;
    const own = performance.now() < this.expectUntil;
    if (own) {
      this.expectUntil = 0;
      return;
    }
    const scene = state.sceneName ? ` "${state.sceneName}"` : '';
    if (state.resetReason === 'scene') this.show(`Someone else loaded the scene${scene}.`);
    else if (state.resetReason === 'reset') this.show('Someone else reset the world.');
  }

  show(text) {
    setText(this.text, text);
    this.root.hidden = false;
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this.hide(), SHOW_MS);
  }

  hide() {
    this.root.hidden = true;
  }

  get message() {
    return this.root.hidden ? null : this.text.textContent;
  }
}
