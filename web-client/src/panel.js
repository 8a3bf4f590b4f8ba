// The panel (plain DOM): connection, role, the scene that runs, per container its volume with a
// live plot, the ledger and the server's rates behind a details toggle, for controllers the
// tap, simulation and scene controls, and the keys and gestures. On a narrow screen it is a
// sheet at the bottom that opens and closes (closed at first), so the picture keeps the screen.
// Refreshed a few times a second, not every display frame; a text node is written only when
// its text changes.

import { el, setText } from './dom.js';
import { GESTURE_HELP, KEY_HELP } from './keyboard.js';
import { formatMl, formatRate, serverRates } from './readouts.js';
import { FLAG_PAUSED, LEDGER_FIELDS, NO_HOLDER } from './state.js';
import { VolumePlot } from './volume-plot.js';

/** Windows this narrow or narrower get the panel as a bottom sheet (style.css agrees). */
const NARROW_MEDIA = '(max-width: 700px)';

const LEDGER_LABELS = {
  initial: 'initial',
  emitted: 'emitted',
  in_containers: 'in containers',
  in_flight: 'in flight',
  spilled: 'spilled',
  drift: 'drift',
};

const fmt = (x, d = 1) => (Number.isFinite(x) ? x.toFixed(d) : '–');

export class Panel {
  /**
   * `root`: the panel; `banner`: the disconnected / paused line; `help`: the wide screen's help
   * line; `share`, `presenter`, `notice`: the share dialog, projector layout and reset notice.
   */
  constructor(root, banner, help, { state, view, api, connection, interaction, share, presenter, notice }) {
    this.root = root;
    this.banner = banner;
    this.help = help;
    this.state = state;
    this.view = view;
    this.api = api;
    this.connection = connection;
    this.interaction = interaction;
    this.share = share;
    this.presenter = presenter;
    this.notice = notice;
    this.rows = [];
    this.ledgerCells = {};
    this.loadedScene = null;
    this.statusText = '';
    this.statusUntil = 0;
    this.narrow = window.matchMedia(NARROW_MEDIA);
    this.buildStatic();
    this.setOpen(!this.narrow.matches);
    this.narrow.addEventListener('change', () => this.setOpen(!this.narrow.matches));
    window.addEventListener('resize', () => this.resizePlots());
  }

  buildStatic() {
    this.root.replaceChildren();
    this.dot = el('span', { class: 'dot' });
    this.connText = el('span', { class: 'conn-text' }, 'connecting');
    this.roleBadge = el('span', { class: 'role', 'data-role': 'none' }, '—');
    this.toggle = el('button', { type: 'button', class: 'sheet-toggle', 'aria-controls': 'sheet-body', onclick: () => this.setOpen(!this.isOpen) }, 'Panel');
    const shareButton = el('button', { type: 'button', class: 'share-button', onclick: () => this.share.open() }, 'Share');
    const projector = el('button', { type: 'button', class: 'presenter-button', onclick: () => this.presenter.show(true) }, 'Projector');
    this.root.append(el('header', {}, el('h1', {}, 'Pourlab'), el('span', { class: 'grow' }), shareButton, this.toggle));
    this.body = el('div', { class: 'sheet-body', id: 'sheet-body' });
    this.root.append(this.body);
    const b = this.body;
    this.sceneText = el('span', { class: 'scene-name' }, '–');
    b.append(el('div', { class: 'conn' }, this.dot, this.connText, this.roleBadge), el('div', { class: 'scene-line' }, 'scene ', this.sceneText));
    this.containerBox = el('section', { class: 'containers' });
    b.append(el('h2', {}, 'Containers'), this.containerBox);

    const ledger = el('table', { class: 'ledger' });
    for (const f of LEDGER_FIELDS) {
      const v = el('td', { class: 'num' }, '–');
      this.ledgerCells[f] = v;
      ledger.append(el('tr', {}, el('td', {}, LEDGER_LABELS[f]), v, el('td', { class: 'unit' }, 'mL')));
    }
    this.rates = {
      sim: el('td', { class: 'num' }, '–'),
      speed: el('td', { class: 'num' }, '–'),
      stream: el('td', { class: 'num' }, '–'),
      fps: el('td', { class: 'num' }, '–'),
      particles: el('td', { class: 'num' }, '–'),
      time: el('td', { class: 'num' }, '–'),
    };
    const r = this.rates;
    const row = (label, cell, unit) => el('tr', {}, el('td', {}, label), cell, el('td', { class: 'unit' }, unit));
    this.details = el(
      'details',
      { class: 'details' },
      el('summary', {}, 'Ledger and rates'),
      el('h2', {}, 'Ledger'),
      ledger,
      el('h2', {}, 'Rates'),
      el(
        'table',
        { class: 'rates' },
        row('simulation', r.sim, 'steps/s'),
        row('speed', r.speed, '× real time'),
        row('stream', r.stream, 'frames/s'),
        row('display', r.fps, 'frames/s'),
        row('droplets', r.particles, 'in flight'),
        row('time', r.time, 's'),
      ),
    );
    b.append(this.details);

    this.controlsBox = el('section', { class: 'controls' });
    b.append(this.controlsBox);
    const keys = el('table', { class: 'keys' });
    for (const [k, what] of KEY_HELP) keys.append(el('tr', {}, el('td', {}, el('kbd', {}, k)), el('td', {}, what)));
    const gestures = el('table', { class: 'keys' });
    for (const [g, what] of GESTURE_HELP) gestures.append(el('tr', {}, el('td', {}, g), el('td', {}, what)));
    b.append(
      el('details', { class: 'details help-keys' }, el('summary', {}, 'Keys and gestures'), keys, gestures),
      el('div', { class: 'buttons' }, projector),
    );
    this.statusLine = el('div', { class: 'status', role: 'status' });
    b.append(this.statusLine);
  }

