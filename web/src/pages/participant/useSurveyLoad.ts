// The page load: the survey's public information, then the view this browser continues at.
import { useEffect } from "react";
import { api } from "../../lib/api";
import type { RetryQueue } from "../../lib/queue";
import { loadSession, type StoredSession } from "../../lib/session";
import type { KeyValueStorage } from "../../lib/queue";
import type { SurveyInfo } from "../../lib/types";
import { firstView, type FetchParticipant } from "./resume";
import type { View } from "./view";

export interface LoadTargets {
  setSurvey: (s: SurveyInfo) => void;
  setSession: (s: StoredSession) => void;
  setView: (v: View) => void;
}

export function useSurveyLoad(
  surveyId: string,
  storage: KeyValueStorage,
  queue: RetryQueue,
  targets: LoadTargets,
  fetchSurvey: (id: string) => Promise<SurveyInfo> = api.survey,
  fetchParticipant: FetchParticipant = api.participant,
): void {
  const { setSurvey, setSession, setView } = targets;
  useEffect(() => {
    let cancelled = false;
    (async () => {
      try {
        const info = await fetchSurvey(surveyId);
        if (cancelled) return;
        setSurvey(info);
        const s = loadSession(storage, surveyId);
        if (s) setSession(s);
        const v = await firstView(info, s, queue, fetchParticipant);
        if (!cancelled) setView(v);
      } catch (err) {
        if (!cancelled) setView({ kind: "error", message: err instanceof Error ? err.message : String(err) });
      }
    })();
    return () => {
      cancelled = true;
    };
  }, [surveyId, storage, queue, setSurvey, setSession, setView, fetchSurvey, fetchParticipant]);
}
