// A controller's hold on a movable container, by mouse, touch or keys (keyboard.js): grab,
// move, tilt, release, and the pose messages (rate-limited, kept alive while holding still).
//
// Mouse: left button on a glass grabs it, drag moves it in a plane facing the camera (shift:
// the horizontal plane), the wheel tilts it so that it pours sideways across the view
// (shift+wheel: towards or away from the viewer), right-drag tilts both ways; button-up
// releases. Touch: one finger on a glass grabs and moves it; a second finger tilts it (twisting
// the two fingers pours sideways, dragging them up or down tilts it towards or away from the
// viewer); lifting the first finger releases. Elsewhere the orbit controls orbit, pan and
// (wheel, pinch) zoom. The tilt axes come from the camera, so a pour is always seen side on.

import { Plane, Quaternion, Raycaster, Vector2, Vector3 } from 'three';

/** Fewest milliseconds between two pose messages (~60 a second; the server allows 240). */
const POSE_INTERVAL_MS = 1000 / 60;
/** Resend the pose this often while holding still (a grab lapses after 5 s of silence). */
const KEEPALIVE_MS = 1000;
const WHEEL_DEG_PER_PIXEL = 0.06;
const DRAG_DEG_PER_PIXEL = 0.4;
const WORLD_UP = new Vector3(0, 1, 0);

/**
 * The two tilt axes, both horizontal: `pour` turns the glass about the camera's view direction
 * (its mouth swings left or right, so the stream falls sideways across the view; a positive
 * angle pours to the right), `toward` about the camera's right (a positive angle tips the
 * mouth towards the viewer).
 */
export const TILT = { pour: 'pour', toward: 'toward' };

// Temporaries, each written and read inside one method call; none carries a value between calls.
const _ndc = new Vector2();
const _hit = new Vector3();
const _axis = new Vector3();
const _dq = new Quaternion();
const _pivot = new Vector3();

export class Interaction {
  constructor(canvas, view, state, connection, { onStatus }) {
    this.canvas = canvas;
    this.view = view;
    this.state = state;
    this.connection = connection;
    this.onStatus = onStatus;
    // { c (view container), index, id, input ('mouse' | 'touch' | 'keys'), mode ('move' |
    //   'tilt' | 'twist'), lastX, lastY, shift, pointerId, twist: {id, angle, midY} | null }
    this.hold = null;
    /** Touch points on the canvas during a touch hold: pointerId -> {x, y}. */
    this.touches = new Map();
    this.plane = new Plane();
    this.offset = new Vector3();
    this.poseDirty = false;
    this.lastPoseAt = 0;
    this.posesSent = 0;
    /** Reused by `aim` for every pointer event. */
    this.raycaster = new Raycaster();

    // Registered before OrbitControls so a grab can switch the controls off first.
    canvas.addEventListener('pointerdown', (e) => this.onDown(e));
    canvas.addEventListener('pointermove', (e) => this.onMove(e));
    canvas.addEventListener('pointerup', (e) => this.onUp(e));
    canvas.addEventListener('pointercancel', (e) => this.onUp(e));
    canvas.addEventListener('lostpointercapture', (e) => this.onUp(e));
    canvas.addEventListener('wheel', (e) => this.onWheel(e), { passive: false, capture: true });
    canvas.addEventListener('contextmenu', (e) => e.preventDefault());
    window.addEventListener('keydown', (e) => {
      if (e.key === 'Shift' && this.hold && this.hold.mode === 'move') this.resetPlane(e.shiftKey);
    });
    window.addEventListener('keyup', (e) => {
      if (e.key === 'Shift' && this.hold && this.hold.mode === 'move') this.resetPlane(false);
    });
  }

  get isController() {
    return this.state.role === 'controller' && this.state.connected;
  }

  /** The movable containers in the hello's order (keys 1-9 grab the n-th). */
  get movable() {
    return this.view.containers.filter((c) => c.spec.movable);
  }

