// The pilot's inputs: the throttle (slider, keyboard, or a USB radio through the Gamepad API),
// the RC-only sticks (arrow keys and R/F, or the radio's sticks), and the gaze from the mouse
// over the FPV (press and hold to look: a stand-in for the eye tracker in training). A radio's
// channels are calibrated in a dialog (which axis, its min and max, inverted or not) and the
// calibration is kept in localStorage per gamepad id.
//
// Safety: a radio that disconnects drops the throttle to zero (deadman), and Space always does.

const STORAGE_KEY = "gpa-console.gamepad-calibration";
export const CHANNELS = ["throttle", "roll", "pitch", "climb"];

export function loadCalibrations() {
  try {
    return JSON.parse(localStorage.getItem(STORAGE_KEY) ?? "{}");
  } catch {
    return {};
  }
}

function saveCalibrations(all) {
  localStorage.setItem(STORAGE_KEY, JSON.stringify(all));
}

// A raw axis value (-1..1) through a channel's calibration: the throttle to 0..1, a stick to -1..1.
export function calibrated(channel, raw, c) {
  if (!c || c.axis === null || c.axis === undefined || !(c.max > c.min)) return null;
  let x = (raw - c.min) / (c.max - c.min);
  x = Math.min(1, Math.max(0, x));
  if (c.invert) x = 1 - x;
  return channel === "throttle" ? x : 2 * x - 1;
}

export class PilotInputs extends EventTarget {
  constructor() {
    super();
    this.throttle = 0;
    this.keySticks = { roll: 0, pitch: 0, climb: 0 };
    this.padSticks = null;       // from the radio, when calibrated
    this.gaze = null;            // {u, v} while the mouse is pressed on the FPV
    this.gamepadId = null;       // the radio in use
    this.gamepadIndex = null;
    this.calibrations = loadCalibrations();
    this.padThrottle = null;     // the radio's throttle (when it has a calibrated throttle channel)
    this.listeners = new AbortController();
    const signal = this.listeners.signal;
    window.addEventListener("gamepadconnected", (e) => this.onPad(e.gamepad, true), { signal });
    window.addEventListener("gamepaddisconnected", (e) => this.onPad(e.gamepad, false), { signal });
    const poll = () => {
      this.pollPad();
      this.animationFrame = requestAnimationFrame(poll);
    };
    this.animationFrame = requestAnimationFrame(poll);
  }

  dispose() {
    cancelAnimationFrame(this.animationFrame);
    this.listeners.abort();
  }

  releaseKeys() {
    for (const k of Object.keys(this.keySticks)) this.keySticks[k] = 0;
  }

  emit(type, detail = {}) {
    this.dispatchEvent(new CustomEvent(type, { detail }));
  }

  setThrottle(v, source = "console") {
    if (!Number.isFinite(v)) return;
    this.throttle = Math.min(1, Math.max(0, Math.round(v * 100) / 100));
    this.emit("throttle", { value: this.throttle, source });
  }

  cutThrottle(why) {
    this.setThrottle(0, why);
  }

  sticks() {
    if (this.padSticks) return this.padSticks;
    return { ...this.keySticks };
  }

  onPad(pad, connected) {
    if (connected) {
      if (this.gamepadIndex === null) {
        this.gamepadIndex = pad.index;
        this.gamepadId = pad.id;
      }
      this.emit("gamepad", { connected: true, id: pad.id });
    } else if (pad.index === this.gamepadIndex) {
      this.gamepadIndex = null;
      this.gamepadId = null;
      this.padSticks = null;
      if (this.padThrottle !== null) this.cutThrottle("radio disconnected");  // the deadman
      this.padThrottle = null;
      this.emit("gamepad", { connected: false, id: pad.id });
    }
  }

  pad() {
    if (this.gamepadIndex === null || !navigator.getGamepads) return null;
    return navigator.getGamepads()[this.gamepadIndex] ?? null;
  }

  pollPad() {
    const pad = this.pad();
    if (!pad) return;
    const c = this.calibrations[pad.id];
    if (!c) return;
    const value = (ch) => (c[ch] ? calibrated(ch, pad.axes[c[ch].axis] ?? 0, c[ch]) : null);
    const th = value("throttle");
    if (th !== null && (this.padThrottle === null || Math.abs(th - this.padThrottle) >= 0.005)) {
      this.padThrottle = th;
      this.setThrottle(th, "radio");
    }
    const roll = value("roll"), pitch = value("pitch"), climb = value("climb");
    this.padSticks = roll !== null || pitch !== null ? { roll: roll ?? 0, pitch: pitch ?? 0, climb: climb ?? 0 } : null;
  }

