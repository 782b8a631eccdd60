// Throng wire protocol, version 2, for JavaScript: the control frames (protocol/SPEC.md §3), the
// Snapshot datagram (§4.6), the whole snapshot codec's decoding side (§5: parts, range coder,
// adaptive Exp-Golomb, body grammar, kinematics, reassembly) and the WebSocket envelope
// (SPEC.md §11). A pure ES module: no dependencies, no DOM, no build step; the
// browser page and Node's test runner import the same file.
//
// Written from SPEC.md and checked against the C++ reference (protocol/src) by vectors that
// the reference encoder writes (tests/web/). Every check of SPEC §2, §3 and §5.10 throws a
// ProtocolError whose `reason` is the drop reason of §8 the C++ decoder returns for the same
// bytes, so a caller can drop the message, count it and carry on.
//
// Integers: u8 … u32 are exact Numbers. u64 fields become Numbers too (exact below 2^53, which
// every counter, time and packet number stays under for centuries). The codec's integer
// arithmetic (§5.4) stays below 2^51 (see Motion), so Numbers are exact there too.

export const PROTOCOL_VERSION = 2;
export const MAX_DATAGRAM_BYTES = 1200;
export const MAX_FRAME_BYTES = 256 * 1024;
export const MAX_NAME_BYTES = 64;
export const MAX_CREDENTIAL_BYTES = 128;
export const MAX_TEXT_BYTES = 1024;
export const MAX_TRACKS = 1024;
export const TOKEN_BYTES = 76;
export const SESSION_KEY_BYTES = 32;
export const NO_AGENT = 0xffffffff;
export const NO_TICK = 0xffffffff;
export const NO_BASELINE_SEQ = 0xffff;
export const HEADING_STEPS = 1024;

// §8, in order: ServerStats' drop counters use these indices.
export const DROP_REASONS = Object.freeze([
  'truncated', 'oversized', 'bad_type', 'bad_value', 'bad_version', 'bad_mac', 'bad_token',
  'expired_token', 'wrong_address', 'replayed', 'unknown_session', 'no_baseline', 'not_allowed',
  'not_vision',
]);

export const Role = Object.freeze({ Spectator: 0, Player: 1, Operator: 2, Vision: 3 });
export const RejectCode = Object.freeze({
  VersionMismatch: 0, ServerFull: 1, BadCredentials: 2, BadRequest: 3, ShuttingDown: 4,
});
export const REJECT_CODE_NAMES = Object.freeze([
  'version mismatch', 'server full', 'bad credentials', 'bad request', 'shutting down',
]);
export const EventKind = Object.freeze({
  AgentAppeared: 0, AgentLost: 1, TrackAppeared: 2, TrackLost: 3, Score: 4, ModeChange: 5,
  LeaderAssigned: 6, Notice: 7, RoundStarted: 8, RoundEnded: 9, Ghost: 10, ExitFlow: 11,
});
export const ByeReason = Object.freeze({
  Normal: 0, Timeout: 1, Kicked: 2, ShuttingDown: 3, SlowReader: 4,
});
export const BYE_REASON_NAMES = Object.freeze([
  'normal', 'timeout', 'kicked', 'shutting down', 'slow reader',
]);
export const WireKind = Object.freeze({ Virtual: 0, Tracked: 1, Remote: 2 });
export const Flag = Object.freeze({ Leader: 1, Player: 2, HeadingFree: 4, Ghost: 8 });
const KNOWN_FLAGS = 15;
const MAX_WIRE_KIND = 2;

// Control frame types (§3.1): the C++ ControlMessage variant index + 1.
export const MessageType = Object.freeze({
  Hello: 1, Welcome: 2, Reject: 3, Event: 4, OperatorCommand: 5, OperatorResult: 6,
  ServerStats: 7, Bye: 8, TrackSet: 9,
});

// WebSocket envelope (SPEC.md §11.2): each binary message is one channel byte, then one
// control frame or one datagram, unchanged.
export const Channel = Object.freeze({ Control: 0x01, Datagram: 0x02 });
// The largest message the server sends (a Welcome with a large scene: one whole frame) and
// the largest it accepts from a client (§11.4), the channel byte included.
export const MAX_SERVER_WS_MESSAGE_BYTES = 1 + 4 + MAX_FRAME_BYTES;
export const MAX_CLIENT_WS_MESSAGE_BYTES = 64 * 1024;

// A failed check: `reason` is one of DROP_REASONS (or 'bad_channel' for the envelope).
export class ProtocolError extends Error {
  constructor(reason, message) {
    super(`${reason}: ${message}`);
    this.name = 'ProtocolError';
    this.reason = reason;
  }
}
const fail = (reason, message) => { throw new ProtocolError(reason, message); };

// ---- Bytes (§2) ---------------------------------------------------------------------------

// WHATWG's fatal UTF-8 decoder rejects exactly what RFC 3629 forbids (overlong forms,
// surrogates, > U+10FFFF); ignoreBOM keeps a leading U+FEFF as a character, as C++ does.
const utf8Decoder = new TextDecoder('utf-8', { fatal: true, ignoreBOM: true });
const utf8Encoder = new TextEncoder();

