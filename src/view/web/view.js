// The live view: one WebSocket to the urteleop binary (/ws), a three.js scene of the arm drawn
// from the hello message's DH table and each frame's joint angles, strip charts, a banner.
// Message fields: docs/VIEW.md. No bundler, no network beyond the page's own origin.

import * as THREE from '/three/build/three.module.js';
import { OrbitControls } from '/three/examples/jsm/controls/OrbitControls.js';
import { chain, poseMatrix } from './kinematics.js';
import { StripChart } from './plots.js';

// Counters the browser test reads (and the page POSTs to /report when the URL has ?report=1).
const stats = {
  frames: 0,          // frames received
  framesApplied: 0,   // frames drawn (not while paused)
  renders: 0,
  fps: 0,             // frames received per second over the last two seconds
  webgl: false,
  webglRenderer: '',
  errors: [],
  hello: null,
  shown: null,        // the last frame drawn: its number, the joint angles as shown
  disconnects: 0,
  socketLog: [],      // when the WebSocket opened and closed (and its close code)
  contactsDrawn: 0,   // contact shapes of the hello added to the scene
  wrenchFrames: 0,    // frames drawn with the contact wrench arrow visible
  maxWrenchN: 0,      // the largest contact force drawn (N)
  wrenchNowN: 0,      // the contact force of the frame drawn last (0: no arrow)
  feedbackFrames: 0,  // frames drawn with the device force arrow visible
};
window.urteleopView = stats;
// The share of the 3D canvas that is not background: proof that WebGL drew the scene.
stats.drawnFraction = () => {
  const probe = document.createElement('canvas');
  probe.width = 160; probe.height = 100;
  const g = probe.getContext('2d');
  g.drawImage(canvas, 0, 0, probe.width, probe.height);
  const px = g.getImageData(0, 0, probe.width, probe.height).data;
  let drawn = 0;
  for (let i = 0; i < px.length; i += 4) {
    if (Math.abs(px[i] - 0x15) + Math.abs(px[i + 1] - 0x18) + Math.abs(px[i + 2] - 0x1c) > 24) drawn++;
  }
  return drawn / (px.length / 4);
};
window.addEventListener('error', e => stats.errors.push(String(e.message || e)));
window.addEventListener('unhandledrejection', e => stats.errors.push('unhandled rejection: ' + String(e.reason)));

const params = new URLSearchParams(location.search);
const $ = id => document.getElementById(id);

// ---- scene ----
const canvas = $('canvas3d');
let renderer;
try {
  renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  const gl = renderer.getContext();
  stats.webgl = !!gl;
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  stats.webglRenderer = info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
} catch (e) {
  stats.errors.push('WebGL: ' + e.message);
}
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x15181c);
const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 50);
camera.up.set(0, 0, 1);  // the robot's base frame: z up
const controls = renderer ? new OrbitControls(camera, canvas) : null;
scene.add(new THREE.HemisphereLight(0xffffff, 0x303030, 1.0));
const sun = new THREE.DirectionalLight(0xffffff, 0.6);
sun.position.set(2, -3, 4);
scene.add(sun);
const grid = new THREE.GridHelper(3, 30, 0x3a424c, 0x262c33);
grid.rotation.x = Math.PI / 2;  // the floor is the base's xy plane
scene.add(grid);

function axes(size) {
  const a = new THREE.AxesHelper(size);
  a.matrixAutoUpdate = false;
  scene.add(a);
  return a;
}
const baseAxes = axes(0.25);
baseAxes.matrix.identity();
const tcpAxes = axes(0.12);
const targetAxes = axes(0.1);
const filteredAxes = axes(0.07);
const jointAxes = [];

const linkMaterial = new THREE.MeshStandardMaterial({ color: 0x9aa7b4, metalness: 0.2, roughness: 0.6 });
const jointMaterial = new THREE.MeshStandardMaterial({ color: 0x4b86c5, metalness: 0.2, roughness: 0.5 });
const links = [];
const joints = [];
const unitCylinder = new THREE.CylinderGeometry(1, 1, 1, 16);
const unitSphere = new THREE.SphereGeometry(1, 16, 12);

function placeLink(mesh, a, b, radius) {
  const va = new THREE.Vector3(...a), vb = new THREE.Vector3(...b);
  const length = va.distanceTo(vb);
  mesh.visible = length > 1e-6;
  if (!mesh.visible) return;
  mesh.position.copy(va).add(vb).multiplyScalar(0.5);
  mesh.scale.set(radius, length, radius);
  mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), vb.sub(va).normalize());
}

