// The review page of `brushlab review`. The server holds the session; this
// page shows it and sends each edit at once. Vertex recomputation (moving 1
// or 5) is done by the server with the correction code of `brushlab correct`;
// the page only draws what it gets back.
//
// Frames: vertices in the footprint frame (u, v) mm, +v the direction of
// travel, +u to its right; the sheet frame x right, y away from the operator.
'use strict';

const state = {
  session: null,
  order: [],          // stroke numbers, worst first
  byStroke: new Map(),
  current: null,      // stroke number
  detail: null,       // the current footprint with outline, crop, history
  crop: null,         // Image of the current close-up
  sheets: new Map(),  // sheet -> Image
  selectedVertex: 0,  // 1..8, 0 none
  drag: null,
  sheetView: {zoom: 1, x: 0, y: 0, sheet: -1},
  closeView: {zoom: 1, x: 0, y: 0},
  undo: [],
  redo: [],
  queue: Promise.resolve(),
  // Per saved edit: the round trip, and the server's part of it, ms.
  timing: {loadMs: null, saves: [], serverSaves: []},
};
window.brushlabReview = state;

const $ = (id) => document.getElementById(id);
const fmt = (x, n = 2) => (x === null || x === undefined || !isFinite(x)) ? '—' : Number(x).toFixed(n);

// ---- server -------------------------------------------------------------

async function api(path, body) {
  const options = body === undefined ? {} : {
    method: 'POST', headers: {'Content-Type': 'application/json'}, body: JSON.stringify(body)};
  options.credentials = 'same-origin';
  const response = await fetch(path, options);
  let json = null;
  try { json = await response.json(); } catch (e) { json = {error: 'not JSON (HTTP ' + response.status + ')'}; }
  const timing = /dur=([0-9.]+)/.exec(response.headers.get('Server-Timing') || '');
  return {status: response.status, json, serverMs: timing ? Number(timing[1]) : null};
}

function storageKey() { return 'brushlab-review-' + (state.session ? state.session.session_id : ''); }

function saveStacks() {
  try {
    sessionStorage.setItem(storageKey(), JSON.stringify({undo: state.undo, redo: state.redo, current: state.current}));
  } catch (e) { /* storage full or off: the stacks live in memory only */ }
}

function loadStacks() {
  try {
    const saved = JSON.parse(sessionStorage.getItem(storageKey()) || 'null');
    if (saved) {
      state.undo = saved.undo || [];
      state.redo = saved.redo || [];
      return saved.current;
    }
  } catch (e) { /* ignore a damaged entry */ }
  return null;
}

function badness(f) {
  const missing = !f.auto_vertices[0];
  return [missing ? 0 : 1, -f.flags.length, f.quality === null ? -1 : f.quality];
}

function compare(a, b) {
  const x = badness(a), y = badness(b);
  for (let i = 0; i < x.length; ++i) if (x[i] !== y[i]) return x[i] - y[i];
  return a.stroke - b.stroke;
}

async function loadSession(keepOrder) {
  const {status, json} = await api('api/session');
  if (status !== 200) { banner(json.error || 'cannot load the session', true); return false; }
  state.session = json;
  $('session-name').textContent = json.session + (json.model ? ' · model ' + json.model : '');
  document.title = 'brushlab review · ' + json.session;
  if (!json.calibrated) {
    $('workspace').hidden = true;
    const box = $('not-calibrated');
    box.hidden = false;
    box.textContent = json.message;
    return false;
  }
  state.byStroke = new Map(json.footprints.map((f) => [f.stroke, f]));
  if (!keepOrder || state.order.length !== json.footprints.length) {
    state.order = json.footprints.slice().sort(compare).map((f) => f.stroke);
  }
  renderCounts(json.counts);
  renderList();
  return true;
}

async function loadFootprint(stroke) {
  const {status, json} = await api('api/footprints/' + stroke);
  if (status !== 200) { banner(json.error, true); return; }
  setFootprint(json);
}

