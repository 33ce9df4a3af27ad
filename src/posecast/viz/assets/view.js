// posecast view: draws the windows of the page's data with three.js. The data format is written
// by posecast/viz/view.py (page_data); window.posecastView is the hook the browser tests drive.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

const data = JSON.parse(document.getElementById("posecast-data").textContent);
const api = (window.posecastView = { ready: false, error: null, frame: 0, window: 0 });

// [left, right, centre] shades per track, from the palette of posecast/viz/colors.py (page_data's "colors"):
// each model in its colour of the report's curves and the renders, the ground truth and the seed their own
const SEED = data.colors.seed;
const TRUTH = data.colors.truth;
const MODELS = data.colors.models;
// error colour map (low → high): pale grey where a joint is right, through yellow to dark red where it breaks
const ERROR_STOPS = ["#d1d5db", "#fde047", "#f97316", "#dc2626", "#7f1d1d"].map((c) => new THREE.Color(c));

const skel = data.skeleton;
const J = skel.joints.length;
const bones = skel.parents.map((p, j) => [p, j]).filter(([p]) => p >= 0);
// a model of K futures a window: its track is the best of them, and a "futures" track draws all K faint beside it
const FUTURES = data.futures || data.models.map(() => 0);
const FAINT = data.future_alpha; // the opacity of one future's bones (viz/colors.py, as the renders draw them)
const tracks = [
  { name: "seed", kind: "seed", colors: SEED },
  { name: "ground truth", kind: "truth", colors: TRUTH },
  ...data.models.map((m, i) => ({ name: FUTURES[i] ? `${m} (best of ${FUTURES[i]})` : m, kind: "pred", model: i, colors: MODELS[i] })),
  ...data.models.flatMap((m, i) =>
    FUTURES[i] ? [{ name: `${m}: ${FUTURES[i]} futures`, kind: "futures", model: i, colors: MODELS[i] }] : []),
];
api.tracks = tracks.map((t) => ({ name: t.name, kind: t.kind, colors: t.colors }));

function message(text) {
  document.getElementById("message").textContent = text;
}

function fail(err) {
  api.error = String(err && err.message ? err.message : err);
  message("posecast view cannot draw: " + api.error);
  console.error(err);
}

// ------------------------------------------------------------------------------------- data

async function decodePositions() {
  if (!("DecompressionStream" in window)) throw new Error("this browser has no DecompressionStream (gzip)");
  const raw = atob(data.positions);
  const bytes = new Uint8Array(raw.length);
  for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
  const q = new Int16Array(await new Response(stream).arrayBuffer());
  const C = J * 3;
  let offset = 0;
  const block = (frames) => {
    const part = q.subarray(offset, offset + frames * C);
    offset += frames * C;
    for (let i = C; i < part.length; i++) part[i] += part[i - C]; // undo the deltas; Int16Array wraps like numpy
    return Float32Array.from(part, (v) => v * data.step);
  };
  for (const w of data.windows) {
    w.seed = block(w.seed_frames);
    w.truth = block(w.frames);
    w.preds = data.models.map(() => block(w.frames));
    w.futures = FUTURES.map((k) => Array.from({ length: k }, () => block(w.frames)));
  }
  if (offset !== q.length) throw new Error(`position buffer has ${q.length} values, the windows need ${offset}`);
}

// the pose a track shows at frame f: the seed first, then its own frames
function pose(w, track, f) {
  const Ts = w.seed_frames;
  if (track.kind === "seed" || f < Ts) return [w.seed, Math.min(f, Ts - 1), true];
  const arr = track.kind === "truth" ? w.truth : w.preds[track.model];
  return [arr, f - Ts, false];
}

function extent(w) {
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (const arr of [w.seed, w.truth]) {
    for (let i = 0; i < arr.length; i++) {
      const k = i % 3;
      if (arr[i] < lo[k]) lo[k] = arr[i];
      if (arr[i] > hi[k]) hi[k] = arr[i];
    }
  }
  return { lo, hi };
}

// ------------------------------------------------------------------------------------- scene

let renderer, scene, camera, controls, floor, figure;
let dirty = true; // draw only when something changed: software WebGL and laptops stay idle otherwise
const invalidate = () => (dirty = true);
const state = { frame: 0, window: 0, playing: false, layout: "side", errors: true, visible: tracks.map(() => true) };