// Fading trails: a ring of points whose colour fades toward the background with age.
class Trail {
  constructor(colour, capacity = 600) {
    this.capacity = capacity;
    this.points = [];
    this.colour = new THREE.Color(colour);
    this.geometry = new THREE.BufferGeometry();
    this.geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(capacity * 3), 3));
    this.geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(capacity * 3), 3));
    this.line = new THREE.Line(this.geometry, new THREE.LineBasicMaterial({ vertexColors: THREE.VertexColors }));
    scene.add(this.line);
  }
  push(p) {
    const last = this.points[this.points.length - 1];
    if (last && Math.hypot(p[0] - last[0], p[1] - last[1], p[2] - last[2]) < 5e-4) return;
    this.points.push(p.slice(0, 3));
    if (this.points.length > this.capacity) this.points.shift();
    const pos = this.geometry.attributes.position, col = this.geometry.attributes.color;
    const bg = scene.background, n = this.points.length;
    for (let i = 0; i < n; ++i) {
      pos.setXYZ(i, ...this.points[i]);
      const f = (i + 1) / n;  // 1: newest
      col.setXYZ(i, bg.r + (this.colour.r - bg.r) * f, bg.g + (this.colour.g - bg.g) * f, bg.b + (this.colour.b - bg.b) * f);
    }
    pos.needsUpdate = true;
    col.needsUpdate = true;
    this.geometry.setDrawRange(0, n);
    this.geometry.computeBoundingSphere();
  }
  clear() { this.points = []; this.geometry.setDrawRange(0, 0); }
}
const tcpTrail = new Trail(0x4fc3f7);
const targetTrail = new Trail(0xffb74d);
const filteredTrail = new Trail(0xba68c8);
let trailsOn = true;

let workspaceBox = null;
const contactMeshes = [];
// A force arrow: a shaft and a head along +y, scaled to the force (ArrowHelper's line is one
// pixel wide, too thin to see at the arm's scale). Drawn over the arm, which it may run along.
function forceArrow(color) {
  const material = new THREE.MeshBasicMaterial({ color, depthTest: false, transparent: true, opacity: 0.9 });
  const shaft = new THREE.Mesh(new THREE.CylinderGeometry(0.008, 0.008, 1, 12), material);
  const head = new THREE.Mesh(new THREE.ConeGeometry(0.025, 1, 16), material);
  const arrow = new THREE.Group();
  arrow.add(shaft, head);
  arrow.shaft = shaft;
  arrow.head = head;
  shaft.renderOrder = head.renderOrder = 10;
  arrow.visible = false;
  return arrow;
}
const wrenchArrow = forceArrow(0xef5350);
const feedbackArrow = forceArrow(0x66bb6a);
scene.add(wrenchArrow, feedbackArrow);
const kForceScale_m_per_N = 0.01;  // 10 N draws 10 cm

function setMatrix(object, m) {
  object.matrix.set(...m);
  object.matrixWorldNeedsUpdate = true;
}

// ---- presets ----
function preset(name) {
  const d = 2.2;
  const p = { iso: [d * 0.8, -d * 0.9, d * 0.7], front: [0, -d * 1.2, 0.5], side: [d * 1.2, 0, 0.5], top: [0.001, 0, d * 1.4] }[name];
  camera.position.set(...p);
  if (controls) { controls.target.set(0, 0, 0.4); controls.update(); }
}
for (const b of document.querySelectorAll('[data-view]')) b.addEventListener('click', () => preset(b.dataset.view));
preset('iso');

let paused = false;
$('pause').addEventListener('click', () => {
  paused = !paused;
  $('pause').textContent = paused ? 'resume display' : 'pause display';
});
$('trails').addEventListener('change', e => {
  trailsOn = e.target.checked;
  for (const t of [tcpTrail, targetTrail, filteredTrail]) t.line.visible = trailsOn;
});

// ---- plots ----
const plots = {
  error: new StripChart($('plot-error')),
  speed: new StripChart($('plot-speed')),
  acc: new StripChart($('plot-acc')),
  jerk: new StripChart($('plot-jerk')),
  cycle: new StripChart($('plot-cycle')),
};

