// What the browser tests share: bounded waits, child processes ended by their pid, a free
// loopback port, a W3C WebDriver client over plain HTTP (fetch; no npm packages), and
// throng-server started on free loopback ports with the ports read from its log. Every wait
// and every request is bounded, and a child that dies fails the wait at once.

import { spawn } from 'node:child_process';
import { createServer } from 'node:net';

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// Any one HTTP request (WebDriver, /metrics) gives up after this long.
export const REQUEST_TIMEOUT_MS = 10_000;
export const fetchBounded = (url, options = {}, ms = REQUEST_TIMEOUT_MS) =>
  fetch(url, { ...options, signal: AbortSignal.timeout(ms) });

// An error that no amount of waiting mends (a child process exited): `until` rethrows it at
// once instead of polling on until its time is up.
export class Fatal extends Error {}

// Polls `fn` until it returns a truthy value or `ms` pass; the last value or error explains a
// timeout. A Fatal thrown by `fn` ends the wait at once.
export async function until(what, ms, fn) {
  const end = Date.now() + ms;
  let last;
  while (Date.now() < end) {
    try {
      last = await fn();
      if (last) return last;
    } catch (e) {
      if (e instanceof Fatal) throw e;
      last = e;
    }
    await sleep(200);
  }
  throw new Error(`timed out after ${ms} ms waiting for ${what}; last: ${
    last instanceof Error ? last.message : JSON.stringify(last)}`);
}

// A child process whose output we keep (and can search) and which we end by its pid.
export function start(name, exe, args) {
  const child = spawn(exe, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  const p = { name, child, output: '', exited: null };
  child.stdout.on('data', (d) => { p.output += d; });
  child.stderr.on('data', (d) => { p.output += d; });
  child.on('exit', (code, signal) => { p.exited = { code, signal }; });
  return p;
}

export async function stop(p) {
  if (!p || p.exited) return;
  p.child.kill('SIGTERM');
  try {
    await until(`${p.name} to exit`, 5000, () => p.exited);
  } catch {
    p.child.kill('SIGKILL');
  }
}

export async function freePort() {
  return new Promise((resolve, reject) => {
    const s = createServer();
    s.once('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

// W3C WebDriver over HTTP.
export class WebDriver {
  constructor(port) { this.base = `http://127.0.0.1:${port}`; }
  async call(method, path, body) {
    const r = await fetchBounded(this.base + path, {
      method,
      headers: { 'content-type': 'application/json' },
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    const j = await r.json();
    if (!r.ok) throw new Error(`WebDriver ${method} ${path}: ${r.status} ${JSON.stringify(j.value)}`);
    return j.value;
  }
  async newSession(chromium) {
    const v = await this.call('POST', '/session', {
      capabilities: {
        alwaysMatch: {
          browserName: 'chrome',
          'goog:chromeOptions': {
            binary: chromium,
            // No sandbox: CI runs as root in a container; no GPU: canvas in software.
            args: ['--headless=new', '--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage',
              '--window-size=1000,700', '--force-device-scale-factor=1', '--no-first-run'],
          },
        },
      },
    });
    this.session = `/session/${v.sessionId}`;
  }
  go(url) { return this.call('POST', `${this.session}/url`, { url }); }
  run(script, ...args) {
    return this.call('POST', `${this.session}/execute/sync`, { script, args });
  }
  close() { return this.session ? this.call('DELETE', this.session) : null; }
}

// throng_agents{kind="virtual"} 40 → { virtual: 40, … } for one metric family.
export function metricByLabel(text, family, label) {
  const out = {};
  const re = new RegExp(`^${family}\\{${label}="([a-z_]+)"\\} ([0-9.e+]+)$`, 'gm');
  for (const m of text.matchAll(re)) out[m[1]] = Number(m[2]);
  return out;
}

// throng-server with the network and HTTP on free loopback ports: { server, net, http }.
export async function startServer(exe, args) {
  const server = start('throng-server', exe, ['--port', '0', '--http', '0', ...args]);
  const ports = await until('the server\'s ports in its log', 15000, () => {
    const net = server.output.match(/listening on [^\s]+:(\d+) \(tcp\+udp\)/);
    const http = server.output.match(/http listening on [^\s]+:(\d+)/);
    if (server.exited) throw new Fatal(`throng-server exited: ${server.output}`);
    return net && http ? { net: Number(net[1]), http: Number(http[1]) } : null;
  });
  return { server, ...ports };
}

// chromedriver on a free loopback port and a headless Chromium session: { driver, wd }. The
// port is free when freePort() looks and taken by chromedriver a moment later; something else
// may take it in between, so a failed start is tried once more on another port.
export async function startBrowser(chromedriverExe, chromiumExe) {
  for (let attempt = 1; ; ++attempt) {
    const port = await freePort();
    const driver = start('chromedriver', chromedriverExe, [`--port=${port}`,
      '--allowed-ips=127.0.0.1']);
    const wd = new WebDriver(port);
    try {
      await until('chromedriver', 15000, async () => {
        if (driver.exited) throw new Fatal(`chromedriver exited: ${driver.output}`);
        return (await wd.call('GET', '/status')).ready;
      });
      await wd.newSession(chromiumExe);
      return { driver, wd };
    } catch (e) {
      await stop(driver);
      if (attempt >= 2) throw e;
    }
  }
}
