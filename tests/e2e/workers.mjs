// How many browsers run at once (JL_E2E_WORKERS, default 1; 2 halves the time but one spec timed out at a slow hour); each has its own server.
const raw = process.env.JL_E2E_WORKERS ?? "1";
if (!/^[1-9][0-9]*$/.test(raw)) throw new Error(`JL_E2E_WORKERS must be a positive integer, got ${JSON.stringify(raw)}`);
export const E2E_WORKERS = Number(raw);
