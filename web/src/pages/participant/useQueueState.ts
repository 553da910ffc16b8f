// How many answers wait in the retry queue, and the first one the server refused for good.
import { useCallback, useState } from "react";
import type { RetryQueue } from "../../lib/queue";

export interface QueueState {
  pending: number;
  rejected: string | null;
  refresh: () => void;
}

export function useQueueState(queue: RetryQueue): QueueState {
  const [pending, setPending] = useState(() => queue.pending().length);
  const [rejected, setRejected] = useState<string | null>(null);
  const refresh = useCallback(() => {
    setPending(queue.pending().length);
    const r = queue.rejected()[0];
    setRejected(r?.rejected ? r.rejected.message : null);
  }, [queue]);
  return { pending, rejected, refresh };
}
