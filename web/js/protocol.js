// A foxglove.websocket.v1 client for the browser (the spec: github.com/foxglove/ws-protocol,
// docs/spec.md), written here because the console loads nothing it does not serve itself and the
// protocol's JSON subset we use is small: serverInfo, advertise/unadvertise, status, subscribe,
// client channels (advertise + binary 0x01), service calls (binary 0x02, answered by 0x03 or
// serviceCallFailure) and parameters. It reconnects with exponential backoff and jitter, and tells
// when the server's sessionId changed (a restarted server: the console reloads its state).
// No DOM: the WebSocket class and the jitter's random source can be handed in (Node's tests do).

export const SUBPROTOCOL = "foxglove.websocket.v1";
// The reconnect's backoff: the first wait is 0.5 .. 1 of BACKOFF_FIRST_MS, each further one draws
// from a step twice the last, up to BACKOFF_MAX_MS; an open link starts it again.
export const BACKOFF_FIRST_MS = 500;
export const BACKOFF_MAX_MS = 8000;
const OPEN = 1;  // WebSocket.readyState of an open socket (the WebSocket standard)

const encoder = new TextEncoder();
const decoder = new TextDecoder();

export class FoxgloveClient extends EventTarget {
  // url: the ws:// URL. topics: the server channels to subscribe to (whenever advertised).
  // clientChannels: [{topic, schemaName}] to advertise once connected (the pilot's inputs).
  // WebSocket: the socket class (the browser's by default); random: 0 <= x < 1 for the jitter.
  constructor(url, { topics = [], clientChannels = [], WebSocket = globalThis.WebSocket, random = Math.random } = {}) {
    super();
    this.url = url;
    this.WebSocket = WebSocket;
    this.random = random;
    this.topics = new Set(topics);
    this.clientChannels = clientChannels;
    this.ws = null;
    this.sessionId = null;
    this.serverName = "";
    this.channels = new Map();      // topic -> advertised channel
    this.services = new Map();      // name -> advertised service
    this.subscriptions = new Map(); // subscription id -> topic
    this.clientIds = new Map();     // topic -> our client channel id
    this.calls = new Map();         // call id -> {resolve, reject, timer}
    this.nextSub = 1;
    this.nextCall = 1;
    this.backoffMs = BACKOFF_FIRST_MS;
    this.closedByUs = false;
    this.retryTimer = null;  // the pending reconnect
  }

  get open() {
    return this.ws !== null && this.ws.readyState === OPEN;
  }

  connect() {
    this.closedByUs = false;
    clearTimeout(this.retryTimer);
    this.retryTimer = null;
    const ws = new this.WebSocket(this.url, [SUBPROTOCOL]);
    ws.binaryType = "arraybuffer";
    this.ws = ws;
    ws.onopen = () => {
      if (this.ws !== ws) return;
      this.backoffMs = BACKOFF_FIRST_MS;
      this.emit("open", {});
    };
    ws.onclose = (e) => {
      if (this.ws !== ws) return;
      this.failCalls("the link was lost");
      this.channels.clear();
      this.services.clear();
      this.subscriptions.clear();
      this.clientIds.clear();
      if (this.closedByUs) return;
      // Exponential backoff with jitter (0.5 .. 1 of the step).
      const wait = this.backoffMs * (0.5 + this.random() * 0.5);
      this.backoffMs = Math.min(this.backoffMs * 2, BACKOFF_MAX_MS);
      this.emit("close", { code: e.code, reason: e.reason, retryInMs: wait });
      this.retryTimer = setTimeout(() => this.connect(), wait);
    };
    ws.onmessage = (m) => {
      if (this.ws !== ws) return;
      if (typeof m.data === "string") {
        let msg;
        try {
          msg = JSON.parse(m.data);
        } catch (err) {
          this.emit("error", { message: `the server sent text that is not JSON: ${err.message}` });
          return;
        }
        this.onText(msg);
      } else {
        this.onBinary(m.data);
      }
    };
  }

  // Closes the link for good: no reconnect, a pending one cancelled; pending calls fail.
  close() {
    this.closedByUs = true;
    clearTimeout(this.retryTimer);
    this.retryTimer = null;
    if (this.ws) this.ws.close();
  }

  emit(type, detail) {
    this.dispatchEvent(new CustomEvent(type, { detail }));
  }

  send(msg) {
    if (this.open) this.ws.send(JSON.stringify(msg));
  }

