// The review page in a real browser: Playwright (npm playwright-core, pinned
// by the lockfile) driving Debian's chromium, headless, against
// `brushlab review` on a free loopback port, over a small session drawn by
// the virtual brush and calibrated (tests/make_calibrated_session).
//
// It works the page as an operator does (keys, mouse drags, reloads, two
// tabs) and checks the session file itself with h5py after every step that
// must have written it (once the server has folded its journal in). The
// page's load time and the time to save a drag are printed as benchmark
// figures, not checked.
//
// node tests/browser/review.test.mjs --brushlab EXE --make-session EXE
//   --chromium PATH --python PATH --dir FOLDER [--session FILE]
//
// --session works on a copy of FILE instead of a new small session, e.g.
// the demo's (demo-output/demo-session.h5) for the figures at full size.

import assert from 'node:assert/strict';
import {spawn, spawnSync, execFileSync} from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';

// Without the npm package (npm ci not run) the test reports itself skipped
// (ctest's SKIP_RETURN_CODE), not passed or failed.
let chromium;
try {
  ({chromium} = await import('playwright-core'));
} catch (e) {
  console.log('skipped: the npm package playwright-core is not installed (run npm ci): ' + e.message);
  process.exit(77);
}

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
for (const name of ['brushlab', 'chromium', 'python', 'dir']) {
  if (!args[name] || !(args['make-session'] || args.session)) {
    console.error('usage: review.test.mjs --brushlab EXE --make-session EXE --chromium PATH --python PATH --dir DIR [--session FILE]');
    process.exit(2);
  }
}

const dir = args.dir;
fs.rmSync(dir, {recursive: true, force: true});
fs.mkdirSync(dir, {recursive: true});
const session = path.join(dir, 'session.h5');

function step(text) { console.log('- ' + text); }

// What the file says, read with h5py (no brushlab code).
function readSession() {
  const script = `
import json, sys, h5py, numpy as np
f = h5py.File(sys.argv[1], 'r')
def clean(a):
    return [[None if not np.isfinite(x) else float(x) for x in row] for row in a]
out = {
  'auto': [clean(v) for v in f['/footprints/auto/vertices'][()]],
  'quality': [None if not np.isfinite(q) else float(q) for q in f['/footprints/auto/quality'][()]],
  'flags': [int(x) for x in f['/footprints/auto/flags'][()]],
  'reasons': (list(f['/footprints/auto/flag_reasons'].asstr()[()]) if '/footprints/auto/flag_reasons' in f
              else [''] * len(f['/footprints/auto/flags'])),
  'final': [clean(v) for v in f['/footprints/final/vertices'][()]],
  'source': [s.decode() if isinstance(s, bytes) else s for s in f['/footprints/final/source'][()]],
  # What each row of the plan is for (plans made before roles: every row a grid stroke).
  'roles': ([r.decode() if isinstance(r, bytes) else r for r in f['/plan/strokes']['role']]
            if 'role' in f['/plan/strokes'].dtype.names else ['grid'] * len(f['/plan/strokes'])),
  'log': [],
}
if '/footprints/corrections' in f:
    for row in f['/footprints/corrections'][()]:
        r = {}
        for name in row.dtype.names:
            v = row[name]
            if isinstance(v, bytes): v = v.decode()
            elif isinstance(v, (np.floating, float)): v = None if not np.isfinite(v) else float(v)
            else: v = int(v)
            r[name] = v
        out['log'].append(r)
print(json.dumps(out))
`;
  return JSON.parse(execFileSync(args.python, ['-c', script, session], {encoding: 'utf8'}));
}

// The server answers an edit once it is saved in the session's journal and
// folds the journal into the file when edits pause: wait until the file
// holds `rows` log entries.
async function folded(rows) {
  for (let i = 0; ; ++i) {
    const file = readSession();
    if (file.log.length >= rows || i === 300) return file;
    await new Promise((resolve) => setTimeout(resolve, 100));
  }
}

function startServer(file = session) {
  const child = spawn(args.brushlab, ['review', file, '--port', '0', '--operator', 'browser-test'],
      {stdio: ['ignore', 'pipe', 'pipe']});
  let output = '';
  const url = new Promise((resolve, reject) => {
    child.stdout.on('data', (d) => {
      output += d;
      const m = output.match(/http:\/\/127\.0\.0\.1:\d+\/\?token=[0-9a-f]+/);
      if (m) resolve(m[0]);
    });
    child.stderr.on('data', (d) => { output += d; });
    child.on('exit', (code) => reject(new Error('brushlab review exited (' + code + '): ' + output)));
  });
  return {child, url, output: () => output};
}