  get isOpen() {
    return !this.root.classList.contains('collapsed');
  }

  /** Opens or closes the sheet (on a wide screen: folds the panel to its header). */
  setOpen(open) {
    this.root.classList.toggle('collapsed', !open);
    this.toggle.setAttribute('aria-expanded', String(open));
    setText(this.toggle, open ? 'Hide' : 'Panel');
    this.resizePlots();
  }

  resizePlots() {
    if (!this.isOpen) return;
    for (const r of this.rows) r.plot.resize();
  }

  /** A new hello: rebuild the per-container rows and the controls. */
  onHello(hello) {
    const state = this.state;
    if (typeof state.sceneName === 'string' && state.sceneName) this.loadedScene = state.sceneName;
    for (const r of this.rows) r.plot.destroy();
    this.rows = state.containers.map((c) => {
      const vol = el('span', { class: 'num' }, '–');
      const fill = el('div', { class: 'fill' });
      const tag = el('span', { class: 'tag' }, c.movable ? 'movable' : 'fixed');
      // A concave container lists its regions, each with its volume; the mouth region says so.
      const regions = c.regions.map((reg, i) => {
        const rvol = el('span', { class: 'num' }, '–');
        const rtag = el('span', { class: 'tag' }, '');
        const line = el('div', { class: 'rline' }, el('span', { class: 'rid' }, reg.parent === null ? `region ${i} · mouth` : `region ${i}`), rtag, rvol);
        return { line, rvol, rtag, reg };
      });
      const plotBox = el('div', { class: 'plot', 'data-container': c.id });
      const row = el(
        'div',
        { class: 'crow' },
        el('div', { class: 'cline' }, el('span', { class: 'cid' }, c.id), tag, vol),
        el('div', { class: 'bar' }, fill),
        plotBox,
        ...regions.map((r) => r.line),
      );
      return { row, vol, fill, tag, rec: c, regions, plotBox };
    });
    this.containerBox.replaceChildren(...this.rows.map((r) => r.row));
    // Built once the rows are in the page, so that the charts know their width.
    for (const r of this.rows) r.plot = new VolumePlot(r.plotBox, r.rec.capacity_ml);
    this.buildControls(hello);
  }

