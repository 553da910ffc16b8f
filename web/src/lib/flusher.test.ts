import { describe, expect, it } from "vitest";
import { Flusher, type FlusherEnv } from "./flusher";
import { MemoryStorage } from "./memoryStorage";
import { RetryQueue } from "./queue";

function fakeTimers() {
  let now = 0;
  const timers: { at: number; fn: () => void }[] = [];
  const env: FlusherEnv = {
    now: () => now,
    setTimer: (fn, ms) => {
      const t = { at: now + ms, fn };
      timers.push(t);
      return t;
    },
    clearTimer: (h) => {
      const i = timers.indexOf(h as (typeof timers)[number]);
      if (i >= 0) timers.splice(i, 1);
    },
  };
  const advance = async (ms: number) => {
    now += ms;
    for (const t of timers.filter((t) => t.at <= now)) {
      timers.splice(timers.indexOf(t), 1);
      t.fn();
    }
    await new Promise((r) => setTimeout(r, 0));
  };
  return { env, advance, timers, clock: () => now };
}

describe("flusher", () => {
  it("retries after the backoff until the server answers, then stops", async () => {
    const t = fakeTimers();
    const q = new RetryQueue(new MemoryStorage(), "demo", t.env.now);
    q.enqueue({ key: "p/rankings/s", method: "PUT", url: "/x", token: "t", body: {} });
    let up = false;
    let calls = 0;
    const f = new Flusher(q, async () => (calls++, { status: up ? 200 : 0 }), t.env);
    await f.kick();
    expect(calls).toBe(1);
    expect(t.timers).toHaveLength(1);
    await t.advance(500);
    expect(calls).toBe(2);
    up = true;
    await t.advance(1000);
    expect(calls).toBe(3);
    expect(q.items()).toEqual([]);
    expect(t.timers).toHaveLength(0);
  });

  it("online() sends at once without waiting out the backoff", async () => {
    const t = fakeTimers();
    const q = new RetryQueue(new MemoryStorage(), "demo", t.env.now);
    q.enqueue({ key: "p/rankings/s", method: "PUT", url: "/x", token: "t", body: {} });
    let up = false;
    const f = new Flusher(q, async () => ({ status: up ? 200 : 0 }), t.env);
    for (let i = 0; i < 5; i++) {
      await f.kick();
      await t.advance((q.nextRetryAt() ?? 0) - t.clock());
    }
    expect((q.nextRetryAt() ?? 0) - t.clock()).toBeGreaterThanOrEqual(8000);
    up = true;
    await f.online();
    expect(q.items()).toEqual([]);
  });

  it("never sends the same item twice at once", async () => {
    const t = fakeTimers();
    const q = new RetryQueue(new MemoryStorage(), "demo", t.env.now);
    q.enqueue({ key: "p/rankings/s", method: "PUT", url: "/x", token: "t", body: {} });
    let inFlight = 0;
    let maxInFlight = 0;
    const f = new Flusher(
      q,
      async () => {
        inFlight++;
        maxInFlight = Math.max(maxInFlight, inFlight);
        await new Promise((r) => setTimeout(r, 5));
        inFlight--;
        return { status: 200 };
      },
      t.env,
    );
    await Promise.all([f.kick(), f.kick(), f.kick()]);
    await new Promise((r) => setTimeout(r, 20));
    expect(maxInFlight).toBe(1);
  });
});
