// web/js/store.js: the console's state and its listeners.

import { test } from "node:test";
import assert from "node:assert/strict";
import { Store } from "../../web/js/store.js";

test("get() is the initial state, frozen, a copy of what was handed in", () => {
  const initial = { a: 1, b: "x" };
  const store = new Store(initial);
  assert.deepEqual(store.get(), { a: 1, b: "x" });
  assert.ok(Object.isFrozen(store.get()));
  initial.a = 2;
  assert.equal(store.get().a, 1);
  assert.throws(() => {
    store.get().a = 5;  // modules are strict: writing a frozen object throws
  }, TypeError);
});

test("set() merges, replaces the state object and returns the changed keys", () => {
  const store = new Store({ a: 1, b: 2 });
  const before = store.get();
  const changed = store.set({ b: 3, c: 4 });
  assert.deepEqual([...changed].sort(), ["b", "c"]);
  assert.deepEqual(store.get(), { a: 1, b: 3, c: 4 });
  assert.notEqual(store.get(), before);
  assert.deepEqual(before, { a: 1, b: 2 }, "an old state is not changed");
});

test("a set() that changes nothing keeps the state and calls no listener", () => {
  const obj = { k: 1 };
  const store = new Store({ a: 1, o: obj, n: NaN });
  const calls = [];
  store.subscribe((s, changed) => calls.push([...changed]));
  const before = store.get();
  assert.equal(store.set({ a: 1, o: obj, n: NaN }).size, 0);
  assert.equal(store.get(), before);
  assert.deepEqual(calls, []);
  store.set({ o: { k: 1 } });  // a new object is a change (Object.is)
  assert.deepEqual(calls, [["o"]]);
});

test("listeners get the new state and the changed keys, in the order they subscribed", () => {
  const store = new Store({ a: 0 });
  const calls = [];
  store.subscribe((s, changed) => calls.push(["first", s.a, [...changed]]));
  store.subscribe((s) => calls.push(["second", s.a]));
  store.set({ a: 1 });
  assert.deepEqual(calls, [["first", 1, ["a"]], ["second", 1]]);
});

test("a listener with keys is called only for changes that touch them", () => {
  const store = new Store({ vehicle: null, rttMs: null, other: 0 });
  const seen = [];
  store.subscribe((s, changed) => seen.push([...changed].sort().join()), ["vehicle", "rttMs"]);
  store.set({ other: 1 });
  store.set({ vehicle: { t: 1 } });
  store.set({ other: 2, rttMs: 12 });
  assert.deepEqual(seen, ["vehicle", "other,rttMs"]);
});

test("unsubscribe: by the returned function and by unsubscribe(fn)", () => {
  const store = new Store({ a: 0 });
  let x = 0, y = 0;
  const fx = () => (x += 1);
  const fy = () => (y += 1);
  const offX = store.subscribe(fx);
  store.subscribe(fy, ["a"]);
  store.set({ a: 1 });
  offX();
  store.set({ a: 2 });
  store.unsubscribe(fy);
  store.set({ a: 3 });
  assert.deepEqual([x, y], [1, 2]);
  assert.equal(store.listeners.length, 0);
});

test("a listener unsubscribed during a change is not called for it", () => {
  const store = new Store({ a: 0 });
  const calls = [];
  let offSecond = null;
  store.subscribe(() => {
    calls.push("first");
    offSecond();
  });
  offSecond = store.subscribe(() => calls.push("second"));
  store.set({ a: 1 });
  store.set({ a: 2 });
  assert.deepEqual(calls, ["first", "first"]);
});

test("a listener that sets the state: the others hear of both changes, each with its state", () => {
  const store = new Store({ a: 0, b: 0 });
  const log = [];
  store.subscribe((s, changed) => {
    if (changed.has("a")) store.set({ b: s.a * 10 });
  });
  store.subscribe((s, changed) => log.push(`${[...changed].join()}: a=${s.a} b=${s.b}`));
  store.set({ a: 2 });
  assert.deepEqual(log, ["b: a=2 b=20", "a: a=2 b=20"]);
  assert.deepEqual(store.get(), { a: 2, b: 20 });
});

test("update(fn) sets what fn makes of the state", () => {
  const store = new Store({ n: 1, layers: { gaze: true, next: true } });
  store.update((s) => ({ n: s.n + 1, layers: { ...s.layers, gaze: !s.layers.gaze } }));
  assert.deepEqual(store.get(), { n: 2, layers: { gaze: false, next: true } });
});

test("subscribe refuses what is not a function", () => {
  assert.throws(() => new Store().subscribe(null), TypeError);
});
