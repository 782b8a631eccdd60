// The JavaScript decoder (client/web/throng-protocol.mjs) against the C++ reference: every
// vector throng-web-vectors wrote (tests/web/web_vectors.cpp) decodes to what the C++ decoder
// read, field by field, and damaged bytes fail with the C++ decoder's drop reason; plus the
// test vectors printed in protocol/SPEC.md §9. Run by CTest (tests/web.cmake):
//   THRONG_WEB_VECTORS=build/.../web_vectors.json node --test tests/web/protocol.test.mjs

import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { test } from 'node:test';

import * as P from '../../client/web/throng-protocol.mjs';
import {
  FAILED_SNAPSHOTS_IN_ROW, SILENCE_MS, SpectatorSession, helloMessage, wsUrlFor,
} from '../../client/web/spectator-session.mjs';

const vectorsPath = process.env.THRONG_WEB_VECTORS;
assert.ok(vectorsPath, 'THRONG_WEB_VECTORS names the file throng-web-vectors wrote');
const V = JSON.parse(readFileSync(vectorsPath, 'utf8'));

const bytes = (h) => Uint8Array.from((h.replace(/\s+/g, '').match(/../g) ?? []).map((b) => parseInt(b, 16)));
const hexOf = (b) => Buffer.from(b).toString('hex');
const agentOf = ([id, x, y, vx, vy, heading, kind, team, flags]) =>
  ({ id, x, y, vx, vy, heading, kind, team, flags });

// JSON carries floats in decimal; the wire carries f32. fround recovers the f32 the C++ side
// had, so floats compare exactly.
function normalizeFloats(expected, actual) {
  if (typeof expected === 'number' && typeof actual === 'number' && !Number.isInteger(expected)) {
    return Math.fround(expected);
  }
  if (Array.isArray(expected)) return expected.map((e, i) => normalizeFloats(e, actual?.[i]));
  if (expected && typeof expected === 'object') {
    const out = {};
    for (const [k, v] of Object.entries(expected)) out[k] = normalizeFloats(v, actual?.[k]);
    return out;
  }
  return expected;
}

// The decoded message in the shape the vectors use (byte arrays as plain arrays).
function plain(m) {
  const out = { ...m };
  for (const k of ['token', 'sessionKey']) if (out[k]) out[k] = [...out[k]];
  return out;
}

function verdict(fn) {
  try {
    return { message: fn() };
  } catch (e) {
    if (!(e instanceof P.ProtocolError)) throw e;
    return { error: e.reason };
  }
}

