// Reads an export folder over HTTP and tells which files changed since the last look.
// With speleo-mothership --serve, a folder URL ending in '/' answers a JSON listing (name, type, size,
// mtime_ns), so a poll costs one small request per folder and nothing 404s. Served by another static
// server (no JSON listings), the page falls back to fetching summary.json on every poll.

export class ExportSource {
  /** base: the export folder's URL (e.g. '/export/'), the one holding mothership/ and relay/. */
  constructor(base) {
    this.base = new URL(base.endsWith('/') ? base : `${base}/`, window.location.href);
    this.signatures = new Map();
  }

  url(relative) {
    return new URL(relative, this.base).href;
  }

  /** The folder's listing as Map(name -> entry), or null where the server gives no JSON listings. */
  async list(folder) {
    const response = await fetch(this.url(folder), { cache: 'no-store' });
    if (!response.ok) return null;
    if (!(response.headers.get('content-type') || '').startsWith('application/json')) return null;
    const body = await response.json();
    if (!body || !Array.isArray(body.entries)) return null;
    return new Map(body.entries.map((e) => [e.name, e]));
  }

  /** A listing entry's (or a whole listing's) signature: changes whenever the file(s) are replaced. */
  static signature(entryOrListing) {
    if (!entryOrListing) return 'absent';
    if (entryOrListing instanceof Map) return [...entryOrListing.values()].map((e) => `${e.name}:${e.size}:${e.mtime_ns}`).join('|');
    return `${entryOrListing.size}:${entryOrListing.mtime_ns}`;
  }

  /** True when @p signature differs from the one remembered for this path. */
  changed(path, signature) {
    return this.signatures.get(path) !== signature;
  }

  /** Remembers a signature once what it stands for has been loaded. */
  remember(path, signature) {
    this.signatures.set(path, signature);
  }

  async fetchOk(relative) {
    const response = await fetch(this.url(relative), { cache: 'no-store' });
    if (!response.ok) throw new Error(`${relative}: HTTP ${response.status}`);
    return response;
  }

  async text(relative) {
    return (await this.fetchOk(relative)).text();
  }

  async json(relative) {
    const text = await this.text(relative);
    try {
      return JSON.parse(text);
    } catch (error) {
      throw new Error(`${relative}: not JSON (${error.message})`);
    }
  }

  async bytes(relative) {
    return (await this.fetchOk(relative)).arrayBuffer();
  }
}
