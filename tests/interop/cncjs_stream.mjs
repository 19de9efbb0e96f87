// A sender nobody here wrote checks the virtual controller: cncjs (npm,
// pinned by package-lock.json) opens the virtual robot's pseudo-terminal as
// a Grbl serial port and streams a session's exported program with its own
// character-counting sender. The sheet it draws must come out as the one
// brushlab's own sender (`acquire run`) draws: the same photo, pixel for
// pixel (PNG; no placement error, the same photo seed), and the same number
// of touch-downs. Everything listens on loopback; every wait is bounded.
//
//   node cncjs_stream.mjs --brushlab EXE --dir DIR

import { spawn, execFileSync } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
const brushlab = args.brushlab;
const dir = path.resolve(args.dir);
const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const cncjsDir = path.join(root, 'node_modules', 'cncjs');
if (!fs.existsSync(cncjsDir)) {
  console.error(`cncjs is not installed (${cncjsDir}): run tools/setup`);
  process.exit(1);
}
// cncjs's own client library and token signer, as its pendants use them.
const cncjsRequire = createRequire(path.join(cncjsDir, 'package.json'));
const io = cncjsRequire('socket.io-client');
const jwt = cncjsRequire('jsonwebtoken');

const children = [];
const deadline = setTimeout(() => fail('took over 240 s'), 240000);
function fail(message) {
  console.error(`FAIL: ${message}`);
  for (const child of children) child.kill('SIGKILL');
  process.exit(1);
}

let diagnose = () => '';
function within(ms, what, promise) {
  return Promise.race([promise, new Promise((_, reject) => setTimeout(() => reject(new Error(`${what}: no result within ${ms / 1000} s${diagnose()}`)), ms))]);
}

// `brushlab robot sim`, resolving its address and, later, its truth file.
function startSim(out, extra) {
  const child = spawn(brushlab, ['robot', 'sim', '--session', 's.h5', '--time-scale', '0', '--format', 'png',
    '--no-placement-error', '--width-px', '1500', '--height-px', '1000', '--out', out, ...extra], { cwd: dir, stdio: ['ignore', 'pipe', 'inherit'] });
  children.push(child);
  let text = '';
  const sim = { child };
  sim.listening = new Promise((resolve) => {
    sim.photographed = new Promise((resolvePhotos) => {
      child.stdout.on('data', (chunk) => {
        text += chunk;
        const m = text.match(/listening on (\S+)/);
        if (m) resolve(m[1]);
        if (/wrote \S*truth\.csv/.test(text)) resolvePhotos();
      });
    });
  });
  return sim;
}

function freePort() {
  return new Promise((resolve) => {
    const server = net.createServer();
    server.listen(0, '127.0.0.1', () => {
      const { port } = server.address();
      server.close(() => resolve(port));
    });
  });
}

function touchdowns(truth) {
  const lines = fs.readFileSync(truth, 'utf8').trim().split('\n');
  const column = lines[0].split(',').indexOf('touchdowns');
  return lines.slice(1).reduce((sum, line) => sum + Number(line.split(',')[column]), 0);
}

function strokeCount(truth) {
  return fs.readFileSync(truth, 'utf8').trim().split('\n').length - 1;
}