// Reads little-endian fields. As the C++ ByteReader: a read past the end marks the reader
// failed and returns 0, so a decoder reads every field and checks once.
class Reader {
  constructor(bytes) {
    this.bytes = bytes;
    this.view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    this.pos = 0;
    this.failed = false;
    this.bad = false;  // a value out of range seen (BadValue unless Truncated)
  }
  remaining() { return this.bytes.length - this.pos; }
  take(n) {
    if (this.failed || this.remaining() < n) {
      this.failed = true;
      return -1;
    }
    const at = this.pos;
    this.pos += n;
    return at;
  }
  u8() { const at = this.take(1); return at < 0 ? 0 : this.bytes[at]; }
  u16() { const at = this.take(2); return at < 0 ? 0 : this.view.getUint16(at, true); }
  u32() { const at = this.take(4); return at < 0 ? 0 : this.view.getUint32(at, true); }
  i32() { const at = this.take(4); return at < 0 ? 0 : this.view.getInt32(at, true); }
  u64() { const at = this.take(8); return at < 0 ? 0 : Number(this.view.getBigUint64(at, true)); }
  f32() { const at = this.take(4); return at < 0 ? 0 : this.view.getFloat32(at, true); }
  raw(n) { const at = this.take(n); return at < 0 ? new Uint8Array(n) : this.bytes.slice(at, at + n); }
  // str(N): u16 length ≤ N, then UTF-8. Over N counts as a failed read (Truncated), as in C++.
  str(max) {
    const n = this.u16();
    if (this.failed || n > max || this.remaining() < n) {
      this.failed = true;
      return '';
    }
    const at = this.take(n);
    try {
      return utf8Decoder.decode(this.bytes.subarray(at, at + n));
    } catch {
      this.bad = true;
      return '';
    }
  }
  finite(...values) {
    if (!values.every(Number.isFinite)) this.bad = true;
  }
  // §2: missing bytes are Truncated, a bad value or trailing bytes BadValue.
  finish(what) {
    if (this.failed) fail('truncated', `${what} ends before its fields do`);
    if (this.bad) fail('bad_value', `${what} has a field out of range`);
    if (this.remaining() !== 0) fail('bad_value', `${what} has ${this.remaining()} trailing bytes`);
  }
}

class Writer {
  constructor() { this.out = []; }
  u8(v) { this.out.push(v & 0xff); }
  u16(v) { this.u8(v); this.u8(v >>> 8); }
  u32(v) { for (let i = 0; i < 4; ++i) this.u8(v >>> (8 * i)); }
  str(s, max) {
    const b = utf8Prefix(utf8Encoder.encode(s), max);
    this.u16(b.length);
    for (const c of b) this.out.push(c);
  }
  bytes() { return Uint8Array.from(this.out); }
}

// The longest prefix of UTF-8 `b` of at most `max` bytes that does not cut a character.
function utf8Prefix(b, max) {
  if (b.length <= max) return b;
  let end = max;
  while (end > 0 && (b[end] & 0xc0) === 0x80) --end;
  return b.subarray(0, end);
}

// ---- Control frames (§3) ------------------------------------------------------------------

// One frame: u32 length (of type + body), u8 type, body.
function frame(type, body) {
  const out = new Uint8Array(5 + body.length);
  new DataView(out.buffer).setUint32(0, 1 + body.length, true);
  out[4] = type;
  out.set(body, 5);
  return out;
}

// §3.2. Strings are cut at a character boundary to their limits, as the C++ encoder does.
export function encodeHello({ version = PROTOCOL_VERSION, role = Role.Spectator, name = '',
  credentials = '' } = {}) {
  const w = new Writer();
  w.u16(version);
  w.u8(role);
  w.str(name, MAX_NAME_BYTES);
  w.str(credentials, MAX_CREDENTIAL_BYTES);
  return frame(MessageType.Hello, w.bytes());
}

// §3.9.
export function encodeBye({ reason = ByeReason.Normal, text = '' } = {}) {
  const w = new Writer();
  w.u8(reason);
  w.str(text, MAX_TEXT_BYTES);
  return frame(MessageType.Bye, w.bytes());
}

function readHello(r) {
  const m = { type: 'hello', version: r.u16() };
  if (r.failed) fail('truncated', 'Hello ends before its version');
  // Only the version is fixed forever (§3.2): another version's Hello is returned unread.
  if (m.version !== PROTOCOL_VERSION) return m;
  m.role = r.u8();
  if (m.role > Role.Vision) r.bad = true;
  m.name = r.str(MAX_NAME_BYTES);
  m.credentials = r.str(MAX_CREDENTIAL_BYTES);
  r.finish('Hello');
  return m;
}

function readRect(r) {
  const v = [r.f32(), r.f32(), r.f32(), r.f32()];
  r.finite(...v);
  return v;
}

