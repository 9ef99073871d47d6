// web/js/map_style.js: the map voxels' colours (viridis by height) and which voxels are the
// floor's. Viridis is checked against matplotlib's published table (_viridis_data, entries 0,
// 64, 128, 192 and 255 of 256) and against the property it was designed for: lightness that
// rises with the value. The voxels are laid out as the server sends an OctoMap cut: cubes of
// edge 0.1 m (or a power-of-two multiple) on a grid with a face on z = 0, float32 numbers.

import { test } from "node:test";
import assert from "node:assert/strict";
import { viridis, isFloorVoxel, styleMapVoxels, FLOOR_Z, MIN_COLOUR_SPAN } from "../../web/js/map_style.js";

const MATPLOTLIB_VIRIDIS = [
  [0, [0.267004, 0.004874, 0.329415]],
  [64, [0.229739, 0.322361, 0.545706]],
  [128, [0.127568, 0.566949, 0.550556]],
  [192, [0.369214, 0.788888, 0.382914]],
  [255, [0.993248, 0.906157, 0.143936]],
];

// Relative luminance (ITU-R BT.709) of an sRGB colour.
function luminance({ r, g, b }) {
  const lin = (c) => (c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4);
  return 0.2126 * lin(r) + 0.7152 * lin(g) + 0.0722 * lin(b);
}

const f = Math.fround;
// An octree cell as the server's cube: {pose: {position, orientation}, size, color}.
function cell(x, y, zMin, size) {
  return {
    pose: { position: { x: f(x), y: f(y), z: f(zMin + size / 2) }, orientation: { x: 0, y: 0, z: 0, w: 1 } },
    size: { x: f(size), y: f(size), z: f(size) },
    color: { r: 0.6, g: 0.6, b: 0.65, a: 0.85 },
  };
}

test("viridis matches matplotlib's table within 1/200", () => {
  for (const [i, [r, g, b]] of MATPLOTLIB_VIRIDIS) {
    const c = viridis(i / 255);
    for (const [name, got, want] of [["r", c.r, r], ["g", c.g, g], ["b", c.b, b]]) {
      assert.ok(Math.abs(got - want) < 0.005, `viridis(${i}/255).${name} = ${got.toFixed(4)}, matplotlib ${want}`);
    }
  }
});

test("viridis: lightness rises all the way, and t is clamped to 0..1", () => {
  let last = -Infinity;
  for (let k = 0; k <= 200; ++k) {
    const y = luminance(viridis(k / 200));
    assert.ok(y > last, `luminance at t = ${k / 200}: ${y} after ${last}`);
    last = y;
  }
  assert.deepEqual(viridis(-3), viridis(0));
  assert.deepEqual(viridis(7), viridis(1));
  assert.deepEqual(viridis(NaN), viridis(0));
});

test("isFloorVoxel: the cells that touch z = 0 from above or below, at any octree depth", () => {
  assert.equal(FLOOR_Z, 0);
  assert.equal(isFloorVoxel(cell(1, 2, 0, 0.1)), true, "0.1 m cell on the floor");
  assert.equal(isFloorVoxel(cell(1, 2, -0.1, 0.1)), true, "0.1 m cell just under it");
  assert.equal(isFloorVoxel(cell(1, 2, 0, 0.8)), true, "0.8 m cell of a coarse cut");
  assert.equal(isFloorVoxel(cell(1, 2, -0.4, 0.4)), true, "0.4 m cell under the floor");
  assert.equal(isFloorVoxel(cell(1, 2, 0.1, 0.1)), false, "the second 0.1 m layer");
  assert.equal(isFloorVoxel(cell(1, 2, 0.4, 0.4)), false, "the second 0.4 m layer");
  assert.equal(isFloorVoxel(cell(1, 2, 1.5, 0.1)), false, "a ring at 1.5 m");
});

// A small map: a floor of 0.1 m cells on both sides of z = 0, a post from the floor to 1.5 m and
// a ring's cells around 1.2 m.
function smallMap() {
  const cubes = [];
  for (let i = 0; i < 5; ++i) cubes.push(cell(i * 0.1, 0, 0, 0.1), cell(i * 0.1, 0.5, -0.1, 0.1));
  for (let k = 0; k < 15; ++k) cubes.push(cell(2, 0, k * 0.1, 0.1));
  cubes.push(cell(3, 0.2, 1.1, 0.1), cell(3, -0.2, 1.2, 0.1));
  return cubes;
}

