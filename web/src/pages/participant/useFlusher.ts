// Delivers the retry queue for as long as the page is open, and at once when the browser is online again.
import { useCallback, useEffect, useRef, useState } from "react";
import { sendQueueItem } from "../../lib/api";
import { browserFlusherEnv, Flusher, type FlusherEnv } from "../../lib/flusher";
import type { RetryQueue, Sender } from "../../lib/queue";

export interface FlusherDeps {
  send: Sender;
  env: (lockName: string) => FlusherEnv;
}

const browser: FlusherDeps = { send: sendQueueItem, env: browserFlusherEnv };

export function useFlusher(
  queue: RetryQueue,
  surveyId: string,
  onChange: () => void,
  deps: FlusherDeps = browser,
): { online: boolean; kick: () => Promise<void> } {
  const [online, setOnline] = useState(navigator.onLine);
  const flusherRef = useRef<Flusher | null>(null);
  const { send, env } = deps;
  useEffect(() => {
    const flusher = new Flusher(queue, send, env(`jitterlab-queue:${surveyId}`), onChange);
    flusherRef.current = flusher;
    void flusher.kick();
    const goOnline = () => {
      setOnline(true);
      void flusher.online();
    };
    const goOffline = () => setOnline(false);
    window.addEventListener("online", goOnline);
    window.addEventListener("offline", goOffline);
    return () => {
      window.removeEventListener("online", goOnline);
      window.removeEventListener("offline", goOffline);
      flusher.stop();
      flusherRef.current = null;
    };
  }, [queue, surveyId, onChange, send, env]);
  const kick = useCallback(() => flusherRef.current?.kick() ?? Promise.resolve(), []);
  return { online, kick };
}
