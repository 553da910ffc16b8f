import type { SurveyInfo } from "../lib/types";
import { texts } from "../texts";

interface Props {
  survey: SurveyInfo;
  onTraining: (() => void) | null;
  onBegin: () => void;
}

export function Instructions({ survey, onTraining, onBegin }: Props) {
  return (
    <main className="page narrow">
      <h1>{texts.instructionsHeading}</h1>
      <p className="prose">{survey.texts.instructions ?? texts.instructionsDefault}</p>
      <div className="actions">
        {onTraining ? (
          <button type="button" onClick={onTraining}>
            {texts.startTraining}
          </button>
        ) : null}
        <button type="button" className="primary" onClick={onBegin}>
          {texts.beginSurvey}
        </button>
      </div>
    </main>
  );
}
