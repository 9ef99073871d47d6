// The training panel: an instructor begins a volunteer's program (scenario, gaze or RC-only
// intent, perception-aware on or off, the practice runs then the recorded trials: three each by
// default, as in the paper), flies it run by run, and reads the results, which the server keeps
// (training-results.jsonl) and exports as CSV (/training/results.csv). Services: training_begin,
// training_next, training_abort, training_end, training_status, training_results; the channel
// /training/status tells every console of a change.
//
// Its root is the training tab. call(name, request) calls a service (a promise); onMessage(text,
// bad) and onStatus(status) tell the console of its messages and of each status.

function tableRow(cells, className = "") {
  const tr = document.createElement("tr");
  tr.className = className;
  tr.replaceChildren(...cells.map((c) => Object.assign(document.createElement("td"), { textContent: c })));
  return tr;
}

// The run's flight recording (MCAP), downloadable; "–" when it was not recorded.
function recordingCell(file) {
  const td = document.createElement("td");
  if (!file) {
    td.textContent = "–";
    return td;
  }
  const a = Object.assign(document.createElement("a"), {
    href: `recordings/download?file=${encodeURIComponent(file)}`, textContent: "mcap", title: file,
  });
  a.setAttribute("download", file);
  td.append(a);
  return td;
}

const fmt = (v, digits = 2, unit = "") => (v === null || v === undefined ? "–" : `${Number(v).toFixed(digits)}${unit}`);

export class TrainingPanel {
  constructor(root, { call, onMessage, onStatus }) {
    this.root = root;
    this.callService = call;
    this.onMessage = onMessage ?? (() => {});
    this.onStatus = onStatus ?? (() => {});
    this.status = null;
    this.rows = [];
    this.summary = [];
    this.el = (selector) => root.querySelector(selector);
    this.listeners = new AbortController();
    const signal = this.listeners.signal;
    this.form = this.el("#training-form");
    this.form.addEventListener("submit", (e) => {
      e.preventDefault();
      this.begin();
    }, { signal });
    this.el("#training-next").addEventListener("click", () => this.next(), { signal });
    this.el("#training-abort").addEventListener("click", () => this.abort(), { signal });
    this.el("#training-end").addEventListener("click", () => this.end(), { signal });
  }

  dispose() {
    this.listeners.abort();
  }

  message(text, bad = false) {
    const m = this.el("#training-message");
    m.textContent = text;
    m.className = bad ? "bad" : "muted";
    this.onMessage(text, bad);
  }

  setScenarios(names, current) {
    const select = this.form.elements.scenario;
    if (select.options.length === names.length) return;
    select.replaceChildren(...names.map((n) => new Option(n, n, false, n === current)));
  }

  async call(name, request = {}) {
    try {
      return await this.callService(name, request);
    } catch (err) {
      this.message(err.message, true);
      return null;
    }
  }

  async begin() {
    const f = this.form.elements;
    if (!f.consent.checked) return this.message("The volunteer's consent is needed before a program records gaze.", true);
    const request = {
      volunteer: f.volunteer.value.trim(),
      scenario: f.scenario.value,
      intent: f.intent.value,
      perception_aware: f.perception_aware.checked,
      practice: Number(f.practice.value),
      trials: Number(f.trials.value),
    };
    if (f.time_limit_s.value !== "") request.time_limit_s = Number(f.time_limit_s.value);
    // Kept in each run's recording (its metadata): how and when consent was given.
    request.consent = `confirmed in the console at ${new Date().toISOString()}`;
    const reply = await this.call("training_begin", request);
    if (!reply) return;
    this.message(reply.message ?? "program begun");
    await this.refresh();
  }

  async next() {
    if (!this.status?.active || this.status.running || this.status.complete) return;
    const reply = await this.call("training_next");
    if (reply) this.message(reply.message ?? "run started");
    await this.refresh();
  }

  async abort() {
    const reply = await this.call("training_abort");
    if (reply) this.message(reply.message ?? "aborted");
    await this.refresh();
  }

  async end() {
    const reply = await this.call("training_end");
    if (reply) this.message(reply.message ?? "program ended");
    await this.refresh();
  }

  // The status (from the channel or the service) and then the results of its volunteer.
  async refresh() {
    const s = await this.call("training_status");
    if (s) this.showStatus(s);
    await this.loadResults();
  }

  showStatus(s) {
    const changed = JSON.stringify(s.last) !== JSON.stringify(this.status?.last);
    this.status = s;
    const active = !!s.active;
    this.el("#training-progress").hidden = !active;
    this.form.querySelector("#training-begin").textContent = active ? "Begin a new program" : "Begin program";
    const what = this.el("#training-what");
    if (active) {
      const p = s.program;
      const mode = `${p.intent === "rc" ? "RC-only" : "gaze"} intent, perception-aware ${p.perception_aware ? "on" : "off"}` +
        (p.time_limit_s ? `, ${p.time_limit_s} s limit` : "");
      const now = s.running
        ? `flying ${s.phase} ${s.index} of ${s.phase === "practice" ? p.practice : p.trials}`
        : s.complete
          ? "program complete"
          : s.next
            ? `next: ${s.next.phase} ${s.next.index} of ${s.next.phase === "practice" ? p.practice : p.trials}`
            : "";
      what.textContent = `${p.volunteer} · ${p.scenario} · ${mode} · practice ${s.practice_done}/${p.practice}, trials ${s.trials_done}/${p.trials} · ${now}`;
      this.el("#training-next").disabled = s.running || s.complete;
      this.el("#training-abort").disabled = !s.running;
    }
    const volunteer = active ? s.program.volunteer : this.form.elements.volunteer.value.trim();
    const link = this.el("#csv-volunteer");
    link.href = volunteer ? `training/results.csv?volunteer=${encodeURIComponent(volunteer)}` : "training/results.csv";
    link.textContent = volunteer ? `CSV (${volunteer})` : "CSV";
    this.onStatus(s);
    if (changed) this.loadResults();
  }

  async loadResults() {
    const volunteer = this.status?.active ? this.status.program.volunteer : undefined;
    const r = await this.call("training_results", volunteer ? { volunteer } : {});
    if (!r) return;
    this.rows = r.rows ?? [];
    this.summary = r.summary ?? [];
    this.renderResults();
  }

  renderResults() {
    const body = this.el("#results tbody");
    body.replaceChildren(...this.rows.slice().reverse().map((row) => {
      const tr = tableRow([
        `${row.volunteer} ${row.phase} ${row.index}`,
        row.end,
        row.success_rate === null ? "–" : `${row.passed}/${row.total}`,
        fmt(row.topological_stability, 2),
        fmt(row.finish_time_s, 1, " s"),
        String(row.collisions),
        fmt(row.first_seen_m, 2, " m"),
      ], row.phase === "trial" ? "trial" : "practice");
      tr.append(recordingCell(row.recording));
      return tr;
    }));
    this.el("#summary tbody").replaceChildren(...this.summary.map((v) => tableRow([
      v.volunteer,
      String(v.trials),
      fmt(v.success_rate_mean, 2),
      fmt(v.stability_mean, 2),
      fmt(v.finish_time_mean_s, 1, " s"),
      String(v.collisions_total),
      fmt(v.first_seen_mean_m, 2, " m"),
    ])));
  }
}
