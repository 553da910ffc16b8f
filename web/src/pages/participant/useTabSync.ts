// The other tabs of this survey: whether one is open, and following one that answered or finished.
import { useCallback, useEffect, useRef, useState } from "react";
import { TabSync, type TabMessage } from "../../lib/sync";

export function useTabSync(
  surveyId: string,
  onProgress: () => void,
): { otherTab: boolean; post: (m: TabMessage) => void } {
  const [otherTab, setOtherTab] = useState(false);
  const syncRef = useRef<TabSync | null>(null);
  const onProgressRef = useRef(onProgress);
  useEffect(() => {
    onProgressRef.current = onProgress;
  }, [onProgress]);
  useEffect(() => {
    const sync = new TabSync(surveyId, (m) => {
      // Another tab of this survey is open: say so, and answer a newcomer so it knows too.
      if (m.type === "hello" || m.type === "here") setOtherTab(true);
      if (m.type === "hello") sync.post({ type: "here" });
      if (m.type === "progress" || m.type === "completed") onProgressRef.current();
    });
    syncRef.current = sync;
    sync.post({ type: "hello" });
    return () => {
      sync.close();
      syncRef.current = null;
    };
  }, [surveyId]);
  const post = useCallback((m: TabMessage) => syncRef.current?.post(m), []);
  return { otherTab, post };
}
