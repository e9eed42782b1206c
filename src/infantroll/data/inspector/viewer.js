// infantroll inspector: 3D replay (three.js) in step with the analysis curves (uPlot).
// Every number drawn here was computed in Python (infantroll.inspector.recording): body
// poses by MuJoCo's mj_kinematics, curves and marks by infantroll.analysis. This file
// only draws them and keeps them in step; it computes no physics and no analysis.
import * as V from 'infantroll-vendor';

const cfg = JSON.parse(document.getElementById('infantroll-config').textContent);
const LIMB_NAMES = {TR: 'torso', IA: 'ipsilateral arm', CA: 'contralateral arm',
                    IL: 'ipsilateral leg', CL: 'contralateral leg'};
const LIMBS = ['TR', 'IA', 'CA', 'IL', 'CL'];
const MAX_PANELS = 6;  // browsers cap live WebGL contexts (Chromium: 16)
const $ = (sel, root = document) => root.querySelector(sel);
const el = (tag, attrs = {}, ...kids) => {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') node.className = v; else if (k.startsWith('on')) node[k] = v;
    else node.setAttribute(k, v);
  }
  for (const kid of kids) node.append(kid);
  return node;
};
const fmt = (v, d = 3) => (v === null || v === undefined) ? 'n/a' : Number(v).toFixed(d);

function f32(b64) {
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return new Float32Array(bytes.buffer);
}

// -- state ---------------------------------------------------------------------------
const state = {time: 0, playing: false, speed: 1, follow: false, layout: 'stack',
               panels: [], shown: [], sequence: 0, last: null, dirty: true};
const dt = cfg.dt;
const cache = new Map();

async function getJSON(url) {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`${url}: ${res.status} ${await res.text()}`);
  return res.json();
}

// Labels and curves; from the server they come at once, the body poses (a replay that
// needs the policy loaded) separately: see bodyPoses.
async function episodeData(k) {
  if (cache.has(k)) return cache.get(k);
  let data;
  if (cfg.episodes) {
    data = cfg.episodes[String(k)];
    if (!data) throw new Error(`episode ${k} is not in this file`);
  } else {
    data = await getJSON(`api/episode/${k}.json`);
  }
  cache.set(k, data);
  return data;
}

async function bodyPoses(data) {
  if (!data.poses) Object.assign(data, await getJSON(`api/poses/${data.episode}.json`));
  return data;
}

// -- 3D --------------------------------------------------------------------------------
function geometryOf(g) {
  const s = g.size;
  let geo;
  switch (g.type) {
    case 'sphere': geo = new V.SphereGeometry(s[0], 24, 16); break;
    case 'capsule': geo = new V.CapsuleGeometry(s[0], 2 * s[1], 8, 16); geo.rotateX(Math.PI / 2); break;
    case 'cylinder': geo = new V.CylinderGeometry(s[0], s[0], 2 * s[1], 24); geo.rotateX(Math.PI / 2); break;
    case 'box': geo = new V.BoxGeometry(2 * s[0], 2 * s[1], 2 * s[2]); break;
    case 'ellipsoid': geo = new V.SphereGeometry(1, 24, 16); geo.scale(s[0], s[1], s[2]); break;
    case 'plane': geo = new V.PlaneGeometry(2 * (s[0] || 1.5), 2 * (s[1] || 1.5)); break;
    default: return null;  // MuJoCo geoms without a primitive here (mesh, hfield) are skipped
  }
  return geo;
}

function quat(wxyz) { return new V.Quaternion(wxyz[1], wxyz[2], wxyz[3], wxyz[0]); }