test('SPEC §9 vectors', () => {
  // 9.1 Hello
  assert.equal(hexOf(P.encodeHello({ version: 2, role: P.Role.Player, name: 'ann' })),
    '0b000000010200010300616e6e0000');
  // 9.2 Reject
  const reason = 'protocol version 1 not supported; this server speaks 2';
  const reject = P.decodeFrame(bytes('3a000000 03 00 3600' + Buffer.from(reason).toString('hex')));
  assert.deepEqual(reject, { type: 'reject', code: P.RejectCode.VersionMismatch, reason });
  // 9.4 Snapshot header, with a part appended (9.7's empty full snapshot)
  const empty = '07000000 ffffffff 0000000000000000 00 01 00000000 ffffffff 00000000';
  const d = P.parseSnapshotDatagram(bytes('04 07000000 0200000000000000 0a00 0800 0100000000000000' + empty), 7);
  assert.deepEqual({ ...d, part: undefined },
    { sessionId: 7, packet: 2, seq: 10, baselineSeq: 8, ackPacket: 1, part: undefined });
  // 9.5 – 9.7
  const q = new P.Quantization({ minX: 0, minY: 0, maxX: 10, maxY: 10 }, 60);
  assert.equal(q.maxXWire, 1000);
  assert.equal(q.xBits, 10);
  const full = P.decodePart(q, null,
    bytes('64000000 ffffffff 00401e18240a0600 00 01 00000000 ffffffff c4fe50fa1f592b4001195200000000'));
  assert.equal(full.header.tickTimeUs, 1700000000000000);
  assert.deepEqual(full.agents, [
    { id: 1, x: 500, y: 250, vx: 50, vy: 0, heading: 0, kind: 0, team: 1, flags: 0 },
    { id: 2, x: 0, y: 1000, vx: 0, vy: 0, heading: 256, kind: 1, team: 0, flags: P.Flag.HeadingFree },
  ]);
  const delta = P.decodePart(q, { tick: 100, agents: full.agents },
    bytes('66000000 64000000 35c21e18240a0600 00 01 00000000 ffffffff 06637ac25c05a2e2000000'));
  assert.deepEqual(delta.agents, [
    { id: 1, x: 503, y: 251, vx: 47, vy: 8, heading: 27, kind: 0, team: 1, flags: 0 },
    full.agents[1],
    { id: 5, x: 10, y: 20, vx: -3, vy: 4, heading: 361, kind: 0, team: 1, flags: 0 },
  ]);
  assert.deepEqual(P.decodePart(q, null, bytes(empty)).agents, []);
  // The delta needs its baseline.
  assert.throws(() => P.decodePart(q, null, bytes('66000000 64000000 35c21e18240a0600 00 01 00000000 ffffffff 06637ac25c05a2e2000000')),
    (e) => e.reason === 'no_baseline');
  // 9.8, 9.9, 9.10
  assert.deepEqual(P.decodeFrame(bytes('29000000 09 0300 63616d 03000000 00401e18240a0600 0100 07000000 01 0000c03f 00000040 0000003f 000080be')),
    { type: 'track_set', camera: 'cam', sequence: 3, captureUnixUs: 1700000000000000,
      tracks: [{ id: 7, state: 1, x: 1.5, y: 2, vx: 0.5, vy: -0.25 }] });
  assert.deepEqual(P.decodeFrame(bytes('1c000000 05 01000000 07 00000000 00000040 00004040 0000c03f 00000000 0000')),
    { type: 'operator_command', requestId: 1, op: 7, arg: 0, x: 2, y: 3, radius: 1.5, value: 0, text: '' });
  assert.deepEqual(P.decodeFrame(bytes('21000000 05 02000000 0a 00000000 00000000 00000000 00000000 00000000 0500 666c6f6f72')),
    { type: 'operator_command', requestId: 2, op: 10, arg: 0, x: 0, y: 0, radius: 0, value: 0, text: 'floor' });
});

test('the protocol version is the C++ one', () => {
  assert.equal(P.PROTOCOL_VERSION, V.protocolVersion);
});

test('control frames decode as the C++ decoder reads them', () => {
  assert.ok(V.control.frames.length >= 30);
  for (const f of V.control.frames) {
    const b = bytes(f.hex);
    const got = verdict(() => plain(P.decodeFrame(b)));
    assert.deepEqual(got, normalizeFloats(f.expect, got.message), f.hex);
    // The same frame inside the WebSocket envelope.
    const ws = P.parseWsMessage(P.wsControl(b));
    assert.equal(ws.channel, 'control');
  }
});

test('damaged control frames fail with the C++ drop reason, or decode alike', () => {
  let failures = 0;
  for (const f of V.control.damaged) {
    const got = verdict(() => plain(P.decodeMessage(bytes(f.hex))));
    assert.deepEqual(got, normalizeFloats(f.expect, got.message), f.hex);
    if (got.error) ++failures;
  }
  // The set exercises the checks, not only the happy path.
  assert.ok(failures > V.control.damaged.length / 2, `${failures} of ${V.control.damaged.length}`);
});

test('Hello and Bye encode as the C++ encoder does', () => {
  for (const h of V.control.hellos) {
    assert.equal(hexOf(P.encodeHello({ role: h.role, name: h.name })), h.hex, h.name);
  }
  const b = V.control.bye;
  assert.equal(hexOf(P.encodeBye({ reason: b.reason, text: b.text })), b.hex);
  // The spectator's first message: channel 1, a Hello with role spectator named "browser".
  const hello = helloMessage();
  assert.equal(hello[0], P.Channel.Control);
  assert.equal(hexOf(hello.subarray(1)), V.control.hellos.find((h) => h.name === 'browser').hex);
});

