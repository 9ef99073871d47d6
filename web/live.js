// The live-flight page: a foxglove.websocket.v1 client in the browser (no libraries, nothing
// from the internet) that shows the FPV video with its annotations (gaze, fixation, topology
// waypoints, local target, planned trajectory), a HUD and the session's events, and, for the
// pilot (the page opened with ?token=<pilot token>), sends the gaze (press and hold on the video)
// and the throttle (slider or keys). The full console (3D view, plots, radio, training sessions)
// is issue 7; this page is where it grows from.

const SUBPROTOCOL = "foxglove.websocket.v1";
const TOPICS = ["/fpv/image", "/fpv/annotations", "/vehicle/state", "/plan/stats", "/session/metrics", "/session/events"];
const STALE_MS = 500;

const $ = (id) => document.getElementById(id);
const token = new URLSearchParams(location.search).get("token");
const canvas = $("fpv");
const ctx = canvas.getContext("2d");

let ws = null;
let backoffMs = 500;
let channels = new Map();       // topic -> channel
let topicOfSub = new Map();     // subscription id -> topic
let clientChannel = {};         // topic -> our client channel id
let sessionId = null;
let lastStateWall = 0;
let lastImage = null, lastAnnotations = null;
let gaze = null;                // {u, v} while the pointer is pressed on the video
let throttle = 0;

function event(text, level = "") {
  const li = document.createElement("li");
  li.textContent = text;
  if (level) li.className = level;
  $("events").prepend(li);
  while ($("events").children.length > 100) $("events").lastChild.remove();
}

function setLink(text, ok) {
  $("link").textContent = text;
  $("link").className = "badge " + (ok ? "ok" : "bad");
}

function connect() {
  const url = `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/${token ? "?token=" + encodeURIComponent(token) : ""}`;
  ws = new WebSocket(url, [SUBPROTOCOL]);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => {
    backoffMs = 500;
    setLink("connected", true);
  };
  ws.onclose = () => {
    setLink(`link lost, retrying in ${(backoffMs / 1000).toFixed(1)} s`, false);
    setTimeout(connect, backoffMs);
    backoffMs = Math.min(backoffMs * 2, 8000);  // reconnect with backoff
  };
  ws.onmessage = (m) => (typeof m.data === "string" ? onText(JSON.parse(m.data)) : onBinary(m.data));
}

function onText(msg) {
  switch (msg.op) {
    case "serverInfo":
      if (sessionId && sessionId !== msg.sessionId) event("server restarted: state reloaded");
      sessionId = msg.sessionId;
      break;
    case "advertise": {
      channels = new Map(msg.channels.map((c) => [c.topic, c]));
      topicOfSub = new Map();
      const subscriptions = [];
      TOPICS.forEach((topic, i) => {
        const c = channels.get(topic);
        if (!c) return;
        subscriptions.push({ id: i + 1, channelId: c.id });
        topicOfSub.set(i + 1, topic);
      });
      send({ op: "subscribe", subscriptions });
      if (token) {
        clientChannel = { "/operator/gaze": 1, "/operator/throttle": 2 };
        send({
          op: "advertise",
          channels: [
            { id: 1, topic: "/operator/gaze", encoding: "json", schemaName: "gpa.GazeInput" },
            { id: 2, topic: "/operator/throttle", encoding: "json", schemaName: "gpa.ThrottleInput" },
          ],
        });
      }
      break;
    }
    case "status":
      event(msg.message, msg.level >= 2 ? "bad" : "warn");
      break;
  }
}

function onBinary(buffer) {
  const view = new DataView(buffer);
  if (view.getUint8(0) !== 1) return;  // message data only
  const topic = topicOfSub.get(view.getUint32(1, true));
  const stampNs = view.getBigUint64(5, true);
  const payload = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 13)));
  switch (topic) {
    case "/fpv/image":
      showImage(payload, stampNs);
      break;
    case "/fpv/annotations":
      lastAnnotations = payload;
      break;
    case "/vehicle/state":
      showState(payload);
      break;
    case "/plan/stats":
      $("solve").textContent = payload.solve_ms === null ? "–" : `${payload.solve_ms.toFixed(1)} ms (${payload.status})`;
      break;
    case "/session/metrics":
      $("replans").textContent = `${payload.replan_rate.toFixed(1)} Hz`;
      $("course").textContent = `${payload.passed} / ${payload.total} passed, ${payload.collisions} contacts`;
      break;
    case "/session/events":
      event(`${payload.t.toFixed(1)} s  ${payload.kind}: ${payload.message}`);
      break;
  }
}

function showImage(image, stampNs) {
  const img = new Image();
  img.onload = () => {
    lastImage = img;
    draw();
  };
  img.src = `data:image/jpeg;base64,${image.data}`;
  const ageMs = Date.now() - Number(stampNs / 1000000n);
  $("age").textContent = `${ageMs} ms`;
}

