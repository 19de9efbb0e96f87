// Loads a fit-error report (brushlab report fit) in a real Chromium driven
// by playwright-core, and checks what a reader sees: no console error, no
// page error, no request beyond the page itself (no network, no script),
// every figure laid out with a size, the expected number of cells and
// points, and the figures printed in the text equal to summary.json.
//
//   node check_fit_report_browser.mjs REPORT_DIR CHROMIUM
//
// Exits 1 with one line per problem; writes REPORT_DIR/screenshot.png.

import { readFileSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const [dir, executable] = process.argv.slice(2);
if (!dir || !executable) {
  console.error('usage: node check_fit_report_browser.mjs REPORT_DIR CHROMIUM');
  process.exit(2);
}
const summary = JSON.parse(readFileSync(join(dir, 'summary.json'), 'utf8'));
const pageUrl = pathToFileURL(resolve(dir, 'index.html')).href;
const problems = [];

const browser = await chromium.launch({
  executablePath: executable,
  args: process.getuid && process.getuid() === 0 ? ['--no-sandbox'] : [],
});
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  page.on('console', (m) => {
    if (m.type() === 'error' || m.type() === 'warning') problems.push(`console ${m.type()}: ${m.text()}`);
  });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url()}`));
  page.on('request', (r) => {
    if (r.url() !== pageUrl) problems.push(`the page requested ${r.url()}`);
  });
  const response = await page.goto(pageUrl, { waitUntil: 'load' });
  if (!response || !response.ok()) problems.push('the page did not load');

  const scripts = await page.locator('script').count();
  if (scripts !== 0) problems.push(`${scripts} script element(s)`);

  // Every figure is laid out with a visible size.
  const sizes = await page.$$eval('svg', (all) =>
    all.map((s) => {
      const r = s.getBoundingClientRect();
      return [r.width, r.height, s.querySelector('title')?.textContent ?? ''];
    }));
  if (sizes.length < 19) problems.push(`only ${sizes.length} figures`);
  for (const [w, h, title] of sizes) {
    if (!(w > 50 && h > 50)) problems.push(`figure '${title}' rendered ${w} x ${h}`);
  }

  const nd = summary.data.pressures_mm.length;
  const nt = summary.data.inclinations_deg.length;
  const maps = await page.locator('#error-maps svg').count();
  if (maps !== 8) problems.push(`${maps} error heat maps, expected 8`);
  const cells = await page.locator('#error-maps rect.cell').count();
  if (cells !== 8 * nd * nt) problems.push(`${cells} heat-map cells, expected 8 x ${nd} x ${nt}`);
  // Cells are drawn where they should be: inside their figure, with a size.
  const badCells = await page.$$eval('#error-maps rect.cell', (all) =>
    all.filter((c) => {
      const r = c.getBoundingClientRect();
      const f = c.ownerSVGElement.getBoundingClientRect();
      return !(r.width > 0.5 && r.height > 0.5 && r.left >= f.left - 1 && r.right <= f.right + 1);
    }).length);
  if (badCells) problems.push(`${badCells} heat-map cells not laid out inside their figure`);
  const centre = await page.locator('#centre-maps svg').count();
  if (centre !== 8) problems.push(`${centre} centre-distance maps, expected 8`);
  const contours = await page.locator('#centre-maps line.contour').count();
  if (contours === 0) problems.push('no contour lines on the centre-distance maps');
  for (const family of ['#family-pressure', '#family-inclination']) {
    const predicted = await page.locator(`${family} polygon.predicted`).count();
    const measured = await page.locator(`${family} polygon.measured`).count();
    if (predicted < 2) problems.push(`${family}: ${predicted} predicted footprints`);
    if (measured < predicted) problems.push(`${family}: ${measured} measured for ${predicted} predicted`);
  }

  const orders = summary.cross_validation.orders.filter((o) => o.rms_mm !== null && Number.isFinite(o.rms_mm));
  if (orders.length) {
    const points = await page.locator('#cv-curve circle.point').count();
    if (points !== orders.length) problems.push(`CV curve: ${points} points for ${orders.length} orders`);
    const highlighted = await page.locator('#cv-curve circle.highlight').count();
    if (highlighted !== 1) problems.push(`CV curve: ${highlighted} fitted orders circled`);
  }

  // The figures in the text are those of summary.json.
  const text = async (id) => (await page.locator(`#${id}`).textContent())?.trim();
  const want4 = (v) => (Math.abs(v) < 5e-5 ? 0 : v).toFixed(4);
  if ((await text('total-rms')) !== want4(summary.errors.total_rms_mm)) {
    problems.push(`total RMS shows ${await text('total-rms')}, summary ${summary.errors.total_rms_mm}`);
  }
  if ((await text('footprints')) !== String(summary.data.footprints)) problems.push('footprint count');
  if ((await text('sessions')) !== String(summary.data.sessions)) problems.push('session count');
  for (const c of summary.errors.coordinates) {
    for (const fig of ['rms', 'max', 'p95']) {
      const shown = await text(`${fig}-${c.name}`);
      if (shown !== want4(c[`${fig}_mm`])) problems.push(`${fig} ${c.name} shows ${shown}, summary ${c[`${fig}_mm`]}`);
    }
  }
  for (const v of summary.errors.vertices) {
    const shown = await text(`rms-vertex${v.vertex}`);
    if (shown !== want4(v.rms_mm)) problems.push(`vertex ${v.vertex} RMS shows ${shown}`);
  }
  const rows = await page.locator('#session-table tr.session').count();
  if (rows !== summary.sessions.length) problems.push(`${rows} session rows for ${summary.sessions.length}`);
  const outliers = await page.locator('#outlier-table tr.outlier').count();
  if (outliers !== summary.outliers.length) problems.push(`${outliers} outlier rows for ${summary.outliers.length}`);
  // Outlier links lead to a footprint figure on the page.
  for (const href of await page.$$eval('#outlier-table a', (a) => a.map((x) => x.getAttribute('href')))) {
    if ((await page.locator(`${href} svg polygon.predicted`).count()) !== 1) problems.push(`link ${href} leads nowhere`);
  }

  await page.screenshot({ path: join(dir, 'screenshot.png'), fullPage: true });
} finally {
  await browser.close();
}

if (problems.length) {
  for (const p of problems) console.log(`check_fit_report_browser: ${p}`);
  process.exit(1);
}
console.log(`check_fit_report_browser: ok (${summary.data.footprints} footprints)`);
