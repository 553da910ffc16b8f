// The participant's survey: consent -> instructions (+ practice) -> every assigned set in order
// -> feedback -> completion. Answers go through the retry queue; the stage after a reload is
// worked out from the server's record plus whatever is still queued (participant/ holds the parts).
import { ParticipantScreen } from "./participant/ParticipantScreen";
import { useParticipantFlow } from "./participant/useParticipantFlow";

export function Participant({ surveyId }: { surveyId: string }) {
  const flow = useParticipantFlow(surveyId);
  return <ParticipantScreen flow={flow} />;
}