function makeView(host, data) {
  const renderer = new V.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
  renderer.setPixelRatio(1);
  host.append(renderer.domElement);
  const scene = new V.Scene();
  scene.background = new V.Color(cfg.background);
  scene.add(new V.HemisphereLight(0xffffff, 0x606060, 2.2));
  const sun = new V.DirectionalLight(0xffffff, 1.6);
  sun.position.set(1, -1.5, 3);
  scene.add(sun);
  const bodies = cfg.scene.bodies.map((b, i) => {
    const group = new V.Group();
    group.name = b.name;
    if (i > 0) scene.add(group);
    return group;
  });
  for (const g of cfg.scene.geoms) {
    const geo = geometryOf(g);
    if (!geo) continue;
    const [r, gr, b, a] = g.rgba;
    const mat = new V.MeshStandardMaterial({color: new V.Color(r, gr, b), roughness: 0.7,
      transparent: a < 1, opacity: a});
    if (g.type === 'plane') { mat.color = new V.Color(cfg.floor); mat.side = V.DoubleSide; }
    const mesh = new V.Mesh(geo, mat);
    mesh.position.set(...g.pos);
    mesh.quaternion.copy(quat(g.quat));
    (g.body === 0 ? scene : bodies[g.body]).add(mesh);
  }
  const grid = new V.GridHelper(3, 30, 0x999999, 0xcccccc);
  grid.rotateX(Math.PI / 2);
  grid.position.z = 0.0005;
  scene.add(grid);
  const start = new V.Vector3(...data.torso_start);
  if (data.labels.direction) {
    const side = data.labels.direction === 'left' ? 1 : -1;
    const dir = new V.Vector3(...data.lateral_axis).multiplyScalar(side).normalize();
    const base = start.clone().addScaledVector(dir, 0.22).setZ(0.01);  // beside the body
    const arrow = new V.ArrowHelper(dir, base, 0.3, 0xe07000, 0.08, 0.05);
    arrow.name = 'rolling side';
    scene.add(arrow);
  }
  const camera = new V.PerspectiveCamera(40, 1, 0.01, 50);
  camera.up.set(0, 0, 1);
  const axis = new V.Vector3(...data.lateral_axis);
  const forward = new V.Vector3(0, 0, 1).cross(axis).normalize();  // towards the feet or head
  camera.position.copy(start).addScaledVector(axis, -0.9).addScaledVector(forward, 0.6)
    .add(new V.Vector3(0, 0, 0.7));
  const controls = new V.OrbitControls(camera, renderer.domElement);
  controls.target.copy(start);
  controls.addEventListener('change', () => { state.dirty = true; });
  controls.update();
  const poses = f32(data.poses);
  return {renderer, scene, camera, controls, bodies, poses, nbody: cfg.scene.bodies.length,
          followFrom: null};
}

function poseFrame(view, frame) {
  const n = view.nbody;
  for (let b = 1; b < n; b++) {
    const o = (frame * n + b) * 7;
    const p = view.poses;
    view.bodies[b].position.set(p[o], p[o + 1], p[o + 2]);
    view.bodies[b].quaternion.set(p[o + 4], p[o + 5], p[o + 6], p[o + 3]);
  }
  const root = view.bodies[1].position;
  if (state.follow) {
    if (view.followFrom) {
      const delta = root.clone().sub(view.followFrom);
      view.camera.position.add(delta);
      view.controls.target.add(delta);
      view.controls.update();
    }
    view.followFrom = root.clone();
  } else {
    view.followFrom = null;
  }
}

function sizeView(view, w, h) {
  view.renderer.setSize(w, h);
  view.camera.aspect = w / h;
  view.camera.updateProjectionMatrix();
}

// -- charts ----------------------------------------------------------------------------
function marks(u, draw) {
  const ctx = u.ctx;
  const {left, top, width, height} = u.bbox;
  ctx.save();
  ctx.beginPath(); ctx.rect(left, top, width, height); ctx.clip();
  const X = v => u.valToPos(v, 'x', true);
  const Y = v => u.valToPos(v, 'y', true);
  const vline = (t, color, dash = []) => {
    if (t === null || t === undefined) return;
    ctx.strokeStyle = color; ctx.setLineDash(dash); ctx.lineWidth = 1.5 * devicePixelRatio;
    ctx.beginPath(); ctx.moveTo(X(t), top); ctx.lineTo(X(t), top + height); ctx.stroke();
  };
  const hline = (y, color, dash = []) => {
    ctx.strokeStyle = color; ctx.setLineDash(dash); ctx.lineWidth = 1 * devicePixelRatio;
    ctx.beginPath(); ctx.moveTo(left, Y(y)); ctx.lineTo(left + width, Y(y)); ctx.stroke();
  };
  const band = (a, b, color) => { ctx.fillStyle = color; ctx.fillRect(X(a), top, X(b) - X(a), height); };
  draw({vline, hline, band});
  ctx.restore();
}