test('the WebSocket envelope', () => {
  assert.throws(() => P.parseWsMessage(new Uint8Array(0)), (e) => e.reason === 'truncated');
  assert.throws(() => P.parseWsMessage(Uint8Array.of(3, 0, 0)), (e) => e.reason === 'bad_channel');
  assert.throws(() => P.parseWsMessage(new Uint8Array(P.MAX_SERVER_WS_MESSAGE_BYTES + 1).fill(1)),
    (e) => e.reason === 'oversized');
  // The largest frame the server may send fits one message (SPEC §11.2): a Notice event whose
  // text pads the frame to the cap is refused for its text, not for its size.
  const big = new Uint8Array(P.MAX_SERVER_WS_MESSAGE_BYTES);
  big[0] = P.Channel.Control;
  new DataView(big.buffer).setUint32(1, P.MAX_FRAME_BYTES, true);
  big[5] = P.MessageType.Event;
  assert.throws(() => P.parseWsMessage(big), (e) => e.reason === 'bad_value');
  const frame = P.encodeBye({ text: 'x' });
  // One frame per message: a length prefix that says more or less than the message holds.
  assert.throws(() => P.parseWsMessage(P.wsControl(frame.subarray(0, frame.length - 1))),
    (e) => e.reason === 'truncated');
  assert.throws(() => P.parseWsMessage(P.wsControl(Uint8Array.of(...frame, 0))),
    (e) => e.reason === 'bad_value');
  const d = P.parseWsMessage(Uint8Array.of(2, 4, 5, 6));
  assert.deepEqual({ channel: d.channel, bytes: [...d.bytes] }, { channel: 'datagram', bytes: [4, 5, 6] });
});

test('kinematics and heading_of agree with the C++ integers', () => {
  const k = V.kinematics;
  assert.ok(k.headingOf.length > 500 && k.predictPosition.length >= 600);
  for (const [vx, vy, h] of k.headingOf) assert.equal(P.headingOf(vx, vy), h, `heading_of(${vx}, ${vy})`);
  for (const [p, v, ticks, rate, out] of k.predictPosition) {
    assert.equal(P.predictPosition(p, v, ticks, rate), out, `predict(${p}, ${v}, ${ticks}, ${rate})`);
  }
  for (const [vb, d, ticks, rate, out] of k.deriveVelocity) {
    assert.equal(P.deriveVelocity(vb, d, ticks, rate), out, `derive(${vb}, ${d}, ${ticks}, ${rate})`);
  }
});

function welcomeOf(stream) {
  return P.decodeFrame(bytes(stream.welcome));
}

test('snapshot streams decode to the views the C++ encoder says every decoder reconstructs', () => {
  for (const s of V.streams) {
    const w = welcomeOf(s);
    assert.equal(w.sessionId, s.sessionId);
    const q = new P.Quantization(w.scene, w.tickRate);
    const rx = new P.SnapshotReceiver(q, s.sessionId);
    let completed = 0, deltas = 0, multiPart = 0;
    const kinds = new Set(), flags = new Set(), teams = new Set();
    for (const d of s.datagrams) {
      const view = rx.onDatagram(bytes(d.hex));
      if (!d.complete) {
        assert.equal(view, null, 'a snapshot completes only with its last part');
        continue;
      }
      assert.ok(view, `snapshot ${d.complete.seq} completes`);
      assert.equal(view.seq, d.complete.seq);
      assert.equal(view.tick, d.complete.tick);
      assert.equal(view.tickTimeUs, d.complete.tickTimeUs);
      assert.equal(view.full, d.complete.full);
      const expected = d.complete.agents.map(agentOf);
      assert.equal(view.agents.length, expected.length);
      for (let i = 0; i < expected.length; ++i) {
        assert.deepEqual(view.agents[i], expected[i], `${s.name} seq ${view.seq} agent ${i}`);
      }
      for (const a of expected) {
        kinds.add(a.kind);
        teams.add(a.team);
        for (const bit of [1, 2, 4, 8]) if (a.flags & bit) flags.add(bit);
      }
      ++completed;
      if (!d.complete.full) ++deltas;
      if (d.complete.parts > 1) ++multiPart;
    }
    // Seqs wrap as the server's do: past 0xFFFE straight to 0, never 0xFFFF (SPEC §6.1).
    const seqs = s.datagrams.filter((d) => d.complete).map((d) => d.complete.seq);
    assert.ok(!seqs.includes(0xffff), `${s.name}: seq 0xFFFF used`);
    const wrap = seqs.indexOf(0xfffe);
    assert.ok(wrap >= 0 && seqs[wrap + 1] === 0, `${s.name}: the seqs cross the wrap`);
    // What the stream is meant to cover, so a generator change cannot quietly thin it out.
    assert.ok(completed >= 20 && deltas >= completed / 2, `${s.name}: ${completed} / ${deltas}`);
    assert.deepEqual([...kinds].sort(), [0, 1, 2]);
    assert.deepEqual([...flags].sort(), [1, 2, 4, 8]);
    assert.ok(teams.size >= 4);
    if (s.name === 'hall') assert.ok(multiPart >= completed / 2);
  }
});