function buildScene() {
  const canvas = document.getElementById("scene");
  renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  scene = new THREE.Scene();
  scene.background = new THREE.Color("#f3f4f6"); // the floor's colour: no horizon line
  const { lo, hi } = extent(data.windows[0]);
  const across = Math.max(hi[0] - lo[0], hi[2] - lo[2]);
  const height = Math.max(hi[1] - lo[1], 0.3 * across, 1e-9);
  const width = Math.max(across, 0.3 * height);
  figure = { height, spacing: Math.max(1.3 * width, 0.7 * height) };
  // Every length of the scene is a multiple of the figure's height, so that any unit (thigh units,
  // metres, mm) draws alike: the clipping planes, the orbit's reach, the floor and the bone radius.
  camera = new THREE.PerspectiveCamera(35, 1, 0.003 * height, 400 * height);
  controls = new OrbitControls(camera, canvas);
  controls.minDistance = 0.1 * height;
  controls.maxDistance = 100 * height; // the floor (400 heights across) still reaches the horizon from there
  controls.addEventListener("change", invalidate);
  floor = new THREE.Group();
  const plane = new THREE.Mesh(new THREE.PlaneGeometry(1, 1), new THREE.MeshBasicMaterial({ color: "#f3f4f6" }));
  plane.rotation.x = -Math.PI / 2;
  plane.scale.set(400 * height, 400 * height, 1);
  const grid = new THREE.GridHelper(20 * height, 40, "#d1d5db", "#e5e7eb");
  grid.position.y = 1e-3 * height;
  floor.add(plane, grid);
  scene.add(floor);
  const boneGeometry = new THREE.CylinderGeometry(1, 1, 1, 10);
  const jointGeometry = new THREE.SphereGeometry(1, 12, 8);
  for (const t of tracks) {
    if (t.kind === "futures") {
      // all K futures' bones in one mesh, in the model's colour, see-through: where futures agree they darken
      const material = new THREE.MeshBasicMaterial({ color: "#ffffff", transparent: true, opacity: FAINT, depthWrite: false });
      t.bones = new THREE.InstancedMesh(boneGeometry, material, bones.length * FUTURES[t.model]);
      t.bones.frustumCulled = false;
      t.bones.renderOrder = -1; // under the solid figures
      scene.add(t.bones);
      continue;
    }
    t.bones = new THREE.InstancedMesh(boneGeometry, new THREE.MeshBasicMaterial({ color: "#ffffff" }), bones.length);
    t.joints = new THREE.InstancedMesh(jointGeometry, new THREE.MeshBasicMaterial({ color: "#ffffff" }), J);
    t.bones.frustumCulled = t.joints.frustumCulled = false; // instances move every frame
    if (t.kind === "pred" && FUTURES[t.model]) {
      // the best future over its faint siblings (which write no depth): drawn after them, in the transparent pass
      for (const mesh of [t.bones, t.joints]) Object.assign(mesh.material, { transparent: true, opacity: 1 });
      t.bones.renderOrder = t.joints.renderOrder = 1;
    }
    scene.add(t.bones, t.joints);
    t.label = document.createElement("div");
    t.label.textContent = t.name;
    document.getElementById("labels").append(t.label);
  }
  new ResizeObserver(resize).observe(document.getElementById("stage"));
  resize();
}

function resize() {
  const stage = document.getElementById("stage");
  const w = Math.max(stage.clientWidth, 1), h = Math.max(stage.clientHeight, 1);
  renderer.setSize(w, h, false);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  invalidate();
}

function sideColor(track, j) {
  const s = skel.sides[j];
  return track.colors[s > 0 ? 0 : s < 0 ? 1 : 2];
}

function errorColor(value, out) {
  const x = Math.min(Math.max(value / (data.error_scale || 1), 0), 1) * (ERROR_STOPS.length - 1);
  const k = Math.min(Math.floor(x), ERROR_STOPS.length - 2);
  return out.copy(ERROR_STOPS[k]).lerp(ERROR_STOPS[k + 1], x - k);
}

// the tracks that take a place of their own (the futures are drawn in their model's place)
function shownTracks() {
  const w = data.windows[state.window];
  return tracks.filter((t, i) => state.visible[i] && t.kind !== "futures" && (t.kind !== "seed" || w.seed_frames > 0));
}

function modelTrack(t) {
  return tracks.find((u) => u.kind === "pred" && u.model === t.model);
}

