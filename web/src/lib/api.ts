// The participant API client (docs/contracts.md section 4). Errors carry the HTTP status so the
// caller can tell a network cut (status 0) from a refusal.
import type { QueueItem } from "./queue";
import type {
  ApiErrorBody,
  CompletionResult,
  CreatedParticipant,
  ParticipantState,
  PreviewData,
  SurveyInfo,
} from "./types";

export class ApiError extends Error {
  constructor(
    readonly status: number,
    message: string,
    readonly body: ApiErrorBody | null = null,
    /** The response's Retry-After in ms (429, 503), 0 when absent. */
    readonly retryAfterMs = 0,
  ) {
    super(message);
    this.name = "ApiError";
  }
}

async function request<T>(method: string, url: string, body?: unknown, token?: string): Promise<T> {
  const headers: Record<string, string> = { Accept: "application/json" };
  if (body !== undefined) headers["Content-Type"] = "application/json";
  if (token) headers.Authorization = `Bearer ${token}`;
  let res: Response;
  try {
    res = await fetch(url, {
      method,
      headers,
      body: body === undefined ? undefined : JSON.stringify(body),
      credentials: "same-origin",
    });
  } catch (err) {
    throw new ApiError(0, err instanceof Error ? err.message : String(err));
  }
  const text = await res.text();
  let parsed: unknown;
  try {
    parsed = text ? JSON.parse(text) : null;
  } catch {
    parsed = null;
  }
  if (!res.ok) {
    const errBody = parsed as ApiErrorBody | null;
    const message = errorMessage(errBody) ?? `${method} ${url}: HTTP ${res.status}`;
    throw new ApiError(res.status, message, errBody, retryAfterMs(res.headers.get("Retry-After")));
  }
  return parsed as T;
}

/** Retry-After as seconds or an HTTP date, in ms from now; 0 when absent or unreadable. */
export function retryAfterMs(header: string | null, now: number = Date.now()): number {
  if (!header) return 0;
  const seconds = Number(header);
  if (Number.isFinite(seconds)) return Math.max(0, seconds * 1000);
  const at = Date.parse(header);
  return Number.isNaN(at) ? 0 : Math.max(0, at - now);
}

function errorMessage(body: ApiErrorBody | null): string | null {
  if (!body || body.error === undefined) return null;
  return typeof body.error === "string" ? body.error : body.error.message;
}

const enc = encodeURIComponent;

export const api = {
  survey: (surveyId: string) => request<SurveyInfo>("GET", `/api/v1/surveys/${enc(surveyId)}`),
  createParticipant: (surveyId: string, prolific: Record<string, string>) =>
    request<CreatedParticipant>("POST", `/api/v1/surveys/${enc(surveyId)}/participants`, prolific),
  participant: (pid: string, token: string) =>
    request<ParticipantState>("GET", `/api/v1/participants/${enc(pid)}`, undefined, token),
  complete: (pid: string, token: string) =>
    request<CompletionResult>("POST", `/api/v1/participants/${enc(pid)}/complete`, {}, token),
  screenout: (surveyId: string, body: { reason: string; fps?: number; screen?: { width: number; height: number }; prolific_pid?: string }) =>
    request<{ stored: boolean }>("POST", `/api/v1/surveys/${enc(surveyId)}/screenouts`, body),
  preview: (surveyId: string) => request<PreviewData>("GET", `/admin/api/surveys/${enc(surveyId)}/preview`),
  rankingUrl: (pid: string, setId: string) => `/api/v1/participants/${enc(pid)}/rankings/${enc(setId)}`,
  feedbackUrl: (pid: string) => `/api/v1/participants/${enc(pid)}/feedback`,
};

/** The queue's sender: one HTTP request per item, status 0 for a network error. */
export async function sendQueueItem(
  item: QueueItem,
): Promise<{ status: number; message?: string; retryAfterMs?: number }> {
  try {
    await request<unknown>(item.method, item.url, item.body, item.token);
    return { status: 200 };
  } catch (err) {
    if (err instanceof ApiError) return { status: err.status, message: err.message, retryAfterMs: err.retryAfterMs };
    throw err;
  }
}