// The Snapshot datagram's seq and baseline_seq (§4.6: type u8, session u32, packet u64, then
// seq u16, baseline_seq u16).
const seqOf = (b) => b[13] | (b[14] << 8);
const baselineSeqOf = (b) => b[15] | (b[16] << 8);

test('baseline_seq 0xFFFF names no baseline: a delta under it is refused as client/net does', () => {
  for (const s of V.streams) {
    const none = s.baselineNone;
    assert.ok(none, `${s.name} has the vector`);
    assert.equal(none.completed, false);
    assert.equal(none.error, 'bad_value', 'client/net refuses it');
    const w = welcomeOf(s);
    const rx = new P.SnapshotReceiver(new P.Quantization(w.scene, w.tickRate), s.sessionId);
    // The receiver holds every view the real delta could need, its own baseline included.
    for (const d of s.datagrams.slice(0, none.afterDatagram)) rx.onDatagram(bytes(d.hex));
    const b = bytes(none.hex);
    assert.equal(baselineSeqOf(b), 0xffff);
    assert.deepEqual(verdict(() => rx.onDatagram(b)), { error: none.error });
    // The same datagram naming its real baseline decodes.
    assert.ok(baselineSeqOf(bytes(s.datagrams[none.afterDatagram].hex)) !== 0xffff);
    assert.equal(verdict(() => rx.onDatagram(bytes(s.datagrams[none.afterDatagram].hex))).error,
      undefined);
  }
});

test('a spectator session over the WebSocket envelope: Welcome, then snapshots', () => {
  for (const s of V.streams) {
    const session = new SpectatorSession();
    assert.equal(session.handle(P.wsControl(bytes(s.welcome))), 'welcome');
    let last = null;
    for (const d of s.datagrams) {
      const what = session.handle(Uint8Array.of(P.Channel.Datagram, ...bytes(d.hex)));
      if (d.complete) {
        assert.equal(what, 'snapshot');
        last = d.complete;
      }
    }
    assert.equal(session.dropped, 0, session.lastError);
    assert.equal(session.restart, null);
    const c = session.counts();
    assert.equal(session.counts(), c, 'counted once per view');
    assert.equal(c.total, last.agents.length);
    for (const [kind, name] of [[0, 'virtual'], [1, 'tracked'], [2, 'remote']]) {
      assert.equal(c.byKind[name], last.agents.filter((a) => a[6] === kind).length);
    }
    assert.equal(session.team(1).color, 0xE69F00);
  }
});