  // Keyboard: W/S throttle up/down by 0.05, Space throttle to zero, arrows and R/F the sticks
  // (held: full deflection while pressed). Returns whether the key was one of ours.
  key(e, down) {
    const k = e.key;
    if (down && (k === "w" || k === "W")) this.setThrottle(this.throttle + 0.05, "keyboard");
    else if (down && (k === "s" || k === "S")) this.setThrottle(this.throttle - 0.05, "keyboard");
    else if (down && k === " ") this.cutThrottle("keyboard");
    else if (k === "ArrowUp") this.keySticks.pitch = down ? 1 : 0;
    else if (k === "ArrowDown") this.keySticks.pitch = down ? -1 : 0;
    else if (k === "ArrowRight") this.keySticks.roll = down ? 1 : 0;
    else if (k === "ArrowLeft") this.keySticks.roll = down ? -1 : 0;
    else if (k === "r" || k === "R") this.keySticks.climb = down ? 1 : 0;
    else if (k === "f" || k === "F") this.keySticks.climb = down ? -1 : 0;
    else return false;
    return true;
  }

  saveCalibration(id, calibration) {
    this.calibrations[id] = calibration;
    saveCalibrations(this.calibrations);
    this.padThrottle = null;
  }
}

// The calibration dialog: pick the radio, then for each channel the axis (move the stick: the
// axis that moves most is taken), its range (move it end to end: the extremes are recorded) and
// whether it is inverted.
export class CalibrationDialog {
  constructor(dialog, inputs) {
    this.dialog = dialog;
    this.inputs = inputs;
    this.channel = "throttle";
    this.draft = {};
    this.recording = null;  // {channel, base: [...axes], min, max}
    this.animationFrame = null;  // the live view's animation frame while the dialog is open
    this.el = (sel) => dialog.querySelector(sel);
    this.listeners = new AbortController();
    const signal = this.listeners.signal;
    this.el("[name=channel]").addEventListener("change", (e) => this.pick(e.target.value), { signal });
    this.el("[data-action=detect]").addEventListener("click", () => this.detect(), { signal });
    this.el("[data-action=save]").addEventListener("click", () => this.save(), { signal });
    this.el("[data-action=clear]").addEventListener("click", () => {
      delete this.draft[this.channel];
      this.show();
    }, { signal });
    this.el("[name=invert]").addEventListener("change", (e) => {
      if (this.draft[this.channel]) this.draft[this.channel].invert = e.target.checked;
    }, { signal });
  }

  dispose() {
    cancelAnimationFrame(this.animationFrame);
    this.listeners.abort();
    if (this.dialog.open) this.dialog.close();
  }

  open() {
    const pad = this.inputs.pad();
    this.draft = pad ? structuredClone(this.inputs.calibrations[pad.id] ?? {}) : {};
    this.pick("throttle");
    this.dialog.showModal();
    cancelAnimationFrame(this.animationFrame);
    const tick = () => {
      this.animationFrame = null;
      if (!this.dialog.open) return;
      this.live();
      this.animationFrame = requestAnimationFrame(tick);
    };
    this.animationFrame = requestAnimationFrame(tick);
  }

  pick(channel) {
    this.channel = channel;
    this.el("[name=channel]").value = channel;
    this.recording = null;
    this.show();
  }

  detect() {
    const pad = this.inputs.pad();
    if (!pad) return;
    this.recording = { base: [...pad.axes], min: Infinity, max: -Infinity, axis: null };
    this.el("[data-role=hint]").textContent = `Move the ${this.channel} stick from one end to the other, then Save.`;
  }

