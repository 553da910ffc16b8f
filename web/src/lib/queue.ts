// The retry queue: every answer is written to storage before it is sent and removed only after
// the server confirmed it with a 2xx. PUTs are idempotent per participant + set on the server,
// so a retry (or a second tab sending the same item) can never store an answer twice.

export interface QueueItem {
  /** Unique per answer slot, e.g. "p123/rankings/jitter-1"; a newer item replaces an older one. */
  key: string;
  method: "PUT" | "POST";
  url: string;
  token: string;
  body: unknown;
  attempts: number;
  /** Epoch ms before which no retry is attempted. */
  notBefore: number;
  /** Set when the server refused the item with a non-retryable 4xx. */
  rejected?: { status: number; message: string };
}

export interface KeyValueStorage {
  getItem(key: string): string | null;
  setItem(key: string, value: string): void;
}

/** `retryAfterMs`: the server's Retry-After (429, 503), which the next retry waits for at least. */
export type Sender = (item: QueueItem) => Promise<{ status: number; message?: string; retryAfterMs?: number }>;

export const BACKOFF_BASE_MS = 500;
export const BACKOFF_MAX_MS = 30_000;

/**
 * Delay before retry number `attempts` (1-based): the step 0.5 s, 1 s, 2 s, ... capped at 30 s, "equal
 * jitter" (half the step plus a random part of the other half), so that many clients cut off by one outage do
 * not all come back in the same instant. `random` returns [0, 1).
 */
export function backoffMs(attempts: number, random: () => number = Math.random): number {
  if (!Number.isInteger(attempts) || attempts < 1) throw new Error(`attempts must be >= 1, got ${attempts}`);
  const step = Math.min(BACKOFF_MAX_MS, BACKOFF_BASE_MS * 2 ** (attempts - 1));
  return Math.round(step / 2 + (random() * step) / 2);
}

/** Network errors (status 0), timeouts, rate limits and server errors are worth retrying. */
export function isRetryable(status: number): boolean {
  return status === 0 || status === 408 || status === 429 || status >= 500;
}

export class RetryQueue {
  private readonly storageKey: string;

  constructor(
    private readonly storage: KeyValueStorage,
    namespace: string,
    private readonly now: () => number = Date.now,
    private readonly random: () => number = Math.random,
  ) {
    this.storageKey = `jitterlab:queue:${namespace}`;
  }

  items(): QueueItem[] {
    const raw = this.storage.getItem(this.storageKey);
    if (!raw) return [];
    try {
      const parsed: unknown = JSON.parse(raw);
      return Array.isArray(parsed) ? (parsed as QueueItem[]) : [];
    } catch {
      // A corrupt entry must not stop the survey; nothing valid can be recovered from it.
      return [];
    }
  }

  pending(): QueueItem[] {
    return this.items().filter((i) => !i.rejected);
  }

  rejected(): QueueItem[] {
    return this.items().filter((i) => i.rejected);
  }

  enqueue(item: Omit<QueueItem, "attempts" | "notBefore">): void {
    const rest = this.items().filter((i) => i.key !== item.key);
    this.save([...rest, { ...item, attempts: 0, notBefore: 0 }]);
  }

  has(key: string): boolean {
    return this.items().some((i) => i.key === key);
  }

  /** Epoch ms of the earliest pending retry, or null when nothing waits. */
  nextRetryAt(): number | null {
    const times = this.pending().map((i) => i.notBefore);
    return times.length ? Math.min(...times) : null;
  }

  /**
   * Send due items in order. Stops at the first retryable failure: when the server or the
   * network is down, sending the rest would only fail the same way.
   * Returns the number of items delivered.
   */
  async flush(send: Sender): Promise<number> {
    let delivered = 0;
    for (const item of this.pending()) {
      if (item.notBefore > this.now()) break;
      let status: number;
      let message: string;
      let retryAfterMs = 0;
      try {
        const res = await send(item);
        status = res.status;
        message = res.message ?? "";
        retryAfterMs = res.retryAfterMs ?? 0;
      } catch (err) {
        status = 0;
        message = err instanceof Error ? err.message : String(err);
      }
      if (status >= 200 && status < 300) {
        this.remove(item);
        delivered += 1;
      } else if (isRetryable(status)) {
        const attempts = item.attempts + 1;
        const wait = Math.max(backoffMs(attempts, this.random), retryAfterMs);
        this.update(item.key, { attempts, notBefore: this.now() + wait });
        break;
      } else {
        this.update(item.key, { rejected: { status, message } });
      }
    }
    return delivered;
  }

  /** Make every pending item due now (the browser reported it is back online). */
  wake(): void {
    this.save(this.items().map((i) => (i.rejected ? i : { ...i, notBefore: 0 })));
  }

  private remove(item: QueueItem): void {
    // Compare the body too: another tab may have replaced the item while it was in flight.
    const body = JSON.stringify(item.body);
    this.save(this.items().filter((i) => !(i.key === item.key && JSON.stringify(i.body) === body)));
  }

  private update(key: string, patch: Partial<QueueItem>): void {
    this.save(this.items().map((i) => (i.key === key ? { ...i, ...patch } : i)));
  }

  private save(items: QueueItem[]): void {
    this.storage.setItem(this.storageKey, JSON.stringify(items));
  }
}