  /** The raycaster through the pointer of event `e`. */
  aim(e) {
    const rect = this.canvas.getBoundingClientRect();
    _ndc.set(((e.clientX - rect.left) / rect.width) * 2 - 1, -((e.clientY - rect.top) / rect.height) * 2 + 1);
    this.raycaster.setFromCamera(_ndc, this.view.camera);
    return this.raycaster;
  }

  pick(e) {
    const hits = this.aim(e).intersectObjects(this.view.pickables, false);
    return hits.length ? hits[0] : null;
  }

  onDown(e) {
    const h = this.hold;
    if (h && h.input === 'touch' && e.pointerType === 'touch') {
      this.secondFinger(e);
      return;
    }
    if (h && h.input === 'mouse' && e.pointerType !== 'touch') {
      // A second button during a hold switches between moving and tilting.
      if (e.button === 2 || e.button === 0) {
        h.mode = e.button === 2 ? 'tilt' : 'move';
        h.lastX = e.clientX;
        h.lastY = e.clientY;
        if (h.mode === 'move') this.resetPlane(e.shiftKey);
        e.stopImmediatePropagation();
      }
      return;
    }
    if (h) return; // held by keys: the pointer orbits
    if (e.button !== 0 && e.button !== 2) return;
    const hit = this.pick(e);
    if (!hit) return;
    if (!this.isController) {
      this.onStatus(this.state.role === 'observer' ? 'observers cannot move containers' : 'not connected');
      return;
    }
    const index = hit.object.userData.container;
    const c = this.view.containers[index];
    if (!c || !c.spec.movable) return;
    e.stopImmediatePropagation();
    e.preventDefault();
    if (this.view.controls) this.view.controls.enabled = false;
    this.canvas.setPointerCapture(e.pointerId);
    const touch = e.pointerType === 'touch';
    this.begin(c, index, {
      input: touch ? 'touch' : 'mouse',
      mode: e.button === 2 && !touch ? 'tilt' : 'move',
      pointerId: e.pointerId,
      x: e.clientX,
      y: e.clientY,
    });
    if (touch) this.touches.set(e.pointerId, { x: e.clientX, y: e.clientY });
    this.grabPoint(hit.point, e.shiftKey);
  }

  /** Starts holding view container `c`: its pose is now the page's to command. */
  begin(c, index, { input, mode, pointerId = null, x = 0, y = 0 }) {
    c.override = true;
    c.overridePos.copy(c.group.position);
    c.overrideQuat.copy(c.group.quaternion);
    this.hold = { c, index, id: c.spec.id, input, mode, lastX: x, lastY: y, shift: false, pointerId, twist: null };
    this.connection.send({ type: 'grab', container: c.spec.id });
    this.onStatus(`holding ${c.spec.id}`);
  }

  /** Keys: grab the n-th movable container (1-based); another one held is released first. */
  grabNth(n) {
    const c = this.movable[n - 1];
    if (!c) return false;
    if (!this.isController) {
      this.onStatus(this.state.role === 'observer' ? 'observers cannot move containers' : 'not connected');
      return false;
    }
    if (this.hold && this.hold.c === c) return true;
    if (this.hold) this.finish(true);
    this.begin(c, this.view.containers.indexOf(c), { input: 'keys', mode: 'move' });
    return true;
  }

  /** Keys: moves the held container by (right, up, forward) metres in the camera's horizontal frame. */
  nudge(right, up, forward) {
    const h = this.hold;
    if (!h) return;
    this.horizontalForward(_axis);
    const p = h.c.overridePos;
    p.x += forward * _axis.x - right * _axis.z;
    p.z += forward * _axis.z + right * _axis.x;
    p.y = Math.max(this.state.groundY, p.y + up);
    this.poseDirty = true;
  }

  /** A second finger during a touch hold: from now on the two fingers tilt. */
  secondFinger(e) {
    const h = this.hold;
    e.stopImmediatePropagation();
    e.preventDefault();
    this.touches.set(e.pointerId, { x: e.clientX, y: e.clientY });
    if (h.twist || e.pointerId === h.pointerId) return;
    const first = this.touches.get(h.pointerId);
    if (!first) return;
    h.mode = 'twist';
    h.twist = { id: e.pointerId, angle: Math.atan2(e.clientY - first.y, e.clientX - first.x), midY: (e.clientY + first.y) / 2 };
  }

