// The spectator page in a real browser: headless Chromium, driven by chromedriver over the
// plain WebDriver HTTP protocol (W3C WebDriver; fetch only, no npm packages), loads the page
// from a real throng-server on loopback, streams over its /ws, and must show what the server
// has: the agent counts of /metrics, grey virtual agents at their positions, team rings in the
// Welcome's team colours, the player's violet leader. A page beyond the server's room is
// refused and says why. Then the server goes away and the page says it is reconnecting. Every
// wait is bounded.
//
// CTest runs it (tests/web.cmake) with THRONG_SERVER_EXE, THRONG_BOTS_EXE, THRONG_CHROMIUM,
// THRONG_CHROMEDRIVER and THRONG_WEB_SCENE set; without them it skips.

import assert from 'node:assert/strict';
import { test } from 'node:test';

import {
  fetchBounded, metricByLabel, start, startBrowser, startServer, stop, until,
} from './webdriver.mjs';
import { startProxy } from './proxy.mjs';

const env = process.env;
const needed = ['THRONG_SERVER_EXE', 'THRONG_BOTS_EXE', 'THRONG_CHROMIUM', 'THRONG_CHROMEDRIVER',
  'THRONG_WEB_SCENE'];
const missing = needed.filter((k) => !env[k]);

// Colour distance: the largest per-channel difference.
const diff = (a, b) => Math.max(...a.map((v, i) => Math.abs(v - b[i])));
const rgbOf = (hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));

// Runs in the page: samples the canvas where the frame last drawn put each agent. The centre
// of a disc is its body colour; a point halfway across the team ring (outside the disc) is the
// team's colour. Samples another agent could cover are left out.
const SAMPLE_SCRIPT = `
  const st = window.throngState;
  const canvas = document.getElementById('view');
  const img = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height);
  const px = (x, y) => {
    const i = (Math.round(y) * img.width + Math.round(x)) * 4;
    return [img.data[i], img.data[i + 1], img.data[i + 2]];
  };
  const scale = st.toCanvas(0, 0).scale;
  const r0 = Math.max(0.3 * scale, 2.5), ringW = Math.max(0.35 * r0, 2);
  const agents = st.drawnAgents().map((a) => ({ ...a, c: st.toCanvas(a.x, a.y) }));
  const clear = (x, y, self) => agents.every((o) => o === self ||
    Math.hypot(o.c.x - x, o.c.y - y) > r0 * 1.15 + ringW + 6);
  const inside = (x, y) => x >= 1 && y >= 1 && x < img.width - 1 && y < img.height - 1;
  const samples = [];
  for (const a of agents) {
    const r = a.flags & 1 ? r0 * 1.15 : r0;
    const s = { id: a.id, kind: a.kind, team: a.team, flags: a.flags, teamColor: st.teamColor(a.team) };
    if (inside(a.c.x, a.c.y) && clear(a.c.x, a.c.y, a)) s.centre = px(a.c.x, a.c.y);
    s.ring = [];
    for (let k = 0; k < 8; ++k) {
      const th = (k * Math.PI) / 4, rr = r + ringW / 2;
      const x = a.c.x + rr * Math.cos(th), y = a.c.y + rr * Math.sin(th);
      if (inside(x, y) && clear(x, y, a)) s.ring.push(px(x, y));
    }
    samples.push(s);
  }
  return { width: canvas.width, height: canvas.height, scale, samples };
`;

