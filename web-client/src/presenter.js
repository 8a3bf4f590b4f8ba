// The projector's layout (`?presenter`, or the panel's Projector button): big readouts of each
// container's volume and the simulated time over the picture, no controls. The panel and the
// help line are hidden; the pointer still orbits. Escape or the corner button leaves it.

import { el, setText } from './dom.js';
import { formatMl } from './readouts.js';

export class Presenter {
  constructor(root) {
    this.root = root;
    this.rows = [];
    this.time = el('span', { class: 'num' }, '–');
    this.scene = el('span', { class: 'p-scene' });
    this.list = el('div', { class: 'p-list' });
    const leave = el('button', { type: 'button', class: 'p-leave', 'aria-label': 'leave the projector view', onclick: () => this.show(false) }, '×');
    root.replaceChildren(leave, el('div', { class: 'p-head' }, this.scene, el('span', { class: 'p-time' }, this.time, ' s')), this.list);
    window.addEventListener('keydown', (e) => {
      if (e.key === 'Escape' && this.shown) this.show(false);
    });
  }

  get shown() {
    return document.body.classList.contains('presenter');
  }

  show(on) {
    document.body.classList.toggle('presenter', on);
    this.root.hidden = !on;
  }

  onHello(state) {
    this.rows = state.containers.map((c) => {
      const vol = el('span', { class: 'p-vol num' }, '–');
      const fill = el('div', { class: 'fill' });
      const row = el('div', { class: 'p-row' }, el('span', { class: 'p-id' }, c.id), vol, el('div', { class: 'bar' }, fill));
      return { row, vol, fill, rec: c };
    });
    this.list.replaceChildren(...this.rows.map((r) => r.row));
  }

  refresh(state) {
    if (!this.shown) return;
    setText(this.scene, state.sceneName ? `scene: ${state.sceneName}` : '');
    setText(this.time, Number.isFinite(state.time) ? state.time.toFixed(1) : '–');
    for (const r of this.rows) {
      const c = r.rec;
      setText(r.vol, `${formatMl(c.volume_ml, c.capacity_ml)} / ${formatMl(c.capacity_ml, c.capacity_ml)} mL`);
      const frac = c.capacity_ml > 0 ? Math.min(1, Math.max(0, c.volume_ml / c.capacity_ml)) : 0;
      r.fill.style.width = `${(frac * 100).toFixed(1)}%`;
    }
  }
}
