import { StrictMode } from "react";
import { createRoot } from "react-dom/client";
import { Participant } from "./pages/Participant";
import { Preview } from "./preview/Preview";
import { route } from "./route";
import "./styles.css";

function App() {
  const r = route(window.location.pathname);
  if (r.kind === "participant") return <Participant surveyId={r.surveyId} />;
  if (r.kind === "preview") return <Preview surveyId={r.surveyId} />;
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
