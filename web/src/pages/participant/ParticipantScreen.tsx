// What the participant sees for each view of the survey.
import { useCallback, useState } from "react";
import { texts } from "../../texts";
import { Closed } from "../Closed";
import { Completion } from "../Completion";
import { Feedback } from "../Feedback";
import { Instructions } from "../Instructions";
import { SetPage } from "../SetPage";
import { Welcome } from "../Welcome";
import { begin, giveFeedback, start } from "./actions";
import { Banner } from "./Banner";
import { setPageProps } from "./setProps";
import type { Flow } from "./useParticipantFlow";

function LoadError({ message }: { message: string }) {
  return (
    <main className="page narrow" role="alert">
      <p>{texts.loadFailed(message)}</p>
      <button type="button" onClick={() => window.location.reload()}>
        {texts.retry}
      </button>
    </main>
  );
}

export function ParticipantScreen({ flow }: { flow: Flow }) {
  const [introSeen, setIntroSeen] = useState<ReadonlySet<string>>(() => new Set());
  const markSeen = useCallback((id: string) => setIntroSeen((s) => new Set([...s, id])), []);
  const { view, survey } = flow;
  if (view.kind === "loading") return <p className="page">{texts.loading}</p>;
  if (view.kind === "error") return <LoadError message={view.message} />;
  if (!survey) return null;
  if (view.kind === "closed") return <Closed survey={survey} status={view.status} />;
  if (view.kind === "welcome") return <Welcome survey={survey} onStart={() => start(flow)} />;
  const banner = <Banner otherTab={flow.otherTab} online={flow.online} pending={flow.pending}
    rejected={flow.rejected} finishing={view.kind === "finishing"} />;
  const props = setPageProps(flow, introSeen, markSeen);
  if (props) {
    // One tree for the practice set and every set: the SetPage (and its WebGL canvas) stays mounted.
    return (
      <div className="shell">
        {banner}
        <SetPage {...props} />
      </div>
    );
  }
  if (view.kind === "instructions") {
    const training = survey.training ? () => flow.setView({ kind: "training" }) : null;
    return (
      <>
        {banner}
        <Instructions survey={survey} onTraining={training} onBegin={() => begin(flow)} />
      </>
    );
  }
  if (view.kind === "feedback") {
    return (
      <>
        {banner}
        <Feedback questions={survey.feedback} onSubmit={(a) => giveFeedback(flow, a)} />
      </>
    );
  }
  if (view.kind === "finishing") {
    return (
      <main className="page narrow">
        {banner}
        <p role="status">{texts.finishing}</p>
        {flow.pending > 0 ? <p className="muted">{texts.pendingAnswers(flow.pending)}</p> : null}
      </main>
    );
  }
  if (view.kind === "done") return <Completion survey={survey} completion={view.completion} />;
  return null;
}