function setFootprint(f) {
  state.byStroke.set(f.stroke, Object.assign(state.byStroke.get(f.stroke) || {}, f));
  if (f.counts) renderCounts(f.counts);
  if (f.stroke === state.current) {
    const cropChanged = !state.detail || state.detail.crop.u_min !== f.crop.u_min ||
        state.detail.crop.v_max !== f.crop.v_max || state.detail.crop.width !== f.crop.width;
    state.detail = f;
    if (cropChanged) loadCrop(f);
    renderDetail();
  }
  renderListRow(f.stroke);
  drawSheet();
}

function loadCrop(f) {
  state.crop = null;
  if (!f.crop.has_image) { drawCloseup(); return; }
  const image = new Image();
  image.onload = () => { if (state.detail && state.detail.stroke === f.stroke) { state.crop = image; drawCloseup(); } };
  image.src = 'api/footprints/' + f.stroke + '/crop.png?r=' + f.revision;
}

// Edits are sent one after the other, each on the revision the previous
// one left, so that nudges and drags never race each other.
function edit(stroke, body, record = true) {
  state.queue = state.queue.then(async () => {
    const before = state.byStroke.get(stroke);
    body.revision = before.revision;
    const started = performance.now();
    const {status, json, serverMs} = await api('api/footprints/' + stroke, body);
    const ms = performance.now() - started;
    if (status === 200) {
      state.timing.saves.push(ms);
      state.timing.serverSaves.push(serverMs);
      if (record) {
        state.undo.push({stroke, before: before.state, after: json.state});
        if (state.undo.length > 500) state.undo.shift();
        state.redo = [];
        saveStacks();
      }
      hideBanner();
      setFootprint(json);
      return true;
    }
    if (status === 409) {
      banner('Not saved: ' + json.error + '. Look at it again before editing.', false);
      if (json.footprint) setFootprint(json.footprint);
      return false;
    }
    banner('Not saved: ' + (json.error || 'HTTP ' + status), true);
    await loadFootprint(stroke);
    return false;
  });
  return state.queue;
}

function restore(entry, target, from, to, why) {
  state.queue = state.queue.then(async () => {
    const f = state.byStroke.get(entry.stroke);
    const {status, json} = await api('api/footprints/' + entry.stroke,
        {revision: f.revision, action: 'restore', state: target, note: why});
    if (status === 200) {
      from.pop();
      to.push(entry);
      saveStacks();
      hideBanner();
      if (entry.stroke !== state.current) await select(entry.stroke);
      setFootprint(json);
    } else if (status === 409) {
      banner('Not undone: ' + json.error + '.', false);
      if (json.footprint) setFootprint(json.footprint);
    } else {
      banner('Not undone: ' + (json.error || 'HTTP ' + status), true);
    }
  });
  return state.queue;
}

function undo() { const e = state.undo[state.undo.length - 1]; if (e) return restore(e, e.before, state.undo, state.redo, 'undo'); }
function redo() { const e = state.redo[state.redo.length - 1]; if (e) return restore(e, e.after, state.redo, state.undo, 'redo'); }

// ---- list, counts, details ----------------------------------------------

function banner(text, isError) {
  const b = $('banner');
  b.textContent = text;
  b.className = isError ? 'error' : 'conflict';
  b.hidden = false;
}
function hideBanner() { $('banner').hidden = true; }

function renderCounts(c) {
  const parts = [['accepted', 'accepted'], ['corrected', 'corrected'], ['rejected', 'rejected'],
    ['flagged', 'flagged'], ['to_review', 'to review']];
  const box = $('counts');
  box.textContent = '';
  for (const [key, label] of parts) {
    const span = document.createElement('span');
    span.id = 'count-' + key;
    const b = document.createElement('b');
    b.textContent = c[key];
    span.append(b, ' ' + label);
    box.append(span);
  }
}

