// What a browser spectator knows, built from the server's WebSocket messages: the Welcome's
// scene and quantization, the newest complete view, the show's mode and scores, server stats,
// and counts of what was dropped. No DOM and no socket, so Node tests drive it with the bytes a
// real server would send; spectator.mjs owns the socket and the drawing.
//
// The session also decides when its connection is no use any more and the page should start a
// fresh one (`restart`): the server counts every snapshot it wrote to the WebSocket as
// acknowledged (SPEC §11.3) and codes the next against it, so one snapshot the page failed to
// decode leaves every later delta without its baseline; only a new session (which starts with
// a full snapshot) recovers. A server that says nothing for SILENCE_MS (half-open TCP after a
// network blip: ServerStats alone come about once a second) is given up on the same way, and so
// is a Welcome the page cannot use.

import {
  EventKind, ProtocolError, PROTOCOL_VERSION, Quantization, REJECT_CODE_NAMES, Role,
  SnapshotReceiver, encodeHello, parseWsMessage, wsControl, BYE_REASON_NAMES,
} from './throng-protocol.mjs';

export const KIND_NAMES = Object.freeze(['virtual', 'tracked', 'remote']);

// Nothing from the server for this long: the connection is given up (snapshots come at the
// snapshot rate, ServerStats about once a second).
export const SILENCE_MS = 5000;
// Snapshot datagrams failing in a row that end the connection. One that fails may be a part no
// later snapshot needs; two say the stream is broken. A delta without its baseline
// (no_baseline) ends it at once: the stream is reliable and in order, so the page lost a
// snapshot the server counts as delivered, and the server codes on from there.
export const FAILED_SNAPSHOTS_IN_ROW = 2;

// The WebSocket's URL for a page at `href`: `ws` next to the page, so a page served under a
// path prefix (a reverse proxy's /throng/) opens /throng/ws; wss: for a page loaded over https:.
export function wsUrlFor(href) {
  const u = new URL('ws', href);
  u.protocol = u.protocol === 'https:' ? 'wss:' : 'ws:';
  return u.href;
}

// The first message a spectator sends on a fresh WebSocket.
export function helloMessage(name = 'browser') {
  return wsControl(encodeHello({ version: PROTOCOL_VERSION, role: Role.Spectator, name }));
}

export class SpectatorSession {
  // `onDrop(reason, message)`, if given, hears of every dropped message as it happens. `now()`
  // is the clock in ms (tests inject one); the session counts its silence from construction.
  constructor({ onDrop = null, now = () => performance.now() } = {}) {
    this.onDrop = onDrop;
    this.now = now;
    this.lastHeardMs = now();
    this.welcome = null;  // the Welcome message, once accepted
    this.quant = null;
    this.receiver = null;
    this.view = null;  // newest complete view { seq, tick, tickTimeUs, agents }
    this.rejected = null;  // { code, codeName, reason } once refused
    this.bye = null;  // { reason, reasonName, text } when the server said goodbye
    this.mode = null;  // { value, name }
    this.scores = new Map();  // team id → score, this round
    this.stats = null;  // newest ServerStats
    this.eventLines = [];  // the newest few events worth a line in the HUD
    this.snapshots = 0;
    this.drops = {};  // reason → count, for messages that failed a check
    this.dropped = 0;
    this.lastError = null;
    // Set once the connection is no use: { kind: 'stream' | 'silent' | 'welcome', message }.
    this.restart = null;
    this.failedInRow = 0;  // snapshot datagrams that failed since the last that decoded
    this.countsCache = null;  // { view, counts } for the newest view
  }

  // Handles one binary WebSocket message. Returns what changed: 'welcome', 'snapshot',
  // 'reject', 'bye', 'event', 'stats', 'restart' (this message made the connection no use: see
  // `restart`), or null (a part of a snapshot, or a message dropped). Never throws on bad
  // bytes: they are counted in drops and lastError.
  handle(bytes) {
    this.lastHeardMs = this.now();
    let datagram = false;
    try {
      const m = parseWsMessage(bytes);
      if (m.channel === 'datagram') {
        datagram = true;
        return this.onDatagram(m.bytes);
      }
      return this.onControl(m.message);
    } catch (e) {
      if (!(e instanceof ProtocolError)) throw e;
      this.drop(e.reason, e.message);
      if (datagram && this.receiver) return this.onSnapshotFailed(e);
      return null;
    }
  }

  // Called by the page's timer: 'restart' once the server has been silent too long.
  check() {
    if (this.restart) return null;
    const silentMs = this.now() - this.lastHeardMs;
    if (silentMs < SILENCE_MS) return null;
    return this.giveUp('silent', `nothing from the server for ${(silentMs / 1000).toFixed(1)} s`);
  }