  live() {
    const pad = this.inputs.pad();
    const axes = this.el("[data-role=axes]");
    if (!pad) {
      axes.textContent = "No radio found: plug it in and move a stick (browsers show a gamepad only after it is used).";
      this.el("[data-role=pad]").textContent = "–";
      return;
    }
    this.el("[data-role=pad]").textContent = pad.id;
    const r = this.recording;
    if (r) {
      let best = r.axis, spread = -1;
      pad.axes.forEach((a, i) => {
        const d = Math.abs(a - r.base[i]);
        if (d > spread && d > 0.2) {
          spread = d;
          best = i;
        }
      });
      if (r.axis === null && best !== null) r.axis = best;
      if (r.axis !== null) {
        const v = pad.axes[r.axis];
        r.min = Math.min(r.min, v);
        r.max = Math.max(r.max, v);
        this.draft[this.channel] = { axis: r.axis, min: r.min, max: r.max, invert: this.el("[name=invert]").checked };
      }
    }
    axes.replaceChildren(...pad.axes.map((a, i) => {
      const row = document.createElement("div");
      row.className = "axis" + (this.draft[this.channel]?.axis === i ? " chosen" : "");
      row.innerHTML = `<span>axis ${i}</span><meter min="-1" max="1" value="${a}"></meter><span>${a.toFixed(2)}</span>`;
      return row;
    }));
    this.show(false);
  }

  show(resetHint = true) {
    const c = this.draft[this.channel];
    this.el("[data-role=setting]").textContent = c
      ? `axis ${c.axis}, min ${c.min.toFixed(2)}, max ${c.max.toFixed(2)}${c.invert ? ", inverted" : ""}`
      : "not set";
    this.el("[name=invert]").checked = !!c?.invert;
    if (resetHint) this.el("[data-role=hint]").textContent = "Press Detect, then move the stick end to end.";
  }

  save() {
    const pad = this.inputs.pad();
    if (!pad) return;
    for (const ch of CHANNELS) {
      const c = this.draft[ch];
      if (c && !(c.max - c.min > 0.1)) delete this.draft[ch];  // no real travel recorded
    }
    this.inputs.saveCalibration(pad.id, this.draft);
    this.recording = null;
    this.show();
    this.el("[data-role=hint]").textContent = "Saved.";
  }
}

// The pilot's controls under the HUD (root: #pilot-controls, shown with a pilot token): the
// throttle slider and its reading, the "hold the look" box (the store's holdLook), the radio's
// name and the calibration dialog's button.
export class PilotControls {
  constructor(root, store, inputs, calibration) {
    this.root = root;
    this.store = store;
    this.inputs = inputs;
    this.el = (sel) => root.querySelector(sel);
    this.listeners = new AbortController();
    const signal = this.listeners.signal;
    inputs.addEventListener("throttle", (e) => {
      this.el("#throttle").value = e.detail.value;
      this.el("#throttle-value").textContent = e.detail.value.toFixed(2);
      this.el("#throttle-source").textContent = e.detail.source === "console" ? "" : `(${e.detail.source})`;
    }, { signal });
    inputs.addEventListener("gamepad", (e) => {
      this.el("#radio").textContent = e.detail.connected ? `radio: ${e.detail.id}` : "no radio";
    }, { signal });
    this.el("#throttle").addEventListener("input", (e) => inputs.setThrottle(Number(e.target.value), "console"), { signal });
    this.el("#btn-calibrate").addEventListener("click", () => calibration.open(), { signal });
    this.el("#hold-look").addEventListener("change", (e) => store.set({ holdLook: e.target.checked }), { signal });
    this.unsubscribe = store.subscribe((s) => this.fromState(s), ["token", "holdLook"]);
    this.fromState(store.get());
  }

  fromState(s) {
    this.root.hidden = !s.token;
    this.el("#hold-look").checked = !!s.holdLook;
  }

  dispose() {
    this.listeners.abort();
    this.unsubscribe();
  }
}

// The pilot's inputs on their client channels while the console holds a pilot token. The
// runtime brakes on inputs older than 300 ms: the gaze goes out at 60 Hz while pressed, the
// throttle at 20 Hz always, the sticks at 50 Hz in an RC-only flight (the store's intent "rc").
// publish(topic, payload) sends on a client channel; gaze() is the look to send now or null.
export class PilotStreams {
  constructor({ store, inputs, gaze, publish }) {
    const pilot = () => !!store.get().token;
    const now = () => performance.now() / 1000;
    this.timers = [
      setInterval(() => {
        const g = pilot() ? gaze() : null;
        if (g) publish("/operator/gaze", { u: g.u, v: g.v, confidence: 1, t: now(), source: "mouse" });
      }, 1000 / 60),
      setInterval(() => pilot() && publish("/operator/throttle", { value: inputs.throttle, t: now() }), 50),
      setInterval(() => pilot() && store.get().intent === "rc" && publish("/operator/sticks", inputs.sticks()), 20),
    ];
  }

  dispose() {
    this.timers.forEach(clearInterval);
  }
}