test('the spectator page shows the server\'s crowd in headless Chromium', {
  skip: missing.length ? `not configured: ${missing.join(', ')}` : false,
  timeout: 150_000,
}, async (t) => {
  const procs = [];
  let wd = null;
  t.after(async () => {
    try { await wd?.close(); } catch { /* the browser may be gone already */ }
    for (const p of procs.reverse()) await stop(p);
  });

  // The server, with the network and HTTP on free loopback ports.
  const { server, ...ports } = await startServer(env.THRONG_SERVER_EXE, ['--scene',
    env.THRONG_WEB_SCENE, '--seconds', '120', '--status-interval', '1', '--max-clients', '2']);
  procs.push(server);
  const origin = `http://127.0.0.1:${ports.http}`;
  const metrics = async () => (await fetchBounded(`${origin}/metrics`)).text();

  // The page is served (by the embedded assets) before any browser comes.
  const index = await fetchBounded(`${origin}/`);
  assert.equal(index.status, 200);
  assert.match(index.headers.get('content-type'), /text\/html/);
  const mod = await fetchBounded(`${origin}/throng-protocol.mjs`);
  assert.equal(mod.status, 200);
  assert.match(mod.headers.get('content-type'), /javascript/);

  // One player, so there is a team: its leader (remote, violet) and teammates with rings.
  const bots = start('throng-bots', env.THRONG_BOTS_EXE, ['--server', `127.0.0.1:${ports.net}`,
    '--players', '1', '--spectators', '0', '--seconds', '110']);
  procs.push(bots);
  await until('a team on the server', 20000, async () => {
    const a = metricByLabel(await metrics(), 'throng_agents', 'kind');
    return a.remote >= 1 && /teams [1-9]/.test(server.output) ? a : null;
  });

  const browser = await startBrowser(env.THRONG_CHROMEDRIVER, env.THRONG_CHROMIUM);
  procs.push(browser.driver);
  wd = browser.wd;
  await wd.go(`${origin}/`);

  // Connected and streaming, and the page's counts are the server's.
  const state = await until('the page to stream the server\'s agents', 30000, async () => {
    const s = await wd.run('const s = window.throngState; return s && { connected: s.connected, ' +
      'connection: s.connection, agents: s.agents, byKind: s.byKind, snapshots: s.snapshots, ' +
      'drops: s.drops, lastError: s.lastError, mode: s.mode, scene: s.scene };');
    if (!s?.connected || s.snapshots < 10) return null;
    const a = metricByLabel(await metrics(), 'throng_agents', 'kind');
    // Ghosts walk as virtual agents on the server and travel as tracked ones (flag ghost).
    const same = s.byKind.virtual === a.virtual && s.byKind.remote === a.remote &&
      s.byKind.tracked === a.tracked + a.ghost;
    return same ? { ...s, server: a } : null;
  });
  assert.equal(state.scene, 'spectator test');
  assert.equal(state.mode, 'installation', 'the standing ModeChange reached the page');
  assert.equal(state.byKind.virtual, state.server.virtual);
  assert.equal(state.byKind.virtual, 40, 'the scene\'s 40 (the team recruits from them)');
  assert.equal(state.byKind.remote, 1);
  assert.deepEqual(state.drops, {}, `nothing dropped (${state.lastError})`);

  // The browser counts as a spectator on the server (/metrics mirrors the network's counters
  // once a second).
  await until('the browser among the server\'s spectators', 5000, async () => {
    const clients = metricByLabel(await metrics(), 'throng_clients', 'role');
    return clients.spectator >= 1 ? clients : null;
  });

  // Pixels: grey discs, team rings, the violet leader.
  const grey = rgbOf('#9A9A9A'), violet = rgbOf('#7C5CFF');
  const shot = await wd.run(SAMPLE_SCRIPT);
  assert.ok(shot.scale > 20, `the 24 m floor fills the 1000 px window (scale ${shot.scale})`);
  const virtualCentres = shot.samples.filter((s) => s.kind === 0 && !(s.flags & 2) && s.centre);
  assert.ok(virtualCentres.length >= 10, `${virtualCentres.length} virtual agents sampled`);
  const greyOnes = virtualCentres.filter((s) => diff(s.centre, grey) <= 12);
  assert.ok(greyOnes.length >= 0.9 * virtualCentres.length,
    `${greyOnes.length} of ${virtualCentres.length} virtual agents grey: ` +
    JSON.stringify(virtualCentres.slice(0, 5)));
  const members = shot.samples.filter((s) => s.team !== 0 && s.ring.length > 0);
  assert.ok(members.length >= 2, `${members.length} team members with a clear ring`);
  const ringed = members.filter((s) =>
    s.ring.filter((c) => diff(c, rgbOf(s.teamColor)) <= 16).length >= s.ring.length / 2);
  assert.ok(ringed.length >= 0.8 * members.length,
    `${ringed.length} of ${members.length} team rings in their team's colour: ` +
    JSON.stringify(members.slice(0, 3)));
  t.diagnostic(`agents ${state.agents} (${JSON.stringify(state.byKind)}), canvas ` +
    `${shot.width}x${shot.height} at ${shot.scale.toFixed(1)} px/m; grey ${greyOnes.length}/` +
    `${virtualCentres.length} virtual centres, team colour ${ringed.length}/${members.length} rings`);
  const leader = shot.samples.find((s) => s.kind === 2);
  assert.ok(leader, 'the player\'s leader is drawn');
  if (leader.centre) assert.ok(diff(leader.centre, violet) <= 12, JSON.stringify(leader));

  // The room holds two clients, the bot (UDP) and this page (WebSocket): a second page is
  // refused, and says so.
  const first = await wd.call('GET', `${wd.session}/window`);
  const tab = await wd.call('POST', `${wd.session}/window/new`, { type: 'tab' });
  await wd.call('POST', `${wd.session}/window`, { handle: tab.handle });
  await wd.go(`${origin}/`);
  const refused = await until('the second page to be refused', 10000, () => wd.run(
    'const s = window.throngState; return s && s.rejected ? { connection: s.connection, ' +
    'rejected: s.rejected, shown: document.getElementById("error").textContent } : null;'));
  assert.equal(refused.connection, 'refused');
  assert.equal(refused.rejected.codeName, 'server full');
  assert.match(refused.shown, /^refused \(server full\): ./);
  await wd.call('DELETE', `${wd.session}/window`);
  await wd.call('POST', `${wd.session}/window`, { handle: first });
  assert.equal(await wd.run('return window.throngState.connection;'), 'streaming');

  // The server goes away: the page notices and tries again.
  await stop(bots);
  await stop(server);
  await until('the page to reconnect', 15000, async () => {
    const c = await wd.run('return window.throngState.connection;');
    return c === 'reconnecting' ? c : null;
  });
});