test('bad messages are dropped and counted; the session keeps going', () => {
  const s = V.streams[0];
  const session = new SpectatorSession();
  // A snapshot before any Welcome.
  assert.equal(session.handle(Uint8Array.of(2, ...bytes(s.datagrams[0].hex))), null);
  assert.equal(session.drops.unknown_session, 1);
  session.handle(P.wsControl(bytes(s.welcome)));
  // Garbage, an unknown channel, a datagram for another session, a delta with no baseline.
  session.handle(Uint8Array.of(1, 0xff));
  session.handle(Uint8Array.of(9, 1, 2, 3));
  const other = bytes(s.datagrams[0].hex);
  other[1] ^= 1;
  session.handle(Uint8Array.of(2, ...other));
  const delta = s.datagrams.find((d) => d.complete && !d.complete.full);
  session.handle(Uint8Array.of(2, ...bytes(delta.hex)));
  assert.deepEqual(session.drops,
    { unknown_session: 2, truncated: 1, bad_channel: 1, no_baseline: 1 });
  assert.equal(session.dropped, 5);
  // Two snapshot datagrams failed in a row: the page would start a new session; this one still
  // decodes what it is given.
  assert.equal(session.restart?.kind, 'stream');
  // And the stream still decodes from its start.
  let snapshots = 0;
  for (const d of s.datagrams) if (session.handle(Uint8Array.of(2, ...bytes(d.hex))) === 'snapshot') ++snapshots;
  assert.equal(snapshots, s.datagrams.filter((d) => d.complete).length);
});

test('damaged parts fail with the C++ drop reason, or decode to the same agents', () => {
  let errors = 0, total = 0;
  for (const g of V.damagedParts) {
    const s = V.streams.find((x) => x.name === g.stream);
    const w = welcomeOf(s);
    const q = new P.Quantization(w.scene, w.tickRate);
    const baseline = g.baseline && { tick: g.baseline.tick, agents: g.baseline.agents.map(agentOf) };
    for (const c of g.cases) {
      ++total;
      const got = verdict(() => P.decodePart(q, baseline, bytes(c.hex)).agents);
      if (c.error) {
        assert.deepEqual(got, { error: c.error }, c.hex);
        ++errors;
      } else {
        assert.deepEqual(got, { message: c.agents.map(agentOf) }, c.hex);
      }
    }
  }
  assert.ok(total >= 200 && errors > total / 2, `${errors} of ${total}`);
});

test('events set the mode and the scores; a new round starts them again', () => {
  const session = new SpectatorSession();
  const event = (kind, agentId, value, text) => {
    // Event: kind u8, tick u32, agent_id u32, value i32, text str
    const t = new TextEncoder().encode(text);
    const body = new Uint8Array(1 + 13 + 2 + t.length);
    const dv = new DataView(body.buffer);
    body[0] = P.MessageType.Event;
    body[1] = kind;
    dv.setUint32(2, 10, true);
    dv.setUint32(6, agentId, true);
    dv.setInt32(10, value, true);
    dv.setUint16(14, t.length, true);
    body.set(t, 16);
    const frame = new Uint8Array(4 + body.length);
    new DataView(frame.buffer).setUint32(0, body.length, true);
    frame.set(body, 4);
    return P.wsControl(frame);
  };
  session.handle(event(P.EventKind.ModeChange, 0, 1, 'herding'));
  session.handle(event(P.EventKind.Score, 2, 5, 'Sky blue'));
  session.handle(event(P.EventKind.Score, 1, 3, 'Orange'));
  assert.deepEqual(session.mode, { value: 1, name: 'herding' });
  assert.deepEqual([...session.scores], [[2, 5], [1, 3]]);
  session.handle(event(P.EventKind.RoundStarted, 0, 2, ''));
  assert.equal(session.scores.size, 0);
  session.handle(event(P.EventKind.Score, 0, 9, 'no team'));  // team 0 is none: ignored
  session.handle(event(P.EventKind.AgentAppeared, 7, 0, ''));  // counted, not listed
  session.handle(event(P.EventKind.ModeChange, 0, 2, ''));
  assert.equal(session.scores.size, 0);
  assert.deepEqual(session.eventLines, ['mode: herding', 'round 2 started', 'mode: mode 2']);
  assert.equal(session.dropped, 0);
});

