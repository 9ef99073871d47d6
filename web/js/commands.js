// Commands (the session's services, told in the event log) and the keyboard shortcuts. Which key
// does what is a pure function (shortcutAction); Shortcuts listens on the window, CommandBar wires
// the header's buttons.

// A service call whose outcome goes to the event log: the reply's message, or the error. Resolves
// with the reply, or null when the call failed. call(name, request): the connection's service call.
export async function runCommand(call, log, name, request = {}) {
  try {
    const r = await call(name, request);
    if (r?.message) log(`${name}: ${r.message}`);
    return r;
  } catch (err) {
    log(`${name}: ${err.message}`, "bad");
    return null;
  }
}

// The console's action for a key press ({key, shiftKey}) that the pilot's inputs did not take:
// "reset" (Shift+R), "next" (Enter: the next training run), "stop" (Esc), "camera" (C: orbit /
// chase), "gaze" (G: the gaze overlay), "floor" (B: the 3D view's floor), "pilot" (P: take the
// pilot role), "help" (?), or null. Shift+R is "reset" whoever holds the keys: the Shortcuts ask
// for it before the pilot's R (climb).
export function shortcutAction({ key, shiftKey = false }) {
  if (key === "R" && shiftKey) return "reset";
  switch (key) {
    case "Enter": return "next";
    case "Escape": return "stop";
    case "c": case "C": return "camera";
    case "g": case "G": return "gaze";
    case "b": case "B": return "floor";
    case "p": case "P": return "pilot";
    case "?": return "help";
    default: return null;
  }
}

// Whether a key event belongs to a text field (typing there is not a shortcut).
function typing(e) {
  const t = e.target;
  return (t instanceof HTMLInputElement && t.type !== "range" && t.type !== "checkbox" && t.type !== "radio") ||
    t instanceof HTMLSelectElement || t instanceof HTMLTextAreaElement;
}

// The keyboard on `win` (the window): nothing while typing or while a dialog is open; Shift+R
// resets; with a pilot token the pilot's keys go to inputs.key (throttle, sticks); then the
// actions of shortcutAction, each a function in `actions`. A lost focus releases the sticks.
export class Shortcuts {
  constructor(win, { inputs, store, actions }) {
    this.listeners = new AbortController();
    const signal = this.listeners.signal;
    const pilotKeys = () => !!store.get().token;
    win.addEventListener("keydown", (e) => {
      if (typing(e) || win.document.querySelector("dialog[open]")) return;
      const action = shortcutAction(e);
      if (action !== "reset" && pilotKeys() && inputs.key(e, true)) return e.preventDefault();
      if (action === null) return;
      actions[action]();
      e.preventDefault();
    }, { signal });
    win.addEventListener("keyup", (e) => pilotKeys() && inputs.key(e, false), { signal });
    win.addEventListener("blur", () => inputs.releaseKeys(), { signal });
  }

  dispose() {
    this.listeners.abort();
  }
}

// The header's buttons (root: the header): each data-command button runs actions[its command].
export class CommandBar {
  constructor(root, actions) {
    this.listeners = new AbortController();
    for (const button of root.querySelectorAll("button[data-command]")) {
      const action = actions[button.dataset.command];
      if (!action) throw new Error(`no action for the button ${button.dataset.command}`);
      button.addEventListener("click", () => action(), { signal: this.listeners.signal });
    }
  }

  dispose() {
    this.listeners.abort();
  }
}