function statusBadge(status) {
  const span = document.createElement('span');
  span.className = 'status ' + status;
  span.textContent = status.replace('_', ' ');
  return span;
}

function renderList() {
  const body = $('list').tBodies[0];
  body.textContent = '';
  for (const stroke of state.order) {
    const tr = document.createElement('tr');
    tr.dataset.stroke = stroke;
    tr.addEventListener('click', () => select(stroke));
    body.append(tr);
    renderListRow(stroke);
  }
}

function renderListRow(stroke) {
  const tr = $('list').querySelector('tr[data-stroke="' + stroke + '"]');
  const f = state.byStroke.get(stroke);
  if (!tr || !f) return;
  tr.textContent = '';
  const cells = [String(stroke), statusBadge(f.status), fmt(f.quality), fmt(f.pressure_mm, 1), fmt(f.inclination_deg, 1)];
  for (const c of cells) { const td = document.createElement('td'); td.append(c); tr.append(td); }
  const flags = document.createElement('td');
  flags.className = 'flags';
  flags.textContent = f.flags.join(' ');
  // Why they were raised, on hover (plain text).
  if (f.flag_reasons) flags.title = f.flag_reasons;
  tr.append(flags);
  tr.classList.toggle('selected', stroke === state.current);
}

// The extraction's reasons for its flags, one per line, as text nodes.
function flagReasons(text) {
  if (!text) return '—';
  const box = document.createElement('div');
  box.className = 'reasons';
  for (const reason of text.split('; ')) {
    const line = document.createElement('div');
    line.textContent = reason;
    box.append(line);
  }
  return box;
}

function renderDetail() {
  const f = state.detail;
  $('detail-number').textContent = f.stroke;
  $('closeup-number').textContent = f.stroke;
  const dl = $('details');
  dl.textContent = '';
  const rows = [['status', statusBadge(f.status)], ['verdict', f.state.verdict || 'none'], ['source', f.source],
    ['revision', String(f.revision)],
    ['pressure d', fmt(f.pressure_mm, 2) + ' mm'], ['inclination θ', fmt(f.inclination_deg, 2) + '°'],
    ['quality', fmt(f.quality, 3)], ['flags', f.flags.join(', ') || 'none'],
    ['reasons', flagReasons(f.flag_reasons)],
    ['width |u7-u3|', f.vertices[2] && f.vertices[6] ? fmt(Math.abs(f.vertices[6][0] - f.vertices[2][0]), 2) + ' mm' : '—'],
    ['note', f.state.note || '—'], ['selected vertex', state.selectedVertex ? String(state.selectedVertex) : 'none']];
  for (const [k, v] of rows) {
    const dt = document.createElement('dt'); dt.textContent = k;
    const dd = document.createElement('dd'); dd.append(v);
    dd.id = 'detail-' + k.split(' ')[0];
    dl.append(dt, dd);
  }
  const body = $('history').tBodies[0];
  body.textContent = '';
  for (const h of f.history.slice().reverse()) {
    const tr = document.createElement('tr');
    const what = h.action === 'move' || h.action === 'revert' ? h.action + ' ' + h.vertex : h.action;
    const point = (p) => p ? '(' + fmt(p[0]) + ', ' + fmt(p[1]) + ')' : '';
    for (const c of [h.time_utc.replace('T', ' ').replace('Z', ''), h.operator, what, point(h.old), point(h.new), h.note]) {
      const td = document.createElement('td'); td.textContent = c; tr.append(td);
    }
    body.append(tr);
  }
  $('undo').disabled = state.undo.length === 0;
  $('redo').disabled = state.redo.length === 0;
  drawCloseup();
}

