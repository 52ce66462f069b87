// The page's text panels: the legend, the per-robot table and the global numbers of summary.json, the
// relay's totals. Every number sits in an element with a data-field (and data-robot-id per robot) and
// its raw value in data-value, so a test reads exactly what is shown.

const ROBOT_FIELDS = ['keyframes_received', 'keyframes_fused', 'keyframes_rejected', 'bytes_received'];

export function formatInteger(value) {
  return Number.isFinite(value) ? Math.round(value).toLocaleString('en-US') : '–';
}

export function formatBytes(value) {
  if (!Number.isFinite(value)) return '–';
  if (value < 1024) return `${value} B`;
  if (value < 1024 * 1024) return `${(value / 1024).toFixed(1)} KiB`;
  return `${(value / 1024 / 1024).toFixed(2)} MiB`;
}

function setNumber(node, value, text = formatInteger(value)) {
  node.dataset.value = String(value);
  node.textContent = text;
}

function cell(tag, field, value, text) {
  const node = document.createElement(tag);
  node.dataset.field = field;
  setNumber(node, value, text);
  return node;
}

/** The legend: one entry per robot id, in id order. details: Map(id -> short text). */
export function renderLegend(list, ids, palette, details = new Map()) {
  list.replaceChildren();
  for (const id of ids) {
    const item = document.createElement('li');
    item.dataset.robotId = String(id);
    const swatch = document.createElement('span');
    swatch.className = 'swatch';
    swatch.style.background = palette.colour(id);
    const name = document.createElement('span');
    name.className = 'legend-name';
    name.textContent = `robot ${id}`;
    const detail = document.createElement('span');
    detail.className = 'legend-detail';
    detail.textContent = details.get(id) || '';
    item.append(swatch, name, detail);
    list.appendChild(item);
  }
}

/** The per-robot table from summary.robots. */
export function renderRobotTable(tbody, robots, palette) {
  tbody.replaceChildren();
  for (const robot of [...robots].sort((a, b) => a.robot_id - b.robot_id)) {
    const row = document.createElement('tr');
    row.dataset.robotId = String(robot.robot_id);
    const head = document.createElement('th');
    head.innerHTML = `<span class="swatch"></span>${Number(robot.robot_id)}`;
    head.firstChild.style.background = palette.colour(robot.robot_id);
    row.appendChild(head);
    for (const field of ROBOT_FIELDS) {
      const td = cell('td', field, robot[field]);
      if (field === 'bytes_received') td.title = formatBytes(robot[field]);
      if (field === 'keyframes_rejected' && robot.rejected_by_reason) {
        const reasons = Object.entries(robot.rejected_by_reason).filter(([, n]) => n > 0);
        td.title = reasons.length ? reasons.map(([r, n]) => `${r}: ${n}`).join('\n') : 'none rejected';
        if (reasons.length) td.classList.add('has-rejections');
      }
      row.appendChild(td);
    }
    tbody.appendChild(row);
  }
}

function formatStamp(stampNs) {
  if (!Number.isFinite(stampNs)) return '–';
  if (stampNs > 1e17) return new Date(stampNs / 1e6).toISOString().replace('T', ' ').replace(/\.\d+Z$/, ' UTC');
  return `${(stampNs / 1e9).toFixed(1)} s`;
}

function formatBox(bbox) {
  if (!bbox || !Array.isArray(bbox.min) || !Array.isArray(bbox.max)) return '–';
  const v = (a) => `[${a.map((x) => Number(x).toFixed(1)).join(', ')}]`;
  return `${v(bbox.min)} – ${v(bbox.max)} m`;
}

/** Global numbers of summary.json (components, keyframes, export time, bounding box, mission). */
export function renderGlobal(root, summary) {
  setNumber(root.querySelector('#global-summary [data-field="components"]'), summary.components);
  setNumber(root.querySelector('#global-summary [data-field="keyframes"]'), summary.keyframes);
  const stamp = root.querySelector('#global-summary [data-field="stamp"]');
  stamp.dataset.value = String(summary.stamp_ns);
  stamp.textContent = formatStamp(summary.stamp_ns);
  root.querySelector('#map-bbox').textContent = formatBox(summary.bbox);
  root.querySelector('#mission-name').textContent = summary.mission ? `· ${summary.mission}` : '';
}

/** The relay's totals (relay/summary.json). */
export function renderRelayTotals(root, relay) {
  for (const field of ['bytes_offered', 'bytes_delivered', 'bytes_dropped', 'deadline_misses']) {
    const node = root.querySelector(`#relay-summary [data-field="${field}"]`);
    const value = relay[field];
    setNumber(node, value, field === 'deadline_misses' ? formatInteger(value) : formatBytes(value));
  }
}