function readWelcome(r) {
  const m = { type: 'welcome' };
  m.sessionId = r.u32();
  m.role = r.u8();
  m.tickRate = r.u16();
  m.snapshotRate = r.u16();
  m.udpPort = r.u16();
  const encrypted = r.u8();
  if (m.role > Role.Vision || encrypted > 1 || m.tickRate === 0 || m.snapshotRate === 0) {
    r.bad = true;
  }
  m.encrypted = encrypted === 1;
  m.budgetBps = r.u32();
  m.tokenExpiryUnixMs = r.u64();
  m.token = r.raw(TOKEN_BYTES);
  m.sessionKey = r.raw(SESSION_KEY_BYTES);
  const s = { name: r.str(MAX_NAME_BYTES), walls: [], zones: [], teams: [] };
  [s.minX, s.minY, s.maxX, s.maxY] = readRect(r);
  if (!(s.minX < s.maxX) || !(s.minY < s.maxY)) r.bad = true;
  // Counts are checked against the bytes left before anything is built for them.
  const nw = r.u16();
  if (r.failed || r.remaining() < nw * 16) fail('truncated', `Welcome: ${nw} walls do not fit`);
  for (let i = 0; i < nw; ++i) {
    const [ax, ay, bx, by] = readRect(r);
    s.walls.push({ ax, ay, bx, by });
  }
  const nz = r.u16();
  if (r.failed || r.remaining() < nz * 18) fail('truncated', `Welcome: ${nz} zones do not fit`);
  for (let i = 0; i < nz; ++i) {
    const name = r.str(MAX_NAME_BYTES);
    const [minX, minY, maxX, maxY] = readRect(r);
    s.zones.push({ name, minX, minY, maxX, maxY });
  }
  const nt = r.u8();
  if (r.failed || r.remaining() < nt * 7) fail('truncated', `Welcome: ${nt} teams do not fit`);
  for (let i = 0; i < nt; ++i) {
    const id = r.u8();
    const name = r.str(MAX_NAME_BYTES);
    const color = r.u32();
    if (id === 0 || color > 0xffffff) r.bad = true;
    s.teams.push({ id, name, color });
  }
  m.scene = s;
  r.finish('Welcome');
  return m;
}

function readReject(r) {
  const m = { type: 'reject', code: r.u8() };
  if (m.code > RejectCode.ShuttingDown) r.bad = true;
  m.reason = r.str(MAX_TEXT_BYTES);
  r.finish('Reject');
  return m;
}

function readEvent(r) {
  const m = { type: 'event', kind: r.u8(), tick: r.u32(), agentId: r.u32(), value: r.i32() };
  if (m.kind > EventKind.ExitFlow) r.bad = true;
  m.text = r.str(MAX_TEXT_BYTES);
  r.finish('Event');
  return m;
}

function readOperatorCommand(r) {
  const m = { type: 'operator_command', requestId: r.u32(), op: r.u8(), arg: r.i32() };
  if (m.op > 10) r.bad = true;  // 10 RelearnBackground is the last op
  [m.x, m.y, m.radius, m.value] = readRect(r);
  m.text = r.str(MAX_TEXT_BYTES);
  r.finish('OperatorCommand');
  return m;
}

function readOperatorResult(r) {
  const m = { type: 'operator_result', requestId: r.u32() };
  const ok = r.u8();
  if (ok > 1) r.bad = true;
  m.ok = ok === 1;
  m.message = r.str(MAX_TEXT_BYTES);
  r.finish('OperatorResult');
  return m;
}

function readServerStats(r) {
  const m = { type: 'server_stats', ticks: r.u64(), lateTicks: r.u64() };
  m.tickMsP50 = r.f32();
  m.tickMsP99 = r.f32();
  r.finite(m.tickMsP50, m.tickMsP99);
  m.clients = r.u32();
  m.datagramsIn = r.u64();
  m.datagramsOut = r.u64();
  m.bytesIn = r.u64();
  m.bytesOut = r.u64();
  m.encodes = r.u64();
  m.encodeCacheHits = r.u64();
  // A sender may know more or fewer reasons (§3.8): extra ones are skipped, missing ones 0.
  const n = r.u8();
  m.drops = new Array(DROP_REASONS.length).fill(0);
  for (let i = 0; i < n; ++i) {
    const d = r.u64();
    if (i < m.drops.length) m.drops[i] = d;
  }
  r.finish('ServerStats');
  return m;
}

function readBye(r) {
  const m = { type: 'bye', reason: r.u8() };
  if (m.reason > ByeReason.SlowReader) r.bad = true;
  m.text = r.str(MAX_TEXT_BYTES);
  r.finish('Bye');
  return m;
}

function readTrackSet(r) {
  const m = { type: 'track_set', camera: r.str(MAX_NAME_BYTES), sequence: r.u32() };
  m.captureUnixUs = r.u64();
  const n = r.u16();
  if (r.failed) fail('truncated', 'TrackSet ends before its count');
  if (n > MAX_TRACKS) fail('bad_value', `TrackSet: ${n} tracks, at most ${MAX_TRACKS}`);
  if (r.remaining() < n * 21) fail('truncated', `TrackSet: ${n} tracks do not fit`);
  m.tracks = [];
  for (let i = 0; i < n; ++i) {
    const t = { id: r.u32(), state: r.u8() };
    if (t.state > 2) r.bad = true;
    [t.x, t.y, t.vx, t.vy] = readRect(r);
    m.tracks.push(t);
  }
  r.finish('TrackSet');
  return m;
}

const readers = [null, readHello, readWelcome, readReject, readEvent, readOperatorCommand,
  readOperatorResult, readServerStats, readBye, readTrackSet];

// One frame body: the type byte and what follows (no length prefix). Returns the message as
// an object with a `type` name; throws ProtocolError.
export function decodeMessage(typeAndBody) {
  if (typeAndBody.length === 0) fail('truncated', 'empty frame');
  if (typeAndBody.length > MAX_FRAME_BYTES) fail('oversized', 'frame over the cap');
  const read = readers[typeAndBody[0]];
  if (!read) fail('bad_type', `unknown message type ${typeAndBody[0]}`);
  return read(new Reader(typeAndBody.subarray(1)));
}

