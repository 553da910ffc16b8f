import { useState } from "react";
import type { SurveyInfo } from "../lib/types";
import { texts } from "../texts";

export function Welcome({ survey, onStart }: { survey: SurveyInfo; onStart: () => Promise<void> }) {
  const [agreed, setAgreed] = useState(false);
  const [busy, setBusy] = useState(false);
  const [error, setError] = useState<string | null>(null);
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
      <button type="button" className="primary" disabled={!agreed || busy} onClick={start}>
        {busy ? texts.starting : texts.start}
      </button>
    </main>
  );
}
