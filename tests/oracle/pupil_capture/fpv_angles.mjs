// Angles in the FPV camera's field of view, from a foxglove.CameraCalibration's K alone (the
// pinhole model written here, not taken from the server or the console): the truth of the eye
// tracker validation's figures in the oracle and browser tests.

// The angle (degrees) between the rays of two FPV pixels, from the calibration's K alone.
export function rayAngleDeg(k, [x0, y0], [x1, y1]) {
  const [fx, , cx, , fy, cy] = k.K;
  const ray = (x, y) => {
    const r = [(x - cx) / fx, (y - cy) / fy, 1];
    const n = Math.hypot(...r);
    return r.map((c) => c / n);
  };
  const a = ray(x0, y0), b = ray(x1, y1);
  return (Math.acos(Math.min(1, a[0] * b[0] + a[1] * b[1] + a[2] * b[2])) * 180) / Math.PI;
}

// The pixel centre of a normalised image point (u W - 0.5, v H - 0.5).
export const pixelOf = (k, u, v) => [u * k.width - 0.5, v * k.height - 0.5];

// Where an eye looking at a world point looks on the FPV panel (0..1, origin bottom-left, as a
// Pupil surface): the point's pixel, or, when it is behind the camera or outside the image, the
// image's edge towards it. worldFromBody (/tf) and bodyFromCamera (/tf_static) are
// foxglove.FrameTransforms (parent -> child: the child's pose in the parent; the optical frame has
// z forward, x right, y down), k a foxglove.CameraCalibration: the projection is written here from
// the pinhole model and those definitions, not taken from the server or the console.
export function lookAtPoint(worldFromBody, bodyFromCamera, k, point) {
  const inBody = rotate(conjugate(worldFromBody.rotation), sub3(point, vec(worldFromBody.translation)));
  const c = rotate(conjugate(bodyFromCamera.rotation), sub3(inBody, vec(bodyFromCamera.translation)));
  const [fx, , cx, , fy, cy] = k.K;
  const W = k.width, H = k.height;
  let u, v;
  if (c[2] > 0.05) {
    u = fx * (c[0] / c[2]) + cx;
    v = fy * (c[1] / c[2]) + cy;
  } else {  // behind: the side edge towards it
    u = c[0] >= 0 ? W : 0;
    v = H / 2;
  }
  const du = u - W / 2, dv = v - H / 2;
  const s = Math.min(1, (W / 2 - 1) / Math.max(Math.abs(du), 1e-9), (H / 2 - 1) / Math.max(Math.abs(dv), 1e-9));
  return { x: (W / 2 + du * s) / W, y: 1 - (H / 2 + dv * s) / H };
}

function rotate(q, v) {  // the unit quaternion {x, y, z, w} applied to v = [x, y, z]
  const [x, y, z] = v;
  const tx = 2 * (q.y * z - q.z * y), ty = 2 * (q.z * x - q.x * z), tz = 2 * (q.x * y - q.y * x);
  return [x + q.w * tx + (q.y * tz - q.z * ty), y + q.w * ty + (q.z * tx - q.x * tz), z + q.w * tz + (q.x * ty - q.y * tx)];
}
const conjugate = (q) => ({ x: -q.x, y: -q.y, z: -q.z, w: q.w });
const sub3 = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const vec = (t) => [t.x, t.y, t.z];