  grabPoint(point, shift) {
    const cam = this.view.camera;
    if (shift) {
      this.plane.setFromNormalAndCoplanarPoint(WORLD_UP, point);
    } else {
      cam.getWorldDirection(_axis);
      this.plane.setFromNormalAndCoplanarPoint(_axis.negate(), point);
    }
    this.offset.copy(this.hold.c.overridePos).sub(point);
    this.hold.shift = shift;
  }

  resetPlane(shift) {
    const h = this.hold;
    if (!h || h.shift === shift || h.input === 'keys') return;
    // Re-anchor the plane at the container's current grab point.
    _hit.copy(h.c.overridePos).sub(this.offset);
    this.grabPoint(_hit, shift);
  }

  onMove(e) {
    const h = this.hold;
    if (!h || h.input === 'keys') {
      if (!h && this.isController && e.buttons === 0 && e.pointerType === 'mouse') {
        const hit = this.pick(e);
        this.canvas.style.cursor = hit ? 'grab' : '';
      }
      return;
    }
    if (h.input === 'touch') {
      if (e.pointerType === 'touch') this.onTouchMove(e);
      return;
    }
    e.stopImmediatePropagation();
    // A second button pressed or released during a hold comes as a move with new `buttons`
    // (pointer events chord buttons): right held means tilt, left alone means move.
    const want = e.buttons & 2 ? 'tilt' : e.buttons & 1 ? 'move' : h.mode;
    if (want !== h.mode) {
      h.mode = want;
      h.lastX = e.clientX;
      h.lastY = e.clientY;
      return;
    }
    if (h.mode === 'move') {
      if (e.shiftKey !== h.shift) this.resetPlane(e.shiftKey);
      this.moveTo(e);
      this.canvas.style.cursor = 'grabbing';
    } else {
      this.tilt((e.clientX - h.lastX) * DRAG_DEG_PER_PIXEL, TILT.pour);
      this.tilt((e.clientY - h.lastY) * DRAG_DEG_PER_PIXEL, TILT.toward);
    }
    h.lastX = e.clientX;
    h.lastY = e.clientY;
  }

  onTouchMove(e) {
    const h = this.hold;
    const point = this.touches.get(e.pointerId);
    if (!point) return;
    e.stopImmediatePropagation();
    point.x = e.clientX;
    point.y = e.clientY;
    if (h.mode === 'move') {
      if (e.pointerId === h.pointerId) this.moveTo(e);
      return;
    }
    const first = this.touches.get(h.pointerId);
    const second = this.touches.get(h.twist.id);
    if (!first || !second) return;
    const angle = Math.atan2(second.y - first.y, second.x - first.x);
    let turn = angle - h.twist.angle;
    if (turn > Math.PI) turn -= 2 * Math.PI;
    if (turn < -Math.PI) turn += 2 * Math.PI;
    const midY = (first.y + second.y) / 2;
    // Screen angles grow clockwise (y points down): a clockwise twist pours to the right.
    this.tilt((turn * 180) / Math.PI, TILT.pour);
    this.tilt((midY - h.twist.midY) * DRAG_DEG_PER_PIXEL, TILT.toward);
    h.twist.angle = angle;
    h.twist.midY = midY;
  }

  /** Moves the held container to where the pointer of `e` meets the grab plane. */
  moveTo(e) {
    if (!this.aim(e).ray.intersectPlane(this.plane, _hit)) return;
    const c = this.hold.c;
    c.overridePos.copy(_hit).add(this.offset);
    const floor = this.state.groundY;
    if (c.overridePos.y < floor) c.overridePos.y = floor;
    this.poseDirty = true;
  }

  /** The camera's view direction on the ground, normalised, into `out`. */
  horizontalForward(out) {
    this.view.camera.getWorldDirection(out);
    out.y = 0;
    if (out.lengthSq() < 1e-8) out.set(0, 0, -1);
    return out.normalize();
  }

