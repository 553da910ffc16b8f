export const E2E_WORKERS: number;
