// The set page's smaller pieces: the section intro and what covers the stage while it loads or failed.
import { ProgressBar } from "../../components/ProgressBar";
import { texts } from "../../texts";

export function SectionIntro(p: { setId: string; title: string; criterion: string; onDone: () => void }) {
  return (
    <main className="page narrow section-intro" data-set-id={p.setId}>
      <h1>{texts.sectionIntro(p.title)}</h1>
      <p>{texts.sectionIntroBody}</p>
      <p className="criterion-box">{p.criterion}</p>
      <button type="button" className="primary" onClick={p.onDone}>
        {texts.sectionIntroContinue}
      </button>
    </main>
  );
}

export function StageOverlay(p: { ready: boolean; error: string | null; loaded: number; onRetry: () => void }) {
  if (p.error) {
    return (
      <div className="stage-overlay" role="alert">
        <p>
          {texts.loadSetFailed} {p.error}
        </p>
        <button type="button" onClick={p.onRetry}>
          {texts.retry}
        </button>
      </div>
    );
  }
  if (p.ready) return null;
  return (
    <div className="stage-overlay">
      <ProgressBar value={p.loaded} label={texts.loadingSet(Math.round(p.loaded * 100))} />
    </div>
  );
}
