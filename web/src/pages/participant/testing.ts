// Shared by the participant unit tests: a two-section assignment and a survey, as the server sends them.
import type { Assignment, SurveyInfo } from "../../lib/types";

const set = (id: string) => ({ set_id: id, stimuli: ["A", "B"].map((l) => ({ label: l, url: `/api/v1/stimuli/${id}-${l}.glb` })) });

export const ASSIGNMENT: Assignment = {
  sections: [
    { section_id: "jitter", title: "Jitter", criterion: "Rank by jitter", sets: [set("j1"), set("j2")] },
    { section_id: "natural", title: "Naturalness", criterion: "Rank by naturalness", sets: [set("n1")] },
  ],
};

export function survey(extra: Partial<SurveyInfo> = {}): SurveyInfo {
  return { survey_id: "s", title: "A study", texts: {}, feedback: [], labels: ["A", "B"], training: set("t"),
    n_sets: 3, ...extra };
}