function stopped(child) {
  return new Promise((resolve) => {
    if (child.exitCode !== null || child.signalCode !== null) resolve(child.exitCode);
    else child.on('exit', (code) => resolve(code));
  });
}

async function ready(page) {
  await page.waitForFunction(() => document.body.dataset.ready === 'true');
}

async function current(page) {
  return page.evaluate(() => {
    const s = window.brushlabReview;
    return {stroke: s.current, revision: s.detail.revision, status: s.detail.status,
      vertices: s.detail.vertices, state: s.detail.state, counts: s.session ? null : null};
  });
}

async function waitRevision(page, revision) {
  await page.waitForFunction((r) => window.brushlabReview.detail && window.brushlabReview.detail.revision === r, revision);
}

// Page coordinates of vertex k (1..8) of the shown footprint.
async function vertexOnPage(page, k) {
  return page.evaluate((k) => {
    const canvas = document.getElementById('closeup');
    const [x, y] = uvToCanvas(window.brushlabReview.detail.vertices[k - 1]);
    const r = canvas.getBoundingClientRect();
    return {x: r.left + x * r.width / canvas.width, y: r.top + y * r.height / canvas.height,
      pxPerMm: window.brushlabReview.closeView.zoom * window.brushlabReview.detail.crop.px_per_mm * r.width / canvas.width};
  }, k);
}

const near = (a, b, tol) => Math.abs(a - b) <= tol;

if (args.session) {
  step('working on a copy of ' + path.basename(args.session));
  fs.copyFileSync(args.session, session);
} else {
  step('making a calibrated session with the virtual brush');
  execFileSync(args['make-session'], [session], {stdio: 'inherit'});
}
const truth = readSession();
assert.equal(truth.log.length, 0);

let server = startServer();
let url = await server.url;
step('server at ' + url.replace(/token=.*/, 'token=…'));

{
  // While it runs: a second server on the session, or on its port, is one
  // clear line and exit code 1; so is `brushlab correct` (the lock).
  const port = new URL(url).port;
  for (const argv of [['review', session, '--port', '0'], ['review', path.join(dir, 'other.h5'), '--port', port],
    ['correct', session, '--apply', path.join(dir, 'none.csv')]]) {
    if (argv[0] === 'review' && argv[1].endsWith('other.h5')) fs.copyFileSync(session, argv[1]);
    if (argv[0] === 'correct') fs.writeFileSync(argv[3], 'stroke,vertex,u_mm,v_mm,note\n');
    const r = spawnSync(args.brushlab, argv, {encoding: 'utf8', timeout: 60000});
    assert.equal(r.status, 1, argv.join(' ') + ': ' + r.stdout + r.stderr);
    assert.equal(r.stderr.trim().split('\n').length, 1, r.stderr);
    assert.match(r.stderr, argv[1].endsWith('other.h5') ? /in use/ : /lock|pid|writ/i);
  }
}

