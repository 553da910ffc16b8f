import { describe, expect, it } from "vitest";
import { MemoryStorage } from "./memoryStorage";
import { backoffMs, isRetryable, RetryQueue, type QueueItem } from "./queue";

function item(set: string, ranking = ["A", "B", "C", "D", "E", "F"]) {
  return {
    key: `p1/rankings/${set}`,
    method: "PUT" as const,
    url: `/api/v1/participants/p1/rankings/${set}`,
    token: "t",
    body: { ranking },
  };
}

describe("retry queue", () => {
  it("keeps an item in storage until a 2xx, across a new queue object (a reload)", async () => {
    const storage = new MemoryStorage();
    let now = 1000;
    const q = new RetryQueue(storage, "demo", () => now, () => 0.999);
    q.enqueue(item("s1"));
    expect(await q.flush(async () => ({ status: 0 }))).toBe(0);
    const reloaded = new RetryQueue(storage, "demo", () => now, () => 0.999);
    expect(reloaded.pending().map((i) => i.key)).toEqual(["p1/rankings/s1"]);
    expect(reloaded.pending()[0].attempts).toBe(1);
    now += backoffMs(1, () => 1);
    const sent: QueueItem[] = [];
    expect(await reloaded.flush(async (i) => (sent.push(i), { status: 200 }))).toBe(1);
    expect(sent[0].body).toEqual({ ranking: ["A", "B", "C", "D", "E", "F"] });
    expect(reloaded.items()).toEqual([]);
  });

  it("backs off exponentially on network errors and 5xx and sends nothing early", async () => {
    let now = 0;
    const q = new RetryQueue(new MemoryStorage(), "demo", () => now, () => 1);
    q.enqueue(item("s1"));
    let calls = 0;
    const fail = async () => (calls++, { status: 503 });
    await q.flush(fail);
    expect(q.nextRetryAt()).toBe(500);
    await q.flush(fail); // not due yet
    expect(calls).toBe(1);
    now = 500;
    await q.flush(fail);
    expect(q.nextRetryAt()).toBe(1500);
    now = 1500;
    await q.flush(async () => {
      throw new TypeError("Failed to fetch");
    });
    expect(q.nextRetryAt()).toBe(3500);
    expect([1, 2, 3, 4, 7, 20].map((n) => backoffMs(n, () => 1))).toEqual([500, 1000, 2000, 4000, 30000, 30000]);
  });

  it("jitters each wait between half and all of its step", () => {
    expect([1, 2, 3, 7].map((n) => backoffMs(n, () => 0))).toEqual([250, 500, 1000, 15000]);
    const draws = Array.from({ length: 200 }, () => backoffMs(3));
    expect(Math.min(...draws)).toBeGreaterThanOrEqual(1000);
    expect(Math.max(...draws)).toBeLessThanOrEqual(2000);
    expect(new Set(draws).size).toBeGreaterThan(20); // spread out, not one instant
  });

  it("waits at least the server's Retry-After", async () => {
    let now = 0;
    const q = new RetryQueue(new MemoryStorage(), "demo", () => now, () => 0);
    q.enqueue(item("s1"));
    await q.flush(async () => ({ status: 429, retryAfterMs: 42_000 }));
    expect(q.nextRetryAt()).toBe(42_000);
    now = 42_000;
    await q.flush(async () => ({ status: 503, retryAfterMs: 100 }));
    expect(q.nextRetryAt()).toBe(42_000 + 500); // the backoff (attempt 2, jitter 0) is longer than 100 ms
  });

  it("stops at the first retryable failure and keeps order", async () => {
    const q = new RetryQueue(new MemoryStorage(), "demo", () => 0);
    q.enqueue(item("s1"));
    q.enqueue(item("s2"));
    const seen: string[] = [];
    await q.flush(async (i) => (seen.push(i.key), { status: 0 }));
    expect(seen).toEqual(["p1/rankings/s1"]);
    expect(q.pending().map((i) => i.key)).toEqual(["p1/rankings/s1", "p1/rankings/s2"]);
  });

  it("a newer answer for the same set replaces the older one", () => {
    const q = new RetryQueue(new MemoryStorage(), "demo");
    q.enqueue(item("s1", ["A", "B", "C", "D", "E", "F"]));
    q.enqueue(item("s1", ["F", "E", "D", "C", "B", "A"]));
    expect(q.items()).toHaveLength(1);
    expect((q.items()[0].body as { ranking: string[] }).ranking[0]).toBe("F");
  });

  it("keeps a refused answer aside with the server's message instead of dropping it", async () => {
    const q = new RetryQueue(new MemoryStorage(), "demo", () => 0);
    q.enqueue(item("s1"));
    q.enqueue(item("s2"));
    const delivered = await q.flush(async (i) =>
      i.key.endsWith("s1") ? { status: 422, message: "not a permutation" } : { status: 200 },
    );
    expect(delivered).toBe(1);
    expect(q.pending()).toEqual([]);
    expect(q.rejected()[0].rejected).toEqual({ status: 422, message: "not a permutation" });
  });

  it("wake() makes backed-off items due at once (the browser is online again)", async () => {
    const q = new RetryQueue(new MemoryStorage(), "demo", () => 0);
    q.enqueue(item("s1"));
    await q.flush(async () => ({ status: 0 }));
    expect(q.nextRetryAt()).toBeGreaterThanOrEqual(250);
    q.wake();
    expect(q.nextRetryAt()).toBe(0);
  });

  it("survives a corrupt storage entry", () => {
    const s = new MemoryStorage();
    s.setItem("jitterlab:queue:demo", "{not json");
    expect(new RetryQueue(s, "demo").items()).toEqual([]);
  });

  it("classifies statuses", () => {
    expect([0, 408, 429, 500, 503].every(isRetryable)).toBe(true);
    expect([400, 401, 403, 404, 409, 413, 422].some(isRetryable)).toBe(false);
    expect(() => backoffMs(0)).toThrow(/attempts/);
  });
});