async function main() {
  fs.rmSync(dir, { recursive: true, force: true });
  fs.mkdirSync(dir, { recursive: true });
  const run = (...a) => execFileSync(brushlab, a, { cwd: dir, stdio: ['ignore', 'pipe', 'inherit'] }).toString();
  run('session', 'new', 's.h5', '--inclinations-deg', '10,40', '--pressures-mm', '3,12');
  run('acquire', 'export', 's.h5', '-o', 's.ngc');
  const gcode = fs.readFileSync(path.join(dir, 's.ngc'), 'utf8');

  // brushlab's own sender.
  const own = startSim('own', ['--listen', '127.0.0.1:0']);
  const address = await within(20000, 'robot sim', own.listening);
  run('acquire', 'run', 's.h5', '--robot', `tcp://${address}`, '--yes');
  await within(60000, 'photos of brushlab\'s run', own.photographed);
  own.child.kill('SIGINT');

  // cncjs, on the pseudo-terminal.
  const third = startSim('cncjs', ['--pty']);
  const serial = await within(20000, 'robot sim --pty', third.listening);
  const device = serial.replace(/^serial:\/\//, '');
  const port = await freePort();
  const secret = 'brushlab-cncjs-check';
  fs.writeFileSync(path.join(dir, 'cncrc.json'), JSON.stringify({ secret }));
  const server = spawn(process.execPath, [path.join(cncjsDir, 'bin', 'cncjs'), '--host', '127.0.0.1', '--port', String(port),
    '--config', path.join(dir, 'cncrc.json')], { cwd: dir, stdio: ['ignore', 'pipe', 'pipe'], env: { ...process.env, HOME: dir } });
  children.push(server);
  let serverLog = '';
  server.stdout.on('data', (c) => { serverLog += c; });
  server.stderr.on('data', (c) => { serverLog += c; });
  await within(60000, 'cncjs server', new Promise((resolve) => {
    const poll = () => {
      const socket = net.connect(port, '127.0.0.1', () => { socket.end(); resolve(); });
      socket.on('error', () => setTimeout(poll, 200));
    };
    poll();
  }));
  const token = jwt.sign({ id: '', name: 'brushlab-test' }, secret, { expiresIn: '1h' });
  const socket = io.connect(`http://127.0.0.1:${port}`, { query: `token=${token}`, transports: ['websocket'] });
  let status = { total: 0, received: 0 };
  let workflow = '';
  socket.on('sender:status', (s) => { status = s; });
  socket.on('workflow:state', (s) => { workflow = s; });
  const traffic = [];
  socket.on('serialport:read', (line) => { traffic.push(`< ${line}`); if (traffic.length > 40) traffic.shift(); });
  socket.on('serialport:write', (line) => { traffic.push(`> ${line.trim()}`); if (traffic.length > 40) traffic.shift(); });
  diagnose = () => `\nsender ${JSON.stringify(status)}, workflow ${workflow}\nlast traffic:\n${traffic.join('\n')}\ncncjs said:\n${serverLog.split('\n').filter((l) => !/^\s+at /.test(l)).slice(-20).join('\n')}`;
  await within(20000, 'socket.io connection to cncjs', new Promise((resolve, reject) => {
    socket.on('connect', resolve);
    socket.on('error', reject);
  }));
  await within(20000, `cncjs opening ${device}`, new Promise((resolve, reject) => {
    socket.emit('open', device, { controllerType: 'Grbl', baudrate: 115200 }, (err) => (err ? reject(err) : resolve()));
  }));
  // Let cncjs take in the greeting and ask its start-up questions.
  await new Promise((r) => setTimeout(r, 1500));
  await within(20000, 'gcode:load', new Promise((resolve, reject) => {
    socket.emit('command', device, 'gcode:load', 's.ngc', gcode, {}, (err) => (err ? reject(err) : resolve()));
  }));
  socket.emit('command', device, 'gcode:start');
  await within(120000, 'cncjs streaming the program', new Promise((resolve) => {
    const poll = () => {
      // Every line acknowledged (cncjs's workflow itself waits for a quiet
      // machine before it calls the job done; not needed here).
      if (status.total > 0 && status.received >= status.total) resolve();
      else setTimeout(poll, 100);
    };
    poll();
  }));
  console.log(`cncjs streamed ${status.total} lines, ${status.received} acknowledged`);
  await within(60000, 'photos of the cncjs run', third.photographed);
  socket.close();
  server.kill('SIGTERM');
  third.child.kill('SIGINT');

  const a = fs.readFileSync(path.join(dir, 'own', 'sheet-0.png'));
  const b = fs.readFileSync(path.join(dir, 'cncjs', 'sheet-0.png'));
  const ownTouchdowns = touchdowns(path.join(dir, 'own', 'truth.csv'));
  const cncjsTouchdowns = touchdowns(path.join(dir, 'cncjs', 'truth.csv'));
  let failed = 0;
  if (!a.equals(b)) {
    console.error(`FAIL: the sheet cncjs drew differs from brushlab's (${a.length} vs ${b.length} bytes)`);
    failed++;
  }
  // Two touch-downs per planned stroke (the stroke and its reference line),
  // registration marks included: one per row of truth.csv.
  const expected = 2 * strokeCount(path.join(dir, 'own', 'truth.csv'));
  if (ownTouchdowns !== cncjsTouchdowns || ownTouchdowns !== expected) {
    console.error(`FAIL: touch-downs: brushlab ${ownTouchdowns}, cncjs ${cncjsTouchdowns}, expected ${expected}`);
    failed++;
  }
  // cncjs counts the empty line after the last line end too.
  if (status.total < gcode.trimEnd().split('\n').length) {
    console.error(`FAIL: cncjs streamed ${status.total} lines of ${gcode.trimEnd().split('\n').length}`);
    failed++;
  }
  clearTimeout(deadline);
  for (const child of children) child.kill('SIGKILL');
  console.log(`${3 - failed} passed, ${failed} failed`);
  if (failed) {
    console.error(serverLog.slice(-3000));
    process.exit(1);
  }
  process.exit(0);
}

main().catch((e) => fail(e.stack || String(e)));
