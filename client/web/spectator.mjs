// The browser spectator (docs/spectator.md): a WebSocket to `ws` next to the page, the Welcome's
// floor plan and the newest snapshot drawn on a canvas fitted to the window, a small HUD, and
// reconnects with backoff. The colours are throng-client's (client/render/src/palette.hpp,
// docs/render.md "The look"). window.throngState says what the page knows, for tests and for
// people with the console open.

import { Flag, WireKind, encodeBye, wsControl } from './throng-protocol.mjs';
import { KIND_NAMES, SpectatorSession, helloMessage, wsUrlFor } from './spectator-session.mjs';

const COLORS = {
  background: '#0E1014', floor: '#262B33', grid: '#2F353F', bounds: '#7A8594', wall: '#D8D2C4',
  capture: '#3FBF6A', exit: '#F08A24', goal: '#4C8DDB',
  virtual: '#9A9A9A', tracked: '#E5231B', remote: '#7C5CFF', marker: '#FFFFFF',
};
const RADIUS_M = 0.3;  // the crowd's mean body radius
const MIN_RADIUS_PX = 2.5;
const MARGIN_PX = 12;
// Reconnect: 0.25 s doubling to 5 s, jittered by ±20 % (throng-client's schedule).
const BACKOFF_FIRST_S = 0.25, BACKOFF_MAX_S = 5;
const STREAMING_SNAPSHOTS = 30;  // about a second of snapshots: the connection works

const canvas = document.getElementById('view');
const ctx = canvas.getContext('2d', { alpha: false });
const hud = document.getElementById('hud');
const errorLine = document.getElementById('error');

const page = {
  session: null,
  socket: null,
  connection: 'connecting',  // connecting | streaming | reconnecting | refused
  connects: 0,
  backoffS: BACKOFF_FIRST_S,
  retryTimer: null,
  lastSnapshotMs: 0,  // performance.now() when the newest view arrived
  drawn: null,  // the view last drawn, with the transform it was drawn with
  transform: null,
  drawQueued: false,
  totalDrops: {},  // over every connection of this page
  // Connections the page ended itself, by why (spectator-session.mjs `restart`): a broken
  // snapshot stream, a silent server, a Welcome of no use.
  restarts: { stream: 0, silent: 0, welcome: 0 },
  warnings: 0,
  hudRightPx: 0,  // how far right of the canvas's left edge the HUD has reached (device px)
  // Costs, as exponential averages over about 30 snapshots (ms): decoding a whole snapshot
  // (all its parts) and drawing a frame.
  decodeMs: 0,
  drawMs: 0,
  pendingDecodeMs: 0,  // this snapshot's parts so far
};
const AVERAGE = 1 / 30;
const average = (old, v) => (old === 0 ? v : old + (v - old) * AVERAGE);

// ---- Connection ---------------------------------------------------------------------------

// Relative to the page, so a reverse proxy may serve it under a path prefix.
const wsUrl = () => wsUrlFor(location.href);

function connect() {
  page.retryTimer = null;
  page.session = new SpectatorSession({ onDrop });
  page.connection = page.connects === 0 ? 'connecting' : 'reconnecting';
  ++page.connects;
  let ws;
  try {
    ws = new WebSocket(wsUrl());
  } catch (e) {
    showError(`cannot open ${wsUrl()}: ${e.message}`);
    scheduleReconnect();
    return;
  }
  ws.binaryType = 'arraybuffer';
  page.socket = ws;
  ws.onopen = () => ws.send(helloMessage('browser'));
  ws.onmessage = (e) => onMessage(ws, e.data);
  ws.onclose = (e) => onClose(ws, e);
}

function onDrop(reason, message) {
  page.totalDrops[reason] = (page.totalDrops[reason] ?? 0) + 1;
  // The first few in the console; a server sending garbage would flood it.
  if (++page.warnings <= 10) console.warn(`throng: dropped a message (${reason}): ${message}`);
}