function drawFutures(t, w, xs, r) {
  const home = modelTrack(t);
  const shown = state.visible[tracks.indexOf(t)] && xs.has(home) && state.frame >= w.seed_frames;
  t.bones.visible = shown;
  if (!shown) return;
  const x0 = xs.get(home), f = state.frame - w.seed_frames;
  w.futures[t.model].forEach((arr, k) => {
    const at = (j, v) => v.set(arr[(f * J + j) * 3] + x0, arr[(f * J + j) * 3 + 1], arr[(f * J + j) * 3 + 2]);
    bones.forEach(([p, j], b) => {
      at(p, _a);
      at(j, _b);
      const length = _d.subVectors(_b, _a).length();
      _q.setFromUnitVectors(_up, length > 1e-9 ? _d.divideScalar(length) : _up);
      _m.compose(_p.addVectors(_a, _b).multiplyScalar(0.5), _q, _s.set(0.6 * r, length, 0.6 * r));
      t.bones.setMatrixAt(k * bones.length + b, _m);
      t.bones.setColorAt(k * bones.length + b, _c.set(sideColor(t, j)));
    });
  });
  t.bones.instanceMatrix.needsUpdate = true;
  t.bones.instanceColor.needsUpdate = true;
}

function offsets() {
  const shown = shownTracks();
  const x = new Map();
  shown.forEach((t, k) => x.set(t, state.layout === "side" ? (k - (shown.length - 1) / 2) * figure.spacing : 0));
  return x;
}

const _m = new THREE.Matrix4(), _q = new THREE.Quaternion(), _s = new THREE.Vector3(), _a = new THREE.Vector3(),
  _b = new THREE.Vector3(), _d = new THREE.Vector3(), _c = new THREE.Color(), _up = new THREE.Vector3(0, 1, 0),
  _p = new THREE.Vector3();

function drawFrame() {
  const w = data.windows[state.window];
  const xs = offsets();
  const r = 0.018 * figure.height;
  for (const t of tracks) {
    if (t.kind === "futures") {
      drawFutures(t, w, xs, r);
      continue;
    }
    const shown = xs.has(t);
    t.bones.visible = t.joints.visible = shown;
    t.label.style.display = shown ? "" : "none";
    if (!shown) continue;
    const x0 = xs.get(t);
    const [arr, f, isSeed] = pose(w, t, state.frame);
    const at = (j, v) => v.set(arr[(f * J + j) * 3] + x0, arr[(f * J + j) * 3 + 1], arr[(f * J + j) * 3 + 2]);
    const colors = isSeed ? SEED : t.colors;
    bones.forEach(([p, j], b) => {
      at(p, _a);
      at(j, _b);
      const length = _d.subVectors(_b, _a).length();
      _q.setFromUnitVectors(_up, length > 1e-9 ? _d.divideScalar(length) : _up);
      _m.compose(_p.addVectors(_a, _b).multiplyScalar(0.5), _q, _s.set(r, length, r));
      t.bones.setMatrixAt(b, _m);
      t.bones.setColorAt(b, _c.set(colors[skel.sides[j] > 0 ? 0 : skel.sides[j] < 0 ? 1 : 2]));
    });
    const withErrors = state.errors && t.kind === "pred" && !isSeed;
    for (let j = 0; j < J; j++) {
      at(j, _a);
      _m.compose(_a, _q.identity(), _s.set(1.8 * r, 1.8 * r, 1.8 * r));
      t.joints.setMatrixAt(j, _m);
      if (withErrors) {
        const i = (f * J + j) * 3;
        const e = Math.hypot(arr[i] - w.truth[i], arr[i + 1] - w.truth[i + 1], arr[i + 2] - w.truth[i + 2]);
        t.joints.setColorAt(j, errorColor(e, _c));
      } else t.joints.setColorAt(j, _c.set(isSeed ? SEED[2] : sideColor(t, j)));
    }
    for (const mesh of [t.bones, t.joints]) {
      mesh.instanceMatrix.needsUpdate = true;
      mesh.instanceColor.needsUpdate = true;
    }
    t.anchor = new THREE.Vector3(x0, floor.position.y + 1.12 * figure.height, 0);
  }
  updateTime();
  invalidate();
}

