// parseCsv / groupBy on tables written here, in the export's formats.
import test from 'node:test';
import assert from 'node:assert/strict';
import { groupBy, parseCsv } from '../../src/csv.js';

const ROBOTS = ['t_s', 'robot_id', 'keyframes', 'bytes', 'rate_bps', 'deadline_misses'];

test('robots.csv rows become numbers keyed by the header', () => {
  const text = 't_s,robot_id,keyframes,bytes,rate_bps,deadline_misses\n0.5,1,2,3536,56576.0,0\r\n1.5,2,1,1768,9429.33,1\n\n';
  const rows = parseCsv(text, { file: 'robots.csv', required: ROBOTS });
  assert.deepEqual(rows, [
    { t_s: 0.5, robot_id: 1, keyframes: 2, bytes: 3536, rate_bps: 56576, deadline_misses: 0 },
    { t_s: 1.5, robot_id: 2, keyframes: 1, bytes: 1768, rate_bps: 9429.33, deadline_misses: 1 },
  ]);
  const groups = groupBy(rows, 'robot_id');
  assert.deepEqual([...groups.keys()], [1, 2]);
  assert.equal(groups.get(2)[0].bytes, 1768);
});
test('a missing column is named', () => {
  assert.throws(() => parseCsv('t_s,robot_id\n1,2\n', { file: 'robots.csv', required: ROBOTS }),
    /robots\.csv: header has no "keyframes" column/);
});
test('a short row and a non-number are errors naming the line', () => {
  assert.throws(() => parseCsv('a,b\n1,2\n3\n', { file: 'x.csv' }), /x\.csv: line 3 has 1 fields/);
  assert.throws(() => parseCsv('a,b\n1,zz\n', { file: 'x.csv' }), /x\.csv: line 2, b: "zz" is not a number/);
  assert.throws(() => parseCsv('a,b\n1,\n', { file: 'x.csv' }), /line 2, b/);
});
test('an empty file is an error', () => assert.throws(() => parseCsv('', { file: 'e.csv' }), /e\.csv: empty/));