const browser = await chromium.launch({executablePath: args.chromium, headless: true, args: ['--no-sandbox']});
let failed = null;
try {
  const context = await browser.newContext({viewport: {width: 1500, height: 950}});
  const page = await context.newPage();
  page.on('pageerror', (e) => { failed = failed || e; console.error('page error: ' + e.message); });

  // Without the token: refused.
  const bare = await page.goto(url.replace(/\?token=.*/, ''));
  assert.equal(bare.status(), 403);

  step('opening the page with the token');
  await page.goto(url);
  await ready(page);
  const timing = await page.evaluate(() => ({
    load: performance.getEntriesByType('navigation')[0].duration, ready: performance.now()}));
  console.log(`benchmark: page ready ${timing.ready.toFixed(0)} ms after navigation start`);

  // The list, worst first, against the file: missing footprints, then more
  // flags, then lower quality.
  // The review lists the grid's footprints, not the plan's registration marks.
  const footprints = [...Array(truth.auto.length).keys()].filter((s) => truth.roles[s] === 'grid');
  const n = footprints.length;
  const badness = (s) => [truth.auto[s][0][0] === null ? 0 : 1,
    -truth.flags[s].toString(2).split('').filter((c) => c === '1').length,
    truth.quality[s] === null ? -1 : truth.quality[s]];
  const expectedOrder = footprints.slice().sort((a, b) => {
    const x = badness(a), y = badness(b);
    for (let i = 0; i < 3; ++i) if (x[i] !== y[i]) return x[i] - y[i];
    return a - b;
  });
  const rows = await page.$$eval('#list tbody tr', (trs) => trs.map((tr) => Number(tr.dataset.stroke)));
  assert.deepEqual(rows, expectedOrder);
  assert.equal((await current(page)).stroke, expectedOrder[0]);

  step('the reasons for the flags, beside them, as text');
  for (const s of expectedOrder) {
    const title = await page.getAttribute(`#list tbody tr[data-stroke="${s}"] td.flags`, 'title');
    assert.equal(title, truth.reasons[s] || null, `list row ${s}`);
  }
  {
    const s = expectedOrder[0];
    const shown = await page.$$eval('#detail-reasons .reasons div', (divs) => divs.map((d) => d.textContent));
    assert.deepEqual(shown, truth.reasons[s] ? truth.reasons[s].split('; ') : [], `details of ${s}`);
    if (!truth.reasons[s]) assert.equal(await page.textContent('#detail-reasons'), '—');
  }
  assert.equal(await page.textContent('#count-to_review b'), String(n));
  assert.match(await page.textContent('#keys'), /Ctrl\+Z/);

  step('D goes to the next footprint, until one with vertices');
  // At least once, then on past any missing footprint.
  let i = 0;
  do {
    await page.keyboard.press('d');
    ++i;
    await page.waitForFunction((s) => window.brushlabReview.detail && window.brushlabReview.detail.stroke === s, expectedOrder[i]);
  } while (truth.auto[expectedOrder[i]][0][0] === null);
  const stroke = expectedOrder[i];
  const before = truth.auto[stroke];

  step(`dragging vertex 1 of footprint ${stroke} with the mouse`);
  const v1 = await vertexOnPage(page, 1);
  const du = 0.15, dv = 0.4;  // mm; +v is up on the screen
  await page.mouse.move(v1.x, v1.y);
  await page.mouse.down();
  await page.mouse.move(v1.x + du * v1.pxPerMm / 2, v1.y - dv * v1.pxPerMm / 2, {steps: 4});
  await page.mouse.move(v1.x + du * v1.pxPerMm, v1.y - dv * v1.pxPerMm, {steps: 4});
  await page.mouse.up();
  await waitRevision(page, 1);
  const [saveMs, serverMs] = await page.evaluate(() =>
    [window.brushlabReview.timing.saves.at(-1), window.brushlabReview.timing.serverSaves.at(-1)]);
  console.log(`benchmark: vertex drag answered and saved in ${saveMs.toFixed(1)} ms ` +
      `(the server's part: checked and saved in the journal in ${serverMs.toFixed(1)} ms)`);
  let file = await folded(1);
  assert.equal(file.log.length, 1);
  const move = file.log[0];
  assert.equal(move.stroke, stroke);
  assert.equal(move.vertex, 1);
  assert.equal(move.operator, 'browser-test');
  const tol = 2 / v1.pxPerMm;  // two screen pixels
  assert.ok(near(move.new_u_mm, before[0][0] + du, tol), `u ${move.new_u_mm} vs ${before[0][0] + du}`);
  assert.ok(near(move.new_v_mm, before[0][1] + dv, tol), `v ${move.new_v_mm} vs ${before[0][1] + dv}`);
  assert.equal(file.source[stroke], 'corrected');
  assert.deepEqual(file.final[stroke][0], [move.new_u_mm, move.new_v_mm]);
  assert.deepEqual(file.final[stroke][4], before[4]);
  for (const k of [1, 2, 3, 5, 6, 7]) {
    // The tip moved 0.4 mm along v: the cross lines at 1/4, 1/2, 3/4 move
    // by 0.3, 0.2, 0.1 mm.
    assert.ok(Math.abs(file.final[stroke][k][1] - before[k][1]) > 0.05, `vertex ${k + 1} did not move`);
  }
  assert.deepEqual(file.auto, truth.auto, 'the automatic footprints changed');
  assert.deepEqual((await current(page)).vertices, file.final[stroke], 'the page shows what the file holds');
  const dragged = file.final[stroke];

  step('Ctrl+Z undoes the drag, Ctrl+Y redoes it');
  await page.keyboard.press('Control+z');
  await waitRevision(page, 2);
  file = await folded(2);
  assert.equal(file.source[stroke], 'auto');
  assert.deepEqual(file.final[stroke], before);
  assert.equal((await current(page)).status, 'to_review');
  await page.keyboard.press('Control+y');
  await waitRevision(page, 3);
  file = await folded(3);
  assert.equal(file.source[stroke], 'corrected');
  assert.deepEqual(file.final[stroke], dragged);

  step('R rejects the next footprint');
  await page.keyboard.press('d');
  const other = expectedOrder[i + 1];
  await page.waitForFunction((s) => window.brushlabReview.detail && window.brushlabReview.detail.stroke === s, other);
  await page.fill('#note', 'ink blot');
  await page.focus('#closeup');
  await page.keyboard.press('r');
  await page.waitForFunction(() => window.brushlabReview.detail.status === 'rejected');
  file = await folded(4);
  assert.equal(file.source[other], 'rejected');
  assert.ok(file.final[other].every((p) => p[0] === null && p[1] === null));
  assert.equal(file.log.at(-1).note, 'ink blot');
  assert.equal(await page.textContent('#count-rejected b'), '1');
  assert.equal(await page.textContent('#count-corrected b'), '1');

  step('reloading the page shows the same state');
  await page.reload();
  await ready(page);
  console.log(`benchmark: page ready ${(await page.evaluate(() => performance.now())).toFixed(0)} ms after a reload`);
  assert.equal((await current(page)).stroke, other);
  assert.equal((await current(page)).status, 'rejected');
  assert.equal(await page.textContent('#count-rejected b'), '1');
  assert.equal(await page.textContent('#count-corrected b'), '1');
  assert.match(await page.textContent(`#list tr[data-stroke="${stroke}"]`), /corrected/);

  step('kill -9 of the server, a new one: the same state');
  server.child.kill('SIGKILL');
  await stopped(server.child);
  server = startServer();
  url = await server.url;
  await page.goto(url + '#stroke=' + stroke);
  await ready(page);
  let shown = await current(page);
  assert.equal(shown.stroke, stroke);
  assert.equal(shown.revision, 3);
  assert.deepEqual(shown.vertices, dragged);
  assert.equal(await page.textContent('#count-rejected b'), '1');
  await page.waitForFunction(() => {
    const s = window.brushlabReview, i = s.sheets.get(s.detail.sheet);
    return i && i.complete;
  });
  await page.screenshot({path: path.join(dir, 'review.png')});

  step('two tabs on the same footprint: the stale save is refused and the page says so');
  const second = await context.newPage();
  second.on('pageerror', (e) => { failed = failed || e; });
  // The page's own address (the cookie belongs to its path), not the token's.
  await second.goto(page.url().replace(/#.*$/, '') + '#stroke=' + stroke);
  await ready(second);
  assert.equal((await current(second)).stroke, stroke);
  await second.keyboard.press('Enter');  // accept, in the second tab
  await waitRevision(second, 4);
  // The first tab has not seen the accept: it still shows revision 3.
  assert.equal((await current(page)).revision, 3);
  await page.keyboard.press('f');  // flag, in the first tab, on revision 3
  await page.waitForSelector('#banner:not([hidden])');
  assert.match(await page.textContent('#banner'), /changed elsewhere/);
  await waitRevision(page, 4);
  assert.equal((await current(page)).state.verdict, 'accepted');
  file = await folded(5);
  assert.equal(file.log.length, 5);
  assert.equal(file.log.at(-1).vertex, -1);  // the accept; the stale flag is not there
  await page.screenshot({path: path.join(dir, 'review-conflict.png')});

  step('Ctrl-C stops the server; the log holds every step');
  server.child.kill('SIGINT');
  assert.equal(await stopped(server.child), 0);
  assert.match(server.output(), /stopped/);
  file = readSession();
  assert.deepEqual(file.log.map((r) => [r.stroke, r.vertex, r.new_u_mm === null]),
      [[stroke, 1, false], [stroke, 1, true], [stroke, 1, false], [other, 0, true], [stroke, -1, true]]);
  execFileSync(args.brushlab, ['dataset', 'validate', session], {stdio: 'inherit'});

  step('a session without calibration: the page says what to run first');
  const bareSession = path.join(dir, 'bare.h5');
  execFileSync(args.brushlab, ['session', 'new', bareSession, '--inclinations-deg', '10', '--pressures-mm', '4'], {stdio: 'ignore'});
  server = startServer(bareSession);
  await page.goto(await server.url);
  await page.waitForSelector('#not-calibrated:not([hidden])');
  assert.match(await page.textContent('#not-calibrated'), /brushlab calibrate bare\.h5/);
  assert.equal(await page.isVisible('#workspace'), false);
  server.child.kill('SIGINT');
  assert.equal(await stopped(server.child), 0);
  await context.close();
} catch (e) {
  failed = e;
} finally {
  await browser.close();
  if (server.child.exitCode === null && server.child.signalCode === null) server.child.kill('SIGKILL');
}
if (failed) {
  console.error('FAILED: ' + (failed.stack || failed));
  process.exit(1);
}
console.log('review browser test passed; screenshots in ' + dir);
