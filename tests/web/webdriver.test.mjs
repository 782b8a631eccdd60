// The browser tests' helpers fail fast and stay bounded (tests/web/webdriver.mjs): a dead child
// ends a wait at once instead of after its whole timeout, and a request that gets no answer
// gives up. Needs node only; the crashed-server case needs THRONG_SERVER_EXE (tests/web.cmake).

import assert from 'node:assert/strict';
import { createServer } from 'node:net';
import { test } from 'node:test';

import { Fatal, fetchBounded, startServer, until } from './webdriver.mjs';

test('until rethrows a Fatal at once and keeps polling past other errors', async () => {
  const t0 = Date.now();
  await assert.rejects(until('nothing', 10_000, () => { throw new Fatal('gone'); }), /gone/);
  assert.ok(Date.now() - t0 < 1000, `${Date.now() - t0} ms`);
  let calls = 0;
  const v = await until('the third call', 10_000, () => {
    if (++calls < 3) throw new Error('not yet');
    return calls;
  });
  assert.equal(v, 3);
  await assert.rejects(until('never', 500, () => { throw new Error('still not'); }),
    /timed out after 500 ms waiting for never; last: still not/);
});

test('a server that exits fails startServer at once, with its output', {
  skip: process.env.THRONG_SERVER_EXE ? false : 'THRONG_SERVER_EXE not set',
}, async () => {
  const t0 = Date.now();
  await assert.rejects(startServer(process.env.THRONG_SERVER_EXE, ['--no-such-flag']),
    (e) => e instanceof Fatal && /throng-server exited: .*no-such-flag/s.test(e.message));
  assert.ok(Date.now() - t0 < 5000, `${Date.now() - t0} ms (the wait's limit is 15 s)`);
});

test('a request that is never answered gives up', async () => {
  const sockets = [];
  const server = createServer((s) => sockets.push(s));  // accepts, never answers
  await new Promise((r) => server.listen(0, '127.0.0.1', r));
  try {
    const t0 = Date.now();
    await assert.rejects(
      fetchBounded(`http://127.0.0.1:${server.address().port}/`, {}, 300),
      // Node 18's fetch may report the abort rather than its reason.
      (e) => e.name === 'TimeoutError' || e.name === 'AbortError');
    assert.ok(Date.now() - t0 < 3000);
  } finally {
    for (const s of sockets) s.destroy();
    await new Promise((r) => server.close(r));
  }
});
