// The mouse gaze's maths (pure functions, no DOM): where a press on the FPV canvas looks, and the
// held look, which keeps the look on its direction in the world while the drone turns, as an eye
// holds a fixation (the vestibulo-ocular reflex), so that the cursor need not chase a gate the
// drone turns towards.
//
// Conventions (geometry.js): the camera frame has z forward, x right, y down; K's principal point
// puts pixel centres on whole numbers, while canvas pixels count from the top-left corner of the
// top-left pixel (hence the 0.5s). A camera is {calibration (foxglove.CameraCalibration, K
// row-major), worldFromCamera (a transform), width, height (canvas pixels)}.

import { compose, conjugate, rotate } from "./geometry.js";

// The camera's pose in the world from /tf's world -> body and body -> fpv, or null while either
// is missing.
export function cameraPose(worldFromBody, bodyFromCamera) {
  return worldFromBody && bodyFromCamera ? compose(worldFromBody, bodyFromCamera) : null;
}

// The unit world direction of the ray through canvas pixel (x, y).
export function directionAt(camera, x, y) {
  const K = camera.calibration.K;
  const d = { x: (x - 0.5 - K[2]) / K[0], y: (y - 0.5 - K[5]) / K[4], z: 1 };
  const r = rotate(camera.worldFromCamera.rotation, d);
  const n = Math.hypot(r.x, r.y, r.z);
  return { x: r.x / n, y: r.y / n, z: r.z / n };
}

// The canvas pixel where a world direction appears, clamped to the outer pixels' half-way
// lines [0.5, size - 0.5]; a direction behind the camera (or at right angles to its axis) goes to
// the middle of the nearer side.
export function pixelOfDirection(camera, dir) {
  const K = camera.calibration.K;
  const c = rotate(conjugate(camera.worldFromCamera.rotation), dir);
  const { width, height } = camera;
  let x, y;
  if (c.z > 1e-3) {
    x = (K[0] * c.x) / c.z + K[2] + 0.5;
    y = (K[4] * c.y) / c.z + K[5] + 0.5;
  } else {
    x = c.x >= 0 ? width : 0;
    y = height / 2;
  }
  return { x: Math.min(width - 0.5, Math.max(0.5, x)), y: Math.min(height - 0.5, Math.max(0.5, y)) };
}

// A pointer at (clientX, clientY) over a canvas of `width` x `height` pixels laid out in `rect`
// (getBoundingClientRect): its normalised image coordinates (u, v in 0..1, origin top-left) and
// canvas pixels (x, y). Clamped to the outer pixels' centres: the image's very edge (u = 0 or 1)
// lies outside its pixels, and the runtime reads a gaze there as off the image (it hovers).
export function pointerPosition(clientX, clientY, rect, width, height) {
  const du = 0.5 / width, dv = 0.5 / height;
  const u = Math.min(1 - du, Math.max(du, (clientX - rect.left) / rect.width));
  const v = Math.min(1 - dv, Math.max(dv, (clientY - rect.top) / rect.height));
  return { u, v, x: u * width, y: v * height };
}

// The look to send now. direction: the held look's world direction (null when the look is not
// held); pressed: {u, v} where the pointer pressed; camera: the camera now, or null while its
// calibration or pose is missing. Returns {u, v, pixel}: with a held direction and a camera, where
// that direction appears now (pixel: its canvas pixel); otherwise the pressed point (pixel null).
export function heldGaze(direction, pressed, camera) {
  if (!direction || !camera) return { u: pressed.u, v: pressed.v, pixel: null };
  const pixel = pixelOfDirection(camera, direction);
  return { u: pixel.x / camera.width, v: pixel.y / camera.height, pixel };
}