// ---- messages ----
let hello = null;
function onHello(h) {
  if (hello) return;  // a reconnect to the same process: the scene is built already
  hello = h;
  stats.hello = { model: h.model, mode: h.mode };
  $('source').textContent = `${h.model} · ${h.mode} · ${h.source}`;
  for (let i = 0; i < 13; ++i) {
    const m = new THREE.Mesh(unitCylinder, linkMaterial);
    scene.add(m);
    links.push(m);
  }
  for (let i = 0; i < 6; ++i) {
    const j = new THREE.Mesh(unitSphere, jointMaterial);
    j.scale.setScalar(0.045);
    scene.add(j);
    joints.push(j);
    jointAxes.push(axes(0.06));
  }
  const w = h.workspace;
  const box = new THREE.Box3(new THREE.Vector3(...w.min_m), new THREE.Vector3(...w.max_m));
  workspaceBox = new THREE.Box3Helper(box, 0x5c6bc0);
  scene.add(workspaceBox);
  for (const c of h.contacts || []) addContact(c);
  plots.speed.limit = h.limits.linear_speed_mps;
  plots.acc.limit = h.limits.linear_acceleration_mps2;
  plots.jerk.limit = h.limits.linear_jerk_mps3;
  if (h.mode === 'replay') setupReplay(h.replay_duration_s);
}

function addContact(c) {
  const material = new THREE.MeshStandardMaterial({ color: 0x8d6e63, transparent: true, opacity: 0.45, side: THREE.DoubleSide });
  let mesh;
  if (c.kind === 'plane') {
    mesh = new THREE.Mesh(new THREE.PlaneGeometry(1.5, 1.5), material);
    mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), new THREE.Vector3(...c.normal).normalize());
  } else if (c.kind === 'box') {
    mesh = new THREE.Mesh(new THREE.BoxGeometry(...c.size_m), material);
  } else {
    mesh = new THREE.Mesh(new THREE.SphereGeometry(c.size_m[0], 24, 16), material);
  }
  mesh.position.set(...c.point_m);
  scene.add(mesh);
  contactMeshes.push(mesh);
  stats.contactsDrawn = contactMeshes.length;
}

const qCells = [...document.querySelectorAll('#joints td.q')];
const stateClass = {
  teleoperating: 'ok', idle: 'idle', 'waiting-for-robot': 'waiting', 'device-stale': 'warn', 'robot-stale': 'warn',
  'device-gap': 'warn', 'robot-gap': 'warn',
  'robot-not-ready': 'warn', 'invalid-input': 'fault', stopped: 'fault',
};

function onFrame(f) {
  stats.frames++;
  received.push(performance.now());
  if (paused || !hello) return;
  stats.framesApplied++;
  const { frames, points, tcp } = chain(hello.dh, hello.tcp_offset, f.q);
  for (let i = 0; i + 1 < points.length && i < links.length; ++i) placeLink(links[i], points[i], points[i + 1], 0.035);
  for (let i = 0; i < 6; ++i) {
    const m = frames[i];
    joints[i].position.set(m[3], m[7], m[11]);
    setMatrix(jointAxes[i], frames[i + 1]);
  }
  setMatrix(tcpAxes, poseMatrix(f.tcp));
  // No target yet (a session before its first engage logs zeros): nothing to draw.
  const hasTarget = Array.isArray(f.target) && f.target.some(v => v !== 0);
  targetAxes.visible = filteredAxes.visible = hasTarget;
  if (hasTarget) {
    setMatrix(targetAxes, poseMatrix(f.target));
    setMatrix(filteredAxes, poseMatrix(f.target_f));
  }
  if (trailsOn) {
    tcpTrail.push(f.tcp);
    if (hasTarget) { targetTrail.push(f.target); filteredTrail.push(f.target_f); }
  }
  const wrenchN = showForce(wrenchArrow, f.wrench, f.tcp);
  stats.wrenchNowN = wrenchArrow.visible ? wrenchN : 0;
  if (wrenchArrow.visible) { stats.wrenchFrames++; stats.maxWrenchN = Math.max(stats.maxWrenchN, wrenchN); }
  showForce(feedbackArrow, f.feedback_n, f.tcp);
  if (feedbackArrow.visible) stats.feedbackFrames++;

  const shownDeg = f.q.map(v => (v * 180 / Math.PI).toFixed(2));
  qCells.forEach((c, i) => { c.textContent = shownDeg[i]; });
  $('time').textContent = f.t.toFixed(2) + ' s';
  $('rate').textContent = (f.rate_hz || 0).toFixed(0) + ' Hz';
  $('clutch').textContent = f.engaged ? 'engaged' : 'released';
  $('robot').textContent = `${f.robot_mode} / ${f.safety_mode}`;
  $('limited').textContent = f.limited || '–';
  const protective = f.safety_mode !== 'NORMAL' && f.safety_mode !== 'REDUCED';
  $('banner').className = 'banner ' + (protective ? 'fault' : (stateClass[f.state] || 'warn'));
  $('banner-state').textContent = protective ? f.safety_mode : f.state;
  $('banner-reason').textContent = f.reason || (f.engaged ? 'following the operator' : '');

  plots.error.push(f.t, hasTarget ? f.err_mm : null, hasTarget ? f.err_mrad : null);
  plots.speed.push(f.t, f.speed, null);
  plots.acc.push(f.t, f.acc, null);
  plots.jerk.push(f.t, f.jerk, null);
  plots.cycle.push(f.t, f.cycle_us, f.rate_hz);
  if (hello.mode === 'replay') updateReplay(f);
  stats.shown = {
    seq: f.seq, t: f.t, q_rad: f.q, q_deg_shown: qCells.map(c => c.textContent),
    fk_tcp_m: [tcp[3], tcp[7], tcp[11]], frame_tcp_m: f.tcp.slice(0, 3),
  };
}

