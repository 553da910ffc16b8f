// Starts one server per Playwright worker, each with its own fresh database (a spec that pauses the demo
// survey or publishes its own must not disturb a spec running beside it); the test app is built once. A
// worker finds its server by its parallel index (helpers.ts). Playwright passes environment set here on.
// The whole-survey tests' short survey (configs/whole.yaml) is built beside the servers' start and
// published into every worker's database.
import { buildInBackground, buildTestApp, publish, startServer } from "./harness.mjs";
import { E2E_WORKERS } from "./workers.mjs";

export default async function globalSetup(): Promise<() => Promise<void>> {
  const webDist = buildTestApp();
  const whole = buildInBackground("tests/e2e/configs/whole.yaml");
  let servers: Awaited<ReturnType<typeof startServer>>[];
  try {
    servers = await Promise.all(Array.from({ length: E2E_WORKERS }, () => startServer({ webDist })));
  } catch (err) {
    await whole.catch(() => undefined); // the server's failure is the one to report
    throw err;
  }
  const stop = async () => {
    await Promise.all(servers.map((s) => s.stop()));
  };
  try {
    const wholeDir = await whole;
    const wholeIds = servers.map((server) => publish(wholeDir, server.databaseUrl));
    process.env.JL_E2E_WHOLE_SURVEY = wholeIds[0];
    process.env.JL_E2E_WHOLE_BUNDLE = wholeDir;
  } catch (err) {
    await stop();
    throw err;
  }
  servers.forEach((server, i) => {
    process.env[`JL_E2E_BASE_URL_${i}`] = server.baseURL;
    process.env[`JL_E2E_DATABASE_URL_${i}`] = server.databaseUrl;
  });
  process.env.JL_E2E_SURVEY = servers[0].surveyId;
  return stop;
}
