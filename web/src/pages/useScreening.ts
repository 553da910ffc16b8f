// The browser check before consent: a participant it screens out (or who declines) is told why,
// and the server records the reason once (a failed report does not change what the participant sees).
import { useEffect, useRef, useState } from "react";
import { api } from "../lib/api";
import { prolificIds } from "../lib/params";
import { checkBrowser, type ScreenCheck } from "../lib/screening";
import type { SurveyInfo } from "../lib/types";

export interface ScreeningDeps {
  check: (minFps: number) => Promise<ScreenCheck>;
  report: typeof api.screenout;
}

const browser: ScreeningDeps = { check: checkBrowser, report: api.screenout };

export function useScreening(
  survey: SurveyInfo,
  deps: ScreeningDeps = browser,
): { check: ScreenCheck | null; decline: () => void } {
  const [check, setCheck] = useState<ScreenCheck | null>(null);
  const reported = useRef(false);
  const report = (c: ScreenCheck) => {
    if (reported.current || !c.reason) return;
    reported.current = true;
    const pid = prolificIds(window.location.search).prolific_pid;
    void deps
      .report(survey.survey_id, {
        reason: c.reason,
        ...(c.fps !== undefined ? { fps: c.fps } : {}),
        screen: c.screen,
        ...(pid ? { prolific_pid: pid } : {}),
      })
      .catch(() => undefined);
  };
  useEffect(() => {
    let cancelled = false;
    void deps.check(survey.min_fps ?? 0).then((c) => {
      if (cancelled) return;
      setCheck(c);
      if (c.reason) report(c);
    });
    return () => {
      cancelled = true;
    };
    // eslint-disable-next-line react-hooks/exhaustive-deps -- once per survey
  }, [survey.survey_id]);
  const decline = () => {
    const c: ScreenCheck = { reason: "declined", screen: check?.screen ?? { width: window.innerWidth, height: window.innerHeight } };
    setCheck(c);
    report(c);
  };
  return { check, decline };
}