// A whole frame, length prefix included, that must be exactly `bytes` long (one frame per
// WebSocket message).
export function decodeFrame(bytes) {
  if (bytes.length < 4) fail('truncated', 'frame shorter than its length prefix');
  const len = new DataView(bytes.buffer, bytes.byteOffset, 4).getUint32(0, true);
  if (len > MAX_FRAME_BYTES) fail('oversized', `frame of ${len} bytes`);
  if (bytes.length - 4 < len) fail('truncated', `frame says ${len} bytes, has ${bytes.length - 4}`);
  if (bytes.length - 4 > len) fail('bad_value', `frame says ${len} bytes, has ${bytes.length - 4}`);
  return decodeMessage(bytes.subarray(4));
}

// ---- WebSocket envelope -------------------------------------------------------------------

// Wraps a control frame for the WebSocket.
export function wsControl(frameBytes) {
  const out = new Uint8Array(1 + frameBytes.length);
  out[0] = Channel.Control;
  out.set(frameBytes, 1);
  return out;
}

// Splits a binary WebSocket message from the server: { channel: 'control', message } or
// { channel: 'datagram', bytes } (the datagram unparsed: its reader needs the session).
export function parseWsMessage(bytes) {
  if (bytes.length === 0) fail('truncated', 'empty WebSocket message');
  if (bytes.length > MAX_SERVER_WS_MESSAGE_BYTES) {
    fail('oversized', `a WebSocket message of ${bytes.length} bytes`);
  }
  const body = bytes.subarray(1);
  if (bytes[0] === Channel.Control) return { channel: 'control', message: decodeFrame(body) };
  if (bytes[0] === Channel.Datagram) return { channel: 'datagram', bytes: body };
  return fail('bad_channel', `unknown channel 0x${bytes[0].toString(16)}`);
}

// ---- Snapshot datagram (§4.1, §4.6) -------------------------------------------------------

export const SNAPSHOT_HEADER_BYTES = 25;

// A plain Snapshot datagram: the 25-byte header and the part it carries (a view, not a copy).
// `sessionId`, when given, must match (the client's check of §4.7: UnknownSession).
export function parseSnapshotDatagram(d, sessionId) {
  if (d.length > MAX_DATAGRAM_BYTES) fail('oversized', `datagram of ${d.length} bytes`);
  if (d.length < 13) fail('truncated', 'datagram shorter than its header');
  if (d[0] < 1 || d[0] > 6) fail('bad_type', `unknown datagram type ${d[0]}`);
  const r = new Reader(d);
  const type = r.u8();
  const h = { sessionId: r.u32(), packet: r.u64() };
  if (sessionId !== undefined && h.sessionId !== sessionId) {
    fail('unknown_session', `datagram for session ${h.sessionId}, ours is ${sessionId}`);
  }
  if (type !== 4) fail('bad_type', `datagram type ${type} is not a Snapshot`);
  if (d.length < SNAPSHOT_HEADER_BYTES) fail('truncated', 'Snapshot shorter than its header');
  h.seq = r.u16();
  h.baselineSeq = r.u16();
  h.ackPacket = r.u64();
  h.part = d.subarray(SNAPSHOT_HEADER_BYTES);
  if (h.part.length === 0) fail('truncated', 'Snapshot without a part');
  return h;
}

// §6.1: a is newer than b.
export function seqNewer(a, b) {
  return a !== b && ((a - b) & 0xffff) < 0x8000;
}

// ---- Quantization (§5.1) ------------------------------------------------------------------

// Round half away from zero for v ≥ 0, exact (Math.round rounds halves up, and v + 0.5 can
// round in binary64).
function roundPositive(v) {
  const f = Math.floor(v);
  return v - f >= 0.5 ? f + 1 : f;
}

// Largest quantized coordinate of an axis from lo to hi (f32 values, m).
function extentCm(lo, hi) {
  const v = (hi - lo) * 100;
  if (!(v > 0)) return 0;
  return Math.min(roundPositive(v), 65535);
}

const bitWidth = (v) => 32 - Math.clz32(v);

// The mapping the scene bounds and the tick rate fix; `bounds` as Welcome's scene.
export class Quantization {
  constructor({ minX, minY, maxX, maxY }, tickRate) {
    Object.assign(this, { minX, minY, maxX, maxY, tickRate });
    this.maxXWire = extentCm(minX, maxX);
    this.maxYWire = extentCm(minY, maxY);
    this.xBits = bitWidth(this.maxXWire);
    this.yBits = bitWidth(this.maxYWire);
  }
  valid() {
    const { minX, minY, maxX, maxY, tickRate } = this;
    if (![minX, minY, maxX, maxY].every(Number.isFinite)) return false;
    if (!(minX < maxX) || !(minY < maxY) || !(tickRate > 0)) return false;
    return (maxX - minX) * 100 < 65535.5 && (maxY - minY) * 100 < 65535.5;
  }
  // Wire → metres, m/s, radians.
  xOf(a) { return Math.fround(this.minX + a.x / 100); }
  yOf(a) { return Math.fround(this.minY + a.y / 100); }
  static vOf(v) { return v / 50; }
  static headingRadOf(a) { return (2 * Math.PI * (a.heading & 1023)) / 1024; }
}

// ---- heading_of (§5.3) --------------------------------------------------------------------

