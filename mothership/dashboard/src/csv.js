// CSV reader for the export's tables (robots.csv, trajectories.csv, relay hop-*.csv): a header line of
// names, then rows of numbers. Columns named in `required` must be present; an unknown extra column is
// kept. A row of the wrong width or a cell that is not a number is an error naming the file and line.

/** Parses numeric CSV text into an array of row objects keyed by the header's names. */
export function parseCsv(text, { file = 'csv', required = [] } = {}) {
  const lines = text.split(/\r?\n/);
  while (lines.length && lines[lines.length - 1].trim() === '') lines.pop();
  if (!lines.length) throw new Error(`${file}: empty (no header)`);
  const header = lines[0].split(',').map((h) => h.trim());
  for (const name of required) {
    if (!header.includes(name)) throw new Error(`${file}: header has no "${name}" column`);
  }
  const rows = [];
  for (let i = 1; i < lines.length; ++i) {
    if (lines[i].trim() === '') continue;
    const cells = lines[i].split(',');
    if (cells.length !== header.length) {
      throw new Error(`${file}: line ${i + 1} has ${cells.length} fields, the header ${header.length}`);
    }
    const row = {};
    header.forEach((name, c) => {
      const cell = cells[c].trim();
      const value = Number(cell);
      if (cell === '' || Number.isNaN(value)) throw new Error(`${file}: line ${i + 1}, ${name}: "${cell}" is not a number`);
      row[name] = value;
    });
    rows.push(row);
  }
  return rows;
}

/** Groups rows by a key column: Map(key -> rows in file order). */
export function groupBy(rows, key) {
  const groups = new Map();
  for (const row of rows) {
    if (!groups.has(row[key])) groups.set(row[key], []);
    groups.get(row[key]).push(row);
  }
  return groups;
}
