// web/js/look.js, the mouse gaze's maths, against pixels and directions worked out by hand with
// the pinhole model (fx = fy = 500, cx = 320, cy = 240, 640 x 480; canvas pixels are K's plus
// half a pixel) and a forward-looking camera on the drone.

import { test } from "node:test";
import assert from "node:assert/strict";
import { cameraPose, directionAt, pixelOfDirection, pointerPosition, heldGaze } from "../../web/js/look.js";

const IDENTITY = { x: 0, y: 0, z: 0, w: 1 };
const calibration = { width: 640, height: 480, K: [500, 0, 320, 0, 500, 240, 0, 0, 1] };
// Camera axes in the body frame: x_c = -y_b, y_c = -z_b, z_c = x_b (see geometry.test.mjs).
const bodyFromCamera = { translation: { x: 0.1, y: 0, z: 0.05 }, rotation: { x: -0.5, y: 0.5, z: -0.5, w: 0.5 } };
const yaw = (deg) => ({ x: 0, y: 0, z: Math.sin((deg * Math.PI) / 360), w: Math.cos((deg * Math.PI) / 360) });
const body = (deg) => ({ translation: { x: 3, y: -1, z: 1.2 }, rotation: yaw(deg) });
const cameraAt = (deg) => ({ calibration, worldFromCamera: cameraPose(body(deg), bodyFromCamera), width: 640, height: 480 });

function near(actual, expected, what, tol = 1e-9) {
  for (const k of Object.keys(expected)) {
    assert.ok(Math.abs(actual[k] - expected[k]) <= tol, `${what}: ${k} = ${actual[k]}, expected ${expected[k]}`);
  }
}

test("cameraPose needs both transforms", () => {
  assert.equal(cameraPose(null, bodyFromCamera), null);
  assert.equal(cameraPose(body(0), null), null);
  near(cameraPose(body(0), bodyFromCamera).translation, { x: 3.1, y: -1, z: 1.25 }, "the camera's position");
});

test("directionAt: the principal point looks along the optical axis, (370.5, 215.5) along (0.2, -0.1, 2)", () => {
  const still = { calibration, worldFromCamera: { translation: { x: 0, y: 0, z: 0 }, rotation: IDENTITY }, width: 640, height: 480 };
  near(directionAt(still, 320.5, 240.5), { x: 0, y: 0, z: 1 }, "the principal point");
  const n = Math.hypot(0.2, -0.1, 2);
  near(directionAt(still, 370.5, 215.5), { x: 0.2 / n, y: -0.1 / n, z: 2 / n }, "(370, 215) in K's pixels");
  // On the drone at yaw 0 the optical axis is world +x; the pixel above the centre looks up.
  near(directionAt(cameraAt(0), 320.5, 240.5), { x: 1, y: 0, z: 0 }, "ahead");
  const up = directionAt(cameraAt(0), 320.5, 240.5 - 500);  // y_c = -1 at z_c = 1: 45 deg up
  near(up, { x: Math.SQRT1_2, y: 0, z: Math.SQRT1_2 }, "45 deg up");
  // Turned 90 deg left, ahead is world +y.
  near(directionAt(cameraAt(90), 320.5, 240.5), { x: 0, y: 1, z: 0 }, "ahead after a left turn");
});

test("pixelOfDirection: back to the pixel; off the image it is clamped; behind, at the nearer side", () => {
  const cam = cameraAt(20);
  for (const [x, y] of [[100.25, 50.5], [320.5, 240.5], [600, 400]]) {
    near(pixelOfDirection(cam, directionAt(cam, x, y)), { x, y }, `the round trip of (${x}, ${y})`);
  }
  // 45 deg to the right of yaw 20: x_c = 1 at z_c = 1, u = 500 + 320.5, clamped to 639.5.
  const right = { x: Math.cos((-25 * Math.PI) / 180), y: Math.sin((-25 * Math.PI) / 180), z: 0 };
  near(pixelOfDirection(cam, right), { x: 639.5, y: 240.5 }, "off the right edge");
  const behindLeft = { x: -Math.cos((20 * Math.PI) / 180), y: -Math.sin((20 * Math.PI) / 180) + 0.3, z: 0 };
  near(pixelOfDirection(cam, behindLeft), { x: 0.5, y: 240 }, "behind, to the left");
  const behindRight = { x: -1, y: -0.9, z: 0 };
  near(pixelOfDirection(cam, behindRight), { x: 639.5, y: 240 }, "behind, to the right");
});

test("pointerPosition: the canvas laid out at half size, clamped to the outer pixels' centres", () => {
  const rect = { left: 100, top: 50, width: 320, height: 240 };
  near(pointerPosition(260, 170, rect, 640, 480), { u: 0.5, v: 0.5, x: 320, y: 240 }, "the middle");
  near(pointerPosition(180, 110, rect, 640, 480), { u: 0.25, v: 0.25, x: 160, y: 120 }, "a quarter in");
  near(pointerPosition(100, 50, rect, 640, 480), { u: 0.5 / 640, v: 0.5 / 480, x: 0.5, y: 0.5 }, "the top-left corner");
  near(pointerPosition(900, 900, rect, 640, 480), { u: 1 - 0.5 / 640, v: 1 - 0.5 / 480, x: 639.5, y: 479.5 }, "beyond the bottom-right");
});

test("heldGaze: a held look stays on its world direction while the drone turns", () => {
  const pressed = { u: 0.5, v: 0.5 };
  const direction = directionAt(cameraAt(0), 320.5, 240.5);  // world +x
  const still = heldGaze(direction, pressed, cameraAt(0));
  near(still.pixel, { x: 320.5, y: 240.5 }, "before the turn");
  // The drone turns 10 deg left: +x is now 10 deg to the camera's right, at fx tan 10 deg.
  const turned = heldGaze(direction, pressed, cameraAt(10));
  const x = 320.5 + 500 * Math.tan((10 * Math.PI) / 180);
  near(turned.pixel, { x, y: 240.5 }, "after a 10 deg left turn");
  near(turned, { u: x / 640, v: 240.5 / 480 }, "the look sent");
  // And 10 deg right: to the left of the centre.
  near(heldGaze(direction, pressed, cameraAt(-10)).pixel, { x: 320.5 - 500 * Math.tan((10 * Math.PI) / 180), y: 240.5 }, "after a right turn");
});

test("heldGaze: without a held direction or without the camera it is the pressed point", () => {
  const pressed = { u: 0.3, v: 0.6 };
  assert.deepEqual(heldGaze(null, pressed, cameraAt(0)), { u: 0.3, v: 0.6, pixel: null });
  assert.deepEqual(heldGaze({ x: 1, y: 0, z: 0 }, pressed, null), { u: 0.3, v: 0.6, pixel: null });
});
