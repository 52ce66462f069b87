// End-to-end check of the dashboard in headless Chromium (Debian's /usr/bin/chromium through
// playwright-core; no browser download). The oracles are the export's own files on disk: summary.json
// (every number shown), map.ply's header (points), robots.csv (one plot line per robot), relay/.
//
// node e2e.mjs --url http://127.0.0.1:PORT/?export=/export/ --export-dir DIR --screenshot OUT.png
//              [--modules NODE_MODULES] [--chromium /usr/bin/chromium] [--timeout-s 90]
// DIR holds mothership/ (and relay/ when the relay ran). Exit 0: all checks passed; 1: a check failed
// (each printed); 77: cannot run here (no chromium or no playwright-core), with the reason.
import { createRequire } from 'node:module';
import { existsSync, readFileSync, renameSync, writeFileSync, mkdirSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));

function option(name, fallback) {
  const i = process.argv.indexOf(name);
  return i < 0 ? fallback : process.argv[i + 1];
}

const url = option('--url');
const exportDir = option('--export-dir');
const screenshot = option('--screenshot');
const modules = option('--modules', path.join(here, '..', 'node_modules'));
const chromiumPath = option('--chromium', '/usr/bin/chromium');
const timeoutS = Number(option('--timeout-s', '90'));
if (!url || !exportDir || !screenshot) {
  console.error('usage: e2e.mjs --url URL --export-dir DIR --screenshot OUT.png [--modules DIR] [--chromium PATH]');
  process.exit(2);
}
if (!existsSync(chromiumPath)) {
  console.log(`SKIP: no Chromium at ${chromiumPath} (deploy/install-deps.sh installs Debian's chromium)`);
  process.exit(77);
}
let chromium;
try {
  ({ chromium } = createRequire(path.join(modules, 'noop.js'))('playwright-core'));
} catch (error) {
  console.log(`SKIP: playwright-core not found under ${modules} (build speleo_dashboard first): ${error.message}`);
  process.exit(77);
}

const started = Date.now();
const elapsed = () => `${((Date.now() - started) / 1000).toFixed(1)} s`;
const failures = [];
let passed = 0;
function check(ok, what) {
  if (ok) {
    passed += 1;
  } else {
    failures.push(what);
    console.log(`FAIL: ${what}`);
  }
}

const mothershipDir = path.join(exportDir, 'mothership');
const summary = JSON.parse(readFileSync(path.join(mothershipDir, 'summary.json'), 'utf8'));
const plyHead = readFileSync(path.join(mothershipDir, 'map.ply')).subarray(0, 4096).toString('latin1');
const plyCount = Number((/element vertex (\d+)/.exec(plyHead) || [])[1]);
const robotsCsv = readFileSync(path.join(mothershipDir, 'robots.csv'), 'utf8').trim().split('\n');
const csvRobotColumn = robotsCsv[0].split(',').indexOf('robot_id');
const csvRobots = [...new Set(robotsCsv.slice(1).map((line) => Number(line.split(',')[csvRobotColumn])))];
const relayFile = path.join(exportDir, 'relay', 'summary.json');
const relay = existsSync(relayFile) ? JSON.parse(readFileSync(relayFile, 'utf8')) : null;
console.log(`export: ${summary.robots.length} robots, ${summary.keyframes} keyframes, ${summary.components} components, ` +
  `${plyCount} points, relay ${relay ? 'present' : 'absent'}`);

const deadline = setTimeout(() => {
  console.log(`FAIL: the browser test ran past ${timeoutS} s`);
  process.exit(1);
}, timeoutS * 1000);

