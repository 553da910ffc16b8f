import { lazy, StrictMode, Suspense } from "react";
import { createRoot } from "react-dom/client";
import { Participant } from "./pages/Participant";
import { route } from "./route";
import "./styles.css";

// The researcher preview is its own chunk: a participant never downloads it.
const Preview = lazy(() => import("./preview/Preview").then((m) => ({ default: m.Preview })));

function App() {
  const r = route(window.location.pathname);
  if (r.kind === "participant") return <Participant surveyId={r.surveyId} />;
  if (r.kind === "preview") {
    return (
      <Suspense fallback={<p className="page">Loading…</p>}>
        <Preview surveyId={r.surveyId} />
      </Suspense>
    );
  }
  return (
    <main className="page narrow" role="alert">
      <p>This address does not lead to a study. Please use the link you were given.</p>
    </main>
  );
}

const root = document.getElementById("root");
if (!root) throw new Error("index.html has no #root element");
createRoot(root).render(
  <StrictMode>
    <App />
  </StrictMode>,
);