function placeLabels() {
  const stage = document.getElementById("stage");
  let k = 0; // overlaid figures share one anchor: their labels stack upwards
  for (const t of tracks) {
    if (!t.label || t.label.style.display === "none" || !t.anchor) continue;
    _p.copy(t.anchor).project(camera);
    const lift = state.layout === "overlay" ? 20 * k++ : 0;
    t.label.style.left = `${((_p.x + 1) / 2) * stage.clientWidth}px`;
    t.label.style.top = `${((1 - _p.y) / 2) * stage.clientHeight - lift}px`;
  }
}

function fitCamera() {
  const n = Math.max(state.layout === "side" ? shownTracks().length : 1, 1);
  const span = Math.max(n * figure.spacing, 1.2 * figure.height);
  const mid = floor.position.y + 0.5 * figure.height;
  const tan = Math.tan((camera.fov * Math.PI) / 360);
  // far enough that the row of figures fits the width and one figure the height, with a margin
  const dist = 0.55 * Math.max(span / (tan * camera.aspect), (1.3 * figure.height) / tan);
  // many figures side by side: let the orbit and the far plane reach past the fitted distance
  controls.maxDistance = Math.max(100 * figure.height, 4 * dist);
  camera.far = controls.maxDistance + 300 * figure.height;
  camera.updateProjectionMatrix();
  camera.position.set(0.12 * dist, mid + 0.22 * dist, dist);
  controls.target.set(0, mid, 0);
  controls.update();
  invalidate();
}

function loop() {
  requestAnimationFrame(loop);
  if (state.playing) {
    const now = performance.now();
    const w = data.windows[state.window];
    const total = w.seed_frames + w.frames;
    const step = Math.floor(((now - state.clock) * data.fps) / 1000);
    if (step > 0) {
      state.clock += (step * 1000) / data.fps;
      setFrame((state.frame + step) % total);
    }
  }
  if (dirty) {
    dirty = false;
    placeLabels();
    renderer.render(scene, camera);
    api.renders = (api.renders || 0) + 1;
  }
}

// ------------------------------------------------------------------------------------- controls

function timeText(w, f) {
  if (w.seed_frames === 0) return `frame ${f} · ${Math.round((f * 1000) / data.fps)} ms`;
  const ms = Math.round(((f - (w.seed_frames - 1)) * 1000) / data.fps);
  return `${f < w.seed_frames ? "seed" : "prediction"} · ${ms > 0 ? "+" : ""}${ms} ms`;
}

function updateTime() {
  const w = data.windows[state.window];
  document.getElementById("time").textContent = timeText(w, state.frame);
  document.getElementById("frame").value = String(state.frame);
}

function setFrame(f) {
  const w = data.windows[state.window];
  state.frame = Math.max(0, Math.min(f, w.seed_frames + w.frames - 1));
  api.frame = state.frame;
  drawFrame();
}

function setWindow(i) {
  state.window = i;
  api.window = i;
  const w = data.windows[i];
  floor.position.y = extent(w).lo[1];
  const slider = document.getElementById("frame");
  slider.max = String(w.seed_frames + w.frames - 1);
  const boundary = document.getElementById("boundary");
  boundary.style.display = w.seed_frames > 0 ? "" : "none";
  // the slider's thumb is ~16 px wide: its centre runs from 8 px to (width − 8 px)
  const fraction = (w.seed_frames - 0.5) / Math.max(w.seed_frames + w.frames - 1, 1);
  boundary.style.left = `calc(8px + (100% - 16px) * ${fraction})`;
  document.querySelectorAll("#windows tbody tr").forEach((tr, k) => tr.classList.toggle("selected", k === i));
  setFrame(Math.min(state.frame, w.seed_frames + w.frames - 1));
}

function fmt(x) {
  return x === undefined || x === null ? "" : Math.abs(x) >= 100 ? x.toFixed(1) : x.toFixed(3);
}

