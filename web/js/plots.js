// Strip charts (uPlot, served from web/node_modules) over the last minute of the flight's
// simulation clock: speed against desired speed, clearance (the true one of the vehicle state and
// the planner's own figure for its trajectory), and the replan's time (wall and CPU, and the CPU
// time of its two costly stages). A flight that starts
// again (its clock runs backwards) clears them. Its root is the plots' box; it reads vehicle and
// planStats from the store.

import uPlot from "uplot";

const WINDOW_S = 60;

function axisStyle() {
  return { stroke: "#9aa0a6", font: "11px system-ui", grid: { stroke: "#2a2e35", width: 1 }, ticks: { stroke: "#2a2e35", width: 1 } };
}

class Strip {
  // xAxis: whether this strip shows the time axis (the bottom one does; they share it).
  // range(min, max) -> [lo, hi] of the y axis (a fixed floor keeps noise near zero from filling it).
  constructor(target, title, series, unit, height, xAxis, range, window) {
    this.columns = [[], ...series.map(() => [])];
    this.dirty = false;
    const label = document.createElement("div");
    label.className = "plot-label";
    label.textContent = title;
    target.append(label);
    this.plot = new uPlot(
      {
        width: Math.max(200, target.clientWidth),
        height: height(xAxis),
        legend: { show: false },
        cursor: { show: false },
        scales: { x: { time: false, range: () => window() }, y: { range: (u, min, max) => range(min ?? 0, max ?? 0) } },
        axes: [
          { ...axisStyle(), show: xAxis, size: 22, values: (u, v) => v.map((s) => `${+s.toFixed(1)} s`) },
          { ...axisStyle(), size: 62, values: (u, v) => v.map((s) => `${+s.toFixed(2)} ${unit}`) },
        ],
        series: [{ label: "t" }, ...series.map((s) => ({ spanGaps: false, width: 1.5, points: { show: false }, ...s }))],
      },
      this.columns,
      target,
    );
    this.target = target;
    this.height = () => height(xAxis);
  }

  push(t, values) {
    const x = this.columns[0];
    if (x.length && t < x[x.length - 1]) this.clear();
    x.push(t);
    values.forEach((v, i) => this.columns[i + 1].push(v === undefined ? null : v));
    while (x.length && x[0] < t - WINDOW_S) this.columns.forEach((c) => c.shift());
    this.dirty = true;
  }

  clear() {
    this.columns.forEach((c) => (c.length = 0));
    this.dirty = true;
  }

  flush() {
    if (!this.dirty) return;
    this.dirty = false;
    this.plot.setData(this.columns);
  }

  resize() {
    this.plot.setSize({ width: Math.max(200, this.target.clientWidth), height: this.height() });
  }

  dispose() {
    this.plot.destroy();
  }
}

export class Plots {
  constructor(root, store) {
    const container = root;
    this.root = root;
    // Three strips share the panel's height; the bottom one also carries the time axis (22 px).
    // One time window for all three (the last minute of the flight's clock), so that they line up.
    const window = () => [Math.max(0, this.now - WINDOW_S), Math.max(this.now, 5)];
    this.now = 0;
    const height = (xAxis) => Math.max(50, Math.floor((container.clientHeight - 26) / 3)) + (xAxis ? 22 : 0);
    const box = (name) => {
      const d = document.createElement("div");
      d.className = "plot";
      d.dataset.plot = name;
      container.append(d);
      return d;
    };
    this.speed = new Strip(box("speed"), "Speed (blue) and desired speed (orange), m/s", [
      { label: "speed", stroke: "#4fc3f7" },
      { label: "desired", stroke: "#ffb74d", dash: [6, 4] },
    ], "m/s", height, false, (min, max) => [0, Math.max(2, max * 1.1)], window);
    this.clearance = new Strip(box("clearance"), "Clearance: true (green), the plan's on the map (violet), m", [
      { label: "true", stroke: "#66bb6a" },
      { label: "plan (map)", stroke: "#ce93d8" },
    ], "m", height, false, (min, max) => [Math.min(0, min), Math.max(1, max * 1.1)], window);
    // Wall time grows with the machine's load; the replanning thread's CPU time is the planner's
    // own work, so the two apart say whether the planner or the machine is slow. The stages are
    // drawn in CPU time, which keeps its meaning on a busy machine.
    this.solve = new Strip(box("solve"), "Replan ms: wall (red), CPU (green): ESDF (violet) + optimise (blue)", [
      { label: "wall", stroke: "#ef9a9a" },
      { label: "CPU", stroke: "#a5d6a7" },
      { label: "ESDF CPU", stroke: "#ce93d8" },
      { label: "optimise CPU", stroke: "#90caf9" },
    ], "ms", height, true, (min, max) => [0, Math.max(5, max * 1.1)], window);
    this.strips = [this.speed, this.clearance, this.solve];
    this.resizer = new ResizeObserver(() => this.strips.forEach((s) => s.resize()));
    this.resizer.observe(container);
    this.flusher = setInterval(() => this.strips.forEach((s) => s.flush()), 250);  // 4 Hz redraws are plenty
    this.lastStateT = -Infinity;
    this.planClearance = null;
    this.unsubscribe = store.subscribe((s, changed) => {
      if (changed.has("vehicle") && s.vehicle) this.vehicleState(s.vehicle);
      if (changed.has("planStats") && s.planStats) this.planStats(s.planStats);
    }, ["vehicle", "planStats"]);
  }

  clear() {
    this.strips.forEach((s) => s.clear());
  }

  dispose() {
    this.unsubscribe();
    clearInterval(this.flusher);
    this.resizer.disconnect();
    this.strips.forEach((s) => s.dispose());
    this.root.replaceChildren();
  }

  vehicleState(s) {
    if (s.t < this.lastStateT - 1e-9) {  // a new flight
      this.strips.forEach((x) => x.clear());
      this.lastStateT = -Infinity;
    }
    if (s.t - this.lastStateT < 0.099 && s.t >= this.lastStateT) return;  // 10 Hz of the 50 Hz state
    this.lastStateT = s.t;
    this.now = s.t;
    this.speed.push(s.t, [s.speed, s.desired_speed]);
    this.clearance.push(s.t, [s.clearance === null || s.clearance === undefined ? null : Math.min(s.clearance, 5), this.planClearance]);
  }

  planStats(p) {
    // Held until the next replan; shown up to 5 m (the planner reports a large figure when its
    // window holds no obstacle at all).
    this.planClearance = p.status === "planned" && p.min_clearance !== null ? Math.min(p.min_clearance, 5) : null;
    const total = (p.esdf_ms ?? 0) + (p.intent_ms ?? 0) + (p.optimize_ms ?? 0);
    this.solve.push(p.t, [total, p.cpu_ms ?? null, p.esdf_cpu_ms ?? null, p.optimize_cpu_ms ?? null]);
  }
}
