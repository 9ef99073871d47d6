// web/js/geometry.js against rotations and projections worked out by hand. Quaternions are
// {x, y, z, w}; a rotation by angle a about the unit axis n is (n sin(a/2), cos(a/2)).

import { test } from "node:test";
import assert from "node:assert/strict";
import { rotate, conjugate, multiply, apply, inverse, compose, project, yawOf } from "../../web/js/geometry.js";

const h = Math.SQRT1_2;  // sin 45 deg = cos 45 deg
const about = (axis, deg) => {
  const a = (deg * Math.PI) / 180;
  const n = Math.hypot(axis.x, axis.y, axis.z);
  const s = Math.sin(a / 2) / n;
  return { x: axis.x * s, y: axis.y * s, z: axis.z * s, w: Math.cos(a / 2) };
};
const IDENTITY = { x: 0, y: 0, z: 0, w: 1 };

function near(actual, expected, what, tol = 1e-12) {
  for (const k of Object.keys(expected)) {
    assert.ok(Math.abs(actual[k] - expected[k]) <= tol, `${what}: ${k} = ${actual[k]}, expected ${expected[k]}`);
  }
}

test("rotate: quarter and half turns about the axes", () => {
  const z90 = { x: 0, y: 0, z: h, w: h };
  near(rotate(z90, { x: 1, y: 0, z: 0 }), { x: 0, y: 1, z: 0 }, "90 deg about z takes x to y");
  near(rotate(z90, { x: 0, y: 1, z: 0 }), { x: -1, y: 0, z: 0 }, "and y to -x");
  near(rotate(z90, { x: 0, y: 0, z: 2 }), { x: 0, y: 0, z: 2 }, "and keeps z");
  const x90 = { x: h, y: 0, z: 0, w: h };
  near(rotate(x90, { x: 0, y: 1, z: 0 }), { x: 0, y: 0, z: 1 }, "90 deg about x takes y to z");
  const y180 = { x: 0, y: 1, z: 0, w: 0 };
  near(rotate(y180, { x: 1, y: 2, z: 3 }), { x: -1, y: 2, z: -3 }, "180 deg about y");
  near(rotate(IDENTITY, { x: 1, y: -2, z: 3 }), { x: 1, y: -2, z: 3 }, "the identity");
});

test("rotate: 120 deg about (1, 1, 1) permutes the axes x -> y -> z -> x", () => {
  const q = { x: 0.5, y: 0.5, z: 0.5, w: 0.5 };  // sin 60 / sqrt 3 = 0.5, cos 60 = 0.5
  near(q, about({ x: 1, y: 1, z: 1 }, 120), "the quaternion", 1e-15);
  near(rotate(q, { x: 1, y: 0, z: 0 }), { x: 0, y: 1, z: 0 }, "x to y");
  near(rotate(q, { x: 0, y: 1, z: 0 }), { x: 0, y: 0, z: 1 }, "y to z");
  near(rotate(q, { x: 0.3, y: -0.7, z: 2 }), { x: 2, y: 0.3, z: -0.7 }, "a general vector");
});

test("rotate: 30 deg about z, the components by hand", () => {
  const q = about({ x: 0, y: 0, z: 1 }, 30);
  near(rotate(q, { x: 2, y: 0, z: 0 }), { x: 2 * Math.cos(Math.PI / 6), y: 1, z: 0 }, "(2, 0, 0)");  // 2 sin 30 = 1
});

test("multiply: the Hamilton product, (90 deg about z) * (90 deg about x) = 120 deg about (1, 1, 1)", () => {
  // w = c c - 0; vector = c (s, 0, 0) + c (0, 0, s) + (0, 0, s) x (s, 0, 0) = (1/2, 1/2, 1/2).
  const q = multiply({ x: 0, y: 0, z: h, w: h }, { x: h, y: 0, z: 0, w: h });
  near(q, { x: 0.5, y: 0.5, z: 0.5, w: 0.5 }, "the product", 1e-15);
  // a * b rotates by b first: y goes to z (about x), then z stays (about z).
  near(rotate(q, { x: 0, y: 1, z: 0 }), { x: 0, y: 0, z: 1 }, "y to z");
});

test("conjugate undoes a rotation", () => {
  const q = about({ x: 1, y: -2, z: 0.5 }, 73);
  const v = { x: 0.4, y: 1.5, z: -2 };
  near(rotate(conjugate(q), rotate(q, v)), v, "q* q v", 1e-12);
  near(multiply(q, conjugate(q)), IDENTITY, "q q*", 1e-15);
});

