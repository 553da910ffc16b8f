import type { SetBounds } from "../viewer/layout";

// Shapes of the participant API (docs/contracts.md section 4) and the researcher preview API (section 5).

export interface StimulusRef {
  label: string;
  url: string;
}

export interface AssignedSet {
  set_id: string;
  stimuli: StimulusRef[];
}

export interface AssignedSection {
  section_id: string;
  title?: string;
  criterion: string;
  sets: AssignedSet[];
}

export interface Assignment {
  sections: AssignedSection[];
}

export interface FeedbackQuestion {
  id: string;
  text: string;
  kind: "text" | "scale";
  min?: number;
  max?: number;
}

export interface SurveyInfo {
  survey_id: string;
  title: string;
  texts: Partial<Record<"welcome" | "consent" | "instructions" | "completion", string>>;
  feedback: FeedbackQuestion[];
  labels: string[];
  training: AssignedSet | null;
  n_sets: number;
  /** Per set id: where its characters ever are (the manifest's build-time bounds), metres. */
  bounds?: Record<string, SetBounds>;
  /** Frames per second below which the study cannot be shown as meant (0: no check). */
  min_fps?: number;
  /** Whether the survey takes new participants: "open", or "paused", "closed", "full" (who is in may finish). */
  status?: "open" | "paused" | "closed" | "full";
  /** Whether the config lets `jl_speed` change the playback rate (its browser tests only). */
  allow_speed?: boolean;
}

export interface CreatedParticipant {
  participant_id: string;
  token: string;
  assignment: Assignment;
}

export interface ParticipantState {
  participant_id: string;
  survey_id: string;
  assignment: Assignment;
  answered: Record<string, string[]>;
  completed: boolean;
  feedback: Record<string, string | number> | null;
}

export interface CompletionResult {
  completion_code: string;
  redirect_url: string | null;
}

export interface PreviewStimulus {
  stimulus_id: string;
  variant: string;
  method: string;
  params: Record<string, unknown>;
  url: string;
  is_ground_truth: boolean;
}

export interface PreviewSet {
  section_id: string;
  set_id: string;
  clip: string;
  priority: string;
  stimuli: PreviewStimulus[];
}

export interface PreviewData {
  sets: PreviewSet[];
}

/** The server's error body: {"error": {"status", "code", "message"}}. */
export interface ApiErrorBody {
  error: { status: number; code: string; message: string } | string;
  missing_sets?: string[];
}
