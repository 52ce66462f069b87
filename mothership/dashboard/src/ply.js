// PLY reader for the export's map.ply: the `vertex` element of an ascii or binary (little or big endian)
// file, every scalar property as a typed array. List properties and other elements are skipped where
// possible (a list inside `vertex` is refused: the map never has one).

const TYPES = {
  char: ['getInt8', 1, Int8Array], int8: ['getInt8', 1, Int8Array],
  uchar: ['getUint8', 1, Uint8Array], uint8: ['getUint8', 1, Uint8Array],
  short: ['getInt16', 2, Int16Array], int16: ['getInt16', 2, Int16Array],
  ushort: ['getUint16', 2, Uint16Array], uint16: ['getUint16', 2, Uint16Array],
  int: ['getInt32', 4, Int32Array], int32: ['getInt32', 4, Int32Array],
  uint: ['getUint32', 4, Uint32Array], uint32: ['getUint32', 4, Uint32Array],
  float: ['getFloat32', 4, Float32Array], float32: ['getFloat32', 4, Float32Array],
  double: ['getFloat64', 8, Float64Array], float64: ['getFloat64', 8, Float64Array],
};

function fail(message) {
  throw new Error(`map.ply: ${message}`);
}

function parseHeader(bytes) {
  const limit = Math.min(bytes.length, 64 * 1024);
  const text = new TextDecoder('latin1').decode(bytes.subarray(0, limit));
  const end = text.search(/end_header\r?\n/);
  if (!text.startsWith('ply') || end < 0) fail('not a PLY file (no "ply" ... "end_header")');
  const headerLength = end + text.slice(end).indexOf('\n') + 1;
  const lines = text.slice(0, end).split(/\r?\n/).map((l) => l.trim()).filter((l) => l.length);
  let format = null;
  const elements = [];
  for (const line of lines.slice(1)) {
    const words = line.split(/\s+/);
    if (words[0] === 'format') format = words[1];
    else if (words[0] === 'element') elements.push({ name: words[1], count: Number(words[2]), props: [] });
    else if (words[0] === 'property') {
      const element = elements[elements.length - 1];
      if (!element) fail(`property before any element: "${line}"`);
      if (words[1] === 'list') element.props.push({ list: [words[2], words[3]], name: words[4] });
      else if (TYPES[words[1]]) element.props.push({ type: words[1], name: words[2] });
      else fail(`unknown property type "${words[1]}"`);
    } else if (words[0] !== 'comment' && words[0] !== 'obj_info') fail(`unexpected header line "${line}"`);
  }
  if (!['ascii', 'binary_little_endian', 'binary_big_endian'].includes(format)) fail(`unknown format "${format}"`);
  for (const e of elements) if (!Number.isInteger(e.count) || e.count < 0) fail(`bad count for "${e.name}"`);
  return { format, elements, headerLength };
}

function readBinary(view, offset, elements, little) {
  let result = null;
  for (const element of elements) {
    const isVertex = element.name === 'vertex';
    if (isVertex && element.props.some((p) => p.list)) fail('list properties in "vertex" are not supported');
    const columns = {};
    if (isVertex) for (const p of element.props) columns[p.name] = new TYPES[p.type][2](element.count);
    for (let i = 0; i < element.count; ++i) {
      for (const p of element.props) {
        if (p.list) {
          const [getter, size] = TYPES[p.list[0]];
          if (offset + size > view.byteLength) fail('truncated');
          const n = view[getter](offset, little);
          offset += size + n * TYPES[p.list[1]][1];
          continue;
        }
        const [getter, size] = TYPES[p.type];
        if (offset + size > view.byteLength) fail(`truncated at ${element.name} ${i} of ${element.count}`);
        if (isVertex) columns[p.name][i] = view[getter](offset, little);
        offset += size;
      }
    }
    if (isVertex) result = { count: element.count, properties: columns };
  }
  return result;
}

function readAscii(text, elements) {
  const tokens = text.split(/\s+/).filter((t) => t.length);
  let at = 0;
  let result = null;
  for (const element of elements) {
    const isVertex = element.name === 'vertex';
    const columns = {};
    if (isVertex) for (const p of element.props) columns[p.name] = new TYPES[p.type][2](element.count);
    for (let i = 0; i < element.count; ++i) {
      for (const p of element.props) {
        if (at >= tokens.length) fail(`truncated at ${element.name} ${i} of ${element.count}`);
        if (p.list) {
          at += 1 + Number(tokens[at]);
          continue;
        }
        const value = Number(tokens[at++]);
        if (Number.isNaN(value) && tokens[at - 1] !== 'nan') fail(`bad number "${tokens[at - 1]}"`);
        if (isVertex) columns[p.name][i] = value;
      }
    }
    if (isVertex) result = { count: element.count, properties: columns };
  }
  return result;
}

/** Parses a PLY file's bytes: { count, properties: { x: Float32Array, ..., robot: Int32Array } }. */
export function parsePly(buffer) {
  const bytes = new Uint8Array(buffer);
  const { format, elements, headerLength } = parseHeader(bytes);
  if (!elements.some((e) => e.name === 'vertex')) fail('no "vertex" element');
  const result = format === 'ascii'
    ? readAscii(new TextDecoder('latin1').decode(bytes.subarray(headerLength)), elements)
    : readBinary(new DataView(bytes.buffer, bytes.byteOffset + headerLength, bytes.byteLength - headerLength),
      0, elements, format === 'binary_little_endian');
  for (const axis of ['x', 'y', 'z']) if (!result.properties[axis]) fail(`vertex has no "${axis}" property`);
  return result;
}
