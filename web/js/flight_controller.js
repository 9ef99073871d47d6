// The flight controller's panel (root: #fc-panel), shown while the vehicle is a MAVLink flight
// controller (gpa-server --vehicle mavlink:...): its link, autopilot, arming, mode (whether it is
// ours, the one the planner steers in), landed state, battery, setpoint stream and newest status
// texts, as the store's flightController holds them (/vehicle/flight_controller at 2 Hz, or the
// status service's vehicle), and the pilot's commands (arm, disarm, offboard or guided, hold,
// land), each confirmed in the panel before it is sent and answered in its result line. What it
// shows and which commands it offers are pure functions; so is the memory of whether our mode was
// reached during this arming (engagedThisArming), which the banner uses.

export const CONFIRM_MS = 10000;  // a confirmation not given within this is cancelled
export const MAX_TEXTS = 5;       // the status texts shown, newest first

// The commands, in the panel's order: the button's label, the question it asks, its confirm button.
export const COMMANDS = {
  arm: { label: "Arm", question: "Arm the drone? The propellers will spin.", confirm: "Confirm arm" },
  disarm: { label: "Disarm", question: "Disarm the drone? The motors stop (the flight controller refuses it in the air).",
    confirm: "Confirm disarm" },
  offboard: { label: "Offboard", question: "Switch to OFFBOARD? The planner steers the drone.", confirm: "Confirm offboard" },
  guided: { label: "Guided", question: "Switch to GUIDED? The planner steers the drone.", confirm: "Confirm guided" },
  hold: { label: "Hold", question: "Hold? The flight controller holds its position; the planner stops steering.", confirm: "Confirm hold" },
  land: { label: "Land", question: "Land here? The flight controller lands the drone; the planner stops steering.", confirm: "Confirm land" },
};

const SEVERITY = ["EMERGENCY", "ALERT", "CRITICAL", "ERROR", "WARNING", "NOTICE", "INFO", "DEBUG"];

// The flight controller in the status service's reply (its vehicle, without `source`), or null
// when the vehicle is the simulator.
export function flightControllerOf(status) {
  if (status?.vehicle?.source !== "mavlink") return null;
  const fc = { ...status.vehicle };
  delete fc.source;
  return fc;
}

// Whether the flight controller was in our mode during this arming, after `fc`: set on our mode
// while armed, cleared on disarm; kept while the link is lost (its armed and mode are then old).
export function trackEngaged(before, fc) {
  if (!fc || fc.link_lost) return !!before;
  return fc.armed && (!!before || fc.in_our_mode);
}

// The commands the panel offers for an autopilot: offboard for PX4 (and one not known yet),
// guided for ArduPilot.
export function commandsFor(autopilot) {
  return ["arm", "disarm", autopilot === "ArduPilot" ? "guided" : "offboard", "hold", "land"];
}

// Whether the commands are enabled, and the buttons' title when not.
export function commandAccess({ pilot, pending }) {
  if (!pilot) return { disabled: true, title: "only the pilot commands the flight controller: take the pilot role (P)" };
  if (pending) return { disabled: true, title: `waiting for the answer to ${pending}` };
  return { disabled: false, title: "" };
}

const seconds = (s) => (typeof s === "number" ? `${s.toFixed(1)} s ago` : "never");

// The panel's readings: element id -> {text, className}.
export function fcFields(fc) {
  const linkOk = !fc.link_lost;
  const link = linkOk ? { text: "LINK OK", className: "fc-badge ok" }
    : fc.telemetry_age_s === null ? { text: "NO TELEMETRY YET", className: "fc-badge" }
      : { text: "LINK LOST", className: "fc-badge bad" };
  const stale = fc.link_lost ? " stale" : "";  // the last values heard, not the flight controller's now
  const battery = [typeof fc.battery_v === "number" ? `${fc.battery_v.toFixed(1)} V` : null,
    typeof fc.battery_percent === "number" ? `${fc.battery_percent} %` : null].filter(Boolean).join(" · ");
  return {
    "fc-autopilot": { text: `${fc.autopilot} · system ${fc.system_id}` },
    "fc-link": link,
    "fc-armed": { text: fc.armed ? "ARMED" : "DISARMED", className: "fc-badge" + (fc.armed ? " armed" : "") + stale },
    "fc-mode": { text: fc.mode || "no mode yet", className: "fc-badge" + (fc.in_our_mode ? " ours" : "") + stale },
    "fc-steer": fc.steering ? { text: "planner steers", className: "fc-badge ok" }
      : { text: "planner does not steer", className: "fc-badge idle" },
    "fc-heartbeat": { text: seconds(fc.heartbeat_age_s) },
    "fc-telemetry": { text: seconds(fc.telemetry_age_s) },
    "fc-landed": { text: fc.landed },
    "fc-battery": { text: battery || "–" },
    "fc-setpoints": { text: `${fc.setpoint_rate_hz.toFixed(0)} Hz · ${fc.setpoints_sent} sent` },
    "fc-frames": { text: [`${fc.frames_in} in`, `${fc.frames_out} out`, `${fc.bad_checksum} bad checksum`,
      fc.signature_refused > 0 ? `${fc.signature_refused} refused (signature)` : null,
      fc.fence_clamps > 0 ? `${fc.fence_clamps} fence clamps` : null].filter(Boolean).join(" · ") },
    "fc-transport": { text: fc.transport },
  };
}