  /** Rotates the held container by `deg` about a horizontal axis (`TILT`) through its centre. */
  tilt(deg, which) {
    if (!deg || !this.hold) return;
    const c = this.hold.c;
    this.horizontalForward(_axis);
    if (which === TILT.toward) _axis.set(-_axis.z, 0, _axis.x); // the camera's right, horizontal
    _dq.setFromAxisAngle(_axis, (deg * Math.PI) / 180);
    // Keep the pivot (the container's box centre) where it is.
    _pivot.copy(c.pivot).applyQuaternion(c.overrideQuat).add(c.overridePos);
    c.overrideQuat.premultiply(_dq).normalize();
    _hit.copy(c.pivot).applyQuaternion(c.overrideQuat);
    c.overridePos.copy(_pivot).sub(_hit);
    this.offset.copy(c.overridePos).sub(_pivot); // keep dragging consistent
    this.poseDirty = true;
  }

  onWheel(e) {
    const h = this.hold;
    if (!h || h.input === 'keys') return; // OrbitControls zooms
    e.preventDefault();
    e.stopImmediatePropagation();
    let d = e.deltaY;
    if (e.deltaMode === 1) d *= 16;
    if (e.shiftKey && e.deltaX && !e.deltaY) d = e.deltaX; // some systems turn shift+wheel sideways
    this.tilt(d * WHEEL_DEG_PER_PIXEL, e.shiftKey ? TILT.toward : TILT.pour);
  }

  onUp(e) {
    const h = this.hold;
    if (!h || h.input === 'keys') return;
    if (h.input === 'touch') {
      if (e.pointerType !== 'touch') return;
      this.touches.delete(e.pointerId);
      if (e.pointerId === h.pointerId) {
        this.finish(true);
      } else if (h.twist && e.pointerId === h.twist.id) {
        // Back to moving with the first finger, from where the container is now.
        h.twist = null;
        h.mode = 'move';
        const first = this.touches.get(h.pointerId);
        if (first && this.aim({ clientX: first.x, clientY: first.y }).ray.intersectPlane(this.plane, _hit)) {
          this.offset.copy(h.c.overridePos).sub(_hit);
        }
      }
      return;
    }
    if (e.type === 'pointerup' && e.buttons !== 0) {
      // One of two buttons went up: go back to the mode of the one still down.
      h.mode = e.buttons & 2 ? 'tilt' : 'move';
      return;
    }
    this.finish(true);
  }

  finish(sendRelease) {
    const h = this.hold;
    if (!h) return;
    this.hold = null;
    this.touches.clear();
    if (sendRelease) {
      this.sendPose(h, performance.now());
      this.connection.send({ type: 'release', container: h.id });
    }
    // Show the frames again once they carry the pose we sent.
    const c = h.c;
    setTimeout(() => {
      if (!this.hold || this.hold.c !== c) c.override = false;
    }, 150);
    if (this.view.controls) this.view.controls.enabled = true;
    if (h.pointerId !== null) {
      try {
        this.canvas.releasePointerCapture(h.pointerId);
      } catch {
        // already released
      }
    }
    this.canvas.style.cursor = '';
    this.onStatus(sendRelease ? `released ${h.id}` : '');
  }

  /** Called by the animation loop: sends the pose at most every POSE_INTERVAL_MS. */
  tick(now) {
    const h = this.hold;
    if (!h) return;
    const due = now - this.lastPoseAt;
    if ((this.poseDirty && due >= POSE_INTERVAL_MS) || due >= KEEPALIVE_MS) this.sendPose(h, now);
  }

  sendPose(h, now) {
    const p = h.c.overridePos;
    const q = h.c.overrideQuat;
    this.connection.send({
      type: 'pose',
      container: h.id,
      position: [p.x, p.y, p.z],
      orientation: [q.x, q.y, q.z, q.w],
    });
    this.poseDirty = false;
    this.lastPoseAt = now;
    this.posesSent++;
  }

  /** A server error while holding ends the hold (the grab was refused or lost). */
  onServerError(msg) {
    if (this.hold && /grab|held|hold|movable|not_found|unknown/i.test(`${msg.error} ${msg.message}`)) this.finish(false);
  }
}