function onMessage(ws, data) {
  if (ws !== page.socket) return;
  const s = page.session;
  if (!(data instanceof ArrayBuffer)) {
    s.drop('bad_type', 'a text message on the WebSocket');
    return;
  }
  const t0 = performance.now();
  const what = s.handle(new Uint8Array(data));
  page.pendingDecodeMs += performance.now() - t0;
  switch (what) {
    case 'welcome':
      page.connection = 'streaming';
      showError('');
      queueDraw();  // the floor plan, before any snapshot
      break;
    case 'snapshot':
      // A connection that streams resets the schedule; one the page keeps restarting (a stream
      // that breaks at once) backs off like a server that is down.
      if (s.snapshots === STREAMING_SNAPSHOTS) page.backoffS = BACKOFF_FIRST_S;
      page.decodeMs = average(page.decodeMs, page.pendingDecodeMs);
      page.pendingDecodeMs = 0;
      page.lastSnapshotMs = performance.now();
      queueDraw();
      break;
    case 'reject':
      page.connection = 'refused';
      showError(`refused (${s.rejected.codeName}): ${s.rejected.reason}`);
      break;
    case 'bye':
      showError(`the server said goodbye (${s.bye.reasonName})${s.bye.text ? ': ' + s.bye.text : ''}`);
      break;
    case 'restart':
      restart(ws);
      break;
    default:
      break;
  }
}

// Ends a connection the session has given up on (a broken stream, a silent server, a useless
// Welcome) and starts a fresh one on the usual schedule; a fresh session begins with a full
// snapshot. The old socket is let go at once: over half-open TCP its close would not finish.
function restart(ws) {
  const r = page.session.restart;
  ++page.restarts[r.kind];
  console.warn(`throng: ${r.message}`);
  showError(r.message);
  page.socket = null;
  if (ws.readyState === WebSocket.OPEN) {
    ws.send(wsControl(encodeBye({ text: `restarting: ${r.kind}` })));
  }
  ws.close();
  page.connection = 'reconnecting';
  scheduleReconnect();
}

// Silence is noticed by the clock, not by a message.
function checkSilence() {
  const ws = page.socket;
  if (ws && page.session.check() === 'restart') restart(ws);
}

function onClose(ws, e) {
  if (ws !== page.socket) return;
  page.socket = null;
  const s = page.session;
  // A version mismatch will not go away by retrying; any other refusal (full, shutting down)
  // may, so those retry at the slowest pace.
  if (s.rejected && s.rejected.code === 0) {
    page.connection = 'refused';
    return;
  }
  if (s.rejected) page.backoffS = BACKOFF_MAX_S;
  else if (!s.bye) showError(`connection closed (${e.code}${e.reason ? ' ' + e.reason : ''})`);
  page.connection = s.rejected ? 'refused' : 'reconnecting';
  scheduleReconnect();
}

function scheduleReconnect() {
  if (page.retryTimer !== null) return;
  const delay = page.backoffS * (0.8 + 0.4 * Math.random());
  page.backoffS = Math.min(page.backoffS * 2, BACKOFF_MAX_S);
  page.retryTimer = setTimeout(connect, delay * 1000);
}

function showError(text) {
  errorLine.textContent = text;
}

// ---- Drawing ------------------------------------------------------------------------------

function hex(rgb) {
  return `#${rgb.toString(16).padStart(6, '0')}`;
}

// World (m, y up) → canvas pixels (y down), the scene's bounds fitted with a margin into the
// canvas right of `left` px.
function fitTransform(scene, w, h, left = 0) {
  const sx = scene.maxX - scene.minX, sy = scene.maxY - scene.minY;
  const aw = w - left;
  const scale = Math.max(1e-3, Math.min((aw - 2 * MARGIN_PX) / sx, (h - 2 * MARGIN_PX) / sy));
  const ox = left + (aw - scale * sx) / 2, oy = (h - scale * sy) / 2;
  return {
    scale,
    x: (x) => ox + (x - scene.minX) * scale,
    y: (y) => h - oy - (y - scene.minY) * scale,
  };
}

function resizeCanvas() {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(window.innerWidth * dpr));
  const h = Math.max(1, Math.round(window.innerHeight * dpr));
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
  }
}

