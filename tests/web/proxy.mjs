// A reverse proxy for the browser test: serves the server's / under a path prefix (PREFIX/),
// WebSocket upgrades included, and answers 404 to anything outside it, so a page that asks for
// an absolute /spectator.mjs or /ws fails. It can also do to the page's live WebSockets what a
// network does: freeze them (no byte either way, no close: half-open TCP after a Wi-Fi blip)
// or cut one snapshot message short (a snapshot the page cannot decode).

import { request as httpRequest, createServer } from 'node:http';
import { connect } from 'node:net';

// Server → client WebSocket frames (RFC 6455 §5.2; a server never masks) are parsed so one
// message can be changed; the client's frames pass as they come.
class FrameRelay {
  constructor(out, proxy) {
    this.out = out;
    this.proxy = proxy;
    this.buf = Buffer.alloc(0);
  }

  push(data) {
    this.buf = Buffer.concat([this.buf, data]);
    for (;;) {
      if (this.buf.length < 2) return;
      let len = this.buf[1] & 127, head = 2;
      if (len === 126) {
        if (this.buf.length < 4) return;
        len = this.buf.readUInt16BE(2);
        head = 4;
      } else if (len === 127) {
        if (this.buf.length < 10) return;
        len = Number(this.buf.readBigUInt64BE(2));
        head = 10;
      }
      if (this.buf.length < head + len) return;
      const frame = this.buf.subarray(0, head + len);
      this.buf = this.buf.subarray(head + len);
      this.out.write(this.maybeCut(frame, head, len));
    }
  }

  // A whole binary message (FIN, opcode 2) on the datagram channel (0x02) loses its last 6
  // bytes when the proxy was asked to cut one.
  maybeCut(frame, head, len) {
    const whole = frame[0] === 0x82;
    if (!this.proxy.cutPending || !whole || len < 40 || frame[head] !== 0x02) return frame;
    this.proxy.cutPending = false;
    ++this.proxy.cut;
    const payload = frame.subarray(head, head + len - 6);
    const n = payload.length;
    const h = n < 126 ? Buffer.from([0x82, n])
      : Buffer.from([0x82, 126, n >> 8, n & 255]);  // snapshot messages stay below 64 KiB
    return Buffer.concat([h, payload]);
  }
}

export async function startProxy(targetPort, prefix = '/throng') {
  const tunnels = new Set();
  const proxy = {
    prefix, port: 0, cutPending: false, cut: 0, requests: [], outside: 0,
    // Every WebSocket open now goes quiet for good; later ones flow.
    freeze() {
      for (const t of tunnels) t.frozen = true;
      return tunnels.size;
    },
    cutNextSnapshot() { this.cutPending = true; },
    close() {
      for (const t of tunnels) {
        t.client.destroy();
        t.upstream.destroy();
      }
      const closed = new Promise((r) => server.close(r));
      server.closeAllConnections();  // keep-alive page loads (Node 18 leaves them open)
      return closed;
    },
  };
  // PREFIX/x → /x; anything else is outside.
  const inner = (url) => (url === prefix || url.startsWith(prefix + '/')
    ? url.slice(prefix.length) || '/' : null);

  const server = createServer((req, res) => {
    proxy.requests.push(req.url);
    const path = inner(req.url);
    if (path === null) {
      ++proxy.outside;
      res.writeHead(404).end('outside the proxy\'s prefix');
      return;
    }
    const up = httpRequest({ host: '127.0.0.1', port: targetPort, path, method: req.method,
      headers: req.headers }, (r) => {
      res.writeHead(r.statusCode, r.headers);
      r.pipe(res);
    });
    up.on('error', () => res.destroy());
    req.pipe(up);
  });

  server.on('upgrade', (req, client, head) => {
    proxy.requests.push(req.url);
    const path = inner(req.url);
    if (path === null) {
      ++proxy.outside;
      client.end('HTTP/1.1 404 Not Found\r\ncontent-length: 0\r\n\r\n');
      return;
    }
    const upstream = connect(targetPort, '127.0.0.1');
    const t = { client, upstream, frozen: false };
    tunnels.add(t);
    const relay = new FrameRelay(client, proxy);
    let answered = false, pending = Buffer.alloc(0);
    upstream.on('connect', () => {
      const lines = [`${req.method} ${path} HTTP/1.1`];
      for (let i = 0; i < req.rawHeaders.length; i += 2) {
        lines.push(`${req.rawHeaders[i]}: ${req.rawHeaders[i + 1]}`);
      }
      upstream.write(lines.join('\r\n') + '\r\n\r\n');
      if (head.length) upstream.write(head);
    });
    upstream.on('data', (d) => {
      if (t.frozen) return;
      if (answered) return relay.push(d);
      // The 101 answer passes as it is; frames follow it.
      pending = Buffer.concat([pending, d]);
      const end = pending.indexOf('\r\n\r\n');
      if (end < 0) return;
      answered = true;
      client.write(pending.subarray(0, end + 4));
      relay.push(pending.subarray(end + 4));
    });
    client.on('data', (d) => {
      if (!t.frozen) upstream.write(d);
    });
    const end = () => {
      tunnels.delete(t);
      client.destroy();
      upstream.destroy();
    };
    client.on('close', end);
    client.on('error', end);
    // A frozen tunnel hides the server's close too.
    upstream.on('close', () => { if (!t.frozen) end(); });
    upstream.on('error', () => { if (!t.frozen) end(); });
  });

  await new Promise((r) => server.listen(0, '127.0.0.1', r));
  proxy.port = server.address().port;
  return proxy;
}
