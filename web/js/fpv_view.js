// The FPV panel: the newest JPEG frame (foxglove.CompressedImage) on a canvas, the server's
// foxglove.ImageAnnotations over it (raw gaze, fixation ring with its state and confidence,
// topology waypoints, local target, planned trajectory), and the console's own layer: the next
// course element projected from the scene (CameraCalibration + /tf), the pilot's mouse gaze
// while it is pressed, and, when asked, the surface markers: the AprilTags 0, 1, 2, 3 (tag36h11,
// served by gpa-server at /surface/marker.svg) in the image's top-left, top-right, bottom-right
// and bottom-left corners, a sixth of the image's height each, so that an eye tracker's surface
// tracker finds the video. Frames are drawn once per animation frame, newest first: a frame decoded
// after a newer one is dropped and counted.
//
// Its root is the FPV panel: the canvas, the layer toggles (data-layer) and the observer's hint.
// From the store it reads fpvLayers (which layers show), token (the hint shows without one) and
// nextElement (the next course element); a layer toggle writes fpvLayers.

import { apply, compose, inverse, project } from "./geometry.js";
import { cameraPose, directionAt, pixelOfDirection, pointerPosition } from "./look.js";

const cameraPoint = (worldFromCamera, p) => apply(inverse(worldFromCamera), p);

function rgba(c) {
  return `rgba(${Math.round(c.r * 255)}, ${Math.round(c.g * 255)}, ${Math.round(c.b * 255)}, ${c.a})`;
}

function base64Bytes(text) {
  const bin = atob(text);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
  return bytes;
}

// createImageBitmap, into a canvas in main memory (below). Measured here in headless Chromium
// (SwiftShader) while flying, 5 s of the page's main thread: WebCodecs' ImageDecoder drew its
// VideoFrames with 1.0 s of drawImage (a read back from the GPU process each), createImageBitmap
// with no drawImage cost to speak of and 1.6 s idle.
async function decodeImage(bytes, type) {
  const bitmap = await createImageBitmap(new Blob([bytes], { type }));
  return { source: bitmap, width: bitmap.width, height: bitmap.height, close: () => bitmap.close() };
}

export class FpvView {
  constructor(root, store) {
    this.root = root;
    this.store = store;
    const canvas = root.querySelector("canvas");
    this.canvas = canvas;
    // A canvas in main memory: without a GPU (SwiftShader) an accelerated 2D canvas costs a round
    // trip to the GPU process for every frame drawn (in a profile of headless Chromium drawImage
    // took 16 % of the main thread, and the frames fell behind).
    this.ctx = canvas.getContext("2d", { willReadFrequently: true });
    this.image = null;          // the decoded frame: {source, width, height, close}
    this.imageStampNs = 0n;
    this.pending = null;        // the newest frame not yet decoded
    this.busy = false;
    this.annotations = null;
    this.calibration = null;    // foxglove.CameraCalibration of the FPV camera
    this.worldFromBody = null;  // from /tf
    this.bodyFromCamera = null; // from /tf (body -> fpv)
    this.nextElement = null;    // {id, center: {x,y,z}} from /scene's course metadata
    this.pointer = null;        // {x, y} canvas pixels of the pilot's mouse gaze, while pressed
    this.layers = { gaze: true, topology: true, trajectory: true, next: true, markers: false };
    this.markerImages = null;   // the four markers' images, loaded when first shown
    this.frames = 0;            // frames shown
    this.dropped = 0;           // frames replaced by a newer one before they were decoded
    this.received = 0;
    this.nextMarker = null;     // where the next element's marker was drawn (canvas pixels)
    this.validationTarget = null;  // the eye tracker validation's target on show
    this.dirty = true;
    this.listeners = new AbortController();
    for (const box of root.querySelectorAll("[data-layer]")) {
      box.addEventListener("change", () => {
        const layers = this.store.get().fpvLayers;
        this.store.set({ fpvLayers: { ...layers, [box.dataset.layer]: box.checked } });
      }, { signal: this.listeners.signal });
    }
    const keys = ["fpvLayers", "token", "nextElement", "validationTarget"];
    this.unsubscribe = store.subscribe((s, changed) => this.fromState(s, changed), keys);
    this.fromState(store.get(), new Set(keys));
    const loop = () => {
      if (this.dirty) this.draw();
      this.animationFrame = requestAnimationFrame(loop);
    };
    this.animationFrame = requestAnimationFrame(loop);
  }

  fromState(s, changed) {
    if (changed.has("fpvLayers")) {
      Object.assign(this.layers, s.fpvLayers);
      for (const box of this.root.querySelectorAll("[data-layer]")) box.checked = !!this.layers[box.dataset.layer];
    }
    if (changed.has("token")) this.root.querySelector("#fpv-hint").hidden = !!s.token;
    if (changed.has("nextElement")) this.nextElement = s.nextElement;
    if (changed.has("validationTarget")) this.validationTarget = s.validationTarget;
    this.dirty = true;
  }