  onText(msg) {
    switch (msg.op) {
      case "serverInfo": {
        const changed = this.sessionId !== null && this.sessionId !== msg.sessionId;
        this.sessionId = msg.sessionId;
        this.serverName = msg.name;
        this.emit("serverInfo", { ...msg, sessionChanged: changed });
        if (this.clientChannels.length) {
          const channels = this.clientChannels.map((c, i) => {
            this.clientIds.set(c.topic, i + 1);
            return { id: i + 1, topic: c.topic, encoding: "json", schemaName: c.schemaName };
          });
          this.send({ op: "advertise", channels });
        }
        break;
      }
      case "advertise": {
        const subscriptions = [];
        for (const c of msg.channels) {
          this.channels.set(c.topic, c);
          if (this.topics.has(c.topic)) {
            const id = this.nextSub++;
            this.subscriptions.set(id, c.topic);
            subscriptions.push({ id, channelId: c.id });
          }
        }
        if (subscriptions.length) this.send({ op: "subscribe", subscriptions });
        this.emit("advertise", { channels: msg.channels });
        break;
      }
      case "unadvertise":
        for (const [topic, c] of this.channels) if (msg.channelIds.includes(c.id)) this.channels.delete(topic);
        break;
      case "advertiseServices":
        for (const s of msg.services) this.services.set(s.name, s);
        this.emit("services", { services: msg.services });
        break;
      case "status":
        this.emit("status", msg);
        break;
      case "serviceCallFailure": {
        const call = this.calls.get(msg.callId);
        if (call) {
          this.calls.delete(msg.callId);
          clearTimeout(call.timer);
          call.reject(new Error(msg.message));
        }
        break;
      }
      case "parameterValues":
        this.emit("parameters", msg);
        break;
      default:
        break;
    }
  }

  onBinary(buffer) {
    const view = new DataView(buffer);
    const op = view.getUint8(0);
    if (op === 1) {  // message data: subscription id, timestamp (ns), payload
      const topic = this.subscriptions.get(view.getUint32(1, true));
      if (topic === undefined) return;
      const stampNs = view.getBigUint64(5, true);
      let payload;
      try {
        payload = JSON.parse(decoder.decode(new Uint8Array(buffer, 13)));
      } catch (err) {
        this.emit("error", { message: `a message on ${topic} is not JSON: ${err.message}` });
        return;
      }
      this.emit("message", { topic, stampNs, payload, bytes: buffer.byteLength });
    } else if (op === 3) {  // service call response: service id, call id, encoding, payload
      const callId = view.getUint32(5, true);
      const encodingLength = view.getUint32(9, true);
      const call = this.calls.get(callId);
      if (!call) return;
      this.calls.delete(callId);
      clearTimeout(call.timer);
      try {
        call.resolve(JSON.parse(decoder.decode(new Uint8Array(buffer, 13 + encodingLength))));
      } catch (err) {
        call.reject(new Error(`the service's response is not JSON: ${err.message}`));
      }
    }
  }

  // Publishes on one of our client channels (dropped while the link is down: inputs are live).
  publish(topic, payload) {
    const id = this.clientIds.get(topic);
    if (!this.open || id === undefined) return false;
    const body = encoder.encode(JSON.stringify(payload));
    const frame = new Uint8Array(5 + body.length);
    frame[0] = 1;
    new DataView(frame.buffer).setUint32(1, id, true);
    frame.set(body, 5);
    this.ws.send(frame);
    return true;
  }

  // Calls a service with a JSON request; resolves with the JSON response, rejects with the
  // server's message (serviceCallFailure), on a lost link or after timeoutMs.
  call(name, request = {}, timeoutMs = 10000) {
    return new Promise((resolve, reject) => {
      const service = this.services.get(name);
      if (!this.open) return reject(new Error(`${name}: not connected`));
      if (!service) return reject(new Error(`${name}: the server offers no such service`));
      const callId = this.nextCall++;
      const encoding = encoder.encode("json");
      const body = encoder.encode(JSON.stringify(request));
      const frame = new Uint8Array(13 + encoding.length + body.length);
      const view = new DataView(frame.buffer);
      frame[0] = 2;
      view.setUint32(1, service.id, true);
      view.setUint32(5, callId, true);
      view.setUint32(9, encoding.length, true);
      frame.set(encoding, 13);
      frame.set(body, 13 + encoding.length);
      const timer = setTimeout(() => {
        this.calls.delete(callId);
        reject(new Error(`${name}: no answer within ${timeoutMs / 1000} s`));
      }, timeoutMs);
      this.calls.set(callId, { resolve, reject, timer });
      this.ws.send(frame);
    });
  }

  failCalls(why) {
    for (const [, call] of this.calls) {
      clearTimeout(call.timer);
      call.reject(new Error(why));
    }
    this.calls.clear();
  }

  getParameters(names = [], id = "console") {
    this.send({ op: "getParameters", parameterNames: names, id });
  }

  setParameters(parameters, id = "console") {
    this.send({ op: "setParameters", parameters, id });
  }
}
