// A survey that takes no new participants (paused, closed or full): said plainly, nothing to start.
import type { SurveyInfo } from "../lib/types";
import { texts } from "../texts";

export function Closed({ survey, status }: { survey: SurveyInfo; status: string }) {
  return (
    <main className="page narrow">
      <h1>{survey.title || texts.appTitle}</h1>
      <p role="alert" data-testid="survey-closed" data-status={status}>
        {texts.surveyClosed(status)}
      </p>
    </main>
  );
}