  dispose() {
    cancelAnimationFrame(this.animationFrame);
    this.listeners.abort();
    this.unsubscribe();
    this.pending = null;
    if (this.image) this.image.close();
    this.image = null;
  }

  // One decode at a time; a frame that arrives meanwhile waits, and a newer one replaces it
  // (newest wins, counted as dropped): the view never falls behind the stream.
  showImage(message, stampNs) {
    this.received += 1;
    if (message.format !== "jpeg" && message.format !== "png") return;
    if (this.pending) this.dropped += 1;
    this.pending = { message, stampNs };
    if (!this.busy) this.decodeNext();
  }

  async decodeNext() {
    this.busy = true;
    while (this.pending) {
      const { message, stampNs } = this.pending;
      this.pending = null;
      try {
        const t0 = performance.now();
        const bitmap = await decodeImage(base64Bytes(message.data), `image/${message.format}`);
        if (this.image) this.image.close();
        this.image = bitmap;
        this.imageStampNs = stampNs;
        this.frames += 1;
        this.decodeMs = performance.now() - t0;  // the last frame's decode (the HUD shows it)
        if (this.canvas.width !== bitmap.width || this.canvas.height !== bitmap.height) {
          this.canvas.width = bitmap.width;
          this.canvas.height = bitmap.height;
        }
        this.dirty = true;
      } catch (err) {
        this.dropped += 1;
        this.decodeError = err.message;
      }
    }
    this.busy = false;
  }

  showAnnotations(a) {
    this.annotations = a;
    this.dirty = true;
  }

  // The FPV camera now (look.js's camera: calibration, pose, canvas size), or null while its
  // calibration or pose is missing.
  camera() {
    const worldFromCamera = cameraPose(this.worldFromBody, this.bodyFromCamera);
    if (!this.calibration || !worldFromCamera) return null;
    return { calibration: this.calibration, worldFromCamera, width: this.canvas.width, height: this.canvas.height };
  }

  // The canvas pixel of a world point in the FPV camera, or null (no calibration yet, behind).
  projectWorld(p) {
    const camera = this.camera();
    return camera && project(camera.calibration, camera.worldFromCamera, p);
  }

  draw() {
    this.dirty = false;
    const ctx = this.ctx;
    const { width, height } = this.canvas;
    if (this.image) {
      ctx.drawImage(this.image.source, 0, 0, width, height);
    } else {
      ctx.fillStyle = "#000";
      ctx.fillRect(0, 0, width, height);
      ctx.fillStyle = "#888";
      ctx.font = "16px system-ui";
      ctx.fillText("waiting for video…", 20, 30);
    }
    if (this.annotations) this.drawAnnotations(this.annotations);
    this.drawNext();
    this.drawMarkers();
    this.drawValidationTarget();
    if (this.pointer) {
      ctx.strokeStyle = "rgba(255, 255, 255, 0.9)";
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      ctx.moveTo(this.pointer.x - 10, this.pointer.y);
      ctx.lineTo(this.pointer.x + 10, this.pointer.y);
      ctx.moveTo(this.pointer.x, this.pointer.y - 10);
      ctx.lineTo(this.pointer.x, this.pointer.y + 10);
      ctx.stroke();
    }
  }

