// What the participant link carries: Prolific's ids, and one documented test-only switch.

export interface ProlificIds {
  prolific_pid?: string;
  study_id?: string;
  session_id?: string;
}

export function prolificIds(search: string): ProlificIds {
  const q = new URLSearchParams(search);
  const out: ProlificIds = {};
  const pid = q.get("PROLIFIC_PID");
  const study = q.get("STUDY_ID");
  const session = q.get("SESSION_ID");
  if (pid) out.prolific_pid = pid;
  if (study) out.study_id = study;
  if (session) out.session_id = session;
  return out;
}

export const MIN_SPEED = 0.25;
export const MAX_SPEED = 16;

/**
 * `jl_speed` multiplies the playback rate so the end-to-end tests can finish "one full loop"
 * quickly under software rendering. It only changes how fast the animation plays; the server
 * still receives every answer the same way, and `loops_watched` / `seconds_on_set` let a
 * researcher spot a participant who used it. Out-of-range values are refused (speed 1).
 */
export function speedMultiplier(search: string): number {
  const raw = new URLSearchParams(search).get("jl_speed");
  if (raw === null) return 1;
  const v = Number(raw);
  return Number.isFinite(v) && v >= MIN_SPEED && v <= MAX_SPEED ? v : 1;
}