// T[k] = round(tan((k + ½) · 2π / 1024) · 2^16), as printed in protocol/src/quantize.cpp.
const TAN_STEPS = Uint32Array.from([
  201, 603, 1005, 1408, 1810, 2213, 2615, 3018, 3421, 3825, 4228, 4632, 5036, 5441, 5846, 6252,
  6658, 7064, 7471, 7879, 8287, 8696, 9106, 9516, 9927, 10339, 10751, 11165, 11579, 11994, 12410,
  12827, 13245, 13664, 14084, 14506, 14928, 15352, 15776, 16202, 16630, 17058, 17489, 17920,
  18353, 18787, 19223, 19661, 20100, 20541, 20983, 21427, 21873, 22321, 22771, 23223, 23676,
  24132, 24590, 25049, 25511, 25975, 26442, 26911, 27382, 27855, 28331, 28810, 29291, 29775,
  30261, 30751, 31243, 31738, 32236, 32736, 33240, 33748, 34258, 34772, 35289, 35809, 36333,
  36861, 37392, 37927, 38465, 39008, 39555, 40105, 40660, 41219, 41782, 42350, 42923, 43500,
  44081, 44668, 45259, 45856, 46457, 47064, 47676, 48294, 48917, 49546, 50181, 50822, 51469,
  52122, 52782, 53448, 54121, 54801, 55488, 56182, 56883, 57592, 58309, 59033, 59766, 60506,
  61255, 62013, 62780, 63556, 64341, 65135,
]);

// s(t): how many entries of T are ≤ t (binary search).
function octantSteps(num, den) {
  const t = Math.floor((num * 65536) / den);  // exact: num · 2^16 < 2^32, den < 2^16
  let lo = 0, hi = TAN_STEPS.length;
  while (lo < hi) {
    const mid = (lo + hi) >>> 1;
    if (TAN_STEPS[mid] <= t) lo = mid + 1; else hi = mid;
  }
  return lo;
}

export function headingOf(vx, vy) {
  const ax = Math.abs(vx), ay = Math.abs(vy);
  if (ax === 0 && ay === 0) return 0;
  const a = ay <= ax ? octantSteps(ay, ax) : 256 - octantSteps(ax, ay);
  let h;
  if (vx >= 0 && vy >= 0) h = a;
  else if (vx < 0 && vy >= 0) h = 512 - a;
  else if (vx < 0) h = 512 + a;
  else h = 1024 - a;
  return h & 1023;
}

// ---- Kinematics (§5.4) --------------------------------------------------------------------

// ⌊x / y⌋ for integers 0 ≤ x, 1 ≤ y, x · y-sized products below 2^53: the float quotient
// corrected by one either way.
function floorDiv(x, y) {
  let q = Math.floor(x / y);
  while (q * y > x) --q;
  while ((q + 1) * y <= x) ++q;
  return q;
}

// round(a / b), b > 0: ⌊(2|a| + b) / (2b)⌋ with the sign of a.
function roundDiv(a, b) {
  const m = floorDiv(2 * Math.abs(a) + b, 2 * b);
  return a < 0 ? -m : m;
}

const clamp = (v, lo, hi) => (v < lo ? lo : v > hi ? hi : v);
const GAIN_TICKS = 1024;
const VELOCITY_FILTER_HZ = 30;

// One snapshot's tick interval: predict_position and derive_velocity for its kept agents.
// Magnitudes, so that Numbers are exact (< 2^53): predict's n = 2 · v · ticks < 2^49; derive's
// |m| ≤ 65535 · rate / (2 · ticks) + 1 and A = (30 · min(ticks, 1024))², so |m − v_b| · A ≤
// 65535² · 450 · 1024 + 32768 · 30720² < 2.1 · 10^15 < 2^51 (rate ≤ 65535).
export class Motion {
  constructor(ticks, tickRate) {
    this.ticks = ticks;
    this.rate = tickRate;
    const g = Math.min(ticks, GAIN_TICKS) * VELOCITY_FILTER_HZ;
    this.gainA = g * g;
    this.gainR = tickRate * tickRate;
  }
  // { p, remainder }: the position v predicts after `ticks`, clamped to 0 … 65535, and where
  // the exact prediction lay (in 1/rate cm).
  predict(p, v) {
    if (this.rate === 0) return { p, remainder: 0 };
    const n = 2 * v * this.ticks;
    const q = roundDiv(n, this.rate);
    return { p: clamp(p + q, 0, 65535), remainder: n - q * this.rate };
  }
  derive(vBase, displacementCm) {
    if (this.ticks === 0 || this.rate === 0) return vBase;
    const d = clamp(displacementCm, -65535, 65535);
    const m = roundDiv(d * this.rate, 2 * this.ticks);
    const step = roundDiv((m - vBase) * this.gainA, this.gainA + this.gainR);
    return clamp(vBase + step, -32768, 32767);
  }
}

export function predictPosition(p, v, ticks, tickRate) {
  return new Motion(ticks, tickRate).predict(p, v).p;
}
export function deriveVelocity(vBase, displacementCm, ticks, tickRate) {
  return new Motion(ticks, tickRate).derive(vBase, displacementCm);
}

// ---- Range coder (§5.6) and value models (§5.7) -------------------------------------------

// The probabilities of one part live in two typed arrays (p: of a 0 bit in 1/32768, n: bits
// seen), addressed by index: a part's ~1,800 models cost two allocations, not 1,800.
const PROB_HALF = 16384;
const MAX_COUNT = 62;
const TOP = 1 << 24;

// A value model: zero (1), exp[0 … 30], top[0 … 31], tree[0 … 56].
const VM_ZERO = 0, VM_EXP = 1, VM_TOP = 32, VM_TREE = 64, VM_SIZE = 121;
const treeOffset = (k) => (1 << k) - k - 1;

