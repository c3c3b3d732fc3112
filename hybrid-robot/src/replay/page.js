// The replay page: decodes the data block (layout in src/replay/pack.rs),
// draws the arm with three.js and steps through the trace.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const status = document.getElementById('replay-status');
const D = JSON.parse(document.getElementById('replay-data').textContent);
const N = D.steps;
const NS = D.spheres[0] + D.spheres[1];
const MODE_NAMES = ['q1 JEM', 'q2 DSM', 'q3 BOM', 'q4 reached', 'q5 done', 'q6 infeasible'];

// ------------------------------------------------------------ decoding

function bytes(b64) {
  const s = atob(b64);
  const u = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
  return new DataView(u.buffer);
}
function decode(name, size, get) {
  const v = bytes(D.columns[name]);
  const out = new Float64Array(v.byteLength / size);
  for (let i = 0; i < out.length; i++) out[i] = get(v, i * size);
  return out;
}
const g = D.grid;
function positions(name) {
  const v = bytes(D.columns[name]);
  const out = new Float32Array(v.byteLength / 2);
  for (let i = 0; i < out.length; i++) {
    const q = v.getInt16(i * 2, true);
    out[i] = q === -32768 ? NaN : g.origin[i % 3] + g.quantum_mm * q;
  }
  return out;
}
const centres = positions('centres');
const tool = positions('tool');
const seen = positions('seen');
const joints = decode('joints', 4, (v, o) => v.getFloat32(o, true));
const error = decode('error', 4, (v, o) => v.getFloat32(o, true));
const period = decode('period', 4, (v, o) => v.getUint32(o, true));
const jump = decode('jump', 4, (v, o) => v.getUint32(o, true));
const target = decode('target', 4, (v, o) => v.getUint32(o, true));
const mode = decode('mode', 1, (v, o) => v.getUint8(o));
for (const [name, arr, per] of [['centres', centres, 3 * NS], ['tool', tool, 3], ['seen', seen, 3],
  ['joints', joints, 4], ['error', error, 1], ['period', period, 1], ['jump', jump, 1],
  ['target', target, 1], ['mode', mode, 1]]) {
  if (arr.length !== N * per) throw new Error('column ' + name + ' has ' + arr.length + ' values, not ' + N * per);
}

// ------------------------------------------------------------ scene

const view = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color('#15181d');
const camera = new THREE.PerspectiveCamera(40, 1, 1, 1e6);
camera.up.set(0, 0, 1);
scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
scene.add(sun);

// The extent of everything drawn, for the camera and the floor.
const box = new THREE.Box3();
const tmp = new THREE.Vector3();
function grow(arr, stride) {
  for (let i = 0; i + 2 < arr.length; i += stride) {
    if (Number.isFinite(arr[i])) box.expandByPoint(tmp.set(arr[i], arr[i + 1], arr[i + 2]));
  }
}
box.expandByPoint(tmp.set(...D.base));
D.path.forEach((p) => box.expandByPoint(tmp.set(...p)));
grow(seen, 3);
grow(centres, 3 * Math.max(1, Math.floor(NS / 4)));
const centre = box.getCenter(new THREE.Vector3());
const size = box.getSize(new THREE.Vector3());
const span = Math.max(size.x, size.y, size.z, 4 * D.radius_mm, 100);
const floorZ = box.min.z - 2 * D.radius_mm;

const floor = new THREE.GridHelper(Math.ceil(span * 1.6 / 100) * 100, Math.ceil(span * 1.6 / 100), 0x3a4250, 0x272c35);
floor.rotation.x = Math.PI / 2;
floor.position.set(centre.x, centre.y, floorZ);
scene.add(floor);

const pedestalHeight = Math.max(1, D.base[2] - floorZ);
const pedestal = new THREE.Mesh(
  new THREE.CylinderGeometry(0.9 * D.radius_mm, 1.4 * D.radius_mm, pedestalHeight, 32),
  new THREE.MeshLambertMaterial({ color: '#5d636e' }));
pedestal.rotation.x = Math.PI / 2;
pedestal.position.set(D.base[0], D.base[1], floorZ + pedestalHeight / 2);
scene.add(pedestal);
const baseJoint = new THREE.Mesh(new THREE.SphereGeometry(1.1 * D.radius_mm, 24, 16),
  new THREE.MeshLambertMaterial({ color: '#8b919b' }));
baseJoint.position.set(...D.base);
scene.add(baseJoint);

const sphereGeometry = new THREE.SphereGeometry(D.radius_mm, 28, 18);
const linkMaterials = [new THREE.MeshLambertMaterial({ color: D.colours.link1 }),
  new THREE.MeshLambertMaterial({ color: D.colours.link2 })];