function chart(host, {title, x, series, data, tEnd, draw, height = 130, width}) {
  const opts = {
    title, width, height,
    scales: {x: {time: false, auto: false, range: [0, tEnd]}},
    cursor: {drag: {x: false, y: false}, y: false, points: {show: false}},
    legend: {show: true, live: true},
    axes: [{size: 28}, {size: 56}],
    series: [{label: 't (s)', value: (u, v) => fmt(v, 2)},
             ...series.map(s => ({points: {show: false}, width: 1.5, ...s,
                                  value: (u, v) => fmt(v, 1)}))],
    hooks: {draw: [u => marks(u, draw)]},
  };
  const u = new V.uPlot(opts, [x, ...data], host);
  // Clicking or dragging in a chart scrubs the replay to that time.
  let down = false;
  const scrub = e => setTime(Math.max(0, Math.min(tEnd, u.posToVal(e.offsetX, 'x'))));
  u.over.addEventListener('mousedown', e => { down = true; state.playing = false; scrub(e); });
  u.over.addEventListener('mousemove', e => { if (down) scrub(e); });
  window.addEventListener('mouseup', () => { down = false; });
  return u;
}

const C = {recorded: '#9a9a9a', filtered: '#1f5fbf', fit: '#d0342c', window: 'rgba(255,170,0,0.18)',
           torso: '#e07000', peak: '#2a9d3a', threshold: '#7b3fa0', side: '#555'};

function limbCharts(host, data, width, tEnd) {
  const a = data.analysis;
  const t = Array.from(f32(a.t));
  const charts = [];
  const w = a.window_s, tTR = a.t_torso;
  for (const limb of LIMBS) {
    const L = a.limbs[limb];
    const det = L.fit_determined;
    const fitLabel = det ? 'fit' : 'fit (not determined)';
    const common = ({vline, band}) => {
      band(tTR - w, tTR + w, C.window);
      vline(tTR, C.torso);
      if (limb !== 'TR') vline(L.t_mid, C.fit, det ? [] : [4, 4]);
      vline(L.t_vpeak, C.peak, [2, 3]);
    };
    const timing = limb === 'TR'
      ? `T_TR ${fmt(tTR)} s, R² ${fmt(L.r2)}`
      : `${L.timing} (${L.timing_source})`;
    const row = el('div', {class: 'limbrow'});
    host.append(row);
    const title = `${limb} ${LIMB_NAMES[limb]} [${L.site}]: ${timing}`;
    charts.push(chart(el('div', {class: 'cell'}), {
      title, width, tEnd, x: t, data: [f32(L.recorded), f32(L.filtered), f32(L.fit)],
      series: [{label: 'recorded (mm)', stroke: C.recorded}, {label: 'filtered', stroke: C.filtered},
               {label: fitLabel, stroke: C.fit, dash: det ? [] : [5, 4]}],
      draw: common,
    }));
    charts.push(chart(el('div', {class: 'cell'}), {
      title: `${limb} lateral velocity (mm/s, + = rolling side)`, width, tEnd, x: t,
      data: [f32(L.velocity), f32(L.fit_velocity)],
      series: [{label: 'velocity', stroke: C.filtered},
               {label: 'fit slope', stroke: C.fit, dash: det ? [] : [5, 4]}],
      draw: m => {
        common(m);
        if (limb === 'IA' || limb === 'IL') {  // only IA and IL are tested for standing still
          m.hline(a.threshold_mm_s, C.threshold, [6, 3]);
          m.hline(-a.threshold_mm_s, C.threshold, [6, 3]);
        }
        m.hline(0, '#bbb');
      },
    }));
    row.append(charts[charts.length - 2].root.parentNode, charts[charts.length - 1].root.parentNode);
  }
  return charts;
}

function rhoChart(host, data, width, tEnd) {
  const rho = f32(data.rho);
  const t = Array.from(rho, (_, i) => i * dt);
  const crop = data.labels.n_samples ? (data.labels.n_samples - 1) * dt : null;
  return chart(host, {
    title: 'roll progress ρ', width, tEnd, x: t, data: [rho], height: 120,
    series: [{label: 'ρ', stroke: '#333'}],
    draw: ({vline, hline, band}) => {
      if (crop !== null) band(0, crop, 'rgba(31,95,191,0.07)');
      hline(data.side_lying_rho, C.side, [5, 3]);
      hline(data.success_rho, C.side, [2, 2]);
      vline(data.t_side_lying, C.side, [5, 3]);
      vline(data.t_success, C.side, [2, 2]);
      if (data.analysis) vline(data.analysis.t_torso, C.torso);
    },
  });
}

