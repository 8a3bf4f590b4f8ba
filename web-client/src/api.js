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

  /**
   * The built-in scenes, as [{name, title, scene?}], or null when the server has no list.
   * Accepts a list of names, a list of objects with `name`, or `{scenes: [...]}`.
   */
  async scenes() {
    const res = await this.request('GET', '/api/scenes');
    if (!res.ok || !res.data) return null;
    let list = Array.isArray(res.data) ? res.data : res.data.scenes;
    if (!Array.isArray(list)) return null;
    list = list
      .map((s) => (typeof s === 'string' ? { name: s } : s && typeof s.name === 'string' ? s : null))
      .filter(Boolean)
      .map((s) => ({ name: s.name, title: s.title || s.description ? `${s.name}` : s.name, scene: s.scene }));
    return list;
  }

  /** Replaces the scene by a built-in one: PUT /api/scene with that scene's JSON. */
  async putScene(entry) {
    if (!entry) return { ok: false, error: 'no such scene' };
    let scene = entry.scene;
    if (!scene) {
      const res = await this.request('GET', `/api/scenes/${encodeURIComponent(entry.name)}`);
      if (!res.ok) return res;
      scene = res.data?.scene || res.data;
    }
    return this.request('PUT', '/api/scene', scene);
  }
}
