// Ridge regression from a feature vector to a few outputs (the webcam gaze's map from eye and
// head features to the FPV image's (u, v)). Pure functions, no DOM: importable from Node.
//
// Contract:
// - fitRidge(X, Y, options) fits one linear map: X is n rows of p features, Y n rows of k outputs.
//   Each feature is standardised (its mean removed, divided by its standard deviation over the n
//   rows; a constant feature is left at 0 and so gets no weight), each output centred (the
//   intercept is its mean and is not penalised), and the weights W (p x k) solve
//   (Zᵀ Z + λ I) W = Zᵀ (Y - ȳ) by Cholesky, Z the standardised features.
// - λ: options.lambda when given (0 allowed: ordinary least squares, which fails on a singular
//   Zᵀ Z); otherwise the value of options.lambdas (default LAMBDAS) with the least leave-one-out
//   error, computed exactly with the hat matrix's diagonal (e_i / (1 - h_ii)); the
//   standardisation uses all n rows. The model keeps λ and that error (looRms: the RMS over the
//   rows and outputs of the leave-one-out residuals; null when λ was given).
// - predictRidge(model, x) is the map at one feature vector.
// - Bad input throws a RidgeError saying what is wrong: no rows, rows of different lengths, a
//   feature or output that is not a finite number (its row and column), fewer rows than p + 1,
//   a negative or non-finite λ, a singular system.

export const LAMBDAS = [1e-6, 1e-4, 1e-3, 1e-2, 0.03, 0.1, 0.3, 1, 3, 10, 30, 100];

export class RidgeError extends Error {
  constructor(message) {
    super(message);
    this.name = "RidgeError";
  }
}

function checkMatrix(M, name) {
  if (!Array.isArray(M) || M.length === 0) throw new RidgeError(`${name}: no rows`);
  const width = Array.isArray(M[0]) ? M[0].length : -1;
  if (width < 1) throw new RidgeError(`${name}: row 0 is not a non-empty array`);
  M.forEach((row, i) => {
    if (!Array.isArray(row) || row.length !== width) {
      throw new RidgeError(`${name}: row ${i} has ${Array.isArray(row) ? row.length : "no"} columns, row 0 has ${width}`);
    }
    row.forEach((x, j) => {
      if (typeof x !== "number" || !Number.isFinite(x)) throw new RidgeError(`${name}: row ${i}, column ${j} is not a finite number (${x})`);
    });
  });
  return width;
}

// The Cholesky factor L (lower, row-major arrays) of a symmetric positive definite A, or a
// RidgeError when a pivot is not positive (relative to the diagonal's scale): A is singular.
export function cholesky(A) {
  const n = A.length;
  const L = A.map(() => new Array(n).fill(0));
  const scale = Math.max(...A.map((row, i) => Math.abs(row[i])), Number.MIN_VALUE);
  for (let i = 0; i < n; ++i) {
    for (let j = 0; j <= i; ++j) {
      let s = A[i][j];
      for (let k = 0; k < j; ++k) s -= L[i][k] * L[j][k];
      if (i === j) {
        if (!(s > scale * 1e-12)) throw new RidgeError(`singular system: pivot ${i} is ${s.toExponential(2)} (a feature is a combination of others; use λ > 0)`);
        L[i][i] = Math.sqrt(s);
      } else {
        L[i][j] = s / L[j][j];
      }
    }
  }
  return L;
}

// Solves L Lᵀ x = b for one right-hand side.
export function choleskySolve(L, b) {
  const n = L.length;
  const y = new Array(n);
  for (let i = 0; i < n; ++i) {
    let s = b[i];
    for (let k = 0; k < i; ++k) s -= L[i][k] * y[k];
    y[i] = s / L[i][i];
  }
  const x = new Array(n);
  for (let i = n - 1; i >= 0; --i) {
    let s = y[i];
    for (let k = i + 1; k < n; ++k) s -= L[k][i] * x[k];
    x[i] = s / L[i][i];
  }
  return x;
}