const spheres = [];
for (let k = 0; k < NS; k++) {
  const m = new THREE.Mesh(sphereGeometry, linkMaterials[k < D.spheres[0] ? 0 : 1]);
  spheres.push(m);
  scene.add(m);
}
const toolMesh = new THREE.Mesh(new THREE.SphereGeometry(0.35 * D.radius_mm, 20, 12),
  new THREE.MeshLambertMaterial({ color: '#ffffff' }));
scene.add(toolMesh);
const chainGeometry = new THREE.BufferGeometry();
chainGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * (NS + 2)), 3));
scene.add(new THREE.Line(chainGeometry, new THREE.LineBasicMaterial({ color: '#d8d8d8' })));

// Targets: reached, current, pending.
const TARGET_COLOURS = { reached: new THREE.Color('#2fb36a'), current: new THREE.Color('#ffd23f'),
  pending: new THREE.Color('#7d848f') };
const targetMesh = new THREE.InstancedMesh(new THREE.SphereGeometry(Math.max(4, 0.28 * D.radius_mm), 14, 10),
  new THREE.MeshBasicMaterial({ color: '#ffffff' }), Math.max(1, D.path.length));
const m4 = new THREE.Matrix4();
D.path.forEach((p, i) => {
  targetMesh.setMatrixAt(i, m4.makeTranslation(p[0], p[1], p[2]));
  targetMesh.setColorAt(i, TARGET_COLOURS.pending);
});
targetMesh.count = D.path.length;
scene.add(targetMesh);
if (D.path.length > 1) {
  const pg = new THREE.BufferGeometry().setFromPoints(D.path.map((p) => new THREE.Vector3(...p)));
  scene.add(new THREE.Line(pg, new THREE.LineBasicMaterial({ color: '#59606b' })));
}

// The end-effector track as the camera saw it, drawn up to the current step.
const trackGeometry = new THREE.BufferGeometry();
trackGeometry.setAttribute('position', new THREE.BufferAttribute(seen, 3));
scene.add(new THREE.Line(trackGeometry, new THREE.LineBasicMaterial({ color: '#8fd3ff' })));

// Bends: x_k^- and x_k^+, shown from the step that bent.
const bendMarks = D.bends.filter((b) => b.step !== null).map((b, k) => {
  const group = new THREE.Group();
  const r = Math.max(5, 0.32 * D.radius_mm);
  const before = new THREE.Mesh(new THREE.SphereGeometry(r, 16, 10), new THREE.MeshBasicMaterial({ color: '#ff4d4d' }));
  before.position.set(...b.before);
  const after = new THREE.Mesh(new THREE.SphereGeometry(r, 16, 10), new THREE.MeshBasicMaterial({ color: '#ff9df5' }));
  after.position.set(...b.after);
  const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints([before.position, after.position]),
    new THREE.LineDashedMaterial({ color: '#ff9df5', dashSize: 8, gapSize: 6 }));
  line.computeLineDistances();
  group.add(before, after, line);
  scene.add(group);
  const label = (text, colour) => {
    const el = document.createElement('div');
    el.textContent = text;
    el.style.cssText = 'position:absolute;font-size:12px;pointer-events:none;color:' + colour + ';';
    document.body.appendChild(el);
    return el;
  };
  return { bend: b, group, labels: [[label('x' + (k + 1) + '-', '#ff4d4d'), before.position],
    [label('x' + (k + 1) + '+', '#ff9df5'), after.position]] };
});

// ------------------------------------------------------------ camera

const controls = new OrbitControls(camera, renderer.domElement);
controls.target.copy(centre);
const dir = new THREE.Vector3(-0.55, -1.0, 0.5).normalize();
camera.position.copy(centre).addScaledVector(dir, 1.45 * span / (2 * Math.tan(THREE.MathUtils.degToRad(camera.fov / 2))));
sun.position.copy(camera.position).add(new THREE.Vector3(0, 0, span));
controls.update();
controls.addEventListener('change', () => render());