class RangeDecoder {
  constructor(bytes, probs) {
    this.bytes = bytes;
    this.pos = 0;
    this.overrun = false;
    this.range = 0xffffffff;
    this.code = 0;
    this.p = probs.p;
    this.n = probs.n;
    for (let i = 0; i < 4; ++i) this.code = ((this.code << 8) | this.next()) >>> 0;
  }
  next() {
    if (this.pos < this.bytes.length) return this.bytes[this.pos++];
    this.overrun = true;
    return 0;
  }
  normalize() {
    while (this.range < TOP) {
      this.range = (this.range * 256) >>> 0;
      this.code = ((this.code << 8) | this.next()) >>> 0;
    }
  }
  bit(i) {
    const p = this.p[i];
    const bound = (this.range >>> 15) * p;
    let b;
    if (this.code >= bound) {
      this.code -= bound;
      this.range -= bound;
      b = 1;
    } else {
      this.range = bound;
      b = 0;
    }
    // Adapt: s = ⌊log2(n + 2)⌋; towards the bit by 1/2^s; count up to 62.
    const n = this.n[i];
    const s = 31 - Math.clz32(n + 2);
    this.p[i] = b === 0 ? p + ((32768 - p) >>> s) : p - (p >>> s);
    if (n < MAX_COUNT) this.n[i] = n + 1;
    this.normalize();
    return b;
  }
  direct(count) {
    let v = 0;
    for (let i = 0; i < count; ++i) {
      this.range = this.range >>> 1;
      let b = 0;
      if (this.code >= this.range) {
        this.code -= this.range;
        b = 1;
      }
      v = v * 2 + b;
      this.normalize();
    }
    return v;
  }
  endedCleanly() {
    return !this.overrun && this.pos === this.bytes.length && this.code === 0;
  }
  // An unsigned value with the value model at `m` (§5.7).
  value(m) {
    if (this.bit(m + VM_ZERO) === 0) return 0;
    let k = 0;
    while (k < 31 && this.bit(m + VM_EXP + k) !== 0) ++k;
    if (k === 0) return 1;
    if (k <= 5) {
      const t = m + VM_TREE + treeOffset(k);
      let node = 1;
      for (let i = 0; i < k; ++i) node = node * 2 + this.bit(t + node - 1);
      return node;
    }
    let v = 2 ** k;
    v += this.bit(m + VM_TOP + k) * 2 ** (k - 1);
    return v + this.direct(k - 1);
  }
  // Zig-zag: 0, −1, 1, −2 … are 0, 1, 2, 3 ….
  signed(m) {
    const u = this.value(m);
    return u % 2 === 0 ? u / 2 : -(u + 1) / 2;
  }
}

// §5.8's models, laid out in one probability table.
const M = (() => {
  let at = 0;
  const probs = (n) => { const i = at; at += n; return i; };
  const values = (n) => { const i = at; at += n * VM_SIZE; return i; };
  const m = {
    addFollows: probs(2), removed: probs(1), held: probs(2), sameAttrs: probs(1),
    attrsChanged: probs(1), derived: probs(2),
    gap: values(1), kind: values(1), team: values(1), flags: values(1),
    dx: values(4), dy: values(4), dheading: values(1), vx: values(1), vy: values(1),
  };
  m.size = at;
  return m;
})();

function freshModels() {
  return { p: new Uint16Array(M.size).fill(PROB_HALF), n: new Uint8Array(M.size) };
}

// ---- Parts (§5.5) and the body grammar (§5.8) ---------------------------------------------

export const PART_HEADER_BYTES = 26;
export const MAX_ITEMS_PER_PART = 65535;

export function parsePartHeader(part) {
  if (part.length < PART_HEADER_BYTES + 4) fail('truncated', `part of ${part.length} bytes`);
  const r = new Reader(part);
  const h = { tick: r.u32(), baselineTick: r.u32(), tickTimeUs: r.u64(), index: r.u8(),
    count: r.u8(), idLo: r.u32(), idHi: r.u32() };
  if (h.count === 0 || h.index >= h.count || h.idLo > h.idHi) {
    fail('bad_value', `part header ${h.index}/${h.count} ids ${h.idLo} … ${h.idHi}`);
  }
  return h;
}

// The baseline agent as the encoder saw it (legal(), snapshot_model.hpp): in range.
function legal(a, q) {
  return { id: a.id, x: Math.min(a.x, q.maxXWire), y: Math.min(a.y, q.maxYWire), vx: a.vx,
    vy: a.vy, heading: a.heading & 1023, kind: a.kind > MAX_WIRE_KIND ? 0 : a.kind, team: a.team,
    flags: a.flags & KNOWN_FLAGS };
}