test("styleMapVoxels: the floor left out by default, counted, and drawn when asked", () => {
  const cubes = smallMap();
  const hidden = styleMapVoxels(cubes);
  assert.equal(hidden.floor, 11, "ten floor cells and the post's foot");
  assert.equal(hidden.cubes.length, cubes.length - 11);
  assert.ok(hidden.cubes.every((c) => c.pose.position.z > 0.1), "nothing of the floor's layer is drawn");
  const shown = styleMapVoxels(cubes, { showFloor: true });
  assert.equal(shown.floor, 11);
  assert.equal(shown.cubes.length, cubes.length);
});

test("styleMapVoxels: colours by the centre's height over the whole map's z range, opaque", () => {
  const cubes = smallMap();
  const { cubes: drawn, zRange } = styleMapVoxels(cubes, { showFloor: true });
  assert.ok(Math.abs(zRange[0] - -0.05) < 1e-6 && Math.abs(zRange[1] - 1.45) < 1e-6, `z range ${zRange}`);
  const colourAt = (z) => drawn.find((c) => Math.abs(c.pose.position.z - z) < 1e-6).color;
  const near = (c, want, what) => {
    for (const k of ["r", "g", "b"]) assert.ok(Math.abs(c[k] - want[k]) < 1e-6, `${what}: ${k} ${c[k]} vs ${want[k]}`);
  };
  near(colourAt(-0.05), viridis(0), "the lowest centre");
  near(colourAt(1.45), viridis(1), "the highest centre");
  near(colourAt(0.65), viridis(0.7 / 1.5), "a centre in between");
  assert.ok(drawn.every((c) => c.color.a === 1), "opaque");
  // The colours do not depend on whether the floor is drawn.
  const without = styleMapVoxels(cubes).cubes;
  const top = without.find((c) => Math.abs(c.pose.position.z - 1.45) < 1e-6);
  near(top.color, viridis(1), "the top, floor hidden");
  const mid = without.find((c) => Math.abs(c.pose.position.z - 0.65) < 1e-6);
  near(mid.color, viridis(0.7 / 1.5), "the middle, floor hidden");
  // What was handed in is not changed.
  assert.deepEqual(cubes[0].color, { r: 0.6, g: 0.6, b: 0.65, a: 0.85 });
});

test("styleMapVoxels: an empty map; a thin map spans at least 1 m of the colormap", () => {
  assert.deepEqual(styleMapVoxels([]), { cubes: [], floor: 0, zRange: null });
  assert.deepEqual(styleMapVoxels(undefined), { cubes: [], floor: 0, zRange: null });
  assert.equal(MIN_COLOUR_SPAN, 1);
  const flat = styleMapVoxels([cell(0, 0, 1, 0.1), cell(1, 0, 1, 0.1)]);
  assert.deepEqual(flat.cubes.map((c) => c.color), [{ ...viridis(0), a: 1 }, { ...viridis(0), a: 1 }], "one layer: the low end");
  // Only the floor mapped yet (0.2 m cells on both sides of z = 0, as early in a flight): its
  // upper layer is 0.2 m above the lower, a fifth of the span, not the top colour.
  const floorOnly = styleMapVoxels([cell(0, 0, -0.2, 0.2), cell(0, 0, 0, 0.2)], { showFloor: true });
  assert.ok(Math.abs(floorOnly.zRange[0] - -0.1) < 1e-6 && Math.abs(floorOnly.zRange[1] - 0.9) < 1e-6, `z range ${floorOnly.zRange}`);
  const [lower, upper] = floorOnly.cubes.map((c) => c.color);
  for (const k of ["r", "g", "b"]) {
    assert.ok(Math.abs(lower[k] - viridis(0)[k]) < 1e-6, `the lower layer: viridis(0).${k}`);
    assert.ok(Math.abs(upper[k] - viridis(0.2)[k]) < 1e-6, `the upper layer: viridis(0.2).${k}`);
  }
});
