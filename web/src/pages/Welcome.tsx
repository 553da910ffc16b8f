import { useEffect, useRef, useState } from "react";
import { api } from "../lib/api";
import { prolificIds } from "../lib/params";
import { checkBrowser, type ScreenCheck } from "../lib/screening";
import type { SurveyInfo } from "../lib/types";
import { texts } from "../texts";

function screenoutText(check: ScreenCheck): string {
  if (check.reason === "no_webgl") return texts.screenedOut.no_webgl;
  if (check.reason === "small_screen") return texts.screenedOut.small_screen;
  if (check.reason === "low_fps") return texts.screenedOut.low_fps(check.fps ?? 0);
  return texts.declined;
}

export function Welcome({ survey, onStart }: { survey: SurveyInfo; onStart: () => Promise<void> }) {
  const [agreed, setAgreed] = useState(false);
  const [busy, setBusy] = useState(false);
  const [error, setError] = useState<string | null>(null);
  const [check, setCheck] = useState<ScreenCheck | null>(null);
  const reported = useRef(false);

  const report = (c: ScreenCheck) => {
    if (reported.current || !c.reason) return;
    reported.current = true;
    const pid = prolificIds(window.location.search).prolific_pid;
    void api
      .screenout(survey.survey_id, {
        reason: c.reason,
        ...(c.fps !== undefined ? { fps: c.fps } : {}),
        screen: c.screen,
        ...(pid ? { prolific_pid: pid } : {}),
      })
      .catch(() => undefined);
  };

  // The browser check runs before consent; a participant it screens out is told why, and the
  // server records the reason once (a failed report does not change what the participant sees).
  useEffect(() => {
    let cancelled = false;
    void checkBrowser(survey.min_fps ?? 0).then((c) => {
      if (cancelled) return;
      setCheck(c);
      if (c.reason) report(c);
    });
    return () => {
      cancelled = true;
    };
    // eslint-disable-next-line react-hooks/exhaustive-deps -- once per survey
  }, [survey.survey_id]);

  const start = async () => {
    setBusy(true);
    setError(null);
    try {
      await onStart();
    } catch (err) {
      setError(err instanceof Error ? err.message : String(err));
      setBusy(false);
    }
  };

  const decline = () => {
    const c: ScreenCheck = { reason: "declined", screen: check?.screen ?? { width: window.innerWidth, height: window.innerHeight } };
    setCheck(c);
    report(c);
  };

  if (check?.reason) {
    return (
      <main className="page narrow">
        <h1>{survey.title || texts.appTitle}</h1>
        <p role="alert" data-testid="screened-out" data-reason={check.reason}>
          {screenoutText(check)}
        </p>
      </main>
    );
  }

  return (
    <main className="page narrow">
      <h1>{survey.title || texts.appTitle}</h1>
      <section aria-labelledby="welcome-h">
        <h2 id="welcome-h">{texts.welcomeHeading}</h2>
        <p className="prose">{survey.texts.welcome ?? texts.welcomeDefault}</p>
      </section>
      <section aria-labelledby="consent-h">
        <h2 id="consent-h">{texts.consentHeading}</h2>
        <p className="prose">{survey.texts.consent ?? texts.consentDefault}</p>
        <label className="check">
          <input type="checkbox" checked={agreed} onChange={(e) => setAgreed(e.target.checked)} />
          {texts.consentAgree}
        </label>
      </section>
      {error ? (
        <p role="alert" className="error">
          {error}
        </p>
      ) : null}
      {!check ? (
        <p role="status" className="muted">
          {texts.checking}
        </p>
      ) : null}
      <div className="actions">
        <button type="button" className="primary" disabled={!agreed || busy || !check} onClick={start}>
          {busy ? texts.starting : texts.start}
        </button>
        <button type="button" onClick={decline} disabled={busy}>
          {texts.decline}
        </button>
      </div>
    </main>
  );
}