const browser = await chromium.launch({
  executablePath: chromiumPath,
  headless: true,
  // WebGL without a GPU: ANGLE on SwiftShader (software), which Chromium only allows when asked.
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
console.log(`chromium started (${elapsed()})`);
const consoleErrors = [];
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1050 } });
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(`page error: ${e.message}`));
  page.on('response', (r) => { if (r.status() >= 400) consoleErrors.push(`HTTP ${r.status()} for ${r.url()}`); });
  await page.goto(url, { waitUntil: 'load' });

  // Loaded: the page has applied this export (its stamp) and drawn the points.
  await page.waitForFunction(
    ([stamp, count]) => document.body.dataset.exportStamp === stamp &&
      Number(document.getElementById('map-points').dataset.value) === count,
    [String(summary.stamp_ns), plyCount], { timeout: 30000, polling: 100 });
  passed += 1;
  console.log(`page loaded the export (${elapsed()})`);

  // Every robot of summary.json has a legend entry (and a row), with the numbers of summary.json.
  const shown = await page.evaluate(() => {
    const value = (node) => (node ? { value: node.dataset.value, text: node.textContent.replace(/,/g, '') } : null);
    const robots = {};
    for (const row of document.querySelectorAll('#robot-summary tbody tr')) {
      const fields = {};
      for (const td of row.querySelectorAll('[data-field]')) fields[td.dataset.field] = value(td);
      robots[row.dataset.robotId] = fields;
    }
    const legend = [...document.querySelectorAll('#legend li')].map((li) => ({
      id: li.dataset.robotId, text: li.textContent, colour: getComputedStyle(li.querySelector('.swatch')).backgroundColor,
      visible: li.getBoundingClientRect().width > 0,
    }));
    const global = {};
    for (const dd of document.querySelectorAll('#global-summary [data-field]')) global[dd.dataset.field] = value(dd);
    const relayPanel = document.getElementById('relay-panel');
    const relay = {};
    for (const dd of relayPanel.querySelectorAll('[data-field]')) relay[dd.dataset.field] = dd.dataset.value;
    const plotLines = (id) => [...document.querySelectorAll(`#${id} polyline[data-series]`)].map((p) => p.dataset.series);
    return { robots, legend, global, relay, relayVisible: !relayPanel.hidden, plots: {
      bytes: plotLines('plot-bytes'), rate: plotLines('plot-rate'), keyframes: plotLines('plot-keyframes'),
      queue: plotLines('plot-relay-queue'), delivered: plotLines('plot-relay-delivered') } };
  });
  for (const robot of summary.robots) {
    const id = String(robot.robot_id);
    const entry = shown.legend.find((l) => l.id === id);
    check(entry && entry.visible && entry.text.includes(`robot ${id}`), `legend entry for robot ${id}`);
    for (const field of ['keyframes_received', 'keyframes_fused', 'keyframes_rejected', 'bytes_received']) {
      const cell = shown.robots[id]?.[field];
      check(cell && cell.value === String(robot[field]) && cell.text === String(robot[field]),
        `robot ${id} ${field}: shown ${JSON.stringify(cell)}, summary.json ${robot[field]}`);
    }
  }
  check(shown.legend.length >= summary.robots.length, `legend has ${shown.legend.length} entries for ${summary.robots.length} robots`);
  check(new Set(shown.legend.map((l) => l.colour)).size === shown.legend.length, 'each robot has its own colour');
  for (const field of ['components', 'keyframes']) {
    const g = shown.global[field];
    check(g && g.value === String(summary[field]) && g.text === String(summary[field]),
      `${field}: shown ${JSON.stringify(g)}, summary.json ${summary[field]}`);
  }
  for (const id of csvRobots) {
    for (const plot of ['bytes', 'rate', 'keyframes']) {
      check(shown.plots[plot].includes(`robot-${id}`), `robot ${id} has a line in the ${plot} plot`);
    }
  }
  check(shown.relayVisible === Boolean(relay), `relay panel ${shown.relayVisible ? 'shown' : 'hidden'}, relay/ ${relay ? 'present' : 'absent'}`);
  if (relay) {
    for (const field of ['bytes_offered', 'bytes_delivered', 'bytes_dropped', 'deadline_misses']) {
      check(shown.relay[field] === String(relay[field]), `relay ${field}: shown ${shown.relay[field]}, summary ${relay[field]}`);
    }
    check(shown.plots.queue.length > 0 && shown.plots.delivered.length > 0, 'relay plots have hop lines');
  }

  // The canvas is not blank: pixels vary, and each robot's colour is on it (the map is coloured by robot).
  const pixels = await page.evaluate((colours) => {
    const canvas = document.querySelector('#map-view canvas');
    const copy = document.createElement('canvas');
    copy.width = canvas.width;
    copy.height = canvas.height;
    const ctx = copy.getContext('2d');
    ctx.drawImage(canvas, 0, 0);
    const data = ctx.getImageData(0, 0, copy.width, copy.height).data;
    const rgb = colours.map((c) => c.match(/\d+/g).slice(0, 3).map(Number));
    const perColour = rgb.map(() => 0);
    const distinct = new Set();
    let differing = 0;
    const [r0, g0, b0] = [data[0], data[1], data[2]];
    for (let i = 0; i < data.length; i += 4) {
      const [r, g, b] = [data[i], data[i + 1], data[i + 2]];
      distinct.add((r >> 3) << 10 | (g >> 3) << 5 | (b >> 3));
      if (Math.abs(r - r0) + Math.abs(g - g0) + Math.abs(b - b0) > 30) differing += 1;
      rgb.forEach(([cr, cg, cb], k) => {
        if (Math.abs(r - cr) + Math.abs(g - cg) + Math.abs(b - cb) < 40) perColour[k] += 1;
      });
    }
    return { width: copy.width, height: copy.height, distinct: distinct.size, differing, perColour };
  }, shown.legend.map((l) => l.colour));
  const total = pixels.width * pixels.height;
  console.log(`canvas ${pixels.width}x${pixels.height}: ${pixels.distinct} distinct colours, ` +
    `${(100 * pixels.differing / total).toFixed(1)} % off the background, per robot ${pixels.perColour.join(' ')}`);
  check(pixels.distinct >= 8 && pixels.differing > total * 0.01, 'the 3-D view is not blank');
  shown.legend.forEach((l, k) => check(pixels.perColour[k] >= 20, `robot ${l.id}'s colour is drawn (${pixels.perColour[k]} px)`));

  mkdirSync(path.dirname(screenshot), { recursive: true });
  await page.screenshot({ path: screenshot, fullPage: true });
  console.log(`screenshot: ${screenshot} (${elapsed()})`);

  // It refreshes when the export changes: a new summary.json (atomic rename, like the mothership) shows up.
  const summaryPath = path.join(mothershipDir, 'summary.json');
  const temporary = path.join(mothershipDir, '.summary.json.e2e-tmp');
  const original = readFileSync(summaryPath);
  const changed = { ...summary, components: summary.components + 7 };
  writeFileSync(temporary, JSON.stringify(changed));
  renameSync(temporary, summaryPath);
  try {
    await page.waitForFunction((n) => document.querySelector('#global-summary [data-field="components"]').dataset.value === n,
      String(changed.components), { timeout: 15000, polling: 100 });
    passed += 1;
  } catch {
    check(false, 'the page shows a changed summary.json within 15 s');
  } finally {
    writeFileSync(temporary, original);
    renameSync(temporary, summaryPath);
  }
  check(consoleErrors.length === 0, `no console errors (got: ${consoleErrors.join(' | ')})`);
} catch (error) {
  check(false, `browser session: ${error.message}`);
} finally {
  await browser.close();
  clearTimeout(deadline);
}
console.log(`${passed} passed, ${failures.length} failed`);
process.exit(failures.length ? 1 : 0);