// The part's decoding state: the coder, the contexts and the first out-of-range value.
class PartDecoder {
  constructor(q, body, ticks) {
    this.q = q;
    this.d = new RangeDecoder(body, freshModels());
    this.mo = new Motion(ticks, q.tickRate);
    this.prevAdd = false;
    this.prevHeld = false;
    this.prev = { kind: 0, team: 0, flags: 0 };
    this.bad = null;  // what was out of range, or null
  }
  checked(v, lo, hi, what) {
    if (v < lo || v > hi) {
      this.bad ??= `${what} ${v} outside ${lo} … ${hi}`;
      return clamp(v, lo, hi);
    }
    return v;
  }
  attrs(t) {
    t.kind = this.checked(this.d.value(M.kind), 0, MAX_WIRE_KIND, 'kind');
    t.team = this.checked(this.d.value(M.team), 0, 255, 'team');
    t.flags = this.checked(this.d.value(M.flags), 0, KNOWN_FLAGS, 'flags');
  }
  heading(base, t) {
    let hasDerived = false;
    if ((t.flags & Flag.HeadingFree) === 0 && (t.vx !== 0 || t.vy !== 0)) {
      if (this.d.bit(M.derived + (base ? 1 : 0)) !== 0) {
        t.heading = headingOf(t.vx, t.vy);
        return;
      }
      hasDerived = true;
    }
    if (base && !hasDerived) {
      const dh = this.checked(this.d.signed(M.dheading), -512, 511, 'heading delta');
      t.heading = (base.heading + dh) & 1023;
    } else {
      t.heading = this.d.direct(10);
    }
  }
  add(firstId, lastId) {
    const d = this.d, q = this.q;
    const t = { id: this.checked(firstId + d.value(M.gap), firstId, lastId, 'id') };
    if (d.bit(M.sameAttrs) !== 0) {
      t.kind = this.prev.kind;
      t.team = this.prev.team;
      t.flags = this.prev.flags;
    } else {
      this.attrs(t);
    }
    t.vx = this.checked(d.signed(M.vx), -32768, 32767, 'vx');
    t.vy = this.checked(d.signed(M.vy), -32768, 32767, 'vy');
    t.x = this.checked(d.direct(q.xBits), 0, q.maxXWire, 'x');
    t.y = this.checked(d.direct(q.yBits), 0, q.maxYWire, 'y');
    this.heading(null, t);
    this.prevAdd = true;
    this.prev = t;
    return ordered(t);
  }
  // RESIDUAL(r) with the models at `models` (dx or dy): the coordinate, checked in 0 … hi.
  residual(models, pr, atRest, hi, what) {
    let model = 0, flip = false;
    if (!atRest) {
      const a = Math.abs(pr.remainder) * 6;
      let bucket = 0;
      while (bucket + 1 < 3 && a >= (bucket + 1) * this.mo.rate) ++bucket;
      model = 1 + bucket;
      flip = pr.remainder < 0;
    }
    const sent = this.d.signed(models + model * VM_SIZE);
    return this.checked(pr.p + (flip ? -sent : sent), 0, hi, what);
  }
  kept(b) {
    const d = this.d, mo = this.mo;
    this.prevAdd = false;
    if (d.bit(M.held + (this.prevHeld ? 1 : 0)) !== 0) {
      this.prevHeld = true;
      this.prev = b;
      return { ...b };
    }
    this.prevHeld = false;
    const t = { id: b.id };
    if (d.bit(M.attrsChanged) !== 0) {
      this.attrs(t);
    } else {
      t.kind = b.kind;
      t.team = b.team;
      t.flags = b.flags;
    }
    const atRest = b.vx === 0 && b.vy === 0;
    t.x = this.residual(M.dx, mo.predict(b.x, b.vx), atRest, this.q.maxXWire, 'x');
    t.y = this.residual(M.dy, mo.predict(b.y, b.vy), atRest, this.q.maxYWire, 'y');
    t.vx = mo.derive(b.vx, t.x - b.x);
    t.vy = mo.derive(b.vy, t.y - b.y);
    this.heading(b, t);
    this.prev = t;
    return ordered(t);
  }
}

// Agents always carry their fields in one order (one hidden class for the engine, and
// field-by-field comparisons in tests read naturally).
function ordered(t) {
  return { id: t.id, x: t.x, y: t.y, vx: t.vx, vy: t.vy, heading: t.heading, kind: t.kind,
    team: t.team, flags: t.flags };
}

// First index in sorted `agents` whose id ≥ id.
function lowerBound(agents, id) {
  let lo = 0, hi = agents.length;
  while (lo < hi) {
    const mid = (lo + hi) >>> 1;
    if (agents[mid].id < id) lo = mid + 1; else hi = mid;
  }
  return lo;
}

// Decodes one part against `baseline` (a view { tick, agents } or null for a full snapshot):
// { header, agents } with the target's agents in [idLo, idHi], sorted by id. Throws
// ProtocolError with the reason §5.10 names.
export function decodePart(q, baseline, part) {
  const h = parsePartHeader(part);
  if (!q.valid()) fail('bad_value', 'the scene bounds are no Quantization');
  const full = h.baselineTick === NO_TICK;
  if (!full && (!baseline || baseline.tick !== h.baselineTick)) {
    fail('no_baseline', `no view at tick ${h.baselineTick}`);
  }
  const base = full ? [] : baseline.agents;
  const ticks = full ? 0 : (h.tick - h.baselineTick) >>> 0;
  const pd = new PartDecoder(q, part.subarray(PART_HEADER_BYTES), ticks);
  const agents = [];
  let bi = lowerBound(base, h.idLo);
  let nextId = h.idLo;  // smallest id the next add may have
  for (let items = 0; ; ++items) {
    const hasBase = bi < base.length && base[bi].id <= h.idHi;
    const add = pd.d.bit(M.addFollows + (pd.prevAdd ? 1 : 0)) !== 0;
    if (!add && !hasBase) break;
    if (items >= MAX_ITEMS_PER_PART) fail('bad_value', 'more than 65,535 items in a part');
    if (add) {
      // 0xFFFFFFFF is no wire id: an add never takes it.
      const lastId = hasBase ? base[bi].id - 1 : Math.min(h.idHi, NO_AGENT - 1);
      if (nextId > lastId) fail('bad_value', `an add with no id left below ${lastId + 1}`);
      const t = pd.add(nextId, lastId);
      if (pd.bad) break;
      agents.push(t);
      nextId = t.id + 1;
    } else {
      const b = legal(base[bi++], q);
      nextId = b.id + 1;
      if (pd.d.bit(M.removed) !== 0) {
        pd.prevAdd = false;
      } else {
        const t = pd.kept(b);
        if (pd.bad) break;
        agents.push(t);
      }
    }
    if (pd.d.overrun) fail('truncated', 'the body ends before its agents do');
  }
  if (pd.d.overrun) fail('truncated', 'the body ends before its agents do');
  if (pd.bad) fail('bad_value', pd.bad);
  if (!pd.d.endedCleanly()) fail('bad_value', 'the body does not end where its coder does');
  return { header: h, agents };
}

