// The WebSocket to /ws: decodes what arrives into the shared state, reconnects with
// exponential back-off, and sends the controller's JSON messages. A server that speaks another
// protocol makes the page reload once (to fetch the viewer that server serves).

import { applyFrame, applyHello, applyWelcome, PROTOCOL } from './state.js';

/** The protocol the page last reloaded for (sessionStorage): it reloads once per protocol. */
export const RELOADED_FOR = 'pourlab.reloadedForProtocol';

const BACKOFF_MIN_MS = 250;
const BACKOFF_MAX_MS = 5000;

export class Connection {
  constructor(state, { token, onHello, onMessage }) {
    this.state = state;
    this.token = token;
    this.onHello = onHello;
    this.onMessage = onMessage;
    this.ws = null;
    this.delay = BACKOFF_MIN_MS;
    this.timer = 0;
    this.sent = 0;
  }

  url() {
    const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
    const q = this.token ? `?token=${encodeURIComponent(this.token)}` : '';
    return `${proto}//${location.host}/ws${q}`;
  }

  open() {
    const state = this.state;
    state.connectionState = state.attempts === 0 ? 'connecting' : 'reconnecting';
    state.attempts++;
    let ws;
    try {
      ws = new WebSocket(this.url());
    } catch (err) {
      state.lastError = String(err);
      this.scheduleRetry();
      return;
    }
    ws.binaryType = 'arraybuffer';
    this.ws = ws;
    ws.onopen = () => {
      state.connectionState = 'open';
    };
    ws.onmessage = (ev) => {
      if (typeof ev.data === 'string') {
        this.handleText(ev.data);
      } else {
        applyFrame(state, ev.data, performance.now());
      }
    };
    ws.onclose = (ev) => {
      if (this.ws !== ws) return;
      this.ws = null;
      state.connected = false;
      if (ev.code === 1008 || ev.code === 1009) {
        state.lastError = `closed by server (${ev.code}${ev.reason ? ': ' + ev.reason : ''})`;
      }
      this.scheduleRetry();
    };
    ws.onerror = () => {
      // onclose follows and schedules the retry.
    };
  }

  handleText(text) {
    let msg;
    try {
      msg = JSON.parse(text);
    } catch {
      return;
    }
    if ((msg.type === 'welcome' || msg.type === 'hello') && !this.speaks(msg.protocol)) return;
    if (msg.type === 'welcome') {
      applyWelcome(this.state, msg);
    } else if (msg.type === 'hello') {
      sessionStorage.removeItem(RELOADED_FOR);
      applyHello(this.state, msg);
      this.state.connected = true;
      this.state.connectionState = 'connected';
      this.delay = BACKOFF_MIN_MS;
      this.onHello(msg);
    } else {
      this.onMessage(msg);
    }
  }

  /**
   * Whether this viewer speaks `protocol`. If not, the page reloads, once for that protocol:
   * the server serves the viewer that speaks it. After that it only says so.
   */
  speaks(protocol) {
    if (protocol === PROTOCOL) return true;
    if (sessionStorage.getItem(RELOADED_FOR) !== String(protocol)) {
      sessionStorage.setItem(RELOADED_FOR, String(protocol));
      location.reload();
    } else {
      this.state.lastError = `the server speaks wire protocol ${protocol}; this viewer speaks ${PROTOCOL} (reloading did not help: rebuild it)`;
    }
    return false;
  }

  scheduleRetry() {
    const state = this.state;
    clearTimeout(this.timer);
    const delay = this.delay;
    this.delay = Math.min(this.delay * 2, BACKOFF_MAX_MS);
    state.connectionState = 'disconnected';
    state.retryAt = performance.now() + delay;
    this.timer = setTimeout(() => this.open(), delay);
  }

  /** Sends a controller message; false when there is no open socket. */
  send(msg) {
    const ws = this.ws;
    if (!ws || ws.readyState !== WebSocket.OPEN || !this.state.connected) return false;
    ws.send(JSON.stringify(msg));
    this.sent++;
    return true;
  }
}
