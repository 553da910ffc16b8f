// Drives the retry queue: sends at once when kicked, waits out the backoff, and sends again as
// soon as the browser says it is online. In a browser with Web Locks only one tab flushes at a
// time; without them two tabs may both send, which the server's idempotent PUT makes harmless.
import type { RetryQueue, Sender } from "./queue";

export interface FlusherEnv {
  setTimer(fn: () => void, ms: number): unknown;
  clearTimer(handle: unknown): void;
  now(): number;
  withLock?<T>(fn: () => Promise<T>): Promise<T>;
}

export class Flusher {
  private timer: unknown = null;
  private running: Promise<void> | null = null;
  private again = false;
  private stopped = false;

  constructor(
    private readonly queue: RetryQueue,
    private readonly send: Sender,
    private readonly env: FlusherEnv,
    private readonly onChange: () => void = () => undefined,
  ) {}

  /** Try to deliver everything due now; resolves when this round is over. */
  kick(): Promise<void> {
    if (this.stopped) return Promise.resolve();
    if (this.running) {
      this.again = true;
      return this.running;
    }
    this.running = this.round().finally(() => {
      this.running = null;
      if (this.again) {
        this.again = false;
        void this.kick();
      }
    });
    return this.running;
  }

  /** The network came back: forget the backoff and send now. */
  online(): Promise<void> {
    this.queue.wake();
    return this.kick();
  }

  stop(): void {
    this.stopped = true;
    if (this.timer !== null) this.env.clearTimer(this.timer);
    this.timer = null;
  }

  private async round(): Promise<void> {
    const work = () => this.queue.flush(this.send);
    await (this.env.withLock ? this.env.withLock(work) : work());
    this.onChange();
    this.schedule();
  }

  private schedule(): void {
    if (this.timer !== null) this.env.clearTimer(this.timer);
    this.timer = null;
    const at = this.queue.nextRetryAt();
    if (at === null || this.stopped) return;
    this.timer = this.env.setTimer(() => {
      this.timer = null;
      void this.kick();
    }, Math.max(0, at - this.env.now()));
  }
}

export function browserFlusherEnv(lockName: string): FlusherEnv {
  const locks = typeof navigator !== "undefined" ? navigator.locks : undefined;
  return {
    setTimer: (fn, ms) => window.setTimeout(fn, ms),
    clearTimer: (h) => window.clearTimeout(h as number),
    now: () => Date.now(),
    withLock: locks ? (fn) => locks.request(lockName, fn) : undefined,
  };
}
