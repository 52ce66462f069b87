// The dashboard: opens an export folder (?export=URL, default /export/, the folder holding mothership/
// and, once the relay runs, relay/), shows it, and polls it (?poll=MS, default 2000) for changes.
// When a poll has applied everything, <body> carries data-export-stamp (summary.json's stamp_ns) and
// data-polls, which the browser test waits on.
import { parseCsv, groupBy } from './csv.js';
import { ExportSource } from './export_source.js';
import { MapView } from './map_view.js';
import { Palette } from './palette.js';
import { renderGlobal, renderLegend, renderRelayTotals, renderRobotTable, formatInteger } from './panels.js';
import { linePlot } from './plot.js';
import { parsePly } from './ply.js';

const ROBOTS_CSV = ['t_s', 'robot_id', 'keyframes', 'bytes', 'rate_bps', 'deadline_misses'];
const TRAJECTORIES_CSV = ['robot_id', 'stamp_ns', 'x', 'y', 'z'];
const HOP_CSV = ['t_s', 'queue_bytes', 'offered_bytes', 'delivered_bytes', 'capacity_bytes', 'dropped_bytes',
  'deadline_misses'];
const HOP_COLOURS = ['#ffb000', '#00b4d8', '#ef476f', '#06d6a0', '#a78bfa', '#f4a261'];

const params = new URLSearchParams(window.location.search);
const source = new ExportSource(params.get('export') || '/export/');
const pollMs = Math.max(250, Number(params.get('poll')) || 2000);
const palette = new Palette();
const view = new MapView(document.getElementById('map-view'));
const state = { summary: null, robotsCsv: [], trajectories: new Map(), cloud: null, polls: 0 };

function robotIds() {
  const ids = new Set();
  for (const r of state.summary?.robots || []) ids.add(Number(r.robot_id));
  for (const r of state.robotsCsv) ids.add(r.robot_id);
  for (const id of state.trajectories.keys()) ids.add(id);
  return [...ids].sort((a, b) => a - b);
}

function setStatus(stateName, text) {
  const status = document.getElementById('status');
  status.dataset.state = stateName;
  status.textContent = text;
}

function renderRobots() {
  const ids = robotIds();
  palette.setRobots(ids);
  const details = new Map();
  for (const r of state.summary?.robots || []) details.set(Number(r.robot_id), `${formatInteger(r.keyframes_fused)} keyframes fused`);
  renderLegend(document.getElementById('legend'), ids, palette, details);
  if (state.summary) {
    renderGlobal(document, state.summary);
    renderRobotTable(document.querySelector('#robot-summary tbody'), state.summary.robots || [], palette);
  }
  const byRobot = groupBy(state.robotsCsv, 'robot_id');
  const series = (column, scale = 1) => ids.map((id) => ({
    id: `robot-${id}`, label: `robot ${id}`, colour: palette.colour(id),
    points: (byRobot.get(id) || []).map((r) => [r.t_s, r[column] * scale]),
  }));
  linePlot(document.getElementById('plot-bytes'), series('bytes'), { yLabel: 'bytes' });
  linePlot(document.getElementById('plot-rate'), series('rate_bps', 1e-3), { yLabel: 'kbit/s' });
  linePlot(document.getElementById('plot-keyframes'), series('keyframes'), { yLabel: 'keyframes' });
  if (state.cloud) {
    const kept = view.setPoints(state.cloud, palette);
    const points = document.getElementById('map-points');
    points.dataset.value = String(kept);
    points.textContent = formatInteger(kept);
  }
  view.setTrajectories(state.trajectories, palette);
  view.renderNow();
}

const MOTHERSHIP_FILES = ['summary.json', 'robots.csv', 'trajectories.csv', 'map.ply'];

async function loadFile(folder, name) {
  if (name === 'summary.json') {
    state.summary = await source.json(`${folder}summary.json`);
  } else if (name === 'robots.csv') {
    state.robotsCsv = parseCsv(await source.text(`${folder}robots.csv`), { file: 'robots.csv', required: ROBOTS_CSV });
  } else if (name === 'trajectories.csv') {
    const rows = parseCsv(await source.text(`${folder}trajectories.csv`), { file: 'trajectories.csv', required: TRAJECTORIES_CSV });
    state.trajectories = groupBy(rows.sort((a, b) => a.stamp_ns - b.stamp_ns), 'robot_id');
  } else if (name === 'map.ply') {
    state.cloud = parsePly(await source.bytes(`${folder}map.ply`));
  }
}

