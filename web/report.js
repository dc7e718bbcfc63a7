// The page of `cager report`: the original and the decoded animation, the
// cage, the per-vertex error as colours, and the per-frame curves linked to
// the viewer's frame. Everything it shows comes from the blocks the program
// wrote into the page (cager-data and the base64 bin-* blocks); three.js is
// embedded too, so the page opens from disk with no network.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const data = JSON.parse(document.getElementById('cager-data').textContent);
const S = data.shown.length;         // frames in the page
const T = data.frames_total;         // frames of the sequence
const n = data.points;

function block(id) {
  const el = document.getElementById(id);
  if (!el) return null;
  const s = atob(el.textContent.trim());
  const b = new Uint8Array(s.length);
  for (let i = 0; i < s.length; ++i) b[i] = s.charCodeAt(i);
  return b.buffer;
}

// Positions, frame after frame (n x 3 floats each), in scene units.
function decodePositions() {
  const p = data.positions;
  const buf = block('bin-decoded');
  if (p.encoding === 'f32') return new Float32Array(buf);
  const q = new Int16Array(buf);
  const out = new Float32Array(q.length);
  for (let i = 0; i < q.length; ++i) {
    const a = i % 3;
    out[i] = (q[i] + 32767) * p.step[a] + p.offset[a];
  }
  return out;
}
const decoded = decodePositions();
let original = null;
if (data.original) {
  const buf = block('bin-original');
  if (data.original.encoding === 'f32') {
    original = new Float32Array(buf);
  } else {  // res8: the original as the decoded plus a residual, one step per frame
    const q = new Int8Array(buf);
    original = new Float32Array(q.length);
    for (let s = 0; s < S; ++s) {
      const k = data.original.scale[s];
      for (let i = s * n * 3; i < (s + 1) * n * 3; ++i) original[i] = decoded[i] + q[i] * k;
    }
  }
}
const error = data.has_error ? new Float32Array(block('bin-error')) : null;  // n per frame, scene units
const faces = new Uint32Array(block('bin-faces'));
const cageFaces = new Uint32Array(block('bin-cage-faces'));
const cage = new Float32Array(block('bin-cage'));
const cv = data.cage_vertices;

// ---------------------------------------------------------------- page
const el = (tag, attrs = {}, ...kids) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v; else if (k === 'text') e.textContent = v; else e.setAttribute(k, v);
  }
  for (const c of kids) e.append(c);
  return e;
};
const fmt = (x, d = 3) => (x === null || x === undefined || Number.isNaN(x)) ? '-' :
  (typeof x === 'number' ? (Number.isInteger(x) ? String(x) : x.toPrecision(d)) : String(x));

document.title = 'cager report: ' + data.title;
const header = el('header', {}, el('h1', { text: 'cager report: ' + data.title }),
  el('div', { class: 'source', text: data.source }));
if (data.notes.length) {
  const ul = el('ul', { class: 'notes' });
  for (const note of data.notes) ul.append(el('li', { text: note }));
  header.append(ul);
}
const main = el('main');
document.body.append(header, main);

const viewerSection = el('section', {}, el('h2', { text: 'Animation, cage and error' }));
const wrap = el('div', { id: 'viewer-wrap' });
const viewer = el('div', { id: 'viewer' });
const controls = el('div', { id: 'controls' });
wrap.append(viewer, controls);
viewerSection.append(wrap);
main.append(viewerSection);

const play = el('button', { id: 'play', text: 'play' });
const scrub = el('input', { id: 'scrub', type: 'range', min: '0', max: String(S - 1), value: '0', step: '1' });
const frameInfo = el('div', { id: 'frame-info' });
controls.append(el('div', { class: 'row' }, play, frameInfo), el('div', { class: 'row' }, scrub));
const check = (id, text, on) => {
  const c = el('input', { type: 'checkbox', id });
  c.checked = on;
  controls.append(el('label', {}, c, ' ' + text));
  return c;
};
const layout = el('select', { id: 'layout' }, el('option', { value: 'side', text: 'side by side' }),
  el('option', { value: 'overlay', text: 'overlaid' }));