  giveUp(kind, message) {
    if (this.restart) return null;
    this.restart = { kind, message };
    return 'restart';
  }

  onSnapshotFailed(e) {
    ++this.failedInRow;
    if (this.failedInRow < FAILED_SNAPSHOTS_IN_ROW && e.reason !== 'no_baseline') return null;
    return this.giveUp('stream', `the snapshot stream lost its baselines (${e.reason}: ` +
      `${e.message}); starting a new session`);
  }

  drop(reason, message) {
    this.drops[reason] = (this.drops[reason] ?? 0) + 1;
    ++this.dropped;
    this.lastError = message;
    this.onDrop?.(reason, message);
  }

  onDatagram(bytes) {
    if (!this.receiver) {
      this.drop('unknown_session', 'a snapshot before the Welcome');
      return null;
    }
    const view = this.receiver.onDatagram(bytes);
    this.failedInRow = 0;
    if (!view) return null;
    this.view = view;
    ++this.snapshots;
    return 'snapshot';
  }

  onControl(m) {
    switch (m.type) {
      case 'welcome':
        if (this.welcome) {
          this.drop('bad_value', 'a second Welcome');
          return null;
        }
        return this.onWelcome(m);
      case 'reject':
        this.rejected = { code: m.code, codeName: REJECT_CODE_NAMES[m.code], reason: m.reason };
        return 'reject';
      case 'bye':
        this.bye = { reason: m.reason, reasonName: BYE_REASON_NAMES[m.reason], text: m.text };
        return 'bye';
      case 'event':
        this.onEvent(m);
        return 'event';
      case 'server_stats':
        this.stats = m;
        return 'stats';
      default:
        // Hello, operator and vision messages are never sent to a spectator.
        this.drop('bad_type', `a ${m.type} message sent to a spectator`);
        return null;
    }
  }

  // A Welcome the page cannot use leaves it waiting for nothing: dropped, and the connection
  // given up (the page retries with backoff, and shows why).
  onWelcome(m) {
    let problem = null;
    if (m.role !== Role.Spectator) {
      problem = `a Welcome for role ${m.role}, not a spectator`;
    } else if (m.encrypted) {
      problem = 'an encrypted Welcome: the WebSocket carries plain snapshots only (SPEC §11)';
    } else {
      const quant = new Quantization(m.scene, m.tickRate);
      if (!quant.valid()) {
        problem = `the scene bounds (${m.scene.minX}, ${m.scene.minY}) – ` +
          `(${m.scene.maxX}, ${m.scene.maxY}) cannot be quantized`;
      } else {
        this.welcome = m;
        this.quant = quant;
        this.receiver = new SnapshotReceiver(quant, m.sessionId);
        return 'welcome';
      }
    }
    this.drop('bad_value', `Welcome dropped: ${problem}`);
    this.giveUp('welcome', `the server's Welcome is of no use here: ${problem}`);
    return 'restart';
  }

  // The same rules and lines as throng-client's HUD (client/app/hud_counters.cpp): agents and
  // tracks come and go all the time, so they are not listed.
  onEvent(e) {
    let line = null;
    switch (e.kind) {
      case EventKind.ModeChange:
        this.mode = { value: e.value, name: e.text || `mode ${e.value}` };
        line = `mode: ${this.mode.name}`;
        this.scores.clear();  // §3.5: a new mode or round starts the scores again
        break;
      case EventKind.Score:
        // agent_id is the team id for this kind (§3.5).
        if (e.agentId >= 1 && e.agentId <= 255) this.scores.set(e.agentId, e.value);
        break;
      case EventKind.RoundStarted:
        line = `round ${e.value} started`;
        this.scores.clear();
        break;
      case EventKind.RoundEnded:
        line = e.text ? `round ended: ${e.text}` : 'round ended';
        break;
      case EventKind.Notice:
        line = e.text;
        break;
      default:
        break;
    }
    if (!line) return;
    this.eventLines.push(line);
    if (this.eventLines.length > 6) this.eventLines.shift();
  }

  // Agents of the newest view by kind name, and in all; walked once per view (the HUD and
  // throngState ask often).
  counts() {
    if (this.countsCache?.view === this.view) return this.countsCache.counts;
    const byKind = { virtual: 0, tracked: 0, remote: 0, ghost: 0 };
    for (const a of this.view?.agents ?? []) {
      ++byKind[KIND_NAMES[a.kind]];
      if (a.flags & 8) ++byKind.ghost;
    }
    const counts = Object.freeze({ total: this.view?.agents.length ?? 0,
      byKind: Object.freeze(byKind) });
    this.countsCache = { view: this.view, counts };
    return counts;
  }

  // The team's name and colour (0xRRGGBB) from the Welcome, by id.
  team(id) {
    return this.welcome?.scene.teams.find((t) => t.id === id) ?? null;
  }
}
