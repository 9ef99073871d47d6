// A WebSocket stand-in for driving the console's protocol client in Node: it records what the
// client sends, and the test plays the server (open, text and binary messages, a lost link).
// readyState follows the WebSocket standard: 0 connecting, 1 open, 3 closed. close() by the
// client tells onclose on a later microtask, as a browser tells it after the closing handshake.

export class FakeWebSocket {
  static instances = [];

  constructor(url, protocols) {
    this.url = url;
    this.protocols = protocols;
    this.readyState = 0;
    this.binaryType = "blob";
    this.sent = [];
    this.onopen = null;
    this.onclose = null;
    this.onmessage = null;
    FakeWebSocket.instances.push(this);
  }

  static reset() {
    FakeWebSocket.instances = [];
  }

  static last() {
    return FakeWebSocket.instances[FakeWebSocket.instances.length - 1];
  }

  send(data) {
    if (this.readyState !== 1) throw new Error("send on a socket that is not open");
    this.sent.push(data);
  }

  close() {
    if (this.readyState === 3) return;
    this.readyState = 3;
    queueMicrotask(() => this.onclose?.({ code: 1000, reason: "" }));
  }

  // ---- the server's side ----

  open() {
    this.readyState = 1;
    this.onopen?.({});
  }

  text(message) {
    this.onmessage({ data: JSON.stringify(message) });
  }

  // bytes: an array of byte values (0..255) or a Uint8Array; delivered as an ArrayBuffer.
  binary(bytes) {
    this.onmessage({ data: Uint8Array.from(bytes).buffer });
  }

  lose(code = 1006) {
    this.readyState = 3;
    this.onclose?.({ code, reason: "" });
  }

  // What the client sent as text, parsed; and as binary, as arrays of byte values.
  sentJson() {
    return this.sent.filter((d) => typeof d === "string").map((d) => JSON.parse(d));
  }

  sentBinary() {
    return this.sent.filter((d) => typeof d !== "string").map((d) => [...new Uint8Array(d.buffer ?? d, d.byteOffset ?? 0, d.byteLength)]);
  }
}

// Little-endian byte values, written out by hand (the layouts' independent truth).
export function u32le(n) {
  return [n & 0xff, (n >>> 8) & 0xff, (n >>> 16) & 0xff, (n >>> 24) & 0xff];
}

export function u64le(n) {
  const out = [];
  for (let i = 0n; i < 8n; ++i) out.push(Number((n >> (8n * i)) & 0xffn));
  return out;
}

export function utf8(text) {
  return [...new TextEncoder().encode(text)];
}