// Behind a reverse proxy that serves the server under /throng/ (and 404s the rest): the page
// loads its modules and opens its WebSocket relative to itself. Then the network misbehaves:
// one snapshot message arrives cut short (the server counts it as delivered and codes the
// next against it), and later the connection goes silent without closing. Each time the page
// gives the connection up, counts why, and streams again on a fresh one.
test('behind a path-prefix proxy; a broken stream and a silent connection are restarted', {
  skip: missing.length ? `not configured: ${missing.join(', ')}` : false,
  timeout: 120_000,
}, async (t) => {
  const procs = [];
  let wd = null, proxy = null;
  t.after(async () => {
    try { await wd?.close(); } catch { /* the browser may be gone already */ }
    await proxy?.close();
    for (const p of procs.reverse()) await stop(p);
  });
  const { server, ...ports } = await startServer(env.THRONG_SERVER_EXE, ['--scene',
    env.THRONG_WEB_SCENE, '--seconds', '100', '--status-interval', '1']);
  procs.push(server);
  proxy = await startProxy(ports.http, '/throng');
  const browser = await startBrowser(env.THRONG_CHROMEDRIVER, env.THRONG_CHROMIUM);
  procs.push(browser.driver);
  wd = browser.wd;
  await wd.go(`http://127.0.0.1:${proxy.port}/throng/`);

  const read = () => wd.run('const s = window.throngState; return s && { connected: ' +
    's.connected, connects: s.connects, snapshots: s.snapshots, restarts: s.restarts, ' +
    'drops: s.drops, lastError: s.lastError, agents: s.agents, ' +
    'shown: document.getElementById("error").textContent, ' +
    'hud: document.getElementById("hud").textContent };');
  // Streaming on the connection after `connects`, with `restarts` so far.
  const streamingAgain = (what, connects, kind) => until(what, 20000, async () => {
    const s = await read();
    return s?.connected && s.connects > connects && s.restarts[kind] >= 1 && s.snapshots >= 5
      ? s : null;
  });

  const first = await until('the page to stream through the proxy', 30000, async () => {
    const s = await read();
    return s?.connected && s.snapshots >= 10 ? s : null;
  });
  assert.equal(first.agents, 40);
  assert.deepEqual(first.restarts, { stream: 0, silent: 0, welcome: 0 });
  assert.equal(proxy.outside, 0, `nothing asked outside /throng/: ${proxy.requests}`);
  for (const u of ['/throng/', '/throng/spectator.mjs', '/throng/throng-protocol.mjs', '/throng/ws']) {
    assert.ok(proxy.requests.includes(u), `${u} among ${proxy.requests}`);
  }

  // One snapshot message cut short. (Should the server's next snapshot be a full one, the
  // stream heals by itself; then another is cut.)
  proxy.cutNextSnapshot();
  let cutAt = Date.now();
  const broken = await until('a restart after the cut snapshot', 20000, async () => {
    const s = await read();
    if (s.restarts.stream >= 1) return s;
    if (!proxy.cutPending && Date.now() - cutAt > 3000) {
      proxy.cutNextSnapshot();
      cutAt = Date.now();
    }
    return null;
  });
  assert.ok(proxy.cut >= 1);
  assert.ok((broken.drops.no_baseline ?? 0) >= 1, JSON.stringify(broken.drops));
  const again = await streamingAgain('streaming after the broken stream', first.connects, 'stream');
  assert.equal(again.restarts.silent, 0);
  assert.match(again.hud, /restarted: stream 1/);

  // The connection goes quiet: no bytes, no close.
  assert.equal(proxy.freeze(), 1, 'one live WebSocket to freeze');
  const frozenAt = Date.now();
  const silent = await until('the page to give the silent connection up', 15000, async () => {
    const s = await read();
    return s.restarts.silent >= 1 ? s : null;
  });
  const noticedS = (Date.now() - frozenAt) / 1000;
  assert.ok(noticedS >= 4 && noticedS < 9, `noticed after ${noticedS} s (SILENCE_MS is 5 s)`);
  assert.match(silent.shown, /nothing from the server for 5\.\d s/);
  const back = await streamingAgain('streaming after the silence', again.connects, 'silent');
  assert.equal(back.restarts.stream, 1);
  t.diagnostic(`restarts ${JSON.stringify(back.restarts)} over ${back.connects} connections; ` +
    `silence noticed after ${noticedS.toFixed(1)} s; drops ${JSON.stringify(back.drops)}`);
});