function queueDraw() {
  if (page.drawQueued) return;
  page.drawQueued = true;
  requestAnimationFrame(() => {
    page.drawQueued = false;
    draw();
  });
}

function zoneColor(name) {
  if (name.startsWith('capture: ')) return COLORS.capture;
  const n = name.toLowerCase();
  if (n.startsWith('exit') || n.endsWith('exit')) return COLORS.exit;
  return COLORS.goal;
}

function drawPlan(scene, t) {
  const x0 = t.x(scene.minX), x1 = t.x(scene.maxX), y0 = t.y(scene.maxY), y1 = t.y(scene.minY);
  ctx.fillStyle = COLORS.floor;
  ctx.fillRect(x0, y0, x1 - x0, y1 - y0);
  // A 1 m grid where it is at least 8 px, else 10 m.
  const step = t.scale >= 8 ? 1 : 10;
  if (t.scale * step >= 8) {
    ctx.strokeStyle = COLORS.grid;
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (let gx = Math.ceil(scene.minX / step) * step; gx <= scene.maxX; gx += step) {
      ctx.moveTo(t.x(gx), y0);
      ctx.lineTo(t.x(gx), y1);
    }
    for (let gy = Math.ceil(scene.minY / step) * step; gy <= scene.maxY; gy += step) {
      ctx.moveTo(x0, t.y(gy));
      ctx.lineTo(x1, t.y(gy));
    }
    ctx.stroke();
  }
  ctx.strokeStyle = COLORS.bounds;
  ctx.lineWidth = 2;
  ctx.strokeRect(x0 - 1, y0 - 1, x1 - x0 + 2, y1 - y0 + 2);
  ctx.font = `${Math.round(12 * (window.devicePixelRatio || 1))}px system-ui, sans-serif`;
  for (const z of scene.zones) {
    const zx = t.x(z.minX), zy = t.y(z.maxY), zw = t.x(z.maxX) - zx, zh = t.y(z.minY) - zy;
    const c = zoneColor(z.name);
    ctx.globalAlpha = 0.16;
    ctx.fillStyle = c;
    ctx.fillRect(zx, zy, zw, zh);
    ctx.globalAlpha = 1;
    ctx.strokeStyle = c;
    ctx.lineWidth = 2;
    ctx.strokeRect(zx, zy, zw, zh);
    ctx.fillStyle = c;
    ctx.fillText(z.name, zx + 3, zy + 13);
  }
  ctx.strokeStyle = COLORS.wall;
  ctx.lineWidth = Math.max(3, 0.15 * t.scale);
  ctx.lineCap = 'square';
  ctx.beginPath();
  for (const w of scene.walls) {
    ctx.moveTo(t.x(w.ax), t.y(w.ay));
    ctx.lineTo(t.x(w.bx), t.y(w.by));
  }
  ctx.stroke();
  ctx.lineCap = 'butt';
}

function bodyColor(a) {
  if (a.kind === WireKind.Remote || (a.flags & Flag.Player)) return COLORS.remote;
  if (a.kind === WireKind.Tracked) return COLORS.tracked;
  return COLORS.virtual;
}

// Batches agents into one path per colour: a 10,000-agent crowd is a few fills, not 10,000.
class Batches {
  constructor() { this.map = new Map(); }
  path(key) {
    let p = this.map.get(key);
    if (!p) this.map.set(key, (p = new Path2D()));
    return p;
  }
}