async function select(stroke) {
  if (!state.byStroke.has(stroke)) return;
  state.current = stroke;
  state.selectedVertex = 0;
  state.detail = null;
  state.crop = null;
  history.replaceState(null, '', '#stroke=' + stroke);
  saveStacks();
  for (const tr of $('list').tBodies[0].rows) tr.classList.toggle('selected', Number(tr.dataset.stroke) === stroke);
  const row = $('list').querySelector('tr[data-stroke="' + stroke + '"]');
  if (row && row.scrollIntoView) row.scrollIntoView({block: 'nearest'});
  await loadFootprint(stroke);
  fitCloseup();
  centreSheetOn(stroke);
}

function step(delta) {
  const i = state.order.indexOf(state.current);
  const next = state.order[Math.max(0, Math.min(state.order.length - 1, (i < 0 ? 0 : i + delta)))];
  if (next !== undefined && next !== state.current) return select(next);
}

// ---- drawing ------------------------------------------------------------

function qualityColour(f, alpha) {
  if (f.status === 'rejected') return 'rgba(120,120,120,' + alpha + ')';
  if (f.status === 'accepted') return 'rgba(46,125,50,' + alpha + ')';
  if (f.status === 'corrected') return 'rgba(2,119,189,' + alpha + ')';
  const q = f.quality === null ? 0 : Math.max(0, Math.min(1, f.quality));
  return 'hsla(' + Math.round(120 * q) + ',90%,45%,' + alpha + ')';
}

function toSheet(f, p) {
  const phi = f.to_sheet.direction_deg * Math.PI / 180;
  return [f.to_sheet.x_mm + p[0] * Math.sin(phi) + p[1] * Math.cos(phi),
    f.to_sheet.y_mm - p[0] * Math.cos(phi) + p[1] * Math.sin(phi)];
}

function sheetInfo(k) { return state.session.sheets[k]; }

function sheetToCanvas(s, x, y) {
  const v = state.sheetView;
  const scale = s.preview_width ? s.preview_width / s.width_mm : 2;
  return [(x * scale) * v.zoom + v.x, ((s.height_mm - y) * scale) * v.zoom + v.y];
}

function resizeCanvas(canvas) {
  const w = Math.max(100, Math.round(canvas.clientWidth)), h = Math.max(100, Math.round(canvas.clientHeight));
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
}

function drawSheet() {
  const canvas = $('sheet');
  if (!state.session || state.current === null) return;
  resizeCanvas(canvas);
  const f0 = state.byStroke.get(state.current);
  const k = f0.sheet;
  const s = sheetInfo(k);
  $('sheet-number').textContent = k;
  if (state.sheetView.sheet !== k) frameSheet(f0);
  const ctx = canvas.getContext('2d');
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.fillStyle = '#777';
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  const image = state.sheets.get(k);
  if (image && image.complete) {
    const [x0, y0] = sheetToCanvas(s, 0, s.height_mm);
    ctx.drawImage(image, x0, y0, s.preview_width * state.sheetView.zoom, s.preview_height * state.sheetView.zoom);
  } else if (s.has_top_view && !image) {
    const img = new Image();
    img.onload = drawSheet;
    img.src = 'api/sheets/' + k + '/preview.jpg';
    state.sheets.set(k, img);
  }
  for (const f of state.byStroke.values()) {
    if (f.sheet !== k) continue;
    const vertices = f.vertices[0] ? f.vertices : f.auto_vertices;
    const selected = f.stroke === state.current;
    if (!vertices[0]) {
      const [cx, cy] = sheetToCanvas(s, f.to_sheet.x_mm, f.to_sheet.y_mm);
      ctx.strokeStyle = selected ? '#fff' : 'rgba(255,0,0,0.9)';
      ctx.lineWidth = selected ? 3 : 1.5;
      ctx.beginPath(); ctx.arc(cx, cy, 6, 0, 2 * Math.PI); ctx.stroke();
      continue;
    }
    ctx.beginPath();
    vertices.forEach((p, i) => {
      const [x, y] = sheetToCanvas(s, ...toSheet(f, p));
      if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
    });
    ctx.closePath();
    ctx.fillStyle = qualityColour(f, 0.45);
    ctx.fill();
    ctx.lineWidth = selected ? 3 : 1;
    ctx.strokeStyle = selected ? '#fff' : qualityColour(f, 1);
    ctx.stroke();
  }
}

