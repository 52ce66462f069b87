// Bundles the dashboard into a static folder: index.html, dashboard.css, dashboard.js (+ source map).
// Usage: node build.mjs --modules BUILD/mothership/dashboard/node_modules --outdir BUILD/mothership/dashboard/dist
// The npm packages live in the build tree (npm ci there), so esbuild and three.js are found through --modules.
import { createRequire } from 'node:module';
import { copyFileSync, mkdirSync, rmSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));

function argument(name, fallback) {
  const i = process.argv.indexOf(name);
  if (i < 0) return fallback;
  if (i + 1 >= process.argv.length) throw new Error(`build.mjs: ${name} needs a value`);
  return path.resolve(process.argv[i + 1]);
}

const modules = argument('--modules', path.join(here, 'node_modules'));
const outdir = argument('--outdir', path.join(here, 'dist'));
const require = createRequire(path.join(modules, 'noop.js'));
let esbuild;
try {
  esbuild = require('esbuild');
} catch (error) {
  console.error(`build.mjs: esbuild not found under ${modules} (run npm ci there first): ${error.message}`);
  process.exit(1);
}

rmSync(outdir, { recursive: true, force: true });
mkdirSync(outdir, { recursive: true });
await esbuild.build({
  entryPoints: { dashboard: path.join(here, 'src', 'main.js') },
  bundle: true,
  format: 'esm',
  target: 'es2020',
  minify: true,
  sourcemap: true,
  nodePaths: [modules],
  outdir,
  logLevel: 'warning',
});
copyFileSync(path.join(here, 'index.html'), path.join(outdir, 'index.html'));
copyFileSync(path.join(here, 'src', 'dashboard.css'), path.join(outdir, 'dashboard.css'));
console.log(`dashboard: built ${outdir}`);
