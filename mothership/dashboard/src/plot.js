// Small SVG line plots (no charting library): axes with round ticks, one polyline per series, the
// series' id in a data attribute so a test can find each robot's line.

const SVG = 'http://www.w3.org/2000/svg';
const H = 210;
const M = { left: 58, right: 12, top: 10, bottom: 34 };

function el(name, attrs = {}, text) {
  const node = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  if (text !== undefined) node.textContent = text;
  return node;
}

/** Round tick values covering [lo, hi], about `count` of them. */
export function niceTicks(lo, hi, count = 5) {
  if (!(hi > lo)) hi = lo + 1;
  const raw = (hi - lo) / count;
  const step0 = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * step0).find((s) => s >= raw);
  const ticks = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) ticks.push(Number(v.toPrecision(12)));
  return ticks;
}

/** Short number: 1.2k, 3.4M. */
export function compact(value) {
  const a = Math.abs(value);
  if (a >= 1e9) return `${(value / 1e9).toPrecision(3)}G`;
  if (a >= 1e6) return `${(value / 1e6).toPrecision(3)}M`;
  if (a >= 1e3) return `${(value / 1e3).toPrecision(3)}k`;
  return `${Number(value.toPrecision(3))}`;
}

/**
 * Draws `series` ([{ id, label, colour, points: [[x, y], ...] }]) into `container` (replacing what was
 * there). Options: xLabel, yLabel, yMin (default 0), step (draw as steps, for queue depths).
 */
export function linePlot(container, series, options = {}) {
  container.speleoPlot = [series, options];
  resizes.observe(container);
  draw(container, series, options);
}

// One SVG unit per CSS pixel (text keeps its size in wide and narrow plots): redrawn when resized.
const resizes = new ResizeObserver((entries) => {
  for (const entry of entries) {
    const [series, options] = entry.target.speleoPlot;
    const width = Math.round(entry.contentRect.width);
    if (width > 0 && width !== entry.target.speleoWidth) draw(entry.target, series, options);
  }
});

function draw(container, series, { xLabel = 't (s)', yLabel = '', yMin = 0, step = false } = {}) {
  const W = Math.max(240, Math.round(container.clientWidth) || 480);
  container.speleoWidth = W;
  container.replaceChildren();
  const svg = el('svg', { viewBox: `0 0 ${W} ${H}`, role: 'img', class: 'plot-svg' });
  container.appendChild(svg);
  const all = series.flatMap((s) => s.points);
  if (!all.length) {
    svg.appendChild(el('text', { x: W / 2, y: H / 2, 'text-anchor': 'middle', class: 'plot-empty' }, 'no data yet'));
    return svg;
  }
  let [x0, x1, y0, y1] = [Infinity, -Infinity, yMin, -Infinity];
  for (const [x, y] of all) {
    x0 = Math.min(x0, x);
    x1 = Math.max(x1, x);
    y0 = Math.min(y0, y);
    y1 = Math.max(y1, y);
  }
  if (x1 <= x0) x1 = x0 + 1;
  if (y1 <= y0) y1 = y0 + 1;
  const yTicks = niceTicks(y0, y1);
  y1 = Math.max(y1, yTicks[yTicks.length - 1]);
  const sx = (x) => M.left + ((x - x0) / (x1 - x0)) * (W - M.left - M.right);
  const sy = (y) => H - M.bottom - ((y - y0) / (y1 - y0)) * (H - M.top - M.bottom);

  const axes = el('g', { class: 'plot-axes' });
  for (const t of yTicks) {
    axes.appendChild(el('line', { x1: M.left, x2: W - M.right, y1: sy(t), y2: sy(t), class: 'plot-grid' }));
    axes.appendChild(el('text', { x: M.left - 6, y: sy(t) + 4, 'text-anchor': 'end' }, compact(t)));
  }
  for (const t of niceTicks(x0, x1, 6)) {
    if (t < x0 || t > x1) continue;
    axes.appendChild(el('line', { x1: sx(t), x2: sx(t), y1: H - M.bottom, y2: H - M.bottom + 4, class: 'plot-tick' }));
    axes.appendChild(el('text', { x: sx(t), y: H - M.bottom + 16, 'text-anchor': 'middle' }, compact(t)));
  }
  axes.appendChild(el('line', { x1: M.left, x2: W - M.right, y1: H - M.bottom, y2: H - M.bottom, class: 'plot-axis' }));
  axes.appendChild(el('line', { x1: M.left, x2: M.left, y1: M.top, y2: H - M.bottom, class: 'plot-axis' }));
  axes.appendChild(el('text', { x: (M.left + W - M.right) / 2, y: H - 4, 'text-anchor': 'middle' }, xLabel));
  if (yLabel) {
    axes.appendChild(el('text', { x: 12, y: (M.top + H - M.bottom) / 2, 'text-anchor': 'middle',
      transform: `rotate(-90 12 ${(M.top + H - M.bottom) / 2})` }, yLabel));
  }
  svg.appendChild(axes);

  for (const s of series) {
    if (!s.points.length) continue;
    const pts = [];
    s.points.forEach(([x, y], i) => {
      if (step && i > 0) pts.push(`${sx(x).toFixed(1)},${sy(s.points[i - 1][1]).toFixed(1)}`);
      pts.push(`${sx(x).toFixed(1)},${sy(y).toFixed(1)}`);
    });
    const line = el('polyline', { points: pts.join(' '), stroke: s.colour, class: 'plot-line', 'data-series': s.id });
    line.appendChild(el('title', {}, s.label));
    svg.appendChild(line);
    if (s.points.length === 1) {
      svg.appendChild(el('circle', { cx: sx(s.points[0][0]), cy: sy(s.points[0][1]), r: 3, fill: s.colour }));
    }
  }
  return svg;
}
