// web/js/ridge.js against independent solutions written here: a known linear map recovered
// exactly from noise-free data (λ = 0), the ridge solution against a Householder QR least-squares
// solve of the augmented system [Z; √λ I] w = [y; 0], the leave-one-out error against refitting
// without each row (Gaussian elimination with partial pivoting), and the bad inputs named.

import { test } from "node:test";
import assert from "node:assert/strict";
import { fitRidge, predictRidge, RidgeError, LAMBDAS } from "../../web/js/ridge.js";

// A seeded generator (mulberry32) and its normal deviates (Box-Muller).
function random(seed) {
  let a = seed >>> 0;
  const uniform = () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
  const normal = () => Math.sqrt(-2 * Math.log(1 - uniform())) * Math.cos(2 * Math.PI * uniform());
  return { uniform, normal };
}

// y = x B + c with B 4 x 2, features on different scales.
const B = [[0.8, -0.1], [0.05, 0.4], [-0.3, 0.25], [0.002, -0.004]];
const C = [0.5, 0.45];
const SCALES = [1, 0.2, 3, 100];
function dataset(n, noise, seed) {
  const r = random(seed);
  const X = [], Y = [];
  for (let i = 0; i < n; ++i) {
    const x = SCALES.map((s) => s * r.normal() + s * 0.3);
    X.push(x);
    Y.push(C.map((c, k) => c + x.reduce((s, xj, j) => s + xj * B[j][k], 0) + noise * r.normal()));
  }
  return { X, Y };
}

// The standardised features as ridge.js documents them (population standard deviation).
function standardised(X) {
  const n = X.length, p = X[0].length;
  const mean = [...Array(p)].map((_, j) => X.reduce((s, r) => s + r[j], 0) / n);
  const sd = [...Array(p)].map((_, j) => Math.sqrt(X.reduce((s, r) => s + (r[j] - mean[j]) ** 2, 0) / n));
  return X.map((r) => r.map((x, j) => (x - mean[j]) / sd[j]));
}

// Least squares min |A w - b| by Householder QR (A m x p, m >= p, full column rank).
function qrLeastSquares(A, b) {
  const m = A.length, p = A[0].length;
  const R = A.map((r) => [...r]);
  const y = [...b];
  for (let j = 0; j < p; ++j) {
    let norm = 0;
    for (let i = j; i < m; ++i) norm += R[i][j] ** 2;
    norm = Math.sqrt(norm);
    const alpha = R[j][j] > 0 ? -norm : norm;
    const v = new Array(m).fill(0);
    for (let i = j; i < m; ++i) v[i] = R[i][j];
    v[j] -= alpha;
    const vv = v.reduce((s, x) => s + x * x, 0);
    if (vv === 0) continue;
    for (let c = j; c < p; ++c) {
      let d = 0;
      for (let i = j; i < m; ++i) d += v[i] * R[i][c];
      for (let i = j; i < m; ++i) R[i][c] -= (2 * d * v[i]) / vv;
    }
    let d = 0;
    for (let i = j; i < m; ++i) d += v[i] * y[i];
    for (let i = j; i < m; ++i) y[i] -= (2 * d * v[i]) / vv;
  }
  const w = new Array(p).fill(0);
  for (let i = p - 1; i >= 0; --i) {
    let s = y[i];
    for (let c = i + 1; c < p; ++c) s -= R[i][c] * w[c];
    w[i] = s / R[i][i];
  }
  return w;
}

// A x = b by Gaussian elimination with partial pivoting.
function gaussSolve(A, b) {
  const n = A.length;
  const M = A.map((r, i) => [...r, b[i]]);
  for (let c = 0; c < n; ++c) {
    let pivot = c;
    for (let r = c + 1; r < n; ++r) if (Math.abs(M[r][c]) > Math.abs(M[pivot][c])) pivot = r;
    [M[c], M[pivot]] = [M[pivot], M[c]];
    for (let r = c + 1; r < n; ++r) {
      const f = M[r][c] / M[c][c];
      for (let k = c; k <= n; ++k) M[r][k] -= f * M[c][k];
    }
  }
  const x = new Array(n).fill(0);
  for (let r = n - 1; r >= 0; --r) {
    let s = M[r][n];
    for (let k = r + 1; k < n; ++k) s -= M[r][k] * x[k];
    x[r] = s / M[r][r];
  }
  return x;
}

test("noise-free data, λ = 0: the known map, to rounding", () => {
  const { X, Y } = dataset(40, 0, 7);
  const model = fitRidge(X, Y, { lambda: 0 });
  assert.equal(model.lambda, 0);
  // Back in the features' own units: B = W / sd, c = ȳ - mean · B.
  for (let j = 0; j < 4; ++j) {
    for (let k = 0; k < 2; ++k) {
      const b = model.weights[j][k] / model.scale[j];
      assert.ok(Math.abs(b - B[j][k]) < 1e-9, `B[${j}][${k}] = ${b}, expected ${B[j][k]}`);
    }
  }
  const r = random(99);
  for (let i = 0; i < 20; ++i) {
    const x = SCALES.map((s) => s * 2 * r.normal());
    const truth = C.map((c, k) => c + x.reduce((s, xj, j) => s + xj * B[j][k], 0));
    const got = predictRidge(model, x);
    for (let k = 0; k < 2; ++k) assert.ok(Math.abs(got[k] - truth[k]) < 1e-9, `prediction ${k} at ${x}: ${got[k]} vs ${truth[k]}`);
  }
});

