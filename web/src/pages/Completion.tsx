import type { CompletionResult, SurveyInfo } from "../lib/types";
import { texts } from "../texts";

export function Completion({ survey, completion }: { survey: SurveyInfo; completion: CompletionResult }) {
  return (
    <main className="page narrow">
      <h1>{texts.completionHeading}</h1>
      <p className="prose">{survey.texts.completion ?? texts.completionDefault}</p>
      <p>
        {texts.completionCode}: <strong data-testid="completion-code">{completion.completion_code}</strong>
      </p>
      {completion.redirect_url ? (
        <a className="button primary" href={completion.redirect_url}>
          {texts.completionRedirect}
        </a>
      ) : null}
    </main>
  );
}