  buildControls(hello) {
    const box = this.controlsBox;
    box.replaceChildren();
    const controller = this.state.role === 'controller';
    if (!controller) {
      box.append(el('p', { class: 'note' }, 'Observer: you can watch and orbit the camera. Open the control URL (with ?token=…) to pour.'));
      this.help.textContent = 'drag: orbit · right-drag: pan · wheel: zoom';
      return;
    }
    this.help.textContent = 'drag a glass to move it · wheel while holding: pour sideways · keys 1-9 grab, arrows move, Q/E pour, Esc releases (all in the panel)';
    if ((hello.sources || []).length) box.append(el('h2', {}, 'Taps'));
    this.tapInputs = [];
    (hello.sources || []).forEach((src, i) => {
      const on = el('input', { type: 'checkbox', 'aria-label': `${src.id} on` });
      on.checked = !!src.on;
      const rate = el('input', { type: 'range', min: '0', max: '200', step: '5', 'aria-label': `${src.id} rate` });
      rate.value = String(src.rate_ml_per_s ?? 60);
      const rateText = el('span', { class: 'num' }, `${fmt(Number(rate.value), 0)} mL/s`);
      const send = () => {
        const msg = { type: 'source', source: src.id, on: on.checked, rate_ml_per_s: Number(rate.value) };
        if (this.connection.send(msg)) this.view.setTapOn(i, on.checked);
        setText(rateText, `${fmt(Number(rate.value), 0)} mL/s`);
      };
      this.tapInputs.push({ id: src.id, index: i, on, rate, rateText });
      on.addEventListener('change', send);
      rate.addEventListener('input', () => setText(rateText, `${fmt(Number(rate.value), 0)} mL/s`));
      rate.addEventListener('change', send);
      box.append(el('div', { class: 'tap' }, el('label', {}, on, ` ${src.id}`), rate, rateText));
    });

    box.append(el('h2', {}, 'Simulation'));
    this.pauseButton = el('button', { onclick: () => this.simAction(this.state.flags & FLAG_PAUSED ? 'resume' : 'pause') }, 'Pause');
    box.append(el('div', { class: 'buttons' }, el('button', { onclick: () => this.simAction('reset') }, 'Reset'), this.pauseButton));
    this.sceneBox = el('div', { class: 'scene' });
    box.append(this.sceneBox);
    this.loadScenes();
  }

  /** Taps' on/rate are not in the frames: read them from /api/state now and then. */
  async syncTaps() {
    if (!this.tapInputs || !this.tapInputs.length || !this.state.connected) return;
    const res = await this.api.request('GET', '/api/state');
    if (!res.ok || !Array.isArray(res.data?.sources)) return;
    for (const t of this.tapInputs) {
      const s = res.data.sources.find((x) => x.id === t.id);
      if (!s) continue;
      if (document.activeElement !== t.on) t.on.checked = !!s.on;
      if (document.activeElement !== t.rate && Number.isFinite(s.rate_ml_per_s)) {
        t.rate.value = String(s.rate_ml_per_s);
        setText(t.rateText, `${fmt(s.rate_ml_per_s, 0)} mL/s`);
      }
      this.view.setTapOn(t.index, !!s.on);
    }
  }

  async simAction(what) {
    if (what === 'reset') this.notice.expect();
    const res = await this.api.post(`/api/sim/${what}`);
    this.status(res.ok ? `${what}: ok` : `${what}: ${res.error}`);
  }

  async loadScenes() {
    const list = await this.api.scenes();
    this.sceneBox.replaceChildren();
    if (!list || !list.length) return; // no list from the server: no choice offered
    const select = el('select', { 'aria-label': 'scene' });
    for (const s of list) select.append(el('option', { value: s.name, title: s.about || '' }, s.name));
    // The chooser shows the scene that runs (the hello's `scene_name`); one that is none of the
    // built-in ones (`custom`: a PUT of its own) shows as such, not as the first in the list.
    const running = this.loadedScene;
    if (list.some((s) => s.name === running)) {
      select.value = running;
    } else {
      select.prepend(el('option', { value: '', disabled: '' }, running && running !== 'custom' ? `${running} (not built in)` : 'a scene of its own'));
      select.value = '';
    }
    const go = el('button', {
      onclick: async () => {
        if (!select.value) return;
        this.notice.expect();
        const res = await this.api.putScene(select.value);
        if (res.ok) this.loadedScene = select.value;
        this.status(res.ok ? `scene: ${select.value}` : `scene: ${res.error}`);
      },
    }, 'Load');
    this.sceneBox.append(el('label', {}, 'scene '), select, go);
  }

  status(text, ms = 4000) {
    this.statusText = text;
    this.statusUntil = performance.now() + ms;
  }