// -- panels ----------------------------------------------------------------------------
function labelsBlock(data) {
  const L = data.labels;
  const box = el('div', {class: 'labels'});
  const outcome = data.success ? `rolled (ρ ≥ ${data.success_rho} at ${fmt(data.t_success, 2)} s)`
                               : 'did not roll';
  box.append(el('div', {class: 'title'},
    `episode ${data.episode} · seed ${data.seed} · ${data.embodiment} · ${outcome}`));
  if (!data.analysis) {
    box.append(el('div', {}, `not classified: ${L.reason}`));
    return box;
  }
  const a = data.analysis;
  box.append(el('div', {class: 'patterns'},
    `rolls ${a.direction} (orange arrow) · support `, el('b', {}, a.support),
    ' · movement ', el('b', {}, a.movement),
    ` (${cfg.timing_convention} timing; other convention: ` +
    `${a.movement_by_convention[cfg.timing_convention === 'paper' ? 'code' : 'paper']})` +
    (a.excluded ? ` · EXCLUDED: ${a.exclusion_reason}` : '')));
  const table = el('table', {class: 'timing'});
  table.append(el('tr', {}, ...['limb', 'timing', 'source', 'fit', 't used (s)', 'v-peak (s)',
    'mean |v| in window'].map(h => el('th', {}, h))));
  for (const limb of a.timed_limbs) {
    const X = a.limbs[limb];
    table.append(el('tr', {}, el('td', {}, limb), el('td', {}, X.timing),
      el('td', {}, X.timing_source),
      // The reasons' numbers (in brackets) go to the tooltip; the reasons stay visible.
      el('td', {title: X.fit_reason || ''}, X.fit_determined ? `determined (R² ${fmt(X.r2, 2)})`
        : `not determined: ${X.fit_reason.replace(/\s*\([^)]*\)/g, '')}`),
      el('td', {}, fmt(X.t_used)), el('td', {}, fmt(X.t_vpeak)),
      el('td', {}, X.mean_speed === null ? '' : `${fmt(X.mean_speed, 0)} mm/s`)));
  }
  box.append(table);
  box.append(el('div', {class: 'legend'},
    `T_TR = ${fmt(a.t_torso)} s (orange line) ± ${a.window_s * 1000} ms window (band); ` +
    `stationary: mean |v| < ${a.threshold_mm_s} mm/s (purple, IA and IL only); ` +
    `fit midpoint red (dashed = not determined); velocity peak green dotted. ` +
    `Labels: ${data.labels_from}` + (data.labels_agree ? '' : ' (DIFFER from recomputation)')));
  return box;
}

async function addPanel(k) {
  if (state.shown.includes(k)) return;
  if (state.shown.length >= MAX_PANELS) removePanel(state.shown[0]);
  state.shown.push(k);
  const root = el('div', {class: 'panel', 'data-episode': String(k)});
  $('#panels').append(root);
  root.append(el('div', {class: 'loading'}, `loading episode ${k} …`));
  let data;
  try {
    data = await episodeData(k);
  } catch (err) {
    root.replaceChildren(el('div', {class: 'warn'}, String(err.message || err)));
    throw err;
  }
  if (!state.shown.includes(k)) { root.remove(); return; }
  root.replaceChildren();
  const head = el('div', {class: 'head'}, labelsBlock(data),
    el('button', {class: 'close', onclick: () => removePanel(k), title: 'close'}, '×'));
  const view3d = el('div', {class: 'view3d'});
  const plots = el('div', {class: 'plots'});
  root.append(head, el('div', {class: 'body'}, view3d, plots));
  const tEnd = (data.frames - 1) * dt;
  const cw = chartWidth();
  const charts = [rhoChart(el('div', {class: 'cell'}), data, 2 * cw, tEnd)];
  plots.append(charts[0].root.parentNode);
  if (data.analysis) charts.push(...limbCharts(plots, data, cw, tEnd));
  const panel = {k, data, view: null, charts, root};
  state.panels.push(panel);
  layoutPanels();
  updateSlider();
  state.dirty = true;
  view3d.append(el('div', {class: 'loading'}, 'replaying the episode for the 3D view …'));
  await bodyPoses(data);
  if (!state.panels.includes(panel)) return;
  view3d.replaceChildren();
  if (data.replay_error_m === null || data.replay_error_m > data.replay_tolerance_m) {
    head.firstChild.append(el('div', {class: 'warn'}, 'replay differs from the recording by ' +
      `up to ${fmt(data.replay_error_m * 1000, 3)} mm: the 3D view may not show the recorded episode`));
  }
  panel.view = makeView(view3d, data);
  layoutPanels();
}

