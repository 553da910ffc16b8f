// While finishing: wait until the queue is empty, then ask the server for the completion code.
import { useEffect, useRef } from "react";
import { api } from "../../lib/api";
import type { RetryQueue } from "../../lib/queue";
import type { StoredSession } from "../../lib/session";
import type { CompletionResult } from "../../lib/types";

export type Complete = (participantId: string, token: string) => Promise<CompletionResult>;

export function useFinishing(
  active: boolean,
  session: StoredSession | null,
  queue: RetryQueue,
  kick: () => Promise<void>,
  onDone: (c: CompletionResult) => void,
  complete: Complete = api.complete,
): void {
  const onDoneRef = useRef(onDone);
  useEffect(() => {
    onDoneRef.current = onDone;
  }, [onDone]);
  useEffect(() => {
    if (!active || !session) return;
    let cancelled = false;
    let timer = 0;
    let attempts = 0;
    const step = async () => {
      if (cancelled) return;
      await kick();
      const waiting = queue.pending().filter((q) => q.key.startsWith(`${session.participantId}/`));
      if (waiting.length === 0) {
        try {
          const c = await complete(session.participantId, session.token);
          if (!cancelled) onDoneRef.current(c);
          return;
        } catch {
          // A network cut or a 5xx: keep trying; a 409 lists missing sets, which the queue is
          // still delivering or has shown as refused.
        }
      }
      attempts += 1;
      timer = window.setTimeout(step, Math.min(1000 * 2 ** Math.min(attempts, 5), 30000));
    };
    void step();
    const wake = () => {
      window.clearTimeout(timer);
      void step();
    };
    window.addEventListener("online", wake);
    return () => {
      cancelled = true;
      window.clearTimeout(timer);
      window.removeEventListener("online", wake);
    };
  }, [active, session, queue, kick, complete]);
}
