// A recorded flight played back by `gpa-server --replay FILE`: the timeline (root: #replay-bar),
// shown when the server advertises /replay/status. Play / pause, a slider over the recording
// (seek on release), the position and length, and the speed (0.25-4x), through the replay_play,
// replay_pause, replay_seek {position_s} and replay_speed {speed} services. The store's `replay`
// is the newest /replay/status (null: a live flight). Nothing here flies: in a replay the
// console's pilot and session controls are hidden (app.js).

export const SPEEDS = [0.25, 0.5, 1, 2, 4];

// "12.3 s / 50.5 s" of a /replay/status.
export function replayTimeText(status) {
  return `${status.position_s.toFixed(1)} s / ${status.duration_s.toFixed(1)} s`;
}

// The banner of a replay: never an alert (nothing flies), it says what is shown.
export function replayBanner(status) {
  const where = `${status.position_s.toFixed(1)} of ${status.duration_s.toFixed(1)} s`;
  const state = status.ended ? "ENDED" : status.playing ? `PLAYING at ${status.speed}x` : "PAUSED";
  const note = status.note ? ` — ${status.note}` : "";
  return `REPLAY ${state}: ${status.file}, ${where}; nothing flies${note}`;
}

export class ReplayBar {
  // call(name, request): a service call (resolves to its reply, rejects naming the failure);
  // log(text, level): the event log.
  constructor(root, store, { call, log }) {
    this.root = root;
    this.store = store;
    this.call = call;
    this.log = log;
    this.el = (s) => root.querySelector(s);
    this.slider = this.el("#replay-position");
    this.seeking = false;  // the slider is held: the status does not move it
    const signal = (this.listeners = new AbortController()).signal;
    this.el("#replay-play").addEventListener("click", () => this.togglePlay(), { signal });
    this.slider.addEventListener("input", () => {
      this.seeking = true;
      this.el("#replay-time").textContent = `${Number(this.slider.value).toFixed(1)} s / ${Number(this.slider.max).toFixed(1)} s`;
    }, { signal });
    this.slider.addEventListener("change", () => this.seek(Number(this.slider.value)), { signal });
    const speed = this.el("#replay-speed");
    speed.replaceChildren(...SPEEDS.map((x) => new Option(`${x}x`, String(x), false, x === 1)));
    speed.addEventListener("change", () => this.run("replay_speed", { speed: Number(speed.value) }), { signal });
    this.unsubscribe = store.subscribe((s) => this.show(s.replay), ["replay"]);
    this.show(store.get().replay);
  }

  async run(name, request = {}) {
    try {
      return await this.call(name, request);
    } catch (e) {
      this.log(`${name}: ${e.message}`, "bad");
      return null;
    }
  }

  togglePlay() {
    const r = this.store.get().replay;
    return this.run(r?.playing ? "replay_pause" : "replay_play");
  }

  async seek(positionS) {
    await this.run("replay_seek", { position_s: positionS });
    this.seeking = false;
  }

  show(r) {
    this.root.hidden = !r;
    if (!r) return;
    this.el("#replay-play").textContent = r.playing ? "Pause" : "Play";
    this.el("#replay-file").textContent = r.file;
    this.slider.max = String(r.duration_s);
    if (!this.seeking) {
      this.slider.value = String(r.position_s);
      this.el("#replay-time").textContent = replayTimeText(r);
    }
    const speed = this.el("#replay-speed");
    if (document.activeElement !== speed) speed.value = String(r.speed);
  }

  dispose() {
    this.listeners.abort();
    this.unsubscribe();
  }
}