// The newest status texts, newest first: {severity (its name), text, className}.
export function fcTexts(texts, max = MAX_TEXTS) {
  return [...(texts ?? [])].sort((a, b) => b.t - a.t).slice(0, max).map((m) => ({
    severity: SEVERITY[m.severity] ?? `SEVERITY ${m.severity}`,
    text: m.text,
    className: m.severity <= 3 ? "bad" : m.severity === 4 ? "warn" : m.severity >= 7 ? "muted" : "",
  }));
}

// call(name, request): the connection's service call (protocol.js); log(text, level): the event
// log. A command asked for replaces the buttons with its question and a confirm button (cancelled
// after CONFIRM_MS, or when this console loses the pilot role); confirmed, it is sent, the
// buttons wait for its answer, and the result line shows it: the server's message, or the failure.
export class FlightControllerPanel {
  constructor(root, store, { call, log }) {
    this.root = root;
    this.store = store;
    this.call = call;
    this.log = log;
    this.el = (sel) => root.querySelector(sel);
    this.asking = null;   // the command awaiting confirmation
    this.pending = null;  // the command sent, awaiting its answer
    this.timer = null;
    this.listeners = new AbortController();
    const signal = this.listeners.signal;
    for (const button of root.querySelectorAll("[data-fc-command]")) {
      button.addEventListener("click", () => this.ask(button.dataset.fcCommand), { signal });
    }
    this.el("#fc-confirm-yes").addEventListener("click", () => this.confirm(), { signal });
    this.el("#fc-confirm-no").addEventListener("click", () => this.cancel("cancelled, not sent"), { signal });
    this.unsubscribe = store.subscribe((s) => this.show(s), ["flightController", "pilot"]);
    this.show(store.get());
  }

  show(s) {
    const fc = s.flightController;
    this.root.hidden = !fc;
    if (!fc || !s.pilot) this.cancel(fc ? "cancelled: this console no longer holds the pilot role" : null);
    if (!fc) return;
    for (const [id, f] of Object.entries(fcFields(fc))) {
      const e = this.el(`#${id}`);
      if (e.textContent !== f.text) e.textContent = f.text;
      if (f.className !== undefined) e.className = f.className;
    }
    this.el("#fc-transport").title = fc.transport;
    const list = this.el("#fc-texts");
    list.replaceChildren(...fcTexts(fc.texts).map((m) => {
      const li = document.createElement("li");
      const severity = document.createElement("b");
      severity.textContent = m.severity;
      li.append(severity, ` ${m.text}`);
      li.title = `${m.severity}: ${m.text}`;
      if (m.className) li.className = m.className;
      return li;
    }));
    list.hidden = list.childElementCount === 0;
    const offered = new Set(commandsFor(fc.autopilot));
    const access = commandAccess({ pilot: s.pilot, pending: this.pending });
    for (const button of this.root.querySelectorAll("[data-fc-command]")) {
      button.hidden = !offered.has(button.dataset.fcCommand);
      button.disabled = access.disabled;
      button.title = access.title || COMMANDS[button.dataset.fcCommand].question;
    }
  }

  ask(name) {
    if (this.pending || !this.store.get().pilot) return;
    this.asking = name;
    this.result("", "muted");
    this.el("#fc-question").textContent = COMMANDS[name].question;
    this.el("#fc-confirm-yes").textContent = COMMANDS[name].confirm;
    this.el("#fc-commands").hidden = true;
    this.el("#fc-confirm").hidden = false;
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this.cancel(`not sent: no confirmation within ${CONFIRM_MS / 1000} s`), CONFIRM_MS);
  }

  // Ends the confirmation without sending; why: the result line's text (null: leave it).
  cancel(why) {
    if (!this.asking) return;
    const name = this.asking;
    this.asking = null;
    clearTimeout(this.timer);
    this.el("#fc-confirm").hidden = true;
    this.el("#fc-commands").hidden = false;
    if (why) this.result(`${name}: ${why}`, "muted");
  }

  async confirm() {
    const name = this.asking;
    if (!name) return;
    this.cancel(null);
    this.pending = name;
    this.show(this.store.get());
    this.result(`${name}: sent, waiting for the flight controller…`, "muted");
    try {
      const r = await this.call(name, {});
      this.result(r?.message ?? `${name}: ok`, "ok");
    } catch (err) {
      this.result(err.message, "bad");
      this.log(`flight controller: ${err.message}`, "bad");
    } finally {
      this.pending = null;
      this.show(this.store.get());
    }
  }

  result(text, className) {
    const line = this.el("#fc-result");
    line.textContent = text;
    line.className = className;
  }

  dispose() {
    clearTimeout(this.timer);
    this.listeners.abort();
    this.unsubscribe();
  }
}