test('a refusal is kept for the page to show: code, its name and the reason', () => {
  const reject = V.control.frames.find((f) => f.expect.message?.type === 'reject' &&
    f.expect.message.code === P.RejectCode.VersionMismatch);
  const session = new SpectatorSession();
  assert.equal(session.handle(P.wsControl(bytes(reject.hex))), 'reject');
  assert.deepEqual(session.rejected, { code: 0, codeName: 'version mismatch',
    reason: reject.expect.message.reason });
  const bye = V.control.frames.find((f) => f.expect.message?.type === 'bye' &&
    f.expect.message.reason === P.ByeReason.SlowReader);
  assert.equal(session.handle(P.wsControl(bytes(bye.hex))), 'bye');
  assert.deepEqual(session.bye, { reason: 4, reasonName: 'slow reader', text: 'too slow' });
});

// ---- When the page gives a connection up -------------------------------------------------

const datagramMsg = (d) => Uint8Array.of(P.Channel.Datagram, ...bytes(d.hex));

// The stream's snapshots: for each, its datagrams' indices and seqs.
function snapshotsOf(s) {
  const out = [];
  let first = 0;
  s.datagrams.forEach((d, i) => {
    if (!d.complete) return;
    out.push({ from: first, to: i, seq: d.complete.seq,
      baselineSeq: baselineSeqOf(bytes(d.hex)) });
    first = i + 1;
  });
  return out;
}

// The first snapshot k (not the stream's first) whose successor is coded against it.
function neededSnapshot(s) {
  const snaps = snapshotsOf(s);
  const k = snaps.findIndex((x, i) => i > 0 && snaps[i + 1]?.baselineSeq === x.seq);
  assert.ok(k > 0, `${s.name} has a snapshot the next one needs`);
  return { snaps, k };
}

// Feeds the stream, `change(i, d)` deciding what each datagram becomes (null: never arrives);
// returns what the session made of it.
function feed(s, change) {
  const session = new SpectatorSession();
  assert.equal(session.handle(P.wsControl(bytes(s.welcome))), 'welcome');
  const results = [];
  s.datagrams.forEach((d, i) => {
    const m = change(i, datagramMsg(d));
    if (m) results.push({ i, what: session.handle(m) });
  });
  return { session, results };
}

test('a snapshot lost on the way leaves later deltas without a baseline: the session restarts', () => {
  for (const s of V.streams) {
    const { snaps, k } = neededSnapshot(s);
    const lost = snaps[k];
    const { session, results } = feed(s, (i, m) => (i >= lost.from && i <= lost.to ? null : m));
    const restarts = results.filter((r) => r.what === 'restart');
    assert.equal(restarts.length, 1, `${s.name}: asked once`);
    assert.equal(session.restart.kind, 'stream');
    assert.match(session.restart.message, /no_baseline/);
    // At the next snapshot's first datagram: the stall is noticed at once, not after a while.
    assert.equal(restarts[0].i, snaps[k + 1].from, s.name);
    assert.ok(session.drops.no_baseline >= 1);
  }
});

test('a snapshot the page fails to decode: the session restarts', () => {
  for (const s of V.streams) {
    const { snaps, k } = neededSnapshot(s);
    const bad = snaps[k].to;  // its last part, cut short
    const { session, results } = feed(s, (i, m) => (i === bad ? m.subarray(0, m.length - 6) : m));
    assert.equal(results.find((r) => r.i === bad).what, null, 'the cut part is dropped');
    assert.ok(session.dropped >= 1);
    const first = results.find((r) => r.what === 'restart');
    assert.equal(first?.i, snaps[k + 1].from, `${s.name}: the cut part is ${bad}`);
    assert.equal(session.restart.kind, 'stream');
  }
});