function drawAgents(session, view, t) {
  const q = session.quant;
  const r0 = Math.max(RADIUS_M * t.scale, MIN_RADIUS_PX);
  const ringW = Math.max(0.35 * r0, 2);
  const bodies = new Batches(), ghosts = new Batches(), rings = new Batches();
  const markers = new Path2D(), headings = new Batches();
  for (const a of view.agents) {
    const x = t.x(q.xOf(a)), y = t.y(q.yOf(a));
    const r = a.flags & Flag.Leader ? r0 * 1.15 : r0;
    const color = bodyColor(a);
    const ghost = (a.flags & Flag.Ghost) !== 0;
    const body = (ghost ? ghosts : bodies).path(color);
    body.moveTo(x + r, y);
    body.arc(x, y, r, 0, 2 * Math.PI);
    if (a.team !== 0) {
      const team = session.team(a.team);
      const ring = rings.path(team ? hex(team.color) : COLORS.marker);
      const rr = r + ringW / 2;
      ring.moveTo(x + rr, y);
      ring.arc(x, y, rr, 0, 2 * Math.PI);
    }
    if (color === COLORS.remote) {
      const rm = r + ringW + 3;
      markers.moveTo(x + rm, y);
      markers.arc(x, y, rm, 0, 2 * Math.PI);
    }
    // Heading: counter-clockwise from +x in the world, so the canvas angle is its negative.
    const th = (2 * Math.PI * a.heading) / 1024;
    const c = Math.cos(th), s = -Math.sin(th);
    const h = headings.path(color);
    h.moveTo(x + 0.2 * r * c, y + 0.2 * r * s);
    h.lineTo(x + r * c, y + r * s);
  }
  for (const [color, p] of bodies.map) {
    ctx.fillStyle = color;
    ctx.fill(p);
  }
  for (const [color, p] of ghosts.map) {
    ctx.globalAlpha = 0.28;
    ctx.fillStyle = color;
    ctx.fill(p);
    ctx.globalAlpha = 1;
    ctx.setLineDash([3, 3]);
    ctx.strokeStyle = color;
    ctx.lineWidth = 1.5;
    ctx.stroke(p);
    ctx.setLineDash([]);
  }
  ctx.lineWidth = ringW;
  for (const [color, p] of rings.map) {
    ctx.strokeStyle = color;
    ctx.stroke(p);
  }
  ctx.setLineDash([4, 3]);
  ctx.lineWidth = 1.5;
  ctx.strokeStyle = COLORS.marker;
  ctx.stroke(markers);
  ctx.setLineDash([]);
  // Heading strokes in 35 % of the body colour.
  ctx.lineWidth = Math.max(1, 0.18 * r0);
  for (const [color, p] of headings.map) {
    ctx.strokeStyle = shade(color, 0.35);
    ctx.stroke(p);
  }
}

function shade(color, f) {
  const v = parseInt(color.slice(1), 16);
  const c = (shift) => Math.round(((v >> shift) & 255) * f);
  return `rgb(${c(16)}, ${c(8)}, ${c(0)})`;
}

// Keeps the floor clear of the HUD where that costs at most 15 % of the scale (throng-client
// does the same). The inset only grows, so the view does not jump as the HUD's text changes.
const BESIDE_HUD_MIN_SCALE = 0.85;
function hudInset(scene, w, h) {
  const dpr = window.devicePixelRatio || 1;
  const right = Math.ceil(hud.getBoundingClientRect().right * dpr);
  const full = fitTransform(scene, w, h).scale;
  if (right > page.hudRightPx && fitTransform(scene, w, h, right).scale >= BESIDE_HUD_MIN_SCALE * full) {
    page.hudRightPx = right;
  }
  const inset = page.hudRightPx;
  return fitTransform(scene, w, h, inset).scale >= BESIDE_HUD_MIN_SCALE * full ? inset : 0;
}

function draw() {
  const t0 = performance.now();
  resizeCanvas();
  const w = canvas.width, h = canvas.height;
  ctx.fillStyle = COLORS.background;
  ctx.fillRect(0, 0, w, h);
  const s = page.session;
  updateHud();
  if (!s?.welcome) return;
  const t = fitTransform(s.welcome.scene, w, h, hudInset(s.welcome.scene, w, h));
  page.transform = t;
  drawPlan(s.welcome.scene, t);
  if (s.view) drawAgents(s, s.view, t);
  page.drawn = s.view;
  page.drawMs = average(page.drawMs, performance.now() - t0);
}

// ---- HUD and state ------------------------------------------------------------------------

// The HUD is text set from draw() (once per frame that shows a snapshot) and from a timer, not
// per message: a snapshot arrives in many parts and events, and the text need not keep up with
// each.

