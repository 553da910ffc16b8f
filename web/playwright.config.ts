// The browser suite: real Debian Chromium (software WebGL) against the real Flask server, which
// tests/e2e/global-setup.ts starts, one per worker, each with a fresh SQLite database and the built demo bundle.
import { defineConfig } from "@playwright/test";
import { CHROMIUM, CHROMIUM_ARGS } from "../tests/e2e/harness.mjs";
import { E2E_WORKERS } from "../tests/e2e/workers.mjs";

export default defineConfig({
  testDir: "../tests/e2e",
  testMatch: "*.spec.ts",
  outputDir: "../test-results/e2e",
  globalSetup: "../tests/e2e/global-setup.ts",
  // JL_E2E_WORKERS browsers at once (default 2: tests/e2e/workers.mjs), each worker with a server of its own
  // (global-setup.ts), tests spread one by one; generous per-test limits.
  workers: E2E_WORKERS,
  fullyParallel: true,
  retries: 0,
  timeout: 300_000,
  expect: { timeout: 30_000 },
  reporter: [["list"]],
  use: {
    // A small viewport keeps software GL fast; the screenshot test switches to 1280 x 720.
    viewport: { width: 960, height: 600 },
    launchOptions: { executablePath: CHROMIUM, args: CHROMIUM_ARGS },
    trace: "off",
    screenshot: "only-on-failure",
  },
});