/** Loads what changed in the mothership's folder; true when anything did. */
async function loadMothership(folder, listing) {
  if (listing) {
    const fresh = MOTHERSHIP_FILES.filter((n) => listing.has(n)).map((n) => [n, ExportSource.signature(listing.get(n))])
      .filter(([n, sig]) => source.changed(folder + n, sig));
    for (const [name, sig] of fresh) {
      await loadFile(folder, name);
      source.remember(folder + name, sig);
    }
    return fresh.length > 0;
  }
  // No listings: summary.json every poll, everything again whenever its text changed (optional files may 404).
  const text = await source.text(`${folder}summary.json`);
  if (!source.changed(`${folder}summary.json`, text)) return false;
  for (const name of MOTHERSHIP_FILES) {
    try {
      await loadFile(folder, name);
    } catch (error) {
      if (name === 'summary.json' || !/HTTP 404/.test(error.message)) throw error;
    }
  }
  source.remember(`${folder}summary.json`, text);
  return true;
}

/** Shows the relay's totals and per-hop plots; listing null: no listings (fetch and see). */
async function loadRelay(folder, listing) {
  const panel = document.getElementById('relay-panel');
  let relay;
  try {
    relay = await source.json(`${folder}summary.json`);
  } catch (error) {
    if (!listing && /HTTP 404/.test(error.message)) return;  // no relay in this export
    throw error;
  }
  const names = listing
    ? [...listing.keys()].filter((n) => /^hop-.+\.csv$/.test(n)).map((n) => n.slice(4, -4))
    : (relay.hops || []).map((h) => (typeof h === 'string' ? h : h?.name)).filter(Boolean);
  const hops = [];
  for (const name of names.sort()) {
    const rows = parseCsv(await source.text(`${folder}hop-${name}.csv`), { file: `relay/hop-${name}.csv`, required: HOP_CSV });
    hops.push({ name, rows, colour: HOP_COLOURS[hops.length % HOP_COLOURS.length] });
  }
  panel.hidden = false;
  renderRelayTotals(document, relay);
  const series = (column) => hops.map((h) => ({
    id: `hop-${h.name}`, label: h.name, colour: h.colour, points: h.rows.map((r) => [r.t_s, r[column]]),
  }));
  linePlot(document.getElementById('plot-relay-queue'), series('queue_bytes'), { yLabel: 'bytes', step: true });
  linePlot(document.getElementById('plot-relay-delivered'), series('delivered_bytes'), { yLabel: 'bytes' });
  const hopLegend = document.getElementById('relay-hops');
  hopLegend.replaceChildren();
  for (const h of hops) {
    const item = document.createElement('li');
    item.dataset.hop = h.name;
    item.innerHTML = '<span class="swatch"></span>';
    item.firstChild.style.background = h.colour;
    item.append(h.name);
    hopLegend.appendChild(item);
  }
}

async function poll() {
  try {
    const root = await source.list('');
    let mothership = 'mothership/';
    let listing = null;
    if (root) {
      if (!root.has('mothership') && root.has('summary.json')) mothership = '';  // served the mothership folder itself
      else if (!root.has('mothership')) {
        setStatus('waiting', 'waiting for the mothership\'s first export…');
        return;
      }
      listing = mothership ? await source.list(mothership) : root;
      if (!listing || !listing.has('summary.json')) {
        setStatus('waiting', 'waiting for the mothership\'s first export…');
        return;
      }
    }
    if (await loadMothership(mothership, listing)) renderRobots();
    if (!root) {
      await loadRelay('relay/', null);
    } else if (root.has('relay')) {
      const relayListing = await source.list('relay/');
      const sig = ExportSource.signature(relayListing);
      if (relayListing && relayListing.has('summary.json') && source.changed('relay/', sig)) {
        await loadRelay('relay/', relayListing);
        source.remember('relay/', sig);
      }
    }
    state.polls += 1;
    document.body.dataset.polls = String(state.polls);
    document.body.dataset.exportStamp = String(state.summary?.stamp_ns ?? '');
    setStatus('ok', `updated ${new Date().toLocaleTimeString()} · export ${source.base.pathname}`);
  } catch (error) {
    console.error(`dashboard: ${error.message}`);
    setStatus('error', error.message);
  } finally {
    setTimeout(poll, pollMs);
  }
}

poll();
