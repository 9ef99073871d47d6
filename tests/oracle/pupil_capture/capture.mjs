// A Pupil Capture stand-in: what Pupil Capture's network API shows a client, written from Pupil
// Labs' documentation of it, on npm `zeromq` (libzmq's own binding) and `@msgpack/msgpack`, so that
// it shares no code with gpa-server's client (hardware/pupil: cppzmq, nlohmann-json's MessagePack).
//
//   Pupil Remote   a REP socket: "v" -> the version, "SUB_PORT" / "PUB_PORT" -> the data sockets'
//                  ports, "t" -> Pupil time (a float, s), "T <s>" -> sets it, "C" / "c" -> "OK"
//                  (the calibration should start / stop: `calibrating`); anything else ->
//                  "Unknown command." (every request is answered, as REQ/REP demands).
//   data           a PUB socket: one `surfaces.<name>` event per world-camera frame (30 Hz), batching
//                  the gaze of the eye cameras (120 Hz) since the frame before: gaze_on_surfaces[]
//                  {topic, norm_pos [x, y] (origin bottom-left), confidence, on_surf, base_data,
//                  timestamp}, plus the fields a real event carries that a client must skip.
//
// Pupil time is CLOCK_MONOTONIC (process.hrtime, which is what std::chrono::steady_clock reads on
// Linux) plus `clockOffset`, so the true offset a client should measure is exactly clockOffset.
// All sockets bind 127.0.0.1 (an ephemeral port unless remotePort is given).

import { encode } from "@msgpack/msgpack";
import * as zmq from "zeromq";

const monotonic = () => Number(process.hrtime.bigint()) / 1e9;
const portOf = (endpoint) => Number(endpoint.slice(endpoint.lastIndexOf(":") + 1));
const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

async function bindRetrying(socket, endpoint, timeoutMs = 3000) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    try {
      await socket.bind(endpoint);
      return;
    } catch (e) {
      if (Date.now() > end) throw new Error(`cannot bind ${endpoint}: ${e.message}`, { cause: e });
      await sleep(50);  // a port just closed by the stand-in before this one
    }
  }
}

export async function startCapture({ remotePort = 0, clockOffset = 0, surface = "fpv", version = "3.6.0" } = {}) {
  const remote = new zmq.Reply({ linger: 0 });
  const pub = new zmq.Publisher({ linger: 0 });
  await bindRetrying(remote, `tcp://127.0.0.1:${remotePort || "*"}`);
  await bindRetrying(pub, "tcp://127.0.0.1:*");
  let offset = clockOffset;
  const pupilTime = () => monotonic() + offset;
  const capture = {
    remotePort: portOf(remote.lastEndpoint),
    subPort: portOf(pub.lastEndpoint),
    requests: [],
    look: null,           // {x, y, confidence} on the surface, or null: no gaze (eyes closed, away)
    jitter: { x: 0, y: 0 },  // added to the look with alternating sign, sample by sample
    onSurface: true,
    published: 0,         // gaze data sent
    calibrating: false,   // between a "C" and a "c"
    closed: false,
  };

  // Pupil Remote.
  const serveRemote = (async () => {
    try {
      for await (const [request] of remote) {
        const text = request.toString();
        capture.requests.push(text);
        let reply = "Unknown command.";
        if (text === "v") reply = version;
        else if (text === "SUB_PORT" || text === "PUB_PORT") reply = String(capture.subPort);
        else if (text === "t") reply = String(pupilTime());
        else if (text === "C" || text === "c") {
          capture.calibrating = text === "C";
          reply = "OK";
        }
        else if (text.startsWith("T ")) {
          offset = Number(text.slice(2)) - monotonic();
          reply = "Timesync successful.";
        }
        await remote.send(reply);
      }
    } catch (e) {
      if (!capture.closed) throw e;
    }
  })();

  // The eye cameras at 120 Hz into a batch, the world camera at 30 Hz sending it.
  let batch = [];
  const produced = [];  // monotonic times of the gaze data of the last 2 s
  capture.rateHz = () => {
    const now = monotonic();
    return produced.filter((t) => t > now - 1).length;
  };
  const eye = setInterval(() => {
    if (!capture.look) return;
    const t = pupilTime();
    produced.push(monotonic());
    while (produced[0] < produced.at(-1) - 2) produced.shift();
    capture.samples = (capture.samples ?? 0) + 1;
    const sign = capture.samples % 2 ? 1 : -1;
    const x = capture.look.x + sign * capture.jitter.x, y = capture.look.y + sign * capture.jitter.y;
    batch.push({ topic: "gaze.3d.01._on_surface", norm_pos: [x, y],
                 confidence: capture.look.confidence ?? 0.95, on_surf: capture.onSurface,
                 base_data: ["gaze.3d.01.", t], timestamp: t });
  }, 1000 / 120);
  const world = setInterval(() => {
    const gaze = batch;
    batch = [];
    const event = { topic: `surfaces.${surface}`, name: surface, uid: "1671234567.0", timestamp: pupilTime(),
                    surf_to_img_trans: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], img_to_surf_trans: [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                    gaze_on_surfaces: gaze, fixations_on_surfaces: [] };
    capture.published += gaze.length;
    pub.send([`surfaces.${surface}`, encode(event)]).catch(() => {});
  }, 1000 / 30);

  // A raw two-frame message on the data socket (for the bad-input checks).
  capture.sendRaw = (topic, payload) => pub.send([topic, payload]);
  capture.encode = encode;
  capture.pupilTime = pupilTime;
  capture.close = async () => {
    if (capture.closed) return;
    capture.closed = true;
    clearInterval(eye);
    clearInterval(world);
    remote.close();
    pub.close();
    await serveRemote.catch(() => {});
  };
  return capture;
}
