// What a browser spectator knows, built from the server's WebSocket messages: the Welcome's
// scene and quantization, the newest complete view, the show's mode and scores, server stats,
// and counts of what was dropped. No DOM and no socket, so Node tests drive it with the bytes a
// real server would send; spectator.mjs owns the socket and the drawing.

import {
  EventKind, ProtocolError, PROTOCOL_VERSION, Quantization, REJECT_CODE_NAMES, Role,
  SnapshotReceiver, encodeHello, parseWsMessage, wsControl, BYE_REASON_NAMES,
} from './throng-protocol.mjs';

export const KIND_NAMES = Object.freeze(['virtual', 'tracked', 'remote']);

// The first message a spectator sends on a fresh WebSocket.
export function helloMessage(name = 'browser') {
  return wsControl(encodeHello({ version: PROTOCOL_VERSION, role: Role.Spectator, name }));
}

export class SpectatorSession {
  // `onDrop(reason, message)`, if given, hears of every dropped message as it happens.
  constructor({ onDrop = null } = {}) {
    this.onDrop = onDrop;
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
  }

  // Handles one binary WebSocket message. Returns what changed: 'welcome', 'snapshot',
  // 'reject', 'bye', 'event', 'stats', or null (a part of a snapshot, or a message dropped).
  // Never throws on bad bytes: they are counted in drops and lastError.
  handle(bytes) {
    try {
      const m = parseWsMessage(bytes);
      if (m.channel === 'datagram') return this.onDatagram(m.bytes);
      return this.onControl(m.message);
    } catch (e) {
      if (!(e instanceof ProtocolError)) throw e;
      this.drop(e.reason, e.message);
      return null;
    }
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
        this.welcome = m;
        this.quant = new Quantization(m.scene, m.tickRate);
        if (!this.quant.valid()) {
          this.drop('bad_value', 'the scene bounds cannot be quantized');
          return null;
        }
        this.receiver = new SnapshotReceiver(this.quant, m.sessionId);
        return 'welcome';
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

  // Agents of the newest view by kind name, and in all.
  counts() {
    const byKind = { virtual: 0, tracked: 0, remote: 0, ghost: 0 };
    for (const a of this.view?.agents ?? []) {
      ++byKind[KIND_NAMES[a.kind]];
      if (a.flags & 8) ++byKind.ghost;
    }
    return { total: this.view?.agents.length ?? 0, byKind };
  }

  // The team's name and colour (0xRRGGBB) from the Welcome, by id.
  team(id) {
    return this.welcome?.scene.teams.find((t) => t.id === id) ?? null;
  }
}
