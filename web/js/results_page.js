// The experiments page (results.html): lists the `gpa-eval experiment` runs that gpa-server's
// `experiments` service finds, and shows the chosen one (the URL's #name, else the newest): its
// preset, seeds and operator error budget, every metric of every arm as a mean with its 95 %
// interval beside the paper's own result, and its SVG plots (GET /experiments/file).
// The pure helpers (formatNumber, intervalText, budgetText, metricTable) need no DOM.

import { FoxgloveClient } from "./protocol.js";

// Three significant digits, as gpa-eval prints them; "–" for none.
export function formatNumber(x) {
  if (x === null || x === undefined || !Number.isFinite(x)) return "–";
  return String(Number(x.toPrecision(3)));
}

// "1.3 [1.29, 1.32]", or the mean alone when there is no interval (fewer than two values).
export function intervalText({ mean, low, high } = {}) {
  if (mean === undefined || mean === null) return "–";
  if (low === undefined || low === null || high === undefined || high === null) return formatNumber(mean);
  return `${formatNumber(mean)} [${formatNumber(low)}, ${formatNumber(high)}]`;
}

// The operator error budget every arm shared, in words (data.json's operator_config.budget).
export function budgetText(b) {
  if (!b || Object.keys(b).length === 0) return "";
  const parts = [];
  if (b.direction_bias_deg !== undefined)
    parts.push(`direction ${formatNumber(b.direction_bias_deg)}° wandering (${formatNumber(b.direction_bias_s)} s)` +
               ` + ${formatNumber(b.direction_jitter_deg)}° jitter`);
  for (const [key, label] of [["reaction_s", "reaction"], ["lag_s", "lag"], ["lead_s", "lead"], ["give_up_s", "gives up after"]])
    if (b[key] !== undefined) parts.push(`${label} ${formatNumber(b[key])} s`);
  return `Operator error budget (every arm): ${parts.join(", ")}.`;
}

// The metrics table of an experiment: {head: [..], rows: [[{text, title?, cls?}, ..], ..]}.
// Columns: the metric and unit, each arm, the paired difference (when any metric has one), the
// paper's result.
export function metricTable(experiment) {
  const arms = (experiment.arms ?? []).map((a) => a.label);
  const metrics = experiment.metrics ?? [];
  const withDifference = metrics.some((m) => m.difference);
  const head = ["metric", ...arms, ...(withDifference ? ["difference"] : []), "paper"];
  const rows = metrics.map((m) => {
    const unit = m.unit ? ` (${m.unit})` : "";
    const row = [{ text: `${m.metric}${unit}` }];
    for (const label of arms) {
      const a = (m.arms ?? []).find((x) => x.arm === label);
      row.push({ text: intervalText(a), title: a ? `${a.n} trials` : "no value", cls: "interval" });
    }
    if (withDifference)
      row.push({ text: m.difference ? intervalText(m.difference) : "–", title: m.difference ? `${m.difference.n} pairs` : "",
                 cls: "interval" });
    row.push({ text: m.paper ?? "", cls: "paper" });
    return row;
  });
  return { head, rows };
}

function metaText(e) {
  const parts = [`preset ${e.experiment}`, `scenario ${e.scenario}`, `${e.seeds} seeds from ${e.seed} per arm`];
  if (e.time_limit_s !== null && e.time_limit_s !== undefined) parts.push(`a smoke run: every trial cut at ${formatNumber(e.time_limit_s)} s`);
  if (Number.isFinite(e.wall_time_s)) parts.push(`${formatNumber(e.wall_time_s)} s to run`);
  return `${e.name}: ${parts.join(" · ")}`;
}

export class ResultsPage {
  // doc: the page's document; win: its window (location, for the server's address and the #name).
  constructor(doc, win) {
    this.doc = doc;
    this.win = win;
    this.experiments = [];
    this.selected = null;
    this.loaded = false;  // the list arrived at least once
    const $ = (s) => doc.querySelector(s);
    this.el = {
      link: $("#link"), dir: $("#experiments-dir"), banner: $("#banner"), list: $("#experiment-list ul"),
      empty: $("#list-empty"), refresh: $("#refresh"), section: $("#experiment"), title: $("#exp-title"),
      meta: $("#exp-meta"), note: $("#exp-note"), budget: $("#exp-budget"), head: $("#exp-metrics thead"),
      body: $("#exp-metrics tbody"), plots: $("#exp-plots"), data: $("#exp-data"),
    };
    const scheme = win.location.protocol === "https:" ? "wss" : "ws";
    this.client = new FoxgloveClient(`${scheme}://${win.location.host}/`);
    this.client.addEventListener("services", () => this.load());
    this.client.addEventListener("open", () => this.setLink("connected", "ok"));
    this.client.addEventListener("close", (e) =>
      this.setLink(`disconnected, retrying in ${(e.detail.retryInMs / 1000).toFixed(1)} s`, "bad"));
    this.el.refresh.addEventListener("click", () => this.load());
    this.onHash = () => this.select(decodeURIComponent(win.location.hash.slice(1)));
    win.addEventListener("hashchange", this.onHash);
    this.client.connect();
  }

