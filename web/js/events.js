// The side panel: its tabs (root: the side panel) and the event log (root: #events), which shows
// the store's events, newest first.

export const MAX_EVENTS = 200;

// The events with one more at the front ({id, text, level}), the oldest dropped past `max`.
export function appendEvent(events, event, max = MAX_EVENTS) {
  return [event, ...events].slice(0, max);
}

export class EventLog {
  constructor(root, store) {
    this.root = root;
    this.unsubscribe = store.subscribe((s) => this.show(s.events), ["events"]);
    this.show(store.get().events);
  }

  // Keeps the list's items in step with `events`: items of events no longer held go, new events
  // are put in front.
  show(events) {
    const ids = new Set(events.map((e) => String(e.id)));
    for (const li of [...this.root.children]) if (!ids.has(li.dataset.id)) li.remove();
    const first = this.root.firstElementChild;
    const shown = first ? Number(first.dataset.id) : -Infinity;
    const fresh = events.filter((e) => e.id > shown);
    for (let i = fresh.length - 1; i >= 0; --i) {
      const li = document.createElement("li");
      li.textContent = fresh[i].text;
      li.dataset.id = String(fresh[i].id);
      if (fresh[i].level) li.className = fresh[i].level;
      this.root.prepend(li);
    }
  }

  dispose() {
    this.unsubscribe();
  }
}

// Tabs: buttons with data-tab show the data-tabpanel of the same name and hide the others.
export class Tabs {
  constructor(root) {
    this.root = root;
    this.listeners = new AbortController();
    for (const tab of root.querySelectorAll("[data-tab]")) {
      tab.addEventListener("click", () => this.select(tab.dataset.tab), { signal: this.listeners.signal });
    }
  }

  select(name) {
    for (const t of this.root.querySelectorAll("[data-tab]")) t.setAttribute("aria-selected", String(t.dataset.tab === name));
    for (const p of this.root.querySelectorAll("[data-tabpanel]")) p.hidden = p.dataset.tabpanel !== name;
  }

  dispose() {
    this.listeners.abort();
  }
}