test("apply, inverse, compose: a transform by hand", () => {
  const t = { translation: { x: 1, y: 2, z: 3 }, rotation: { x: 0, y: 0, z: h, w: h } };  // 90 deg about z, then +(1, 2, 3)
  near(apply(t, { x: 1, y: 0, z: 0 }), { x: 1, y: 3, z: 3 }, "(1, 0, 0) -> (0, 1, 0) + (1, 2, 3)");
  near(apply(t, { x: 0, y: 1, z: 5 }), { x: 0, y: 2, z: 8 }, "(0, 1, 5) -> (-1, 0, 5) + (1, 2, 3)");
  const ti = inverse(t);
  near(ti.translation, { x: -2, y: 1, z: -3 }, "the inverse's translation: -R^T t = -(2, -1, 3)");
  near(apply(ti, { x: 1, y: 3, z: 3 }), { x: 1, y: 0, z: 0 }, "the inverse takes it back");
  const id = compose(t, ti);
  near(id.translation, { x: 0, y: 0, z: 0 }, "t * t^-1: no translation");
  near(id.rotation, IDENTITY, "t * t^-1: no rotation", 1e-15);
  // a_from_b * b_from_c: first b_from_c, then a_from_b.
  const bFromC = { translation: { x: 0, y: 0, z: 1 }, rotation: IDENTITY };
  near(apply(compose(t, bFromC), { x: 1, y: 0, z: 0 }), { x: 1, y: 3, z: 4 }, "compose");
});

// The pinhole model: u = fx x / z + cx, v = fy y / z + cy in the camera frame (z forward, x right,
// y down), pixel centres on whole numbers; project() returns canvas coordinates, which count from
// the top-left pixel's corner: half a pixel more.
const K500 = { width: 640, height: 480, K: [500, 0, 320, 0, 500, 240, 0, 0, 1] };

test("project: fx = fy = 500, cx = 320, cy = 240; (0.2, -0.1, 2) in the camera frame lands on (370, 215)", () => {
  const camera = { translation: { x: 0, y: 0, z: 0 }, rotation: IDENTITY };
  const p = project(K500, camera, { x: 0.2, y: -0.1, z: 2 });
  near(p, { x: 370 + 0.5, y: 215 + 0.5, depth: 2 }, "the canvas pixel", 1e-9);
  near(project(K500, camera, { x: 0, y: 0, z: 7 }), { x: 320.5, y: 240.5, depth: 7 }, "the optical axis: the principal point");
  assert.equal(project(K500, camera, { x: 0.2, y: -0.1, z: -2 }), null, "behind the camera");
  assert.equal(project(K500, camera, { x: 1, y: 0, z: 0 }), null, "in the camera's plane");
});

test("project: a forward-looking camera on a drone in the world", () => {
  // The camera's axes in the body frame (x forward, y left, z up): x_c = -y_b, y_c = -z_b,
  // z_c = x_b, i.e. R = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]; from R: w = sqrt(1 + trace) / 2 = 1/2,
  // x = (R32 - R23) / 4w = -1/2, y = (R13 - R31) / 4w = 1/2, z = (R21 - R12) / 4w = -1/2.
  const bodyFromCamera = { translation: { x: 0, y: 0, z: 0 }, rotation: { x: -0.5, y: 0.5, z: -0.5, w: 0.5 } };
  near(rotate(bodyFromCamera.rotation, { x: 0, y: 0, z: 1 }), { x: 1, y: 0, z: 0 }, "the optical axis looks along the body's x");
  const worldFromBody = { translation: { x: 10, y: 5, z: 1.5 }, rotation: IDENTITY };
  const worldFromCamera = compose(worldFromBody, bodyFromCamera);
  // (0.2, -0.1, 2) in the camera frame is (2, -0.2, 0.1) in the body frame: 2 m ahead, 0.2 m to
  // the right, 0.1 m up.
  near(project(K500, worldFromCamera, { x: 12, y: 4.8, z: 1.6 }), { x: 370.5, y: 215.5, depth: 2 }, "the canvas pixel", 1e-9);
  // The drone turned 90 deg left (about z): ahead is world +y.
  const turned = compose({ translation: { x: 10, y: 5, z: 1.5 }, rotation: about({ x: 0, y: 0, z: 1 }, 90) }, bodyFromCamera);
  near(project(K500, turned, { x: 10.2, y: 7, z: 1.6 }), { x: 370.5, y: 215.5, depth: 2 }, "after a left turn", 1e-9);
  assert.equal(project(K500, turned, { x: 12, y: 4.8, z: 1.6 }), null, "what was ahead is now to the right, 0.2 m behind the camera's plane");
});

test("yawOf: the heading of the body's x axis", () => {
  assert.ok(Math.abs(yawOf(about({ x: 0, y: 0, z: 1 }, 30)) - Math.PI / 6) < 1e-12);
  assert.ok(Math.abs(yawOf(about({ x: 0, y: 0, z: 1 }, -135)) + (3 * Math.PI) / 4) < 1e-12);
  // A pitch does not change the heading.
  const q = multiply(about({ x: 0, y: 0, z: 1 }, 60), about({ x: 0, y: 1, z: 0 }, 20));
  assert.ok(Math.abs(yawOf(q) - Math.PI / 3) < 1e-12);
});
