// The eye tracker's validation on the FPV panel (root: the pilot's controls, with its button
// #btn-validate and its result line #validation-result): shown when the server's gaze comes from
// an eye tracker and this console is the pilot. It asks gpa-server for the targets
// (gaze_validation_begin), shows each in turn for its dwell time (the store's validationTarget,
// which the FPV view draws) while telling the server (gaze_validation_target), and ends with the
// accuracy and precision in degrees of the FPV camera's field of view (gaze_validation_end), kept
// in the store's validation. The button, while it runs, cancels: the result is then not shown.
// Beside it, #btn-tracker-calibrate starts Pupil Capture's own calibration (gaze_calibration_start:
// its selected method, e.g. the screen markers on Capture's monitor) and, pressed again, stops it
// (gaze_calibration_stop); validate after calibrating.

// The result line: "accuracy 1.45° · precision 0.46° · 9 targets" (or why there is none).
export function validationText(r) {
  if (!r) return "";
  const looked = r.targets.filter((t) => typeof t.error_deg === "number").length;
  if (typeof r.accuracy_deg !== "number") return `no target was looked at (${r.samples} samples)`;
  const precision = typeof r.precision_deg === "number" ? ` · precision ${r.precision_deg.toFixed(2)}°` : "";
  return `accuracy ${r.accuracy_deg.toFixed(2)}°${precision} · ${looked} of ${r.targets.length} targets`;
}

const sleep = (ms, signal) => new Promise((resolve) => {
  const timer = setTimeout(resolve, ms);
  signal.addEventListener("abort", () => { clearTimeout(timer); resolve(); }, { once: true });
});

export class GazeValidationFlow {
  constructor(root, store, { call, log }) {
    this.root = root;
    this.store = store;
    this.call = call;
    this.log = log;
    this.running = null;  // the AbortController of the running validation
    this.listeners = new AbortController();
    this.button = root.querySelector("#btn-validate");
    this.result = root.querySelector("#validation-result");
    this.button.addEventListener("click", () => (this.running ? this.cancel() : this.run()), { signal: this.listeners.signal });
    this.calibrateButton = root.querySelector("#btn-tracker-calibrate");
    this.calibrating = false;
    this.calibrateButton.addEventListener("click", () => this.toggleCalibration(), { signal: this.listeners.signal });
    this.unsubscribe = store.subscribe((s) => this.fromState(s), ["status", "pilot", "validation"]);
    this.fromState(store.get());
  }

  fromState(s) {
    const tracker = !!s.status?.gaze;
    this.button.hidden = !(tracker && s.pilot);
    this.calibrateButton.hidden = !(tracker && s.pilot);
    this.result.hidden = !tracker;
    const r = s.validation ?? s.status?.gaze?.validation ?? null;
    this.result.textContent = r ? `validated: ${validationText(r)}` : "not validated";
  }

  async run() {
    const running = new AbortController();
    this.running = running;
    this.button.textContent = "Cancel validation";
    try {
      const begun = await this.call("gaze_validation_begin", {});
      for (const [index, t] of begun.targets.entries()) {
        if (running.signal.aborted) return;
        // The server's window opens first, then the target shows (its settle time covers the gap).
        await this.call("gaze_validation_target", { index });
        this.store.set({ validationTarget: { index, u: t.u, v: t.v, count: begun.targets.length } });
        await sleep(begun.dwell_s * 1000, running.signal);
      }
      const r = await this.call("gaze_validation_end", {});
      if (running.signal.aborted) return;
      this.store.set({ validation: r });
      this.log(`gaze validation: ${validationText(r)}`);
    } catch (err) {
      this.log(`gaze validation failed: ${err.message}`, "bad");
    } finally {
      this.running = null;
      this.button.textContent = "Validate eye tracker…";
      this.store.set({ validationTarget: null });
    }
  }

  async toggleCalibration() {
    const start = !this.calibrating;
    this.calibrateButton.disabled = true;
    try {
      const r = await this.call(start ? "gaze_calibration_start" : "gaze_calibration_stop", {});
      this.calibrating = start;
      this.log(r.message ?? (start ? "Pupil Capture's calibration started" : "Pupil Capture's calibration stopped"));
    } catch (err) {
      this.calibrating = false;
      this.log(`Pupil Capture's calibration: ${err.message}`, "bad");
    } finally {
      this.calibrateButton.disabled = false;
      this.calibrateButton.textContent = this.calibrating ? "Stop Pupil Capture's calibration" : "Calibrate in Pupil Capture";
    }
  }

  cancel() {
    this.running?.abort();
    this.log("gaze validation cancelled", "warn");
  }

  dispose() {
    this.running?.abort();
    this.listeners.abort();
    this.unsubscribe();
  }
}
