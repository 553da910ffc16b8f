// How many browsers run at once (JL_E2E_WORKERS), each with its own server. Default 2, one per core: two halve
// the suite's time here (a third gains nothing, the suite is CPU-bound). JL_E2E_WORKERS=1 runs one at a time.
const raw = process.env.JL_E2E_WORKERS ?? "2";
if (!/^[1-9][0-9]*$/.test(raw)) throw new Error(`JL_E2E_WORKERS must be a positive integer, got ${JSON.stringify(raw)}`);
export const E2E_WORKERS = Number(raw);