// #canvas=WxH fixes the canvas size whatever the window (so that a
// headless browser's screen boxes do not depend on its viewport).
const fixed = /^(\d+)x(\d+)$/.exec(new URLSearchParams(location.hash.slice(1)).get('canvas') || '');
function resize() {
  const w = fixed ? Number(fixed[1]) : view.clientWidth, h = fixed ? Number(fixed[2]) : view.clientHeight;
  renderer.setSize(w, h);
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', () => { resize(); render(); });
resize();

// ------------------------------------------------------------ stepping

const $ = (id) => document.getElementById(id);
const slider = $('timeline');
slider.max = String(Math.max(0, N - 1));
let current = 0;

function f(v, digits) { return Number.isFinite(v) ? v.toFixed(digits) : String(v); }

function show(i) {
  current = Math.max(0, Math.min(N - 1, i | 0));
  slider.value = String(current);
  const pos = chainGeometry.attributes.position;
  pos.setXYZ(0, ...D.base);
  for (let k = 0; k < NS; k++) {
    const o = 3 * (current * NS + k);
    spheres[k].position.set(centres[o], centres[o + 1], centres[o + 2]);
    spheres[k].visible = Number.isFinite(centres[o]);
    pos.setXYZ(k + 1, centres[o], centres[o + 1], centres[o + 2]);
  }
  toolMesh.position.set(tool[3 * current], tool[3 * current + 1], tool[3 * current + 2]);
  pos.setXYZ(NS + 1, tool[3 * current], tool[3 * current + 1], tool[3 * current + 2]);
  pos.needsUpdate = true;
  trackGeometry.setDrawRange(0, current + 1);
  const t = target[current];
  for (let k = 0; k < D.path.length; k++) {
    const state = t === 0 || k + 1 < t ? 'reached' : k + 1 === t ? 'current' : 'pending';
    targetMesh.setColorAt(k, TARGET_COLOURS[state]);
  }
  if (targetMesh.instanceColor) targetMesh.instanceColor.needsUpdate = true;
  let bends = 0;
  for (const m of bendMarks) {
    m.group.visible = current >= m.bend.step;
    bends += m.group.visible ? 1 : 0;
  }
  const q = mode[current];
  const label = $('mode');
  label.textContent = MODE_NAMES[q - 1] || ('mode ' + q);
  label.style.background = D.colours.modes[q - 1] || '#888';
  // A terminal mode has no step of its own: the last step says where the run went.
  const final = Number(D.final_mode.slice(1));
  if (current === N - 1 && final !== q && final >= 1 && final <= 6) {
    label.textContent += ', then ' + MODE_NAMES[final - 1];
    label.style.background = D.colours.modes[final - 1];
  }
  $('v-step').textContent = (current + 1) + ' / ' + N;
  $('v-time').textContent = period[current] + ', ' + jump[current];
  $('v-target').textContent = t === 0 ? 'done (' + D.path.length + ' of ' + D.path.length + ')' : t + ' of ' + D.path.length;
  $('v-error').textContent = f(error[current], 2) + ' mm';
  $('v-joints').textContent = [0, 1, 2, 3].map((k) => f(joints[4 * current + k], 3)).join(', ');
  $('v-bends').textContent = bends + ' of ' + D.bends.length;
  render();
}

function screenBox(from, to) {
  const rect = renderer.domElement.getBoundingClientRect();
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  for (let k = from; k < to; k++) {
    if (!spheres[k].visible) continue;
    tmp.copy(spheres[k].position).project(camera);
    const x = rect.left + (tmp.x + 1) / 2 * rect.width, y = rect.top + (1 - tmp.y) / 2 * rect.height;
    x0 = Math.min(x0, x); y0 = Math.min(y0, y); x1 = Math.max(x1, x); y1 = Math.max(y1, y);
  }
  return [x0, y0, x1, y1].map((v) => Math.round(v)).join(',');
}

function render() {
  renderer.render(scene, camera);
  const rect = renderer.domElement.getBoundingClientRect();
  for (const m of bendMarks) {
    for (const [el, p] of m.labels) {
      tmp.copy(p).project(camera);
      el.style.display = m.group.visible && tmp.z < 1 ? 'block' : 'none';
      el.style.left = (rect.left + (tmp.x + 1) / 2 * rect.width + 8) + 'px';
      el.style.top = (rect.top + (1 - tmp.y) / 2 * rect.height - 8) + 'px';
    }
  }
  if (status.dataset.state !== 'error' && N > 0) {
    Object.assign(status.dataset, {
      step: String(current), steps: String(N), period: String(period[current]), mode: 'q' + mode[current],
      link1Box: screenBox(0, D.spheres[0]), link2Box: screenBox(D.spheres[0], NS),
      canvas: [rect.left, rect.top, rect.width, rect.height].map(Math.round).join(','),
      dpr: String(window.devicePixelRatio || 1),
    });
  }
}

// ------------------------------------------------------------ controls

let playing = false, last = 0, carry = 0;
function frame(now) {
  if (!playing) return;
  const speed = Number($('speed').value);
  carry += (now - last) / 1000 * speed;
  last = now;
  const n = Math.floor(carry);
  carry -= n;
  if (n > 0) show(current + n);
  if (current >= N - 1) { setPlaying(false); return; }
  requestAnimationFrame(frame);
}
function setPlaying(on) {
  playing = on && N > 1;
  $('b-play').textContent = playing ? 'pause' : 'play';
  if (playing) {
    if (current >= N - 1) show(0);
    last = performance.now();
    carry = 0;
    requestAnimationFrame(frame);
  }
}
function nextBend() {
  const b = D.bends.find((b) => b.step !== null && b.step > current);
  show(b ? b.step : 0);
}
$('b-play').onclick = () => setPlaying(!playing);
$('b-start').onclick = () => { setPlaying(false); show(0); };
$('b-end').onclick = () => { setPlaying(false); show(N - 1); };
$('b-back').onclick = () => { setPlaying(false); show(current - 1); };
$('b-fwd').onclick = () => { setPlaying(false); show(current + 1); };
$('b-bend').onclick = () => { setPlaying(false); nextBend(); };
slider.oninput = () => { setPlaying(false); show(Number(slider.value)); };
window.addEventListener('keydown', (e) => {
  const keys = { ' ': () => setPlaying(!playing), ArrowLeft: () => show(current - 1),
    ArrowRight: () => show(current + 1), Home: () => show(0), End: () => show(N - 1), b: nextBend };
  if (keys[e.key]) { e.preventDefault(); keys[e.key](); }
});

// #step=start|end|bendK|N or #period=P picks the step shown first.
function fromHash() {
  const h = new URLSearchParams(location.hash.slice(1));
  const s = h.get('step');
  if (s === 'start') return 0;
  if (s === 'end') return N - 1;
  if (s && s.startsWith('bend')) {
    const b = D.bends.filter((b) => b.step !== null)[Number(s.slice(4)) - 1];
    return b ? b.step : 0;
  }
  if (s !== null && s !== '' && Number.isFinite(Number(s))) return Number(s);
  const p = h.get('period');
  if (p !== null) {
    for (let i = 0; i < N; i++) if (period[i] >= Number(p)) return i;
    return N - 1;
  }
  return 0;
}
window.addEventListener('hashchange', () => { setPlaying(false); show(fromHash()); });

// ------------------------------------------------------------ first frame

$('title').textContent = D.name;
$('subtitle').textContent = D.controller_mode + ' controller: ended in ' + D.final_mode + ', '
  + D.targets_reached + ' of ' + D.path.length + ' targets, ' + D.control_periods + ' control periods';
const fid = D.fidelity;
const note = $('note');
if (fid.exact) {
  note.textContent = 'Arm drawn from the recorded joints and the bends solved again; its tool point is within 1 \u00b5m'
    + ' of the camera\u2019s end effector at every step (largest gap ' + fid.max_tool_gap_mm.toExponential(1) + ' mm).';
} else {
  note.className = 'warn';
  note.textContent = 'The drawn arm departs from the camera by up to ' + f(fid.max_tool_gap_mm, 2)
    + ' mm (camera noise ' + fid.camera_noise_mm + ' mm, ' + fid.bends_matched + ' of ' + fid.bends_total
    + ' bends rebuilt exactly); the track shows what the camera saw.';
}
const swatch = (c, text) => '<div><span class="sw" style="background:' + c + '"></span>' + text + '</div>';
$('legend').innerHTML = swatch(D.colours.link1, 'link 1 (' + D.spheres[0] + ' spheres)')
  + swatch(D.colours.link2, 'link 2 (' + D.spheres[1] + ' spheres)')
  + swatch('#ffffff', 'tool point')
  + swatch('#8fd3ff', 'end-effector track (camera)')
  + swatch('#2fb36a', 'target reached') + swatch('#ffd23f', 'current target') + swatch('#7d848f', 'target pending')
  + swatch('#ff4d4d', 'bend: x_k^- (before)') + swatch('#ff9df5', 'bend: x_k^+ (after)')
  + '<div style="margin-top:4px">' + MODE_NAMES.map((m, i) => swatch(D.colours.modes[i], m)).join('') + '</div>';

if (N === 0) {
  $('mode').textContent = 'no trace recorded';
  render();
} else {
  show(fromHash());
}
if (status.dataset.state !== 'error') {
  status.dataset.resources = String(performance.getEntriesByType('resource').length);
  status.dataset.readyMs = performance.now().toFixed(1);
  status.dataset.state = 'ready';
}
