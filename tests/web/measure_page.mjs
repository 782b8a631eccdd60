// What the spectator page costs in headless Chromium on a given scene: decode and draw time
// per snapshot (the page's own averages, window.throngState.decodeMs / drawMs), snapshots per
// second and agents drawn. For docs/spectator.md; not a test.
//   node tests/web/measure_page.mjs BUILD/server/app/throng-server content/scenes/plaza_10k.json [SECONDS]
// THRONG_CHROMIUM / THRONG_CHROMEDRIVER override /usr/bin/chromium and /usr/bin/chromedriver.

import { sleep, startBrowser, startServer, stop } from './webdriver.mjs';

const [serverExe, scene, seconds = '10'] = process.argv.slice(2);
if (!serverExe || !scene) {
  console.error('usage: measure_page.mjs THRONG_SERVER SCENE [SECONDS]');
  process.exit(2);
}
const window_s = Number(seconds);
const { server, http } = await startServer(serverExe, ['--scene', scene, '--seconds',
  String(window_s + 50)]);
let browser = null;
try {
  browser = await startBrowser(process.env.THRONG_CHROMEDRIVER ?? '/usr/bin/chromedriver',
    process.env.THRONG_CHROMIUM ?? '/usr/bin/chromium');
  const wd = browser.wd;
  await wd.go(`http://127.0.0.1:${http}/`);
  const read = () => wd.run('const s = window.throngState; return { connected: s.connected, ' +
    'snapshots: s.snapshots, tick: s.tick, agents: s.agents, decodeMs: s.decodeMs, ' +
    'drawMs: s.drawMs, ageMs: s.snapshotAgeMs, drops: s.drops };');
  const deadline = Date.now() + 20000;
  let a = await read();
  while (!(a.connected && a.snapshots > 30) && Date.now() < deadline) {
    await sleep(250);
    a = await read();
  }
  if (!a.connected) throw new Error('the page did not stream');
  // The first snapshots (full, every agent an add) and the first draws are the slowest; a
  // page that fell behind catches up from the socket's buffer. Measure after that.
  await sleep(5000);
  a = await read();
  const t0 = Date.now();
  await sleep(window_s * 1000);
  const b = await read();
  const s = (Date.now() - t0) / 1000;
  // Snapshot age: the server's clock at the tick against the page's, one machine here.
  console.log(JSON.stringify({ scene, agents: b.agents,
    snapshotsPerS: +((b.snapshots - a.snapshots) / s).toFixed(1),
    ticksPerS: +(((b.tick - a.tick) >>> 0) / s).toFixed(1), decodeMs: +b.decodeMs.toFixed(2),
    drawMs: +b.drawMs.toFixed(2), ageMs: Math.round(b.ageMs), drops: b.drops }));
} finally {
  try { await browser?.wd.close(); } catch { /* gone already */ }
  await stop(browser?.driver);
  await stop(server);
}
