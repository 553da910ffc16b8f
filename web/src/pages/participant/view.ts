// What the participant page shows, and the one rule about moving between views: forward only.
import type { Stage } from "../../lib/session";

export type View =
  | Stage
  | { kind: "loading" }
  | { kind: "welcome" }
  | { kind: "training" }
  | { kind: "closed"; status: string }
  | { kind: "error"; message: string };

/** A view's place in the survey: sets in order, then feedback, finishing and done (the rest: 0). */
export function stageOrder(v: View): number {
  switch (v.kind) {
    case "set":
      return 10 + v.index;
    case "feedback":
      return 100000;
    case "finishing":
      return 100001;
    case "done":
      return 100002;
    default:
      return 0;
  }
}

/** Whether `next` may replace `current`: another tab (or a late answer) must never send a tab back. */
export function isForward(next: View, current: View): boolean {
  return stageOrder(next) >= stageOrder(current) || current.kind === "loading";
}

/** The view after set `index` of `nSteps` is answered. */
export function viewAfterSet(index: number, nSteps: number, hasFeedback: boolean): View {
  if (index + 1 < nSteps) return { kind: "set", index: index + 1 };
  return hasFeedback ? { kind: "feedback" } : { kind: "finishing" };
}
