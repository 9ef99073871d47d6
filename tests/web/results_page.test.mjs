// web/js/results_page.js's pure helpers: the numbers as gpa-eval prints them (three significant
// digits), intervals, the operator budget in words, and the metrics table built from an
// experiments-service entry (the shape gpa-server's listExperiments gives for a data.json).

import { test } from "node:test";
import assert from "node:assert/strict";
import { formatNumber, intervalText, budgetText, metricTable } from "../../web/js/results_page.js";

test("numbers keep three significant digits; none is a dash", () => {
  assert.equal(formatNumber(1.30412), "1.3");
  assert.equal(formatNumber(-0.09751), "-0.0975");
  assert.equal(formatNumber(63.14), "63.1");
  assert.equal(formatNumber(100), "100");
  assert.equal(formatNumber(null), "–");
  assert.equal(formatNumber(Number.NaN), "–");
});

test("an interval shows its bounds; a single value only its mean", () => {
  assert.equal(intervalText({ mean: 2.78, low: 2.712, high: 2.851, n: 10 }), "2.78 [2.71, 2.85]");
  assert.equal(intervalText({ mean: 7.5, n: 1 }), "7.5");
  assert.equal(intervalText(undefined), "–");
});

test("the budget reads as the report's line", () => {
  assert.equal(budgetText({ direction_bias_deg: 1, direction_bias_s: 0.8, direction_jitter_deg: 1, reaction_s: 0.22,
                            lag_s: 0.15, lead_s: 1.5, give_up_s: 6 }),
               "Operator error budget (every arm): direction 1° wandering (0.8 s) + 1° jitter, reaction 0.22 s, " +
               "lag 0.15 s, lead 1.5 s, gives up after 6 s.");
  assert.equal(budgetText({}), "");
});

test("the table has a column per arm, the difference and the paper", () => {
  const experiment = {
    arms: [{ label: "PA (ours)" }, { label: "NoPA" }],
    metrics: [
      { metric: "first seen SO1", unit: "m", paper: "PA sees them earlier (Fig. 12)",
        arms: [{ arm: "PA (ours)", mean: 2.8, low: 2.7, high: 2.9, n: 10 }, { arm: "NoPA", mean: 2.9, low: 2.8, high: 3.0, n: 10 }],
        difference: { mean: -0.1, low: -0.18, high: -0.02, n: 10 } },
      { metric: "T (finish)", unit: "s", paper: "not given",
        arms: [{ arm: "PA (ours)", mean: 40, n: 1 }] },  // NoPA had no value at all
    ],
  };
  const { head, rows } = metricTable(experiment);
  assert.deepEqual(head, ["metric", "PA (ours)", "NoPA", "difference", "paper"]);
  assert.deepEqual(rows.map((r) => r.map((c) => c.text)), [
    ["first seen SO1 (m)", "2.8 [2.7, 2.9]", "2.9 [2.8, 3]", "-0.1 [-0.18, -0.02]", "PA sees them earlier (Fig. 12)"],
    ["T (finish) (s)", "40", "–", "–", "not given"],
  ]);
  assert.equal(rows[0][1].title, "10 trials");
  assert.equal(rows[1][2].title, "no value");
});

test("without paired arms there is no difference column", () => {
  const { head } = metricTable({ arms: [{ label: "a" }, { label: "b" }],
                                 metrics: [{ metric: "S", unit: "%", paper: "", arms: [] }] });
  assert.deepEqual(head, ["metric", "a", "b", "paper"]);
});