  setLink(text, cls) {
    this.el.link.textContent = text;
    this.el.link.className = `badge ${cls}`;
  }

  showBanner(text) {
    this.el.banner.textContent = text;
    this.el.banner.hidden = text === "";
    this.el.banner.classList.toggle("alert", text !== "");
  }

  async load() {
    if (!this.client.services.has("experiments")) {
      this.showBanner("This server offers no experiments service (gpa-server --replay serves its recording only).");
      return;
    }
    try {
      const reply = await this.client.call("experiments");
      this.experiments = reply.experiments ?? [];
      this.el.dir.textContent = reply.dir ? `from ${reply.dir}` : "";
      this.loaded = true;
      this.showBanner("");
      this.renderList();
      const wanted = decodeURIComponent(this.win.location.hash.slice(1));
      const keep = this.experiments.find((e) => e.name === (this.selected ?? wanted) && !e.error);
      this.select(keep ? keep.name : this.experiments.find((e) => !e.error)?.name ?? null);
    } catch (err) {
      this.showBanner(`The experiments could not be listed: ${err.message}`);
    }
  }

  renderList() {
    const { list, empty } = this.el;
    list.replaceChildren();
    empty.hidden = this.experiments.length > 0;
    for (const e of this.experiments) {
      const li = this.doc.createElement("li");
      const b = this.doc.createElement("button");
      b.dataset.name = e.name;
      const name = this.doc.createElement("span");
      name.className = "run-name";
      name.textContent = e.name;
      const what = this.doc.createElement("span");
      if (e.error) {
        what.className = "run-error";
        what.textContent = e.error;
        b.disabled = true;
      } else {
        what.className = "muted";
        what.textContent = `${e.experiment}, ${e.seeds} seeds${e.time_limit_s !== null && e.time_limit_s !== undefined ? ", smoke run" : ""}`;
        b.addEventListener("click", () => { this.win.location.hash = encodeURIComponent(e.name); });
      }
      b.append(name, what);
      li.append(b);
      list.append(li);
    }
  }

  select(name) {
    const e = this.experiments.find((x) => x.name === name && !x.error);
    this.selected = e ? e.name : null;
    for (const b of this.el.list.querySelectorAll("button"))
      b.setAttribute("aria-current", String(b.dataset.name === this.selected));
    this.el.section.hidden = !e;
    if (!e) return;
    const { title, meta, note, budget, head, body, plots, data } = this.el;
    title.textContent = e.title || e.experiment;
    meta.textContent = metaText(e);
    note.textContent = e.note ?? "";
    budget.textContent = budgetText(e.budget);
    const table = metricTable(e);
    const tr = this.doc.createElement("tr");
    for (const h of table.head) {
      const th = this.doc.createElement("th");
      th.textContent = h;
      tr.append(th);
    }
    head.replaceChildren(tr);
    body.replaceChildren(...table.rows.map((row) => {
      const r = this.doc.createElement("tr");
      for (const cell of row) {
        const td = this.doc.createElement("td");
        td.textContent = cell.text;
        if (cell.title) td.title = cell.title;
        if (cell.cls) td.className = cell.cls;
        r.append(td);
      }
      return r;
    }));
    data.href = e.data_url.replace(/^\//, "");
    plots.replaceChildren(...(e.plots ?? []).map((p) => {
      const figure = this.doc.createElement("figure");
      const img = this.doc.createElement("img");
      img.src = p.url.replace(/^\//, "");
      img.alt = `${e.name}: ${p.file}`;
      const caption = this.doc.createElement("figcaption");
      caption.textContent = p.file;
      figure.append(img, caption);
      return figure;
    }));
  }

  // For the browser tests and the devtools console.
  handle() {
    return { page: this, get experiments() { return this.page.experiments; }, get selected() { return this.page.selected; },
             get loaded() { return this.page.loaded; } };
  }

  dispose() {
    this.win.removeEventListener("hashchange", this.onHash);
    this.client.close();
  }
}