function removePanel(k) {
  const i = state.panels.findIndex(p => p.k === k);
  state.shown = state.shown.filter(x => x !== k);
  if (i >= 0) {
    const p = state.panels[i];
    p.charts.forEach(c => c.destroy());
    if (p.view) {
      p.view.controls.dispose();
      p.view.renderer.dispose();
      p.view.renderer.forceContextLoss();
    }
    p.root.remove();
    state.panels.splice(i, 1);
  } else {
    document.querySelector(`.panel[data-episode="${k}"]`)?.remove();
  }
  syncList();
  updateSlider();
}

// Side by side: narrow columns, 3D above the charts. Otherwise two chart columns beside
// the 3D view, as wide as the window allows.
function chartWidth() {
  if (state.layout === 'columns') return 250;
  return Math.max(220, Math.min(360, Math.floor((window.innerWidth - 210 - 440 - 70) / 2)));
}

function layoutPanels() {
  state.sequence = Math.min(state.sequence, Math.max(0, state.panels.length - 1));
  const host = $('#panels');
  host.className = state.layout;
  const cw = chartWidth();
  state.panels.forEach((p, i) => {
    const visible = state.layout !== 'sequence' || i === state.sequence;
    p.root.style.display = visible ? '' : 'none';
    const size = state.layout === 'columns' ? 2 * cw + 10 : 440;
    if (p.view) sizeView(p.view, size, state.layout === 'columns' ? Math.round(size * 0.75) : size);
    p.charts.forEach((c, j) => c.setSize({width: j === 0 ? 2 * cw : cw, height: c.height}));
  });
  syncList();
  state.dirty = true;
}

function maxFrames() {
  const visible = visiblePanels();
  return visible.length ? Math.max(...visible.map(p => p.data.frames)) : 1;
}

function visiblePanels() {
  return state.layout === 'sequence' ? state.panels.slice(state.sequence, state.sequence + 1)
                                     : state.panels;
}

function updateSlider() {
  const s = $('#scrub');
  s.max = String(maxFrames() - 1);
  s.value = String(Math.round(state.time / dt));
}

function setTime(t) {
  state.time = t;
  state.dirty = true;
}

function frameOf(p) { return Math.min(Math.round(state.time / dt), p.data.frames - 1); }

function draw() {
  for (const p of visiblePanels()) {
    const f = frameOf(p);
    if (p.view) {
      poseFrame(p.view, f);
      p.view.renderer.render(p.view.scene, p.view.camera);
    }
    const t = f * dt;
    for (const c of p.charts) {
      const left = c.valToPos(t, 'x');
      if (Number.isFinite(left)) c.setCursor({left, top: c.bbox.height / devicePixelRatio / 2});
    }
  }
  const f = Math.round(state.time / dt);
  $('#scrub').value = String(f);
  $('#clock').textContent = `t = ${state.time.toFixed(2)} s · frame ${f}`;
}

function tick(now) {
  if (state.playing && state.last !== null) {
    const end = (maxFrames() - 1) * dt;
    state.time += (now - state.last) / 1000 * state.speed;
    if (state.time > end) {
      if (state.layout === 'sequence' && state.sequence < state.panels.length - 1) {
        state.sequence += 1; state.time = 0; layoutPanels(); updateSlider();
      } else { state.time = end; state.playing = false; syncPlay(); }
    }
    state.dirty = true;
  }
  state.last = now;
  if (state.dirty) { state.dirty = false; draw(); }
  requestAnimationFrame(tick);
}

function syncPlay() { $('#play').textContent = state.playing ? 'pause' : 'play'; }

// -- episode list ----------------------------------------------------------------------
function matches(row, label) {
  if (!label) return true;
  if (label === 'rolled') return row.success;
  if (label === 'failed') return !row.success;
  return row.included && (row.support === label || row.movement === label);
}