function standardise(X) {
  const n = X.length, p = X[0].length;
  const mean = new Array(p).fill(0), scale = new Array(p).fill(0);
  for (const row of X) row.forEach((x, j) => { mean[j] += x / n; });
  for (const row of X) row.forEach((x, j) => { scale[j] += (x - mean[j]) ** 2 / n; });
  for (let j = 0; j < p; ++j) {
    const sd = Math.sqrt(scale[j]);
    scale[j] = sd > 1e-12 * Math.max(1, Math.abs(mean[j])) ? sd : 0;  // 0: a constant feature
  }
  const Z = X.map((row) => row.map((x, j) => (scale[j] ? (x - mean[j]) / scale[j] : 0)));
  return { mean, scale, Z };
}

// W (p x k) and the factor of Zᵀ Z + λ I for one λ.
function solveFor(ZtZ, ZtY, lambda) {
  const A = ZtZ.map((row, i) => row.map((a, j) => a + (i === j ? lambda : 0)));
  const L = cholesky(A);
  const k = ZtY[0].length;
  const columns = [];
  for (let c = 0; c < k; ++c) columns.push(choleskySolve(L, ZtY.map((row) => row[c])));
  return { W: ZtY.map((_, j) => columns.map((col) => col[j])), L };
}

function looRms(Z, Yc, W, L) {
  const n = Z.length, k = Yc[0].length;
  let sum = 0;
  for (let i = 0; i < n; ++i) {
    const z = Z[i];
    const Az = choleskySolve(L, z);
    const h = 1 / n + z.reduce((s, zj, j) => s + zj * Az[j], 0);
    if (!(1 - h > 1e-9)) return Infinity;  // the row alone decides its fit: it cannot be left out
    for (let c = 0; c < k; ++c) {
      const fit = z.reduce((s, zj, j) => s + zj * W[j][c], 0);
      sum += ((Yc[i][c] - fit) / (1 - h)) ** 2;
    }
  }
  return Math.sqrt(sum / (n * k));
}

export function fitRidge(X, Y, { lambda = null, lambdas = LAMBDAS } = {}) {
  const p = checkMatrix(X, "features");
  const k = checkMatrix(Y, "outputs");
  const n = X.length;
  if (Y.length !== n) throw new RidgeError(`${n} feature rows but ${Y.length} output rows`);
  if (n < p + 1) throw new RidgeError(`too few samples: ${n} for ${p} features (at least ${p + 1})`);
  const candidates = lambda === null ? lambdas : [lambda];
  if (!Array.isArray(candidates) || candidates.length === 0) throw new RidgeError("no λ to try");
  for (const l of candidates) {
    if (typeof l !== "number" || !Number.isFinite(l) || l < 0) throw new RidgeError(`λ must be a finite number ≥ 0 (${l})`);
  }
  const { mean, scale, Z } = standardise(X);
  const intercept = new Array(k).fill(0);
  for (const row of Y) row.forEach((y, c) => { intercept[c] += y / n; });
  const Yc = Y.map((row) => row.map((y, c) => y - intercept[c]));
  const ZtZ = Array.from({ length: p }, (_, a) => Array.from({ length: p }, (__, b) => Z.reduce((s, z) => s + z[a] * z[b], 0)));
  const ZtY = Array.from({ length: p }, (_, a) => Array.from({ length: k }, (__, c) => Z.reduce((s, z, i) => s + z[a] * Yc[i][c], 0)));
  let best = null;
  let lastError = null;
  for (const l of candidates) {
    let solved;
    try {
      solved = solveFor(ZtZ, ZtY, l);
    } catch (err) {
      lastError = err;
      continue;
    }
    const loo = lambda === null ? looRms(Z, Yc, solved.W, solved.L) : null;
    if (!best || loo < best.loo) best = { lambda: l, W: solved.W, loo };
  }
  if (!best) throw lastError;
  return { mean, scale, weights: best.W, intercept, lambda: best.lambda, looRms: best.loo, samples: n, features: p, outputs: k };
}

export function predictRidge(model, x) {
  if (!Array.isArray(x) || x.length !== model.features) {
    throw new RidgeError(`expected ${model.features} features, got ${Array.isArray(x) ? x.length : typeof x}`);
  }
  x.forEach((v, j) => {
    if (typeof v !== "number" || !Number.isFinite(v)) throw new RidgeError(`feature ${j} is not a finite number (${v})`);
  });
  const out = [...model.intercept];
  for (let j = 0; j < model.features; ++j) {
    if (!model.scale[j]) continue;
    const z = (x[j] - model.mean[j]) / model.scale[j];
    for (let c = 0; c < model.outputs; ++c) out[c] += z * model.weights[j][c];
  }
  return out;
}
