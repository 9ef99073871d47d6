// The 3D panel (three.js, served from web/node_modules): the entities of foxglove.SceneUpdate
// (obstacles, course, the global map's voxels, the planned, flown and topology paths), the drone
// from /tf with its FPV camera frustum from the CameraCalibration, a ground grid; an orbit camera
// (drag to turn, wheel to zoom, right-drag to pan) and a chase camera behind the drone. World
// frame: z up, as the server's. The map's voxels are coloured by height, the floor's left out
// unless asked (map_style.js).
//
// Its root is the 3D panel: the canvas, the camera radios (name=camera) and the floor toggle
// (data-scene=floor). From the store it reads cameraMode ("orbit" or "chase") and showFloor;
// its controls write them.

import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { styleMapVoxels } from "./map_style.js";

function color(c) {
  return new THREE.Color(c.r, c.g, c.b);
}

function setPose(object, pose) {
  if (!pose) return;
  object.position.set(pose.position.x, pose.position.y, pose.position.z);
  object.quaternion.set(pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w);
}

const unitBox = new THREE.BoxGeometry(1, 1, 1);
// Foxglove's cylinders stand on z; three.js's on y.
const unitCylinder = new THREE.CylinderGeometry(0.5, 0.5, 1, 20).rotateX(Math.PI / 2);
const unitSphere = new THREE.SphereGeometry(0.5, 12, 8);

// Materials are shared and kept: disposing one frees its shader program when nothing else uses
// it, and compiling it again for the next scene update cost about 250 ms a time in software GL
// (measured here: long tasks at every /scene update, none with shared materials).
const materials = new Map();
function sharedMaterial(type, options) {
  const key = `${type.name} ${JSON.stringify(options)}`;
  let m = materials.get(key);
  if (!m) {
    m = new type(options);
    materials.set(key, m);
  }
  return m;
}

// Instanced meshes for a list of primitives that share a shape (cubes, cylinders, spheres).
// colorSpace: the space the colours are given in (none: taken as they are, as the scene's other
// colours).
function instanced(geometry, list, opaque, colorSpace = null) {
  const transparent = !opaque && list.some((p) => p.color.a < 0.999);
  const material = sharedMaterial(THREE.MeshLambertMaterial, { transparent, opacity: transparent ? list[0].color.a : 1 });
  const mesh = new THREE.InstancedMesh(geometry, material, list.length);
  const m = new THREE.Matrix4(), q = new THREE.Quaternion(), s = new THREE.Vector3(), t = new THREE.Vector3();
  list.forEach((p, i) => {
    t.set(p.pose.position.x, p.pose.position.y, p.pose.position.z);
    q.set(p.pose.orientation.x, p.pose.orientation.y, p.pose.orientation.z, p.pose.orientation.w);
    s.set(p.size.x, p.size.y, p.size.z);
    mesh.setMatrixAt(i, m.compose(t, q, s));
    mesh.setColorAt(i, colorSpace ? new THREE.Color().setRGB(p.color.r, p.color.g, p.color.b, colorSpace) : color(p.color));
  });
  mesh.instanceMatrix.needsUpdate = true;
  if (mesh.instanceColor) mesh.instanceColor.needsUpdate = true;
  return mesh;
}

function lineObject(l) {
  const pts = l.points.map((p) => new THREE.Vector3(p.x, p.y, p.z));
  const geometry = new THREE.BufferGeometry().setFromPoints(pts);
  const material = sharedMaterial(THREE.LineBasicMaterial, { color: color(l.color).getHex(), transparent: l.color.a < 1, opacity: l.color.a });
  const type = l.type === 2 ? THREE.LineSegments : l.type === 1 ? THREE.LineLoop : THREE.Line;  // LINE_LIST, LOOP, STRIP
  const line = new type(geometry, material);
  setPose(line, l.pose);
  return line;
}

function disposeTree(object) {
  object.traverse((o) => {
    if (o.isInstancedMesh) o.dispose();  // its instance buffers
    else if (o.geometry && o.geometry !== unitBox && o.geometry !== unitCylinder && o.geometry !== unitSphere) o.geometry.dispose();
  });
}

