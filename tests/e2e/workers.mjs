// How many browsers run at once (JL_E2E_WORKERS), each with its own server. Default 1: two halve the suite's
// time, but reliability.spec's tab-close spec timed out on two workers when the machine was slowest.
const raw = process.env.JL_E2E_WORKERS ?? "1";
if (!/^[1-9][0-9]*$/.test(raw)) throw new Error(`JL_E2E_WORKERS must be a positive integer, got ${JSON.stringify(raw)}`);
export const E2E_WORKERS = Number(raw);
