// The JavaScript decoder (client/web/throng-protocol.mjs) against the C++ reference: every
// vector throng-web-vectors wrote (tests/web/web_vectors.cpp) decodes to what the C++ decoder
// read, field by field, and damaged bytes fail with the C++ decoder's drop reason; plus the
// test vectors printed in protocol/SPEC.md §9. Run by CTest (tests/web.cmake):
//   THRONG_WEB_VECTORS=build/.../web_vectors.json node --test tests/web/protocol.test.mjs

import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { test } from 'node:test';

import * as P from '../../client/web/throng-protocol.mjs';
import { SpectatorSession, helloMessage } from '../../client/web/spectator-session.mjs';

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
  // 9.8, 9.9
  assert.deepEqual(P.decodeFrame(bytes('29000000 09 0300 63616d 03000000 00401e18240a0600 0100 07000000 01 0000c03f 00000040 0000003f 000080be')),
    { type: 'track_set', camera: 'cam', sequence: 3, captureUnixUs: 1700000000000000,
      tracks: [{ id: 7, state: 1, x: 1.5, y: 2, vx: 0.5, vy: -0.25 }] });
  assert.deepEqual(P.decodeFrame(bytes('1c000000 05 01000000 07 00000000 00000040 00004040 0000c03f 00000000 0000')),
    { type: 'operator_command', requestId: 1, op: 7, arg: 0, x: 2, y: 3, radius: 1.5, value: 0, text: '' });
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
    // What the stream is meant to cover, so a generator change cannot quietly thin it out.
    assert.ok(completed >= 20 && deltas >= completed / 2, `${s.name}: ${completed} / ${deltas}`);
    assert.deepEqual([...kinds].sort(), [0, 1, 2]);
    assert.deepEqual([...flags].sort(), [1, 2, 4, 8]);
    assert.ok(teams.size >= 4);
    if (s.name === 'hall') assert.ok(multiPart >= completed / 2);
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
    const c = session.counts();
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
