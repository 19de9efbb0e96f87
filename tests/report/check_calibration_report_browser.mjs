// Loads a calibration report (brushlab report calibration) in a real
// Chromium driven by playwright-core, and checks what an operator sees: no
// console error, no page error, no request beyond the page itself (no
// network, no script), every figure laid out with a size, one grid cell per
// stroke, one residual arrow per marker corner, the counts shown equal to
// summary.json, and every flagged or missing footprint of a calibrated sheet
// shown as a thumbnail whose embedded image decodes, with its flags and
// reasons, reached from its grid cell.
//
//   node check_calibration_report_browser.mjs REPORT_DIR CHROMIUM SCREENSHOT.png
//
// Exits 1 with one line per problem; writes the full page to SCREENSHOT.png.

import { readFileSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const [dir, executable, screenshot] = process.argv.slice(2);
if (!dir || !executable || !screenshot) {
  console.error('usage: node check_calibration_report_browser.mjs REPORT_DIR CHROMIUM SCREENSHOT.png');
  process.exit(2);
}
const summary = JSON.parse(readFileSync(join(dir, 'summary.json'), 'utf8'));
const pageUrl = pathToFileURL(resolve(dir, 'index.html')).href;
const problems = [];
let thumbnails = 0;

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
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url().slice(0, 80)}`));
  page.on('request', (r) => {
    if (r.url() !== pageUrl && !r.url().startsWith('data:')) problems.push(`the page requested ${r.url()}`);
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
  if (sizes.length < 4) problems.push(`only ${sizes.length} figures`);
  for (const [w, h, title] of sizes) {
    if (!(w > 40 && h > 40)) problems.push(`figure '${title}' rendered ${w} x ${h}`);
  }

  // The grid: one cell per stroke, laid out inside its figure.
  const cells = await page.$$eval('#grid-figure rect.grid-cell', (all) =>
    all.map((c) => {
      const r = c.getBoundingClientRect();
      const f = c.ownerSVGElement.getBoundingClientRect();
      return { stroke: Number(c.dataset.stroke), inside: r.width > 2 && r.height > 2 && r.left >= f.left - 1 && r.right <= f.right + 1 };
    }));
  if (cells.length !== summary.strokes.length) problems.push(`${cells.length} grid cells for ${summary.strokes.length} strokes`);
  const outside = cells.filter((c) => !c.inside).length;
  if (outside) problems.push(`${outside} grid cells not laid out inside the figure`);

  // The marker corners: one arrow each, per sheet.
  for (const sheet of summary.sheets) {
    if (!sheet.calibrated) continue;
    const arrows = await page.locator(`#residuals-sheet${sheet.sheet} g.residual`).count();
    if (arrows !== sheet.corner_residuals.length) {
      problems.push(`sheet ${sheet.sheet}: ${arrows} residual arrows for ${sheet.corner_residuals.length} corners`);
    }
    const shown = (await page.locator(`#rms-sheet${sheet.sheet}`).textContent())?.trim();
    if (shown !== sheet.rms_px.toFixed(3)) problems.push(`sheet ${sheet.sheet}: RMS shows ${shown}, summary ${sheet.rms_px}`);
  }

  // The counts shown are summary.json's.
  for (const key of ['strokes', 'found', 'unflagged', 'flagged', 'missing']) {
    const shown = (await page.locator(`#${key}`).textContent())?.trim();
    if (shown !== String(summary.yield[key])) problems.push(`${key} shows ${shown}, summary ${summary.yield[key]}`);
  }

  // Every flagged or missing footprint of a calibrated sheet: a thumbnail
  // that decodes, its flags and reasons, and its grid cell links to it.
  const calibrated = new Set(summary.sheets.filter((s) => s.calibrated).map((s) => s.sheet));
  for (const s of summary.strokes) {
    const wanted = (s.flags.length > 0 || !s.found) && calibrated.has(s.sheet);
    if (!wanted) continue;
    if (!s.thumbnail) {
      problems.push(`stroke ${s.stroke} (${s.flags.join(', ')}) has no thumbnail`);
      continue;
    }
    const figure = page.locator(`#stroke-${s.stroke}`);
    if ((await figure.count()) !== 1) {
      problems.push(`no thumbnail of stroke ${s.stroke}`);
      continue;
    }
    await figure.scrollIntoViewIfNeeded();
    if (!(await figure.isVisible())) problems.push(`the thumbnail of stroke ${s.stroke} is not visible`);
    const decoded = await figure.locator('image.crop').evaluate(async (image) => {
      const box = image.getBoundingClientRect();
      const img = new Image();
      img.src = image.getAttribute('href');
      try {
        await img.decode();
      } catch (e) {
        return { ok: false, why: String(e) };
      }
      return { ok: img.naturalWidth > 8 && img.naturalHeight > 8 && box.width > 40 && box.height > 40, why: `${img.naturalWidth} x ${img.naturalHeight}, shown ${box.width} x ${box.height}` };
    });
    if (!decoded.ok) problems.push(`stroke ${s.stroke}: the thumbnail's image: ${decoded.why}`);
    const reasons = await figure.locator('ul.reasons li').allTextContents();
    if (JSON.stringify(reasons) !== JSON.stringify(s.reasons)) problems.push(`stroke ${s.stroke}: reasons shown ${JSON.stringify(reasons)}`);
    const chips = (await figure.locator('span.chip:not(.done)').allTextContents()).map((c) => c.replaceAll(' ', '_'));
    if (JSON.stringify(chips) !== JSON.stringify(s.flags)) problems.push(`stroke ${s.stroke}: flags shown ${JSON.stringify(chips)}`);
    const links = await page.locator(`#grid-figure a[href="#stroke-${s.stroke}"]`).count();
    if (links !== 1) problems.push(`stroke ${s.stroke}: ${links} grid cells link to its thumbnail`);
    ++thumbnails;
  }
  // A grid link leads to its thumbnail.
  const first = summary.strokes.find((s) => s.thumbnail);
  if (first) {
    await page.locator(`#grid-figure a[href="#stroke-${first.stroke}"] rect.grid-cell`).click();
    const target = await page.evaluate(() => location.hash);
    if (target !== `#stroke-${first.stroke}`) problems.push(`clicking stroke ${first.stroke}'s cell went to '${target}'`);
  }
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.screenshot({ path: screenshot, fullPage: true });
} finally {
  await browser.close();
}

if (problems.length) {
  for (const p of problems) console.log(`check_calibration_report_browser: ${p}`);
  process.exit(1);
}
console.log(`check_calibration_report_browser: ok (${summary.strokes.length} strokes, ${thumbnails} thumbnails)`);