export class SceneView {
  constructor(root, store) {
    this.root = root;
    this.store = store;
    const canvas = root.querySelector("canvas");
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: false });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x14161a);
    this.camera = new THREE.PerspectiveCamera(60, 1, 0.05, 400);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(-8, -8, 7);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(5, 0, 1);
    this.controls.enableDamping = true;
    this.mode = "orbit";  // or "chase"
    this.entities = new Map();  // id -> Object3D
    this.renders = 0;
    this.sceneUpdates = 0;
    this.mapEntity = null;      // the newest "map" entity as received (redrawn when the floor is toggled)
    this.showFloor = false;
    this.mapStyle = null;       // what the map's drawing holds: {drawn, floor, zRange}

    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x303040, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(5, -10, 20);
    this.scene.add(sun);
    const grid = new THREE.GridHelper(80, 80, 0x3a3f47, 0x262a30);
    grid.rotateX(Math.PI / 2);  // into the xy plane
    this.scene.add(grid);
    this.scene.add(new THREE.AxesHelper(1));

    this.drone = this.makeDrone();
    this.drone.visible = false;
    this.scene.add(this.drone);
    this.frustum = null;

    this.resizer = new ResizeObserver(() => this.resize());
    this.resizer.observe(canvas);
    this.resize();
    // Drawn on demand (a scene update, a pose, the camera moved), at most once per animation
    // frame: software GL in a headless browser or a laptop on battery should not redraw a still view.
    this.dirty = true;
    this.controls.addEventListener("change", () => (this.dirty = true));
    // Without a GPU (SwiftShader: headless browsers, remote desktops) every presented WebGL frame
    // is read back into the software compositor, which starves the FPV's decoding (measured here:
    // FPV at 7 fps when the 3D view ran at its natural rate, 30 fps without it): the view then
    // draws at most 4 times a second, and its title says so.
    this.software = /SwiftShader|llvmpipe|Software/i.test(this.rendererName());
    this.minIntervalMs = this.software ? 250 : 0;
    if (this.software) this.renderer.setPixelRatio(1);
    this.lastRender = -Infinity;
    const loop = (now) => {
      const moved = this.mode === "orbit" ? this.controls.update() : false;
      if (moved) this.dirty = true;
      if (this.dirty && now - this.lastRender >= this.minIntervalMs) {
        this.lastRender = now;
        this.render();
      }
      this.animationFrame = requestAnimationFrame(loop);
    };
    this.animationFrame = requestAnimationFrame(loop);

    this.listeners = new AbortController();
    const signal = this.listeners.signal;
    for (const radio of root.querySelectorAll("input[name=camera]")) {
      radio.addEventListener("change", () => radio.checked && store.set({ cameraMode: radio.value }), { signal });
    }
    const floorBox = root.querySelector("[data-scene=floor]");
    floorBox.addEventListener("change", () => store.set({ showFloor: floorBox.checked }), { signal });
    this.unsubscribe = store.subscribe((st, changed) => this.fromState(st, changed), ["cameraMode", "showFloor"]);
    this.fromState(store.get(), new Set(["cameraMode", "showFloor"]));
  }

  fromState(s, changed) {
    if (changed.has("cameraMode") && s.cameraMode !== this.mode) this.setMode(s.cameraMode);
    if (changed.has("cameraMode")) {
      for (const radio of this.root.querySelectorAll("input[name=camera]")) radio.checked = radio.value === s.cameraMode;
    }
    if (changed.has("showFloor")) {
      this.showFloor = !!s.showFloor;
      this.root.querySelector("[data-scene=floor]").checked = this.showFloor;
      if (this.mapEntity) this.addEntity(this.mapEntity);
    }
  }

  dispose() {
    cancelAnimationFrame(this.animationFrame);
    this.listeners.abort();
    this.unsubscribe();
    this.resizer.disconnect();
    this.controls.dispose();
    this.clear();
    this.renderer.dispose();
  }

  rendererName() {
    const gl = this.renderer.getContext();
    const info = gl.getExtension("WEBGL_debug_renderer_info");
    return info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)) : "";
  }

  makeDrone() {
    const g = new THREE.Group();
    const body = new THREE.Mesh(new THREE.BoxGeometry(0.22, 0.12, 0.06), new THREE.MeshLambertMaterial({ color: 0x4fc3f7 }));
    g.add(body);
    const arm = new THREE.MeshLambertMaterial({ color: 0x90a4ae });
    for (const [x, y] of [[1, 1], [1, -1], [-1, 1], [-1, -1]]) {
      const rotor = new THREE.Mesh(new THREE.CylinderGeometry(0.08, 0.08, 0.01, 16).rotateX(Math.PI / 2), arm);
      rotor.position.set(0.13 * x, 0.13 * y, 0.03);
      g.add(rotor);
    }
    const nose = new THREE.Mesh(new THREE.ConeGeometry(0.03, 0.08, 8).rotateZ(-Math.PI / 2), new THREE.MeshLambertMaterial({ color: 0xef5350 }));
    nose.position.set(0.15, 0, 0);
    g.add(nose);
    return g;
  }

  resize() {
    const w = this.canvas.clientWidth, h = this.canvas.clientHeight;
    if (w === 0 || h === 0) return;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  // One foxglove.SceneUpdate: deletions, then each entity replaces the one of its id.
  update(msg) {
    this.sceneUpdates += 1;
    for (const d of msg.deletions ?? []) {
      if (d.type === 1) this.clear();  // ALL
      else this.remove(d.id);
    }
    for (const e of msg.entities ?? []) this.addEntity(e);
    this.dirty = true;
  }

  // One entity, in place of the one of its id. The map's cubes go through styleMapVoxels.
  addEntity(e) {
    this.remove(e.id);
    const g = new THREE.Group();
    g.name = e.id;
    if (e.id === "map") {
      // Viridis is defined in sRGB: converted, it looks as designed (dark violet to yellow).
      this.mapEntity = e;
      const styled = styleMapVoxels(e.cubes, { showFloor: this.showFloor });
      this.mapStyle = { drawn: styled.cubes.length, floor: styled.floor, zRange: styled.zRange };
      if (styled.cubes.length) g.add(instanced(unitBox, styled.cubes, true, THREE.SRGBColorSpace));
    } else if (e.cubes?.length) {
      g.add(instanced(unitBox, e.cubes, true));
    }
    if (e.cylinders?.length) g.add(instanced(unitCylinder, e.cylinders, true));
    if (e.spheres?.length) g.add(instanced(unitSphere, e.spheres, true));
    for (const l of e.lines ?? []) if (l.points.length > 1) g.add(lineObject(l));
    this.entities.set(e.id, g);
    this.scene.add(g);
    if (e.id === "course" && !this.framed && g.children.length) this.frame(g);
    this.dirty = true;
  }

  // The orbit camera's first view: the whole course, from behind its start and above.
  frame(object) {
    const box = new THREE.Box3().setFromObject(object);
    if (box.isEmpty()) return;
    this.framed = true;
    const center = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3()).length();
    this.controls.target.copy(center);
    this.camera.position.set(box.min.x - 0.35 * size, center.y - 0.55 * size, center.z + 0.45 * size);
    this.controls.update();
    this.dirty = true;
  }

  remove(id) {
    if (id === "map") {
      this.mapEntity = null;
      this.mapStyle = null;
    }
    const old = this.entities.get(id);
    if (!old) return;
    this.scene.remove(old);
    disposeTree(old);
    this.entities.delete(id);
  }

  clear() {
    for (const id of [...this.entities.keys()]) this.remove(id);
    this.framed = false;
  }

  // /tf world -> body.
  setPose(transform) {
    this.drone.visible = true;
    this.drone.position.set(transform.translation.x, transform.translation.y, transform.translation.z);
    this.drone.quaternion.set(transform.rotation.x, transform.rotation.y, transform.rotation.z, transform.rotation.w);
    this.dirty = true;
  }

  // The FPV camera's frustum (to 2 m), from its calibration and the body -> camera transform.
  setCamera(calibration, bodyFromCamera) {
    if (this.frustum) {
      this.drone.remove(this.frustum);
      disposeTree(this.frustum);
    }
    const K = calibration.K, w = calibration.width, h = calibration.height, d = 2.0;
    const corner = (u, v) => new THREE.Vector3(((u - K[2]) / K[0]) * d, ((v - K[5]) / K[4]) * d, d);
    const o = new THREE.Vector3(0, 0, 0);
    const c = [corner(0, 0), corner(w, 0), corner(w, h), corner(0, h)];
    const pts = [o, c[0], o, c[1], o, c[2], o, c[3], c[0], c[1], c[1], c[2], c[2], c[3], c[3], c[0]];
    const frustum = new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(pts),
      new THREE.LineBasicMaterial({ color: 0xffd54f, transparent: true, opacity: 0.8 }));
    frustum.position.set(bodyFromCamera.translation.x, bodyFromCamera.translation.y, bodyFromCamera.translation.z);
    const r = bodyFromCamera.rotation;
    frustum.quaternion.set(r.x, r.y, r.z, r.w);
    this.frustum = frustum;
    this.drone.add(frustum);
  }

  setMode(mode) {
    this.mode = mode;
    this.controls.enabled = mode === "orbit";
    if (mode === "orbit") this.controls.target.copy(this.drone.position);
    this.dirty = true;
  }

  render() {
    this.dirty = false;
    if (this.mode === "chase" && this.drone.visible) {
      // 3 m behind and 1.2 m above the drone, along its heading, looking 3 m ahead of it.
      const forward = new THREE.Vector3(1, 0, 0).applyQuaternion(this.drone.quaternion);
      forward.z = 0;
      if (forward.lengthSq() < 1e-6) forward.set(1, 0, 0);
      forward.normalize();
      const want = this.drone.position.clone().addScaledVector(forward, -3).add(new THREE.Vector3(0, 0, 1.2));
      this.camera.position.lerp(want, 0.15);
      this.camera.lookAt(this.drone.position.clone().addScaledVector(forward, 3));
    }
    this.renderer.render(this.scene, this.camera);
    this.renders += 1;
  }

  // The share of the canvas's pixels that are not the background (the browser test's check that
  // the view draws the scene).
  drawnFraction() {
    this.render();  // and read it back in the same task (the drawing buffer is not preserved)
    const gl = this.renderer.getContext();
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    const px = new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    let n = 0;
    for (let i = 0; i < px.length; i += 4) if (Math.abs(px[i] - 0x14) + Math.abs(px[i + 1] - 0x16) + Math.abs(px[i + 2] - 0x1a) > 12) n += 1;
    return n / (w * h);
  }
}