function snapshotAgeMs() {
  const v = page.session?.view;
  if (!v) return null;
  // The server's clock at the tick against ours; meaningful when both keep NTP time.
  return Date.now() - v.tickTimeUs / 1000;
}

function updateHud() {
  const s = page.session;
  const lines = [];
  lines.push(`connection: ${page.connection}`);
  if (s?.welcome) {
    lines.push(`scene: ${s.welcome.scene.name}`);
    lines.push(`mode: ${s.mode?.name ?? '—'}`);
    const c = s.counts();
    lines.push(`agents ${c.total}: ${KIND_NAMES.map((k) => `${k} ${c.byKind[k]}`).join(', ')}` +
      (c.byKind.ghost ? `, ghosts ${c.byKind.ghost}` : ''));
    const scores = [...s.scores].map(([id, v]) => `${s.team(id)?.name ?? 'team ' + id} ${v}`);
    lines.push(`scores: ${scores.length ? scores.join(', ') : '—'}`);
    const age = snapshotAgeMs();
    lines.push(`snapshot: tick ${s.view?.tick ?? '—'}` +
      (age === null ? '' : `, age ${Math.round(age)} ms`));
    lines.push(`decode ${page.decodeMs.toFixed(2)} ms, draw ${page.drawMs.toFixed(2)} ms`);
    if (s.dropped) lines.push(`dropped: ${s.dropped}`);
  }
  const restarts = Object.entries(page.restarts).filter(([, n]) => n > 0);
  if (restarts.length) lines.push(`restarted: ${restarts.map(([k, n]) => `${k} ${n}`).join(', ')}`);
  if (s?.welcome) {
    for (const l of s.eventLines) lines.push(`· ${l}`);
  }
  hud.textContent = lines.join('\n');
}

// What tests read (through WebDriver) and people can inspect. `toCanvas(x, y)` maps metres to
// the canvas pixels of the frame last drawn; `drawnAgents()` lists that frame's agents in
// metres.
window.throngState = {
  get connected() { return page.connection === 'streaming'; },
  get connection() { return page.connection; },
  get connects() { return page.connects; },
  get tick() { return page.session?.view?.tick ?? null; },
  get snapshots() { return page.session?.snapshots ?? 0; },
  get agents() { return page.session?.counts().total ?? 0; },
  get byKind() { return page.session?.counts().byKind ?? null; },
  get mode() { return page.session?.mode?.name ?? null; },
  get scores() { return Object.fromEntries(page.session?.scores ?? []); },
  get drops() { return { ...page.totalDrops }; },
  get restarts() { return { ...page.restarts }; },
  get lastError() { return page.session?.lastError ?? null; },
  get rejected() { return page.session?.rejected ?? null; },
  get scene() { return page.session?.welcome?.scene.name ?? null; },
  get snapshotAgeMs() { return snapshotAgeMs(); },
  get decodeMs() { return page.decodeMs; },
  get drawMs() { return page.drawMs; },
  toCanvas(x, y) {
    const t = page.transform;
    return t ? { x: t.x(x), y: t.y(y), scale: t.scale } : null;
  },
  drawnAgents() {
    const s = page.session, v = page.drawn;
    if (!s?.quant || !v) return [];
    return v.agents.map((a) => ({ id: a.id, x: s.quant.xOf(a), y: s.quant.yOf(a),
      kind: a.kind, team: a.team, flags: a.flags, heading: a.heading }));
  },
  teamColor(id) {
    const t = page.session?.team(id);
    return t ? hex(t.color) : null;
  },
};

window.addEventListener('resize', queueDraw);
// A page that goes away says goodbye (SPEC §11.3), so the server logs a normal end rather than
// a lost connection.
window.addEventListener('pagehide', () => {
  if (page.socket?.readyState === WebSocket.OPEN) {
    page.socket.send(wsControl(encodeBye({ text: 'page closed' })));
  }
});
// The HUD's snapshot age and the connection state change with time, not only with snapshots.
setInterval(updateHud, 500);
setInterval(checkSilence, 500);
connect();
draw();