// Draws `force` (N) as an arrow from the TCP; returns its magnitude.
function showForce(arrow, force, tcpPose) {
  if (!Array.isArray(force)) { arrow.visible = false; return 0; }
  const v = new THREE.Vector3(force[0], force[1], force[2]);
  const n = v.length();
  arrow.visible = n > 1e-3;
  if (!arrow.visible) return n;
  arrow.position.set(tcpPose[0], tcpPose[1], tcpPose[2]);
  arrow.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), v.normalize());
  const length = Math.max(0.02, n * kForceScale_m_per_N);
  const headLength = Math.min(0.06, 0.4 * length);
  arrow.shaft.scale.set(1, length - headLength, 1);
  arrow.shaft.position.y = (length - headLength) / 2;
  arrow.head.scale.set(1, headLength, 1);
  arrow.head.position.y = length - headLength / 2;
  return n;
}

// ---- replay controls ----
let replayPlaying = true;
let sliderHeld = false;
function setupReplay(duration) {
  $('replay').hidden = false;
  $('replay-slider').max = String(duration);
  $('replay-play').textContent = 'pause';
  $('replay-play').addEventListener('click', () => {
    replayPlaying = !replayPlaying;
    send({ cmd: replayPlaying ? 'play' : 'pause' });
    $('replay-play').textContent = replayPlaying ? 'pause' : 'play';
  });
  const slider = $('replay-slider');
  slider.addEventListener('input', () => {
    sliderHeld = true;
    for (const t of [tcpTrail, targetTrail, filteredTrail]) t.clear();
    send({ cmd: 'seek', t: Number(slider.value) });
  });
  slider.addEventListener('change', () => { sliderHeld = false; });
}
function updateReplay(f) {
  replayPlaying = !!f.playing;  // the server's clock decides (it stops at the end)
  $('replay-play').textContent = replayPlaying ? 'pause' : 'play';
  if (!sliderHeld) $('replay-slider').value = String(f.t);
  $('replay-time').textContent = `${f.t.toFixed(2)} / ${hello.replay_duration_s.toFixed(2)} s`;
}

// ---- connection ----
let socket = null;
function send(message) {
  if (socket && socket.readyState === WebSocket.OPEN) socket.send(JSON.stringify(message));
}
function connect() {
  socket = new WebSocket(`ws://${location.host}/ws`);
  socket.onmessage = e => {
    const m = JSON.parse(e.data);
    if (m.type === 'hello') onHello(m);
    else if (m.type === 'frame') onFrame(m);
  };
  socket.onopen = () => { stats.socketLog.push(`open ${Math.round(performance.now())} ms`); };
  socket.onclose = e => {
    stats.disconnects = (stats.disconnects || 0) + 1;
    stats.socketLog.push(`closed ${e.code} ${Math.round(performance.now())} ms`);
    $('banner').className = 'banner waiting';
    $('banner-state').textContent = 'disconnected';
    $('banner-reason').textContent = 'the urteleop process ended or closed the view; retrying';
    setTimeout(connect, 1000);
  };
}
connect();

const received = [];
function render() {
  requestAnimationFrame(render);
  const now = performance.now();
  while (received.length && received[0] < now - 2000) received.shift();
  stats.fps = received.length / 2;
  if (!renderer) return;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (canvas.width !== w || canvas.height !== h) {
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
  }
  renderer.render(scene, camera);
  stats.renders++;
  if (stats.renders % 4 === 0) for (const p of Object.values(plots)) p.draw();
  $('counters').textContent = `${stats.frames} frames · ${stats.fps.toFixed(1)} /s${paused ? ' · display paused' : ''}`;
}
requestAnimationFrame(render);

if (params.get('report') === '1') {
  setInterval(() => {
    fetch('/report', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(stats) })
      .catch(() => {});
  }, 500);
}
