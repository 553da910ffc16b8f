import { useState } from "react";
import type { FeedbackQuestion } from "../lib/types";
import { texts } from "../texts";

type Answers = Record<string, string | number>;

export function Feedback({ questions, onSubmit }: { questions: FeedbackQuestion[]; onSubmit: (a: Answers) => void }) {
  const [answers, setAnswers] = useState<Answers>({});
  const set = (id: string, v: string | number) => setAnswers((a) => ({ ...a, [id]: v }));
  return (
    <main className="page narrow">
      <h1>{texts.feedbackHeading}</h1>
      <form
        onSubmit={(e) => {
          e.preventDefault();
          onSubmit(answers);
        }}
      >
        {questions.map((q) => (
          <fieldset key={q.id} className="question">
            <legend>
              {q.text} <span className="muted">{texts.feedbackOptional}</span>
            </legend>
            {q.kind === "scale" ? (
              <div className="scale" role="radiogroup" aria-label={q.text}>
                {range(q.min ?? 1, q.max ?? 5).map((v) => (
                  <label key={v}>
                    <input type="radio" name={q.id} value={v} checked={answers[q.id] === v} onChange={() => set(q.id, v)} />
                    {v}
                  </label>
                ))}
              </div>
            ) : (
              <textarea
                name={q.id}
                aria-label={q.text}
                rows={3}
                value={String(answers[q.id] ?? "")}
                onChange={(e) => set(q.id, e.target.value)}
              />
            )}
          </fieldset>
        ))}
        <button type="submit" className="primary">
          {texts.submit}
        </button>
      </form>
    </main>
  );
}

function range(min: number, max: number): number[] {
  return Array.from({ length: Math.max(0, max - min + 1) }, (_, i) => min + i);
}
