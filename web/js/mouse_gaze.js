// The mouse gaze on the FPV canvas (its root): pressed on the video, the mouse looks there until
// released. With the store's holdLook (the default) the look is held on its direction in the
// world while the drone turns (look.js); without the camera's calibration and pose yet, or
// unticked, it is the pressed pixel. Only with a pilot token (the store's token).
//
// While pressed, inputs.gaze is the pressed point {u, v} and fpv.pointer the cross to draw;
// current() is the look to send now ({u, v}, or null while not pressed).

import { heldGaze } from "./look.js";

export class MouseGaze {
  constructor(canvas, { fpv, inputs, store }) {
    this.canvas = canvas;
    this.fpv = fpv;
    this.inputs = inputs;
    this.store = store;
    this.direction = null;  // world direction of the held look
    this.listeners = new AbortController();
    const signal = this.listeners.signal;
    canvas.addEventListener("pointerdown", (e) => {
      if (!store.get().token) return;
      canvas.setPointerCapture(e.pointerId);
      this.look(e);
    }, { signal });
    canvas.addEventListener("pointermove", (e) => inputs.gaze && this.look(e), { signal });
    canvas.addEventListener("pointerup", () => this.release(), { signal });
    canvas.addEventListener("pointercancel", () => this.release(), { signal });
  }

  look(e) {
    const p = this.fpv.eventPosition(e);
    this.direction = this.store.get().holdLook ? this.fpv.worldDirectionAt(p.x, p.y) : null;
    this.inputs.gaze = { u: p.u, v: p.v };
    this.fpv.pointer = { x: p.x, y: p.y };
    this.fpv.dirty = true;
  }

  release() {
    this.inputs.gaze = null;
    this.direction = null;
    this.fpv.pointer = null;
    this.fpv.dirty = true;
  }

  current() {
    if (!this.inputs.gaze) return null;
    const g = heldGaze(this.direction, this.inputs.gaze, this.fpv.camera());
    if (g.pixel) {
      this.fpv.pointer = g.pixel;
      this.fpv.dirty = true;
    }
    return { u: g.u, v: g.v };
  }

  dispose() {
    this.listeners.abort();
    this.release();
  }
}