function showState(s) {
  lastStateWall = performance.now();
  $("speed").textContent = `${s.speed.toFixed(2)} m/s`;
  $("desired").textContent = `${s.desired_speed.toFixed(2)} m/s`;
  $("throttle-now").textContent = s.throttle.toFixed(2);
  $("mode").textContent = s.mode + (s.mode_reason ? ` (${s.mode_reason})` : "");
  $("scenario").textContent = `${s.scenario}, flight ${s.flight}, ${s.run_state}, t = ${s.t.toFixed(1)} s`;
}

// Foxglove's image annotations: circles, points (1 points, 2 loop, 3 strip, 4 list) and texts.
function rgba(c) {
  return `rgba(${Math.round(c.r * 255)}, ${Math.round(c.g * 255)}, ${Math.round(c.b * 255)}, ${c.a})`;
}

function draw() {
  if (lastImage) ctx.drawImage(lastImage, 0, 0, canvas.width, canvas.height);
  const a = lastAnnotations;
  if (!a) return;
  for (const p of a.points) {
    ctx.strokeStyle = rgba(p.outline_color);
    ctx.fillStyle = rgba(p.fill_color);
    ctx.lineWidth = p.thickness;
    if (p.type === 1) {
      for (const q of p.points) {
        ctx.beginPath();
        ctx.arc(q.x, q.y, p.thickness / 2, 0, 2 * Math.PI);
        ctx.fill();
      }
    } else if (p.points.length > 1) {
      ctx.beginPath();
      p.points.forEach((q, i) => (i ? ctx.lineTo(q.x, q.y) : ctx.moveTo(q.x, q.y)));
      if (p.type === 2) ctx.closePath();
      ctx.stroke();
    }
  }
  for (const c of a.circles) {
    ctx.beginPath();
    ctx.arc(c.position.x, c.position.y, c.diameter / 2, 0, 2 * Math.PI);
    ctx.fillStyle = rgba(c.fill_color);
    ctx.fill();
    if (c.thickness > 0) {
      ctx.lineWidth = c.thickness;
      ctx.strokeStyle = rgba(c.outline_color);
      ctx.stroke();
    }
  }
  for (const t of a.texts) {
    ctx.font = `${t.font_size}px system-ui`;
    ctx.fillStyle = rgba(t.text_color);
    ctx.fillText(t.text, t.position.x, t.position.y);
  }
}

function send(msg) {
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(msg));
}

function publish(topic, payload) {
  if (!ws || ws.readyState !== WebSocket.OPEN || !(topic in clientChannel)) return;
  const body = new TextEncoder().encode(JSON.stringify(payload));
  const frame = new Uint8Array(5 + body.length);
  frame[0] = 1;
  new DataView(frame.buffer).setUint32(1, clientChannel[topic], true);
  frame.set(body, 5);
  ws.send(frame);
}

// ---- The pilot's inputs -------------------------------------------------------------------------

function setThrottle(v) {
  throttle = Math.min(1, Math.max(0, v));
  $("throttle").value = throttle;
  $("throttle-value").textContent = throttle.toFixed(2);
}

function gazeAt(e) {
  const r = canvas.getBoundingClientRect();
  gaze = { u: Math.min(1, Math.max(0, (e.clientX - r.left) / r.width)), v: Math.min(1, Math.max(0, (e.clientY - r.top) / r.height)) };
}

if (token) {
  $("role").textContent = "pilot";
  $("role").className = "badge pilot";
  $("pilot-controls").hidden = false;
  $("fpv-hint").hidden = true;
  $("throttle").addEventListener("input", (e) => setThrottle(Number(e.target.value)));
  canvas.addEventListener("pointerdown", (e) => {
    canvas.setPointerCapture(e.pointerId);
    gazeAt(e);
  });
  canvas.addEventListener("pointermove", (e) => gaze && gazeAt(e));
  canvas.addEventListener("pointerup", () => (gaze = null));
  window.addEventListener("keydown", (e) => {
    if (e.key === "w" || e.key === "W") setThrottle(throttle + 0.05);
    else if (e.key === "s" || e.key === "S") setThrottle(throttle - 0.05);
    else if (e.key === " ") setThrottle(0);
    else return;
    e.preventDefault();
  });
  // The runtime brakes on inputs older than 300 ms: the gaze goes out at 60 Hz while pressed, the
  // throttle at 20 Hz always.
  setInterval(() => gaze && publish("/operator/gaze", { ...gaze, confidence: 1, t: performance.now() / 1000, source: "mouse" }), 1000 / 60);
  setInterval(() => publish("/operator/throttle", { value: throttle, t: performance.now() / 1000 }), 50);
}

// The loud banner: no state for more than STALE_MS, or no link.
setInterval(() => {
  const banner = $("banner");
  const open = ws && ws.readyState === WebSocket.OPEN;
  const stale = performance.now() - lastStateWall > STALE_MS;
  banner.hidden = open && !stale;
  banner.textContent = !open ? "LINK LOST: reconnecting" : `STALE DATA: no vehicle state for ${((performance.now() - lastStateWall) / 1000).toFixed(1)} s`;
}, 100);

connect();
