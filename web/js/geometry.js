// Small rigid-body helpers for the console (pure functions, no three.js): quaternions as
// {x, y, z, w} (Foxglove's field names), transforms as {translation, rotation}, and the pinhole
// projection of a foxglove.CameraCalibration. Conventions (planner/geometry/camera.hpp): the
// camera frame has z forward, x right, y down; K's principal point puts pixel centres on whole
// numbers (ROS), while canvases and Foxglove's ImageAnnotations count from the top-left corner of
// the top-left pixel: hence the + 0.5 in project().

export function rotate(q, v) {
  // v' = q v q*, expanded (t = 2 q_vec x v; v' = v + w t + q_vec x t).
  const tx = 2 * (q.y * v.z - q.z * v.y);
  const ty = 2 * (q.z * v.x - q.x * v.z);
  const tz = 2 * (q.x * v.y - q.y * v.x);
  return {
    x: v.x + q.w * tx + (q.y * tz - q.z * ty),
    y: v.y + q.w * ty + (q.z * tx - q.x * tz),
    z: v.z + q.w * tz + (q.x * ty - q.y * tx),
  };
}

export function conjugate(q) {
  return { x: -q.x, y: -q.y, z: -q.z, w: q.w };
}

export function multiply(a, b) {
  return {
    w: a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
    x: a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
    y: a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
    z: a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
  };
}

// parent_from_child applied to a point in the child frame.
export function apply(t, p) {
  const r = rotate(t.rotation, p);
  return { x: r.x + t.translation.x, y: r.y + t.translation.y, z: r.z + t.translation.z };
}

export function inverse(t) {
  const qi = conjugate(t.rotation);
  const r = rotate(qi, t.translation);
  return { translation: { x: -r.x, y: -r.y, z: -r.z }, rotation: qi };
}

export function compose(a, b) {  // a_from_b * b_from_c = a_from_c
  return { translation: apply(a, b.translation), rotation: multiply(a.rotation, b.rotation) };
}

// The canvas pixel of a world point, or null when behind the camera. worldFromCamera: a transform;
// calibration: foxglove.CameraCalibration (K row-major).
export function project(calibration, worldFromCamera, p) {
  const c = apply(inverse(worldFromCamera), p);
  if (!(c.z > 1e-6)) return null;
  const K = calibration.K;
  return { x: (K[0] * c.x) / c.z + K[2] + 0.5, y: (K[4] * c.y) / c.z + K[5] + 0.5, depth: c.z };
}

// Yaw (rad, about world z) of a body quaternion: where its x axis points in the horizontal plane.
export function yawOf(q) {
  const f = rotate(q, { x: 1, y: 0, z: 0 });
  return Math.atan2(f.y, f.x);
}