function fitSheet(k) {
  const canvas = $('sheet');
  const s = sheetInfo(k);
  const w = s.preview_width || s.width_mm * 2, h = s.preview_height || s.height_mm * 2;
  const zoom = Math.min(canvas.width / w, canvas.height / h);
  state.sheetView = {zoom, x: (canvas.width - w * zoom) / 2, y: (canvas.height - h * zoom) / 2, sheet: k};
}

// Fits the sheet, then zooms to about 150 mm across, centred on footprint f.
function frameSheet(f) {
  const canvas = $('sheet');
  resizeCanvas(canvas);
  const s = sheetInfo(f.sheet);
  fitSheet(f.sheet);
  const scale = s.preview_width ? s.preview_width / s.width_mm : 2;
  const zoom = Math.max(state.sheetView.zoom, canvas.width / (150 * scale));
  zoomAt(state.sheetView, 0, 0, zoom / state.sheetView.zoom);
  centreView(f);
}

function centreView(f) {
  const canvas = $('sheet');
  const [x, y] = sheetToCanvas(sheetInfo(f.sheet), f.to_sheet.x_mm, f.to_sheet.y_mm);
  state.sheetView.x += canvas.width / 2 - x;
  state.sheetView.y += canvas.height / 2 - y;
}

function centreSheetOn(stroke) {
  const f = state.byStroke.get(stroke);
  resizeCanvas($('sheet'));
  if (state.sheetView.sheet !== f.sheet) frameSheet(f); else centreView(f);
  drawSheet();
}

// Close-up: crop pixel (c, r) is (u, v) = (u_min + c/q, v_max - r/q); its
// centre is drawn at image coordinate (c + 0.5, r + 0.5).
function uvToCanvas(p) {
  const c = state.detail.crop, v = state.closeView;
  return [((p[0] - c.u_min) * c.px_per_mm + 0.5) * v.zoom + v.x, ((c.v_max - p[1]) * c.px_per_mm + 0.5) * v.zoom + v.y];
}

function canvasToUv(x, y) {
  const c = state.detail.crop, v = state.closeView;
  return [((x - v.x) / v.zoom - 0.5) / c.px_per_mm + c.u_min, c.v_max - ((y - v.y) / v.zoom - 0.5) / c.px_per_mm];
}

function fitCloseup() {
  const canvas = $('closeup');
  resizeCanvas(canvas);
  if (!state.detail) return;
  const c = state.detail.crop;
  const zoom = Math.min(canvas.width / c.width, canvas.height / c.height);
  state.closeView = {zoom, x: (canvas.width - c.width * zoom) / 2, y: (canvas.height - c.height * zoom) / 2};
  drawCloseup();
}

function polyline(ctx, points, close) {
  let first = true;
  ctx.beginPath();
  for (const p of points) {
    if (!p) continue;
    const [x, y] = uvToCanvas(p);
    if (first) { ctx.moveTo(x, y); first = false; } else ctx.lineTo(x, y);
  }
  if (close) ctx.closePath();
  ctx.stroke();
}

function displayedVertices() {
  const f = state.detail;
  const vertices = f.vertices.map((p) => p && p.slice());
  if (state.drag) vertices[state.drag.vertex - 1] = state.drag.at;
  return vertices;
}