if (original) controls.append(el('label', {}, 'original and decoded: ', layout));
const showOriginal = original ? check('show-original', 'original (input frames)', true) : null;
const showDecoded = check('show-decoded', 'decoded (from the cage)', true);
const showCage = check('show-cage', 'cage (wireframe)', true);
const showWorst = error ? check('show-worst', 'worst vertex marker', true) : null;
const scaleMode = el('select', { id: 'scale-mode' }, el('option', { value: 'p99', text: '99th percentile of all' }),
  el('option', { value: 'all', text: 'worst of all frames' }),
  el('option', { value: 'frame', text: 'worst of this frame' }));
const legend = el('div', { id: 'legend' });
const worstInfo = el('div', { id: 'worst' });
if (error) {
  controls.append(el('div', { class: 'row' }, el('div', { text: 'per-vertex error, colours up to the' }), scaleMode),
    legend, el('div', { class: 'row' }, worstInfo));
} else {
  controls.append(el('div', { class: 'row', text: 'No input frames: the decoded animation only, without error.' }));
}

// ---------------------------------------------------------------- 3D
const renderer = new THREE.WebGLRenderer({ antialias: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setClearColor(0x20242c);
viewer.append(renderer.domElement);
const scene = new THREE.Scene();
scene.add(new THREE.HemisphereLight(0xffffff, 0x445566, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
scene.add(sun);

// Bounds over every frame of the decoded animation.
const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
for (let i = 0; i < decoded.length; ++i) {
  const a = i % 3;
  if (decoded[i] < lo[a]) lo[a] = decoded[i];
  if (decoded[i] > hi[a]) hi[a] = decoded[i];
}
const size = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) || 1;
const centre = new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2);
// The camera looks along the thinner horizontal axis (y is up), so the
// shape shows its broad side; the original stands beside it along the other.
const ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
const alongX = ext[0] <= ext[2];
const viewDir = alongX ? new THREE.Vector3(1, 0.3, 0.25) : new THREE.Vector3(0.25, 0.3, 1);
viewDir.normalize();
const right = new THREE.Vector3().crossVectors(new THREE.Vector3(0, 1, 0), viewDir).normalize();
const across = alongX ? ext[2] : ext[0];  // extent along the screen's horizontal
const deep = alongX ? ext[0] : ext[2];
const shift = 1.1 * (across || size);  // the original's offset side by side

function meshOf(colourful) {
  const g = new THREE.BufferGeometry();
  const pos = new THREE.BufferAttribute(new Float32Array(n * 3), 3);
  pos.setUsage(THREE.DynamicDrawUsage);
  g.setAttribute('position', pos);
  if (colourful) {
    const col = new THREE.BufferAttribute(new Float32Array(n * 3).fill(0.8), 3);
    col.setUsage(THREE.DynamicDrawUsage);
    g.setAttribute('color', col);
  }
  g.setIndex(new THREE.BufferAttribute(faces, 1));
  const m = new THREE.MeshLambertMaterial({ color: colourful ? 0xffffff : 0xb8c0cc, vertexColors: colourful,
    side: THREE.DoubleSide });
  return new THREE.Mesh(g, m);
}
const decodedMesh = meshOf(true);
scene.add(decodedMesh);
const originalMesh = original ? meshOf(false) : null;
if (originalMesh) scene.add(originalMesh);

// The cage's edges, once each.
const edgeList = [];
{
  const seen = new Set();
  for (let f = 0; f < cageFaces.length; f += 3)
    for (let k = 0; k < 3; ++k) {
      const a = cageFaces[f + k], b = cageFaces[f + (k + 1) % 3];
      const key = a < b ? a * cv + b : b * cv + a;
      if (!seen.has(key)) { seen.add(key); edgeList.push(a, b); }
    }
}
const cageGeom = new THREE.BufferGeometry();
const cagePos = new THREE.BufferAttribute(new Float32Array(cv * 3), 3);
cagePos.setUsage(THREE.DynamicDrawUsage);
cageGeom.setAttribute('position', cagePos);
cageGeom.setIndex(edgeList);
const cageLines = new THREE.LineSegments(cageGeom, new THREE.LineBasicMaterial({ color: 0xffa040, transparent: true, opacity: 0.45 }));
scene.add(cageLines);

const marker = new THREE.Mesh(new THREE.SphereGeometry(0.015 * size, 16, 12),
  new THREE.MeshBasicMaterial({ color: 0xff2060, depthTest: false, transparent: true, opacity: 0.85 }));
marker.renderOrder = 10;  // drawn over the mesh, so it shows wherever the vertex is
marker.visible = false;
scene.add(marker);

const camera = new THREE.PerspectiveCamera(35, 1, size / 100, size * 100);
const orbit = new OrbitControls(camera, renderer.domElement);
function frameCamera() {
  const side = originalMesh && layout.value === 'side' && showOriginal.checked;
  const target = centre.clone();
  if (side) target.addScaledVector(right, shift / 2);
  // Near enough that the shapes fill the view, whatever its aspect.
  const width = across + (side ? shift : 0), height = ext[1];
  const tanHalf = Math.tan(THREE.MathUtils.degToRad(camera.fov / 2));
  const distance = 1.1 * Math.max(height / 2 / tanHalf, width / 2 / (tanHalf * camera.aspect), size / 4) + deep / 2;
  camera.position.copy(target).addScaledVector(viewDir, distance);
  orbit.target.copy(target);
  orbit.update();
  dirty = true;
}

const labels = [el('div', { class: 'label', text: 'decoded from the cage' }),
  el('div', { class: 'label', text: 'original' })];
labels[0].style.left = '8px';
labels[1].style.right = '8px';
viewer.append(labels[0]);
if (originalMesh) viewer.append(labels[1]);

// A perceptual colour map (turbo, polynomial fit by A. Mikhailov).
function turbo(x) {
  x = Math.min(1, Math.max(0, x));
  const r = 0.13572138 + x * (4.6153926 + x * (-42.66032258 + x * (132.13108234 + x * (-152.94239396 + x * 59.28637943))));
  const g = 0.09140261 + x * (2.19418839 + x * (4.84296658 + x * (-14.18503333 + x * (4.27729857 + x * 2.82956604))));
  const b = 0.1066733 + x * (12.64194608 + x * (-60.58204836 + x * (110.36276771 + x * (-89.90310912 + x * 27.34824973))));
  return [Math.min(1, Math.max(0, r)), Math.min(1, Math.max(0, g)), Math.min(1, Math.max(0, b))];
}

let current = 0;
let dirty = true;
function scaleMax(s) {
  if (scaleMode.value === 'frame') {
    let m = 0;
    for (let i = s * n; i < (s + 1) * n; ++i) m = Math.max(m, error[i]);
    return m || 1;
  }
  if (scaleMode.value === 'p99') return data.error_p99 || data.error_max || 1;
  return data.error_max || 1;
}
function drawLegend(max) {
  legend.replaceChildren();
  const c = el('canvas', { width: '200', height: '1' });
  const ctx = c.getContext('2d');
  for (let x = 0; x < 200; ++x) {
    const [r, g, b] = turbo(x / 199);
    ctx.fillStyle = `rgb(${255 * r},${255 * g},${255 * b})`;
    ctx.fillRect(x, 0, 1, 1);
  }
  const d = data.diagonal;
  const ticks = el('div', { class: 'ticks' });
  for (const f of [0, 0.5, 1]) ticks.append(el('span', { text: fmt(f * max / d, 2) + (f === 1 && max < data.error_max ? '+' : '') }));
  const units = el('div', { class: 'ticks' });
  for (const f of [0, 0.5, 1]) units.append(el('span', { text: fmt(f * max, 2) }));
  legend.append(c, ticks, el('div', { class: 'ticks', text: 'fraction of the diagonal' }), units,
    el('div', { class: 'ticks', text: `scene units (diagonal ${fmt(d, 4)})` }));
}

function setFrame(s) {
  current = Math.max(0, Math.min(S - 1, s | 0));
  scrub.value = String(current);
  const off = current * n * 3;
  decodedMesh.geometry.attributes.position.array.set(decoded.subarray(off, off + n * 3));
  decodedMesh.geometry.attributes.position.needsUpdate = true;
  decodedMesh.geometry.computeVertexNormals();
  decodedMesh.geometry.computeBoundingSphere();
  if (originalMesh) {
    originalMesh.geometry.attributes.position.array.set(original.subarray(off, off + n * 3));
    originalMesh.geometry.attributes.position.needsUpdate = true;
    originalMesh.geometry.computeVertexNormals();
    originalMesh.geometry.computeBoundingSphere();
  }
  cagePos.array.set(cage.subarray(current * cv * 3, (current + 1) * cv * 3));
  cagePos.needsUpdate = true;
  cageGeom.computeBoundingSphere();
  if (error) {
    const max = scaleMax(current);
    const col = decodedMesh.geometry.attributes.color;
    for (let i = 0; i < n; ++i) {
      const [r, g, b] = turbo(error[current * n + i] / max);
      col.array[3 * i] = r; col.array[3 * i + 1] = g; col.array[3 * i + 2] = b;
    }
    col.needsUpdate = true;
    drawLegend(max);
    const w = data.worst;
    marker.visible = showWorst.checked && showDecoded.checked;
    marker.position.set(decoded[off + 3 * w.vertex], decoded[off + 3 * w.vertex + 1], decoded[off + 3 * w.vertex + 2]);
    marker.scale.setScalar(data.shown[current] === w.frame ? 1.6 : 1);
  }
  const t = data.shown[current];
  frameInfo.textContent = `frame ${t + data.start_frame} (${t + 1} of ${T}${S < T ? `, ${current + 1} of ${S} in the page` : ''}), ` +
    `${(t / data.fps).toFixed(2)} s`;
  for (const c of curveViews) c.update(t);
  dirty = true;
}

function applyVisibility() {
  decodedMesh.visible = showDecoded.checked;
  cageLines.visible = showCage.checked;
  if (originalMesh) {
    originalMesh.visible = showOriginal.checked;
    const overlay = layout.value === 'overlay';
    originalMesh.position.copy(right).multiplyScalar(overlay ? 0 : shift);
    originalMesh.material.transparent = overlay;
    originalMesh.material.opacity = overlay ? 0.35 : 1;
    originalMesh.material.depthWrite = !overlay;
    originalMesh.material.needsUpdate = true;
    labels[1].textContent = overlay ? 'original: translucent grey' : 'original (right)';
    labels[0].textContent = overlay ? 'decoded from the cage: coloured by error' : 'decoded from the cage (left)';
  }
  if (error) marker.visible = showWorst.checked && showDecoded.checked;
  dirty = true;
}
for (const c of [showOriginal, showDecoded, showCage, showWorst]) if (c) c.addEventListener('change', applyVisibility);
layout.addEventListener('change', () => { applyVisibility(); frameCamera(); });
scaleMode.addEventListener('change', () => setFrame(current));
scrub.addEventListener('input', () => { playing = false; play.textContent = 'play'; setFrame(Number(scrub.value)); });

let playing = false, clockStart = 0, frameStart = 0;
play.addEventListener('click', () => {
  playing = !playing;
  play.textContent = playing ? 'pause' : 'play';
  clockStart = performance.now();
  frameStart = data.shown[current];
});

function resize() {
  const w = viewer.clientWidth, h = viewer.clientHeight;
  renderer.setSize(w, h, false);
  renderer.domElement.style.width = w + 'px';
  renderer.domElement.style.height = h + 'px';
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
  if (!userMoved) frameCamera();
  dirty = true;
}
let userMoved = false;
orbit.addEventListener('start', () => { userMoved = true; });
new ResizeObserver(resize).observe(viewer);
orbit.addEventListener('change', () => { dirty = true; });

function render() {
  sun.position.copy(camera.position).add(new THREE.Vector3(size, 2 * size, 0));
  renderer.render(scene, camera);
  dirty = false;
}
renderer.setAnimationLoop(() => {
  if (playing) {
    const t = (frameStart + (performance.now() - clockStart) / 1000 * data.fps) % T;
    let s = 0;  // the last frame of the page at or before t
    while (s + 1 < S && data.shown[s + 1] <= t) ++s;
    if (s !== current) setFrame(s);
  }
  if (dirty) render();
});

// ---------------------------------------------------------------- curves
const curveViews = [];
const curveSection = el('section', {}, el('h2', { text: 'Per frame (click a curve to go to its frame)' }));
const curveGrid = el('div', { class: 'curves' });
curveSection.append(curveGrid);
main.append(curveSection);
const SVG = 'http://www.w3.org/2000/svg';
const svgEl = (tag, attrs) => {
  const e = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  return e;
};
function nearestShown(t) {
  let best = 0;
  for (let s = 0; s < S; ++s) if (Math.abs(data.shown[s] - t) < Math.abs(data.shown[best] - t)) best = s;
  return best;
}
for (const c of data.curves) {
  const W = 320, H = 130, L = 52, R = 6, Tp = 8, B = 18;
  const vals = c.values;
  const finite = vals.filter((v) => v !== null && Number.isFinite(v));
  const vmax = Math.max(...finite, 0) || 1;
  const x = (t) => L + (W - L - R) * (T > 1 ? t / (T - 1) : 0.5);
  const y = (v) => H - B - (H - B - Tp) * (v / vmax);
  const svg = svgEl('svg', { viewBox: `0 0 ${W} ${H}`, preserveAspectRatio: 'none' });
  svg.append(svgEl('line', { class: 'axis', x1: L, y1: H - B, x2: W - R, y2: H - B }),
    svgEl('line', { class: 'axis', x1: L, y1: Tp, x2: L, y2: H - B }));
  let d = '', pen = false;
  vals.forEach((v, t) => {
    if (v === null || !Number.isFinite(v)) { pen = false; return; }
    d += `${pen ? 'L' : 'M'}${x(t).toFixed(1)},${y(v).toFixed(1)}`;
    pen = true;
  });
  svg.append(svgEl('path', { class: 'line', d, stroke: c.colour || '#1f77b4' }));
  const label = (text, xx, yy, anchor) => {
    const e = svgEl('text', { x: xx, y: yy, 'text-anchor': anchor });
    e.textContent = text;
    svg.append(e);
  };
  label(vmax < 0.01 ? vmax.toExponential(2) : fmt(vmax, 3), L - 3, Tp + 8, 'end');
  label('0', L - 3, H - B, 'end');
  label(String(data.start_frame), L, H - 4, 'start');
  label(String(data.start_frame + T - 1), W - R, H - 4, 'end');
  const now = svgEl('line', { class: 'now', x1: 0, x2: 0, y1: Tp, y2: H - B });
  svg.append(now);
  const title = el('h3', { text: c.name });
  const value = el('span', {});
  svg.addEventListener('click', (ev) => {
    const r = svg.getBoundingClientRect();
    const t = ((ev.clientX - r.left) / r.width * W - L) / (W - L - R) * (T - 1);
    playing = false;
    play.textContent = 'play';
    setFrame(nearestShown(t));
  });
  const box = el('div', { class: 'curve' }, title, svg, value);
  curveGrid.append(box);
  curveViews.push({
    update(t) {
      now.setAttribute('x1', x(t)); now.setAttribute('x2', x(t));
      const v = vals[t];
      value.textContent = `frame ${t + data.start_frame}: ${fmt(v, 4)}` +
        (c.unit === 'diagonal' && v !== null ? ` of the diagonal, ${fmt(v * data.diagonal, 4)} scene units` : '') +
        (c.unit === 'points' && v !== null ? ' points' : '') + (c.unit === 'pairs' && v !== null ? ' face pairs' : '');
    }
  });
}

// ---------------------------------------------------------------- tables
function table(rows) {
  const t = el('table');
  for (const [k, v] of rows) {
    const isNum = typeof v === 'number';
    t.append(el('tr', {}, el('td', { text: k }), el('td', { class: isNum ? 'num' : '', text: fmt(v, 4) })));
  }
  return t;
}
function flatten(obj, prefix = '', out = []) {
  for (const [k, v] of Object.entries(obj ?? {})) {
    if (v === null || typeof v !== 'object') out.push([prefix + k, v]);
    else if (!Array.isArray(v)) flatten(v, prefix + k + '.', out);
    else if (v.length <= 4 && v.every((e) => typeof e !== 'object')) out.push([prefix + k, v.join(', ')]);
  }
  return out;
}
const report = data.report;
const tables = el('div', { class: 'tables' });
const tableBox = (title, rows) => { if (rows.length) tables.append(el('div', {}, el('h2', { text: title }), table(rows))); };
if (report) {
  const settingsKeys = ['inputs', 'coords', 'hc_resolution', 'solver', 'reference_frame', 'regularization', 'maxvol',
    'auto_cage', 'noise', 'pack', 'reference_points'];
  const skip = new Set([...settingsKeys, 'timings_ms', 'per_frame', 'singular_values', 'validity', 'files', 'warnings',
    'frame_times', 'quality', 'format', 'format_version', 'cage_fnv1a64']);
  const summary = Object.entries(report).filter(([k, v]) => !skip.has(k) && (v === null || typeof v !== 'object'));
  tableBox('Summary (report.json)', summary);
  if (report.validity) tableBox('Cage validity', flatten(report.validity).filter(([k]) => !k.startsWith('per_frame')));
  if (report.quality) tableBox('Quality', flatten(report.quality));
  tableBox('Settings', flatten(Object.fromEntries(settingsKeys.filter((k) => k in report).map((k) => [k, report[k]]))));
  tableBox('Timings (ms)', flatten(report.timings_ms));
  if (Array.isArray(report.warnings) && report.warnings.length)
    tableBox('Warnings', report.warnings.map((w, i) => [String(i + 1), typeof w === 'string' ? w : JSON.stringify(w)]));
}
tableBox('This page', flatten(data.page));
const tableSection = el('section', {}, tables);
main.append(tableSection);

worstInfo.textContent = data.worst ?
  `worst: vertex ${data.worst.vertex} at frame ${data.worst.frame + data.start_frame}, ` +
  `${fmt(data.worst.error / data.diagonal, 3)} of the diagonal (${fmt(data.worst.error, 3)} scene units) ` : '';
if (data.worst) {
  const go = el('button', { id: 'go-worst', text: 'go to it' });
  go.addEventListener('click', () => { playing = false; play.textContent = 'play'; setFrame(nearestShown(data.worst.frame)); });
  worstInfo.append(go);
}

applyVisibility();
resize();
frameCamera();
setFrame(0);

// For tests and scripts: read back what the viewer shows.
window.cagerReport = {
  frames: S,
  shown: data.shown,
  frame: () => current,
  sequenceFrame: () => data.shown[current],
  setFrame: (s) => { setFrame(s); render(); },
  /** Positions of the decoded mesh as drawn now (n x 3, scene units). */
  decodedPositions: () => Array.from(decodedMesh.geometry.attributes.position.array),
  /** Largest deviation of a drawn coordinate from the program's float32 decode. */
  positionTolerance: data.positions.tolerance,
  /** Renders and counts the pixels that are not the background. */
  pixelStats: () => {
    render();
    const gl = renderer.getContext();
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    const px = new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    let lit = 0;
    for (let i = 0; i < px.length; i += 4)
      if (Math.abs(px[i] - 0x20) + Math.abs(px[i + 1] - 0x24) + Math.abs(px[i + 2] - 0x2c) > 24) ++lit;
    return { width: w, height: h, nonBackground: lit };
  },
  ready: true,
};
