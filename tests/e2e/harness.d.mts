export const REPO: string;
export const ADMIN: { username: string; password: string };
export const CHROMIUM: string;
export const CHROMIUM_ARGS: string[];
export function buildTestApp(): string;
export function startServer(opts?: { bundle?: string; surveyId?: string; webDist?: string }): Promise<{
  baseURL: string;
  databaseUrl: string;
  surveyId: string;
  stop: () => Promise<void>;
}>;
export function bundlePath(bundle?: string): string;
export function buildAndPublish(config: string, databaseUrl: string): string;
export function publish(dir: string, databaseUrl: string): string;
export function buildInBackground(config: string): Promise<string>;
