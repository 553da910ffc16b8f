// Assignment handling: the server's nested sections -> sets become one ordered list of steps,
// and the resume position follows from which sets already have an answer.
import type { AssignedSet, Assignment } from "./types";

export interface SetStep {
  /** 0-based position in the participant's whole survey. */
  index: number;
  sectionId: string;
  sectionTitle: string;
  criterion: string;
  /** True for the first set of a section, where the criterion changes. */
  startsSection: boolean;
  set: AssignedSet;
}

export function flattenAssignment(assignment: Assignment): SetStep[] {
  if (!assignment || !Array.isArray(assignment.sections)) {
    throw new Error("assignment.sections is missing");
  }
  const steps: SetStep[] = [];
  const seen = new Set<string>();
  for (const section of assignment.sections) {
    section.sets.forEach((set, i) => {
      if (seen.has(set.set_id)) throw new Error(`set ${set.set_id} appears twice in the assignment`);
      if (set.stimuli.length === 0) throw new Error(`set ${set.set_id} has no stimuli`);
      seen.add(set.set_id);
      steps.push({
        index: steps.length,
        sectionId: section.section_id,
        sectionTitle: section.title ?? section.section_id,
        criterion: section.criterion,
        startsSection: i === 0,
        set: { ...set, stimuli: [...set.stimuli].sort((a, b) => a.label.localeCompare(b.label)) },
      });
    });
  }
  return steps;
}

/** Index of the first step without an answer; steps.length when every set is answered. */
export function firstUnanswered(steps: readonly SetStep[], answered: ReadonlySet<string>): number {
  const i = steps.findIndex((s) => !answered.has(s.set.set_id));
  return i < 0 ? steps.length : i;
}

/** Labels of a set in screen order (the assignment's label is the on-screen position). */
export function labelsOf(set: AssignedSet): string[] {
  return set.stimuli.map((s) => s.label).sort();
}
