import { useState } from "react";
import type { ScreenCheck } from "../lib/screening";
import type { SurveyInfo } from "../lib/types";
import { texts } from "../texts";
import { useScreening } from "./useScreening";

function screenoutText(check: ScreenCheck): string {
  if (check.reason === "no_webgl") return texts.screenedOut.no_webgl;
  if (check.reason === "small_screen") return texts.screenedOut.small_screen;
  if (check.reason === "low_fps") return texts.screenedOut.low_fps(check.fps ?? 0);
  return texts.declined;
}

function ScreenedOut({ survey, check }: { survey: SurveyInfo; check: ScreenCheck }) {
  return (
    <main className="page narrow">
      <h1>{survey.title || texts.appTitle}</h1>
      <p role="alert" data-testid="screened-out" data-reason={check.reason}>
        {screenoutText(check)}
      </p>
    </main>
  );
}

export function Welcome({ survey, onStart }: { survey: SurveyInfo; onStart: () => Promise<void> }) {
  const [agreed, setAgreed] = useState(false);
  const [busy, setBusy] = useState(false);
  const [error, setError] = useState<string | null>(null);
  const { check, decline } = useScreening(survey);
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
  if (check?.reason) return <ScreenedOut survey={survey} check={check} />;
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
