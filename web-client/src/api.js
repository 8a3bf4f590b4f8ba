// The HTTP API calls a controller makes (docs: the server's README / OpenAPI document).

export class Api {
  constructor(token) {
    this.token = token;
  }

  headers(json) {
    const h = {};
    if (this.token) h.Authorization = `Bearer ${this.token}`;
    if (json) h['Content-Type'] = 'application/json';
    return h;
  }

  async request(method, path, body) {
    try {
      const res = await fetch(path, {
        method,
        headers: this.headers(body !== undefined),
        body: body === undefined ? undefined : JSON.stringify(body),
      });
      let data = null;
      const text = await res.text();
      try {
        data = text ? JSON.parse(text) : null;
      } catch {
        data = text;
      }
      if (!res.ok) return { ok: false, status: res.status, error: data?.message || data?.error || `HTTP ${res.status}` };
      return { ok: true, status: res.status, data };
    } catch (err) {
      return { ok: false, status: 0, error: String(err.message || err) };
    }
  }

  post(path, body) {
    return this.request('POST', path, body);
  }

  /** The built-in scenes (`GET /api/scenes`: [{name, about}]), or null when it fails. */
  async scenes() {
    const res = await this.request('GET', '/api/scenes');
    return res.ok && Array.isArray(res.data) ? res.data : null;
  }

  /** Replaces the scene by a built-in one: its JSON from `GET /api/scenes/{name}`, then PUT. */
  async putScene(name) {
    const res = await this.request('GET', `/api/scenes/${encodeURIComponent(name)}`);
    if (!res.ok) return res;
    return this.request('PUT', '/api/scene', res.data);
  }
}
