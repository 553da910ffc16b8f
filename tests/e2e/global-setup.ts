// Starts one server for the whole suite; Playwright passes environment set here to the workers.
import { startServer } from "./harness.mjs";

export default async function globalSetup(): Promise<() => Promise<void>> {
  const server = await startServer();
  process.env.JL_E2E_BASE_URL = server.baseURL;
  process.env.JL_E2E_SURVEY = server.surveyId;
  process.env.JL_E2E_DATABASE_URL = server.databaseUrl;
  return server.stop;
}