test('bad datagrams the stream does not need, not in a row, are dropped; no restart', () => {
  for (const s of V.streams) {
    const other = bytes(s.datagrams[3].hex);
    other[1] ^= 1;  // another session's: FAILED_SNAPSHOTS_IN_ROW - 1 of them do no harm
    assert.equal(FAILED_SNAPSHOTS_IN_ROW, 2);
    const session = new SpectatorSession();
    session.handle(P.wsControl(bytes(s.welcome)));
    let snapshots = 0;
    s.datagrams.forEach((d, i) => {
      if (i === 5 || i === 9) {
        assert.equal(session.handle(Uint8Array.of(P.Channel.Datagram, ...other)), null);
      }
      if (session.handle(datagramMsg(d)) === 'snapshot') ++snapshots;
    });
    assert.deepEqual(session.drops, { unknown_session: 2 });
    assert.equal(session.restart, null);
    assert.equal(snapshots, s.datagrams.filter((d) => d.complete).length);
  }
});

test('a silent server is given up after SILENCE_MS; any message keeps it alive', () => {
  let t = 1000;
  const session = new SpectatorSession({ now: () => t });
  const s = V.streams[0];
  // Silence counts from the connection's start: a socket that never answers is given up too.
  t += SILENCE_MS - 1;
  assert.equal(session.check(), null);
  assert.equal(session.handle(P.wsControl(bytes(s.welcome))), 'welcome');
  t += SILENCE_MS - 1;
  assert.equal(session.check(), null);
  session.handle(Uint8Array.of(1, 0xff));  // garbage is dropped, but the server is there
  assert.equal(session.dropped, 1);
  t += SILENCE_MS - 1;
  assert.equal(session.check(), null);
  t += 1;
  assert.equal(session.check(), 'restart');
  assert.equal(session.restart.kind, 'silent');
  assert.match(session.restart.message, /nothing from the server for 5\.0 s/);
  t += 10_000;
  assert.equal(session.check(), null, 'asked once');
});

// The stream's Welcome with `patch(bytes, view, rectOffset)` applied.
function patchedWelcome(s, patch) {
  const b = bytes(s.welcome);
  const dv = new DataView(b.buffer);
  // frame length u32, type u8, session u32, role u8 (9), tick and snapshot rate, udp port,
  // encrypted u8 (16), budget u32, token expiry u64, token, session key, then the scene name.
  const nameAt = 17 + 4 + 8 + P.TOKEN_BYTES + P.SESSION_KEY_BYTES;
  patch(b, dv, nameAt + 2 + dv.getUint16(nameAt, true));
  return b;
}

test('a Welcome the page cannot use is dropped and the connection given up', () => {
  const s = V.streams[0];
  const cases = [
    ['encrypted', (b) => { b[16] = 1; }, /encrypted/],
    ['a player', (b) => { b[9] = P.Role.Player; }, /role 1, not a spectator/],
    ['bounds 1 km wide', (b, dv, rect) => {
      dv.setFloat32(rect + 8, dv.getFloat32(rect, true) + 1000, true);
    }, /cannot be quantized/],
  ];
  for (const [what, patch, message] of cases) {
    const w = patchedWelcome(s, patch);
    assert.equal(P.decodeFrame(w).type, 'welcome', `${what}: a well-formed Welcome`);
    const session = new SpectatorSession();
    assert.equal(session.handle(P.wsControl(w)), 'restart', what);
    assert.equal(session.welcome, null);
    assert.deepEqual(session.drops, { bad_value: 1 });
    assert.equal(session.restart.kind, 'welcome');
    assert.match(session.restart.message, message);
    assert.match(session.lastError, message);
    // Its snapshots are of no use either.
    assert.equal(session.handle(datagramMsg(s.datagrams[0])), null);
  }
  // Unpatched, the same bytes are accepted.
  assert.equal(new SpectatorSession().handle(P.wsControl(patchedWelcome(s, () => {}))), 'welcome');
});

test('the WebSocket URL sits next to the page, wss: under https:', () => {
  assert.equal(wsUrlFor('http://127.0.0.1:8080/'), 'ws://127.0.0.1:8080/ws');
  assert.equal(wsUrlFor('https://show.example/throng/?x=1#top'), 'wss://show.example/throng/ws');
  assert.equal(wsUrlFor('http://h/a/b/index.html'), 'ws://h/a/b/ws');
});
