// The console's state in one place: a plain object, replaced (never mutated) by set(), and the
// listeners told of each change. No DOM, no framework: importable from Node.
//
// Contract:
// - get() is the current state, a frozen shallow copy: read it, never write it.
// - set(patch) merges `patch` into the state; the keys whose value changed (Object.is) are the
//   change. No changed key: nothing is replaced and no listener is called. Returns the changed
//   keys (a Set, empty when nothing changed).
// - update(fn) is set(fn(state)).
// - subscribe(fn, keys) calls fn(state, changed) after each change that touches one of `keys`
//   (every change when keys is omitted) and returns the function that unsubscribes it;
//   unsubscribe(fn) does the same. A listener unsubscribed while a change is being told is not
//   called for it. Listeners are called in the order they subscribed; a listener that sets the
//   state tells the others of its own change before the outer call goes on.

export class Store {
  constructor(initial = {}) {
    this.state = Object.freeze({ ...initial });
    this.listeners = [];  // {fn, keys: Set | null}
  }

  get() {
    return this.state;
  }

  set(patch) {
    const changed = new Set();
    for (const key of Object.keys(patch)) if (!Object.is(this.state[key], patch[key])) changed.add(key);
    if (changed.size === 0) return changed;
    this.state = Object.freeze({ ...this.state, ...patch });
    for (const entry of [...this.listeners]) {
      if (!this.listeners.includes(entry)) continue;
      if (entry.keys && ![...entry.keys].some((k) => changed.has(k))) continue;
      entry.fn(this.state, changed);
    }
    return changed;
  }

  update(fn) {
    return this.set(fn(this.state));
  }

  subscribe(fn, keys = null) {
    if (typeof fn !== "function") throw new TypeError("subscribe: the listener is not a function");
    this.listeners.push({ fn, keys: keys ? new Set(keys) : null });
    return () => this.unsubscribe(fn);
  }

  unsubscribe(fn) {
    this.listeners = this.listeners.filter((entry) => entry.fn !== fn);
  }
}