test("noisy data: the ridge weights equal the augmented QR solve, and the fit is near the known map", () => {
  const { X, Y } = dataset(60, 0.01, 11);
  const Z = standardised(X);
  for (const lambda of [0.01, 1, 30]) {
    const model = fitRidge(X, Y, { lambda });
    for (let k = 0; k < 2; ++k) {
      const yMean = Y.reduce((s, r) => s + r[k], 0) / Y.length;
      const A = [...Z, ...Z[0].map((_, j) => Z[0].map((__, c) => (c === j ? Math.sqrt(lambda) : 0)))];
      const b = [...Y.map((r) => r[k] - yMean), ...Z[0].map(() => 0)];
      const w = qrLeastSquares(A, b);
      for (let j = 0; j < 4; ++j) {
        assert.ok(Math.abs(model.weights[j][k] - w[j]) < 1e-9 * Math.max(1, Math.abs(w[j])),
          `λ = ${lambda}: W[${j}][${k}] = ${model.weights[j][k]}, QR ${w[j]}`);
      }
      assert.ok(Math.abs(model.intercept[k] - yMean) < 1e-12, "the intercept is the output's mean");
    }
  }
  const chosen = fitRidge(X, Y);
  assert.ok(LAMBDAS.includes(chosen.lambda), `λ from the list (${chosen.lambda})`);
  assert.ok(chosen.lambda <= 0.1, `little noise: a small λ (${chosen.lambda})`);
  const r = random(5);
  let worst = 0;
  for (let i = 0; i < 50; ++i) {
    const x = SCALES.map((s) => s * r.normal());
    const truth = C.map((c, k) => c + x.reduce((s, xj, j) => s + xj * B[j][k], 0));
    const got = predictRidge(chosen, x);
    worst = Math.max(worst, ...got.map((g, k) => Math.abs(g - truth[k])));
  }
  assert.ok(worst < 0.02, `predictions within 0.02 of the map (noise sd 0.01): worst ${worst}`);
});

test("the leave-one-out error equals refitting without each row", () => {
  const { X, Y } = dataset(25, 0.05, 3);
  const Z = standardised(X);
  const lambda = 0.3;
  const model = fitRidge(X, Y, { lambdas: [lambda] });
  let sum = 0;
  for (let i = 0; i < Z.length; ++i) {
    const rows = Z.filter((_, r) => r !== i), ys = Y.filter((_, r) => r !== i);
    // [1, z] with the penalty on z only: the normal equations, solved by elimination.
    const D = rows.map((z) => [1, ...z]);
    const A = D[0].map((_, a) => D[0].map((__, b) => D.reduce((s, d) => s + d[a] * d[b], 0) + (a === b && a > 0 ? lambda : 0)));
    for (let k = 0; k < 2; ++k) {
      const w = gaussSolve(A, D[0].map((_, a) => D.reduce((s, d, r) => s + d[a] * ys[r][k], 0)));
      const fit = w[0] + Z[i].reduce((s, z, j) => s + z * w[j + 1], 0);
      sum += (Y[i][k] - fit) ** 2;
    }
  }
  const brute = Math.sqrt(sum / (Z.length * 2));
  assert.ok(Math.abs(model.looRms - brute) < 1e-9, `leave-one-out RMS ${model.looRms}, refitted ${brute}`);
  const chosen = fitRidge(X, Y, { lambdas: [1e-4, 0.3, 1000] });
  assert.ok(chosen.lambda !== 1000, "a huge λ (everything to the mean) is not the least leave-one-out error");
});

test("a constant feature gets no weight; a duplicated feature is singular without λ", () => {
  const { X, Y } = dataset(30, 0.01, 2);
  const withConstant = X.map((r) => [...r, 4.2]);
  const model = fitRidge(withConstant, Y);
  assert.equal(model.scale[4], 0);
  assert.deepEqual(predictRidge(model, [...X[0], 4.2]), predictRidge(model, [...X[0], -1e6]), "the constant column is ignored");
  const duplicated = X.map((r) => [...r, 2 * r[0]]);
  assert.throws(() => fitRidge(duplicated, Y, { lambda: 0 }), (e) => e instanceof RidgeError && /singular system/.test(e.message));
  assert.doesNotThrow(() => fitRidge(duplicated, Y, { lambda: 0.1 }), "λ > 0 makes it solvable");
});

test("bad inputs are named", () => {
  const { X, Y } = dataset(10, 0.01, 1);
  const fails = (f, pattern) => assert.throws(f, (e) => e instanceof RidgeError && pattern.test(e.message), String(pattern));
  fails(() => fitRidge([], []), /features: no rows/);
  fails(() => fitRidge(X.slice(0, 4), Y.slice(0, 4)), /too few samples: 4 for 4 features \(at least 5\)/);
  fails(() => fitRidge(X, Y.slice(1)), /10 feature rows but 9 output rows/);
  fails(() => fitRidge([...X.slice(0, 9), [1, 2, 3]], Y), /features: row 9 has 3 columns, row 0 has 4/);
  fails(() => fitRidge(X.map((r, i) => (i === 3 ? [r[0], NaN, r[2], r[3]] : r)), Y), /features: row 3, column 1 is not a finite number \(NaN\)/);
  fails(() => fitRidge(X, Y.map((r, i) => (i === 5 ? [r[0], Infinity] : r))), /outputs: row 5, column 1 is not a finite number/);
  fails(() => fitRidge(X, Y, { lambda: -1 }), /λ must be a finite number ≥ 0 \(-1\)/);
  const model = fitRidge(X, Y);
  fails(() => predictRidge(model, [1, 2, 3]), /expected 4 features, got 3/);
  fails(() => predictRidge(model, [1, 2, NaN, 4]), /feature 2 is not a finite number/);
});