// ---- Reassembly (§5.9) --------------------------------------------------------------------

// Joins every decoded part of one snapshot (any order) into its view { tick, tickTimeUs,
// agents }.
export function assemble(parts) {
  if (parts.length === 0) fail('bad_value', 'no parts');
  const sorted = [...parts].sort((a, b) => a.header.index - b.header.index);
  const first = sorted[0].header;
  if (sorted.length !== first.count) fail('bad_value', `${sorted.length} of ${first.count} parts`);
  const agents = [];
  for (let i = 0; i < sorted.length; ++i) {
    const h = sorted[i].header;
    if (h.index !== i || h.count !== first.count || h.tick !== first.tick ||
        h.baselineTick !== first.baselineTick || h.tickTimeUs !== first.tickTimeUs) {
      fail('bad_value', `part ${h.index} disagrees with part 0`);
    }
    const starts = i === 0 ? h.idLo === 0 : h.idLo === sorted[i - 1].header.idHi + 1;
    const last = i + 1 === sorted.length;
    if (!starts || h.idLo > h.idHi || (last && h.idHi !== NO_AGENT) ||
        (!last && h.idHi === NO_AGENT)) {
      fail('bad_value', `part ${i} does not tile the id space`);
    }
    for (const a of sorted[i].agents) {
      if (a.id < h.idLo || a.id > h.idHi) fail('bad_value', `agent ${a.id} outside part ${i}`);
      agents.push(a);
    }
  }
  for (let i = 1; i < agents.length; ++i) {
    if (agents[i - 1].id >= agents[i].id) fail('bad_value', 'agents out of id order');
  }
  return { tick: first.tick, tickTimeUs: first.tickTimeUs, agents };
}

// ---- The stream of one session ------------------------------------------------------------

// Snapshot datagrams of one session in, complete views out. The WebSocket is reliable and
// ordered, so this needs no acks: it keeps the views of the last KEPT_VIEWS snapshots by seq
// (the server codes against one of the last 32 it sent) and the parts of snapshots not yet
// complete. Errors throw ProtocolError; the receiver stays usable.
export class SnapshotReceiver {
  static KEPT_VIEWS = 32;
  static MAX_PENDING = 8;

  constructor(q, sessionId) {
    this.q = q;
    this.sessionId = sessionId;
    this.views = new Map();  // seq → view, oldest first
    this.pending = new Map();  // seq → { baselineSeq, baseline, first, parts[], have Set }
  }

  // Returns the completed view (with its seq) when this datagram completes a snapshot, else
  // null.
  onDatagram(bytes) {
    const h = parseSnapshotDatagram(bytes, this.sessionId);
    const ph = parsePartHeader(h.part);
    // The datagram's baseline_seq and the part's baseline_tick must tell the same story:
    // baseline_seq 0xFFFF is "none" and never a snapshot's seq (SPEC §6.1), so it goes with a
    // full part only (as client/net's snapshot_receiver.cpp rules).
    const full = ph.baselineTick === NO_TICK;
    if (full !== (h.baselineSeq === NO_BASELINE_SEQ)) {
      fail('bad_value', full ? 'a full part in a datagram that names a baseline'
        : 'a delta part in a datagram whose baseline_seq is 0xFFFF (none)');
    }
    let p = this.pending.get(h.seq);
    if (!p) {
      let baseline = null;
      if (!full) {
        baseline = this.views.get(h.baselineSeq);
        if (!baseline || baseline.tick !== ph.baselineTick) {
          fail('no_baseline', `no snapshot ${h.baselineSeq} at tick ${ph.baselineTick}`);
        }
      }
      if (this.pending.size >= SnapshotReceiver.MAX_PENDING) {
        this.pending.delete(this.pending.keys().next().value);  // the oldest gives way
      }
      p = { baselineSeq: h.baselineSeq, baseline, first: ph, parts: [], have: new Set() };
      this.pending.set(h.seq, p);
    } else if (p.baselineSeq !== h.baselineSeq || p.first.tick !== ph.tick ||
               p.first.baselineTick !== ph.baselineTick || p.first.count !== ph.count ||
               p.first.tickTimeUs !== ph.tickTimeUs) {
      fail('bad_value', `part ${ph.index} of snapshot ${h.seq} disagrees with the first`);
    }
    if (p.have.has(ph.index)) fail('bad_value', `part ${ph.index} of snapshot ${h.seq} twice`);
    const decoded = decodePart(this.q, p.baseline, h.part);
    p.parts.push(decoded);
    p.have.add(ph.index);
    if (p.parts.length < ph.count) return null;
    this.pending.delete(h.seq);
    const view = assemble(p.parts);
    view.seq = h.seq;
    view.full = full;
    this.views.delete(h.seq);
    this.views.set(h.seq, view);
    while (this.views.size > SnapshotReceiver.KEPT_VIEWS) {
      this.views.delete(this.views.keys().next().value);
    }
    return view;
  }
}