function buildList() {
  const list = $('#list');
  const label = $('#label').value;
  list.replaceChildren();
  let n = 0;
  for (const row of cfg.index) {
    if (!matches(row, label)) continue;
    n += 1;
    const available = !cfg.episodes || (String(row.episode) in cfg.episodes);
    const item = el('label', {class: 'item' + (available ? '' : ' absent'),
                              'data-episode': String(row.episode)},
      el('input', {type: 'checkbox'}),
      ` ${row.episode} · ${row.success ? 'rolled' : 'failed'}` +
      (row.included ? ` · ${row.support} · ${row.movement}` : row.success ? ' · not classified' : ''));
    const box = $('input', item);
    box.disabled = !available;
    box.onchange = () => {
      if (box.checked) addPanel(row.episode).catch(e => console.error(e)); else removePanel(row.episode);
    };
    list.append(item);
  }
  $('#count').textContent = `${n} of ${cfg.index.length} episodes`;
  syncList();
}

function syncList() {
  document.querySelectorAll('#list .item').forEach(item => {
    $('input', item).checked = state.shown.includes(Number(item.dataset.episode));
  });
}

// -- wiring ----------------------------------------------------------------------------
function wire() {
  $('#title').textContent = `${cfg.run} · ${cfg.embodiment}`;
  const labelSel = $('#label');
  for (const l of ['', ...cfg.label_choices]) labelSel.append(el('option', {value: l}, l || 'all episodes'));
  labelSel.value = cfg.label || '';
  labelSel.onchange = buildList;
  $('#play').onclick = () => {
    if (!state.playing && state.time >= (maxFrames() - 1) * dt) state.time = 0;
    state.playing = !state.playing; syncPlay();
  };
  $('#scrub').oninput = e => {
    state.playing = false; syncPlay(); setTime(Number(e.target.value) * dt); draw();
  };
  $('#speed').onchange = e => { state.speed = Number(e.target.value); };
  $('#follow').onchange = e => { state.follow = e.target.checked; state.dirty = true; };
  $('#layout').onchange = e => {
    state.layout = e.target.value; state.sequence = 0; layoutPanels(); updateSlider();
  };
  $('#prev').onclick = () => { state.sequence = Math.max(0, state.sequence - 1); layoutPanels(); updateSlider(); };
  $('#next').onclick = () => {
    state.sequence = Math.min(state.panels.length - 1, state.sequence + 1); layoutPanels(); updateSlider();
  };
  window.addEventListener('keydown', e => {
    if (e.target.tagName === 'INPUT' || e.target.tagName === 'SELECT') return;
    if (e.key === ' ') { e.preventDefault(); $('#play').click(); }
    const step = {ArrowRight: 1, ArrowLeft: -1}[e.key];  // one frame (10 ms) at a time
    if (step) {
      e.preventDefault();
      window.infantroll.setFrame(Math.max(0, Math.min(maxFrames() - 1,
                                                      window.infantroll.frame() + step)));
    }
  });
  buildList();
}

// -- test and scripting hooks ------------------------------------------------------------
window.infantroll = {
  opened: false,
  ready: false,
  episodes: () => state.panels.map(p => p.k),
  setFrame(n) { state.playing = false; syncPlay(); setTime(n * dt); draw(); return Math.round(state.time / dt); },
  frame: () => Math.round(state.time / dt),
  bodyNames: () => cfg.scene.bodies.slice(1).map(b => b.name),
  // World positions of bodies 1..nbody-1 as three.js places them (the drawn scene).
  bodyPositions(panel = 0) {
    const p = state.panels[panel];
    p.view.scene.updateMatrixWorld(true);
    return p.view.bodies.slice(1).map(b => b.getWorldPosition(new V.Vector3()).toArray());
  },
  // Canvas pixel of each body's origin, for the screenshot check.
  bodyPixels(panel = 0) {
    const p = state.panels[panel];
    const {width, height} = p.view.renderer.domElement;
    return this.bodyPositions(panel).map(xyz => {
      const v = new V.Vector3(...xyz).project(p.view.camera);
      return [(v.x + 1) / 2 * width, (1 - v.y) / 2 * height];
    });
  },
  setBodiesVisible(visible, panel = 0) {
    state.panels[panel].view.bodies.forEach(b => { b.visible = visible; });
    draw();
  },
  show: k => addPanel(k),
};

async function main() {
  wire();
  window.infantroll.opened = true;  // controls and episode list are up
  await Promise.all(cfg.initial.map(k => addPanel(k)));
  draw();
  requestAnimationFrame(tick);
  window.infantroll.ready = true;
}
main().catch(err => {
  const box = $('#panels');
  box.prepend(el('div', {class: 'warn'}, `could not open the view: ${err.message || err}`));
  console.error(err);
});