function drawCloseup() {
  const canvas = $('closeup');
  resizeCanvas(canvas);
  const ctx = canvas.getContext('2d');
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.fillStyle = '#777';
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  const f = state.detail;
  if (!f) return;
  const c = f.crop, v = state.closeView;
  if (state.crop) {
    ctx.imageSmoothingEnabled = v.zoom < 2;
    ctx.drawImage(state.crop, v.x, v.y, c.width * v.zoom, c.height * v.zoom);
  }
  ctx.lineWidth = 1.5;
  ctx.setLineDash([]);
  ctx.strokeStyle = '#76ff03';
  if (f.outline.length) polyline(ctx, f.outline, true);
  ctx.strokeStyle = 'rgba(255,235,59,0.8)';
  ctx.setLineDash([3, 3]);
  if (f.auto_vertices[0]) polyline(ctx, f.auto_vertices, true);
  if (f.prediction) {
    ctx.strokeStyle = '#ff4081';
    ctx.setLineDash([8, 4]);
    polyline(ctx, f.prediction, true);
  }
  const vertices = displayedVertices();
  if (vertices[0] && vertices[4]) {
    // Centre line (parallel to v, u = (u1 + u5) / 2) and the cross lines at
    // 1/4, 1/2, 3/4 of the way from tip to bottom.
    const uc = (vertices[0][0] + vertices[4][0]) / 2;
    const span = (c.width / c.px_per_mm);
    ctx.strokeStyle = 'rgba(255,255,255,0.85)';
    ctx.setLineDash([6, 4]);
    polyline(ctx, [[uc, vertices[0][1]], [uc, vertices[4][1]]], false);
    for (const t of [0.25, 0.5, 0.75]) {
      const vv = vertices[0][1] + t * (vertices[4][1] - vertices[0][1]);
      polyline(ctx, [[uc - span, vv], [uc + span, vv]], false);
    }
  }
  ctx.setLineDash([]);
  ctx.strokeStyle = '#00e5ff';
  ctx.lineWidth = 2;
  if (vertices[0]) polyline(ctx, vertices, true);
  ctx.font = 'bold 13px system-ui, sans-serif';
  vertices.forEach((p, i) => {
    if (!p) return;
    const [x, y] = uvToCanvas(p);
    const selected = state.selectedVertex === i + 1;
    ctx.beginPath();
    ctx.arc(x, y, selected ? 7 : 5, 0, 2 * Math.PI);
    ctx.fillStyle = i === 0 || i === 4 ? '#ff1744' : '#00e5ff';
    ctx.fill();
    ctx.lineWidth = selected ? 3 : 1;
    ctx.strokeStyle = '#000';
    ctx.stroke();
    ctx.fillStyle = '#fff';
    ctx.strokeStyle = '#000';
    ctx.lineWidth = 3;
    ctx.strokeText(String(i + 1), x + 8, y - 8);
    ctx.fillText(String(i + 1), x + 8, y - 8);
  });
  if (f.status === 'rejected') {
    ctx.fillStyle = 'rgba(0,0,0,0.55)';
    ctx.fillRect(0, 0, canvas.width, 34);
    ctx.fillStyle = '#fff';
    ctx.fillText('rejected: no usable footprint' + (f.state.note ? ' (' + f.state.note + ')' : ''), 10, 22);
  }
}

// ---- interaction --------------------------------------------------------

function vertexAt(x, y) {
  if (!state.detail) return 0;
  let best = 0, bestDistance = 10;
  state.detail.vertices.forEach((p, i) => {
    if (!p) return;
    const [px, py] = uvToCanvas(p);
    const d = Math.hypot(px - x, py - y);
    if (d < bestDistance) { best = i + 1; bestDistance = d; }
  });
  return best;
}

function canvasPoint(canvas, event) {
  const r = canvas.getBoundingClientRect();
  return [(event.clientX - r.left) * canvas.width / r.width, (event.clientY - r.top) * canvas.height / r.height];
}

function zoomAt(view, x, y, factor) {
  view.x = x - (x - view.x) * factor;
  view.y = y - (y - view.y) * factor;
  view.zoom *= factor;
}

