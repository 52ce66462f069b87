// parsePly against PLY files this test writes byte by byte (Buffer writers: an independent encoder).
import test from 'node:test';
import assert from 'node:assert/strict';
import { parsePly } from '../../src/ply.js';

const points = [
  { x: 1.5, y: -2.25, z: 3, red: 10, green: 20, blue: 30, robot: 1 },
  { x: -0.125, y: 1e3, z: -7.5, red: 255, green: 0, blue: 128, robot: 2 },
  { x: 0, y: 0, z: 0.5, red: 1, green: 2, blue: 3, robot: 70000 },
];
const header = (format, extra = '') => `ply\nformat ${format} 1.0\ncomment test\nelement vertex ${points.length}\n` +
  'property float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n' +
  `property uchar blue\nproperty int robot\n${extra}end_header\n`;

function binary(littleEndian, extra = '', tail = Buffer.alloc(0)) {
  const body = Buffer.alloc(points.length * 19);
  points.forEach((p, i) => {
    const o = i * 19;
    const f = littleEndian ? 'writeFloatLE' : 'writeFloatBE';
    body[f](p.x, o); body[f](p.y, o + 4); body[f](p.z, o + 8);
    body.writeUInt8(p.red, o + 12); body.writeUInt8(p.green, o + 13); body.writeUInt8(p.blue, o + 14);
    body[littleEndian ? 'writeInt32LE' : 'writeInt32BE'](p.robot, o + 15);
  });
  const h = header(littleEndian ? 'binary_little_endian' : 'binary_big_endian', extra);
  return new Uint8Array(Buffer.concat([Buffer.from(h, 'latin1'), body, tail])).buffer;
}

function expectPoints(cloud) {
  assert.equal(cloud.count, points.length);
  for (const key of Object.keys(points[0])) {
    assert.deepEqual([...cloud.properties[key]], points.map((p) => p[key]), key);
  }
  assert.ok(cloud.properties.robot instanceof Int32Array);
  assert.ok(cloud.properties.red instanceof Uint8Array);
}

test('binary little endian, as the mothership writes it', () => expectPoints(parsePly(binary(true))));
test('binary big endian', () => expectPoints(parsePly(binary(false))));
test('ascii', () => {
  const rows = points.map((p) => `${p.x} ${p.y} ${p.z} ${p.red} ${p.green} ${p.blue} ${p.robot}`).join('\n');
  expectPoints(parsePly(new TextEncoder().encode(`${header('ascii')}${rows}\n`).buffer));
});
test('an element after the vertices (a face list) is skipped', () => {
  const face = Buffer.from([3, 0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0]);  // uchar count 3, int indices 0 1 2
  expectPoints(parsePly(binary(true, 'element face 1\nproperty list uchar int vertex_indices\n', face)));
});
test('a truncated file is an error, not fewer points', () => {
  const whole = binary(true);
  assert.throws(() => parsePly(whole.slice(0, whole.byteLength - 3)), /map\.ply: truncated/);
});
test('not a PLY', () => assert.throws(() => parsePly(new TextEncoder().encode('hello').buffer), /not a PLY/));
test('no x property', () => {
  const text = 'ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\nproperty float z\nend_header\n1 2\n';
  assert.throws(() => parsePly(new TextEncoder().encode(text).buffer), /no "x" property/);
});