  /** A few times a second. */
  refresh(now) {
    const state = this.state;
    const cs = state.connectionState;
    const connected = state.connected;
    let connText = connected ? 'connected' : cs === 'disconnected' ? 'disconnected — retrying' : cs;
    if (!connected && cs === 'disconnected') {
      const s = Math.max(0, (state.retryAt - now) / 1000);
      connText = `disconnected — retrying in ${s.toFixed(1)} s`;
    }
    setText(this.connText, connText);
    this.dot.dataset.state = connected ? 'on' : 'off';
    const role = connected || state.role !== 'none' ? state.role : 'none';
    setText(this.roleBadge, role === 'none' ? '—' : role);
    this.roleBadge.dataset.role = role;
    setText(this.sceneText, state.sceneName || this.loadedScene || '–');

    const paused = !!(state.flags & FLAG_PAUSED);
    if (!connected) {
      setText(this.banner, state.frames > 0 || state.helloCount > 0 ? `${connText} (showing the last state)` : connText);
      this.banner.classList.remove('hidden');
    } else if (paused) {
      setText(this.banner, 'paused');
      this.banner.classList.remove('hidden');
    } else {
      this.banner.classList.add('hidden');
    }

    const sampling = state.frames > 0;
    for (const r of this.rows) {
      const c = r.rec;
      setText(r.vol, `${formatMl(c.volume_ml, c.capacity_ml)} / ${formatMl(c.capacity_ml, c.capacity_ml)} mL`);
      const frac = c.capacity_ml > 0 ? Math.min(1, Math.max(0, c.volume_ml / c.capacity_ml)) : 0;
      r.fill.style.width = `${(frac * 100).toFixed(1)}%`;
      const held = c.holder !== NO_HOLDER;
      setText(r.tag, held ? (c.holder === state.slot ? 'held by you' : 'held') : c.movable ? 'movable' : 'fixed');
      if (sampling) r.plot.sample(state.time, c.volume_ml);
      for (const line of r.regions) {
        const reg = line.reg;
        setText(line.rvol, `${formatMl(reg.volume_ml, c.capacity_ml)} / ${formatMl(reg.capacity_ml, c.capacity_ml)} mL`);
        // Which surface it shows (3.8-3.13): its own, one joined with a neighbour, or none.
        const joined = reg.hasSurface && c.regions.some((o) => o !== reg && o.hasSurface && o.surfaceGroup === reg.surfaceGroup);
        setText(line.rtag, !reg.hasSurface ? (reg.volume_ml > 1e-6 ? 'covered' : '') : joined ? 'joined' : 'surface');
      }
    }
    if (this.details.open) this.refreshDetails(paused);
    if (this.pauseButton) setText(this.pauseButton, paused ? 'Resume' : 'Pause');
    const err = state.lastError;
    setText(this.statusLine, now < this.statusUntil ? this.statusText : err);
  }

  /** The ledger and the rates, while the details are open. Rates are the server's own. */
  refreshDetails(paused) {
    const state = this.state;
    for (let i = 0; i < LEDGER_FIELDS.length; i++) setText(this.ledgerCells[LEDGER_FIELDS[i]], fmt(state.ledger[i], i === 5 ? 3 : 1));
    const r = this.rates;
    const rates = serverRates(state);
    const steps = paused ? 0 : rates.stepsPerSecond;
    const dt = Number(state.hello?.dt);
    setText(r.sim, formatRate(steps));
    setText(r.speed, formatRate(steps !== null && dt > 0 ? steps * dt : null, 2));
    setText(r.stream, formatRate(rates.framesPerSecond));
    setText(r.fps, fmt(this.view.fps, 0));
    setText(r.particles, String(this.view.particlesDrawn));
    setText(r.time, fmt(state.time, 2));
  }

  /** What the tests read through window.pourlab: the plots and the panel's state. */
  readouts() {
    return {
      sheetOpen: this.isOpen,
      scene: this.sceneText.textContent,
      rates: { simulation: this.rates.sim.textContent, speed: this.rates.speed.textContent, stream: this.rates.stream.textContent },
      plots: this.rows.map((r) => ({ id: r.rec.id, points: r.plot.points, last_ml: r.plot.last })),
      notice: this.notice.message,
    };
  }
}