function setUpCloseup() {
  const canvas = $('closeup');
  canvas.addEventListener('mousedown', (e) => {
    const [x, y] = canvasPoint(canvas, e);
    const k = vertexAt(x, y);
    canvas.focus();
    if (k) {
      state.selectedVertex = k;
      state.drag = {vertex: k, at: state.detail.vertices[k - 1].slice(), moved: false};
    } else {
      state.drag = {pan: true, x, y};
    }
    e.preventDefault();
    renderDetail();
  });
  window.addEventListener('mousemove', (e) => {
    if (!state.drag || state.drag.settled) return;
    const [x, y] = canvasPoint(canvas, e);
    if (state.drag.pan) {
      state.closeView.x += x - state.drag.x;
      state.closeView.y += y - state.drag.y;
      state.drag.x = x;
      state.drag.y = y;
    } else {
      state.drag.at = canvasToUv(x, y);
      state.drag.moved = true;
    }
    drawCloseup();
  });
  window.addEventListener('mouseup', () => {
    const drag = state.drag;
    if (!drag || drag.settled) return;
    if (!drag.pan && drag.moved) {
      edit(state.current, {action: 'move', vertex: drag.vertex, u_mm: drag.at[0], v_mm: drag.at[1]}).then(() => {
        state.drag = null;
        drawCloseup();
      });
      // Keep drawing the dragged vertex where it was dropped until the answer.
      state.drag = Object.assign({}, drag, {pan: false, settled: true});
      return;
    }
    state.drag = null;
    drawCloseup();
  });
  canvas.addEventListener('wheel', (e) => {
    const [x, y] = canvasPoint(canvas, e);
    zoomAt(state.closeView, x, y, e.deltaY < 0 ? 1.2 : 1 / 1.2);
    drawCloseup();
    e.preventDefault();
  }, {passive: false});

  const sheet = $('sheet');
  let sheetDrag = null;
  sheet.addEventListener('mousedown', (e) => {
    const [x, y] = canvasPoint(sheet, e);
    sheetDrag = {x, y, x0: x, y0: y};
    e.preventDefault();
  });
  window.addEventListener('mousemove', (e) => {
    if (!sheetDrag) return;
    const [x, y] = canvasPoint(sheet, e);
    state.sheetView.x += x - sheetDrag.x;
    state.sheetView.y += y - sheetDrag.y;
    sheetDrag.x = x;
    sheetDrag.y = y;
    drawSheet();
  });
  window.addEventListener('mouseup', (e) => {
    if (!sheetDrag) return;
    const moved = Math.hypot(sheetDrag.x - sheetDrag.x0, sheetDrag.y - sheetDrag.y0);
    sheetDrag = null;
    if (moved < 3) pickOnSheet(...canvasPoint(sheet, e));
  });
  sheet.addEventListener('wheel', (e) => {
    const [x, y] = canvasPoint(sheet, e);
    zoomAt(state.sheetView, x, y, e.deltaY < 0 ? 1.25 : 1 / 1.25);
    drawSheet();
    e.preventDefault();
  }, {passive: false});
}

function pickOnSheet(x, y) {
  const k = state.sheetView.sheet;
  const s = sheetInfo(k);
  let best = null, bestDistance = 25;
  for (const f of state.byStroke.values()) {
    if (f.sheet !== k) continue;
    const [px, py] = sheetToCanvas(s, f.to_sheet.x_mm, f.to_sheet.y_mm);
    const d = Math.hypot(px - x, py - y);
    if (d < bestDistance) { best = f.stroke; bestDistance = d; }
  }
  if (best !== null) select(best);
}

function nudge(du, dv) {
  const k = state.selectedVertex;
  const f = state.detail;
  if (!k || !f || !f.vertices[k - 1]) return;
  const p = f.vertices[k - 1];
  // The local copy moves at once; the server's answer replaces it.
  f.vertices[k - 1] = [p[0] + du, p[1] + dv];
  drawCloseup();
  edit(f.stroke, {action: 'move', vertex: k, u_mm: p[0] + du, v_mm: p[1] + dv});
}

