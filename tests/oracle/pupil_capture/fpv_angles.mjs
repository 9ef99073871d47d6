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