  // Which layer an annotation belongs to, by its role's colour (messages.cpp): fixation and raw
  // gaze (circles), waypoints (POINTS), the trajectory (LINE_STRIP), the local target (orange).
  drawAnnotations(a) {
    const ctx = this.ctx;
    for (const p of a.points ?? []) {
      const layer = p.type === 1 ? "topology" : "trajectory";
      if (!this.layers[layer]) continue;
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
    for (const c of a.circles ?? []) {
      const target = c.outline_color.r > 0.9 && c.outline_color.g > 0.4 && c.outline_color.g < 0.6;
      if (!this.layers[target ? "topology" : "gaze"]) continue;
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
    if (!this.layers.gaze) return;
    for (const t of a.texts ?? []) {
      ctx.font = `${t.font_size}px system-ui`;
      const w = ctx.measureText(t.text).width;
      if (t.background_color && t.background_color.a > 0) {
        ctx.fillStyle = rgba(t.background_color);
        ctx.fillRect(t.position.x - 2, t.position.y - t.font_size, w + 4, t.font_size + 4);
      }
      ctx.fillStyle = rgba(t.text_color);
      ctx.fillText(t.text, t.position.x, t.position.y);
    }
  }

  // The next course element (or the goal): a diamond at its projected centre, or an arrow on the
  // image's edge in its direction when it is out of view. nextMarker keeps where (canvas pixels,
  // clamped to the image) and whether it was in view: where a trainee would look.
  drawNext() {
    this.nextMarker = null;
    if (!this.nextElement || !this.calibration || !this.worldFromBody || !this.bodyFromCamera) return;
    const { width, height } = this.canvas;
    let p = this.projectWorld(this.nextElement.center);
    const inView = p !== null && p.x >= 0 && p.y >= 0 && p.x < width && p.y < height;
    if (p === null) {  // behind the camera: towards the nearer side
      const c = cameraPoint(compose(this.worldFromBody, this.bodyFromCamera), this.nextElement.center);
      p = { x: c.x >= 0 ? width : 0, y: height / 2, depth: Math.hypot(c.x, c.y, c.z) };
    }
    const x = Math.min(width - 1, Math.max(0, p.x)), y = Math.min(height - 1, Math.max(0, p.y));
    this.nextMarker = { x, y, inView, id: this.nextElement.id, range: p.depth };
    if (!this.layers.next) return;
    const ctx = this.ctx;
    ctx.strokeStyle = "rgba(255, 217, 26, 0.95)";
    ctx.fillStyle = "rgba(255, 217, 26, 0.95)";
    ctx.lineWidth = 2;
    if (inView) {
      ctx.beginPath();
      ctx.moveTo(x, y - 12);
      ctx.lineTo(x + 12, y);
      ctx.lineTo(x, y + 12);
      ctx.lineTo(x - 12, y);
      ctx.closePath();
      ctx.stroke();
      ctx.font = "13px system-ui";
      ctx.fillText(`${this.nextElement.id} ${p.depth.toFixed(1)} m`, x + 15, y + 4);
    } else {
      const ex = Math.min(width - 14, Math.max(14, x)), ey = Math.min(height - 14, Math.max(14, y));
      const a = Math.atan2(p.y - height / 2, p.x - width / 2);
      ctx.beginPath();
      ctx.moveTo(ex + 12 * Math.cos(a), ey + 12 * Math.sin(a));
      ctx.lineTo(ex + 8 * Math.cos(a + 2.4), ey + 8 * Math.sin(a + 2.4));
      ctx.lineTo(ex + 8 * Math.cos(a - 2.4), ey + 8 * Math.sin(a - 2.4));
      ctx.closePath();
      ctx.fill();
    }
  }

  // The surface markers (when the layer shows) at the image's corners, over everything else; the
  // canvas pixels of each marker's square are kept in markerBoxes (for the tests).
  drawMarkers() {
    this.markerBoxes = [];
    if (!this.layers.markers) return;
    if (!this.markerImages) {
      this.markerImages = [0, 1, 2, 3].map((id) => {
        const image = new Image();
        image.onload = () => { this.dirty = true; };
        image.src = `/surface/marker.svg?id=${id}`;
        return image;
      });
    }
    const { width, height } = this.canvas;
    const side = Math.round(height / 6 / 12) * 12;  // whole pixels a module (12 modules a side)
    const corners = [[0, 0], [width - side, 0], [width - side, height - side], [0, height - side]];
    this.ctx.imageSmoothingEnabled = false;
    this.markerImages.forEach((image, id) => {
      if (!image.complete || image.naturalWidth === 0) return;
      const [x, y] = corners[id];
      this.ctx.drawImage(image, x, y, side, side);
      this.markerBoxes.push({ id, x, y, side });
    });
    this.ctx.imageSmoothingEnabled = true;
  }

  // The eye tracker validation's target (store's validationTarget): a ring with a dot at its
  // centre, the pixel centre of (u W - 0.5, v H - 0.5), and its number.
  drawValidationTarget() {
    const t = this.validationTarget;
    if (!t) return;
    const ctx = this.ctx;
    const x = t.u * this.canvas.width - 0.5, y = t.v * this.canvas.height - 0.5;
    ctx.lineWidth = 3;
    ctx.strokeStyle = "#fff";
    ctx.beginPath();
    ctx.arc(x, y, 14, 0, 2 * Math.PI);
    ctx.stroke();
    ctx.fillStyle = "#e53935";
    ctx.beginPath();
    ctx.arc(x, y, 3, 0, 2 * Math.PI);
    ctx.fill();
    ctx.fillStyle = "#fff";
    ctx.font = "13px system-ui";
    ctx.fillText(`${t.index + 1}/${t.count}`, x + 18, y - 10);
  }

  // The world direction (unit) of the ray through canvas pixel (x, y), or null without the camera.
  worldDirectionAt(x, y) {
    const camera = this.camera();
    return camera && directionAt(camera, x, y);
  }

  // The canvas pixel where a world direction appears now (look.js), or null without the camera.
  pixelOfDirection(dir) {
    const camera = this.camera();
    return camera && pixelOfDirection(camera, dir);
  }

  // Canvas pixels and the normalised image coordinates (0..1, origin top-left) of a pointer event.
  eventPosition(e) {
    return pointerPosition(e.clientX, e.clientY, this.canvas.getBoundingClientRect(), this.canvas.width, this.canvas.height);
  }
}