function buildPanel() {
  document.getElementById("title").textContent = data.title;
  const names = [
    ["protocol", data.protocol || "none (files)"],
    ["data", data.data],
    ["metric", `${data.metric} (${data.units}); window error: ${data.window_error}`],
    ["skeleton", `${skel.name}, ${J} joints · ${data.fps} fps · ${data.windows.length} windows`],
  ];
  if (data.note) names.push(["note", data.note]);
  const box = document.getElementById("names");
  for (const [k, v] of names) {
    const span = document.createElement("span");
    span.innerHTML = `<b>${k}:</b> `;
    span.append(document.createTextNode(v));
    box.append(span);
  }
  const list = document.getElementById("tracks");
  tracks.forEach((t, i) => {
    const label = document.createElement("label");
    const box = document.createElement("input");
    box.type = "checkbox";
    box.checked = state.visible[i];
    box.dataset.track = t.name;
    box.addEventListener("change", () => {
      state.visible[i] = box.checked;
      drawFrame();
    });
    const swatch = document.createElement("span");
    swatch.className = "swatch";
    swatch.style.background = `linear-gradient(90deg, ${t.colors[0]} 50%, ${t.colors[1]} 50%)`;
    label.append(box, swatch, document.createTextNode(` ${t.name}`));
    list.append(label);
  });
  const hint = document.createElement("div");
  hint.textContent = "left limbs dark, right limbs light";
  list.append(hint);
  const head = document.querySelector("#windows thead");
  head.innerHTML = "<tr><th>#</th><th>action</th><th>index</th></tr>";
  for (const m of data.models) head.rows[0].append(Object.assign(document.createElement("th"), { textContent: m }));
  const body = document.querySelector("#windows tbody");
  data.windows.forEach((w, k) => {
    const tr = body.insertRow();
    for (const v of [k, w.action, w.index, ...data.models.map((m) => fmt(w.errors[m]))]) tr.insertCell().textContent = v;
    tr.addEventListener("click", () => setWindow(k));
  });
  sortable(head, body);
  const legend = document.getElementById("legend");
  if (data.models.length && data.error_scale > 0) {
    const stops = ERROR_STOPS.map((c) => "#" + c.getHexString()).join(", ");
    legend.innerHTML = `<div>per-joint error (${data.units})</div><div class="bar" style="background: linear-gradient(90deg, ${stops})"></div>`;
    const ends = Object.assign(document.createElement("div"), { className: "ends" });
    ends.append(Object.assign(document.createElement("span"), { textContent: "0" }),
      Object.assign(document.createElement("span"), { textContent: `≥ ${fmt(data.error_scale)}` }));
    legend.append(ends);
  } else {
    legend.style.display = "none";
    document.getElementById("error-colours").parentElement.style.display = "none";
  }
}

// clicking a column header sorts the windows by it
function sortable(head, body) {
  head.querySelectorAll("th").forEach((th, col) => {
    th.addEventListener("click", () => {
      const rows = [...body.rows];
      const key = (tr) => (col === 1 ? tr.cells[col].textContent : parseFloat(tr.cells[col].textContent) || 0);
      const up = th.dataset.order !== "up";
      rows.sort((a, b) => (key(a) < key(b) ? -1 : key(a) > key(b) ? 1 : 0) * (up ? 1 : -1));
      th.dataset.order = up ? "up" : "down";
      body.append(...rows);
    });
  });
}

function bindControls() {
  const slider = document.getElementById("frame");
  slider.addEventListener("input", () => setFrame(parseInt(slider.value, 10)));
  const play = document.getElementById("play");
  const setPlaying = (on) => {
    state.playing = on;
    state.clock = performance.now();
    play.textContent = on ? "pause" : "play";
  };
  play.addEventListener("click", () => setPlaying(!state.playing));
  document.addEventListener("keydown", (e) => {
    if (e.target.closest("input, button, select")) return; // controls handle their own keys (the slider its arrows)
    if (e.code === "Space") { e.preventDefault(); setPlaying(!state.playing); }
    if (e.code === "ArrowRight") setFrame(state.frame + 1);
    if (e.code === "ArrowLeft") setFrame(state.frame - 1);
  });
  document.querySelectorAll("input[name=layout]").forEach((radio) => radio.addEventListener("change", () => {
    state.layout = radio.value;
    drawFrame();
    fitCamera();
  }));
  const errors = document.getElementById("error-colours");
  errors.addEventListener("change", () => { state.errors = errors.checked; drawFrame(); });
  document.getElementById("reset-camera").addEventListener("click", fitCamera);
  api.setFrame = setFrame;
  api.setWindow = setWindow;
  api.play = setPlaying;
}

async function main() {
  try {
    buildPanel();
    await decodePositions();
    buildScene();
    bindControls();
    setWindow(0);
    fitCamera();
    renderer.render(scene, camera);
    loop();
    api.ready = true;
  } catch (err) {
    fail(err);
  }
}

main();