function verdict(action) {
  if (state.current === null) return;
  const note = $('note').value.trim();
  const body = {action};
  if (note && (action === 'flag' || action === 'reject' || action === 'accept')) body.note = note;
  edit(state.current, body).then((ok) => { if (ok) $('note').value = ''; });
}

function setUpKeys() {
  document.addEventListener('keydown', (e) => {
    const typing = e.target && e.target.id === 'note';
    const ctrl = e.ctrlKey || e.metaKey;
    const key = e.key;
    if (ctrl && (key === 'z' || key === 'Z')) { e.preventDefault(); if (e.shiftKey) redo(); else undo(); return; }
    if (ctrl && (key === 'y' || key === 'Y')) { e.preventDefault(); redo(); return; }
    if (ctrl && (key === 'f' || key === 'F')) { e.preventDefault(); fitCloseup(); centreSheetOn(state.current); return; }
    if (typing) {
      if (key === 'Enter') { e.preventDefault(); verdict('flag'); e.target.blur(); }
      if (key === 'Escape') e.target.blur();
      return;
    }
    if (ctrl || e.altKey) return;
    const fine = e.shiftKey ? 0.5 : 0.05;
    switch (key) {
      case 'd': case 'D': step(1); break;
      case 'a': case 'A': step(-1); break;
      case 'Enter': verdict('accept'); break;
      case 'r': case 'R': verdict('reject'); break;
      case 'f': case 'F': verdict('flag'); break;
      case 'c': case 'C': verdict('clear'); break;
      case '+': case '=': zoomAt(state.closeView, $('closeup').width / 2, $('closeup').height / 2, 1.25); drawCloseup(); break;
      case '-': case '_': zoomAt(state.closeView, $('closeup').width / 2, $('closeup').height / 2, 0.8); drawCloseup(); break;
      case 'ArrowLeft': nudge(-fine, 0); break;
      case 'ArrowRight': nudge(fine, 0); break;
      case 'ArrowUp': nudge(0, fine); break;
      case 'ArrowDown': nudge(0, -fine); break;
      default:
        if (key >= '1' && key <= '8') { state.selectedVertex = Number(key); renderDetail(); break; }
        return;
    }
    e.preventDefault();
  });
  $('accept').addEventListener('click', () => verdict('accept'));
  $('reject').addEventListener('click', () => verdict('reject'));
  $('flag').addEventListener('click', () => verdict('flag'));
  $('clear').addEventListener('click', () => verdict('clear'));
  $('undo').addEventListener('click', () => undo());
  $('redo').addEventListener('click', () => redo());
  $('fit').addEventListener('click', () => fitCloseup());
}

async function main() {
  const started = performance.now();
  setUpCloseup();
  setUpKeys();
  // The token has done its work (the server set the cookie of the page's
  // path, where the printed address redirects): keep it out of the address
  // bar and of bookmarks when the page was opened with it directly.
  if (location.search.includes('token=')) history.replaceState(null, '', location.pathname + location.hash);
  if (!(await loadSession(false))) return;
  const fromHash = Number((location.hash.match(/stroke=(\d+)/) || [])[1]);
  const remembered = loadStacks();
  const first = Number.isFinite(fromHash) && state.byStroke.has(fromHash) ? fromHash
      : (remembered !== null && state.byStroke.has(remembered) ? remembered : state.order[0]);
  await select(first);
  state.timing.loadMs = performance.now() - started;
  document.body.dataset.ready = 'true';
  window.addEventListener('resize', () => { fitCloseup(); drawSheet(); });
  // Back to a tab: what another tab saved meanwhile.
  document.addEventListener('visibilitychange', async () => {
    if (document.visibilityState !== 'visible') return;
    await loadSession(true);
    if (state.current !== null) await loadFootprint(state.current);
  });
}

main();
