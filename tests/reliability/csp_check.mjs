// Loads the built participant app from a running jitterlab server in Chromium (software GL) and reports every
// Content-Security-Policy violation while it starts, takes consent and plays the first set, plus the researcher
// login page. Usage: node tests/reliability/csp_check.mjs BASE_URL SURVEY_ID  -> one JSON line on stdout.
import { chromium } from "playwright-core";
import { CHROMIUM, CHROMIUM_ARGS } from "../e2e/harness.mjs";

const [base, surveyId] = process.argv.slice(2);
if (!base || !surveyId) {
  console.error("usage: node csp_check.mjs BASE_URL SURVEY_ID");
  process.exit(2);
}
const browser = await chromium.launch({ executablePath: CHROMIUM, args: CHROMIUM_ARGS });
const violations = [];
const steps = [];
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 720 } });
  await page.exposeFunction("__cspViolation", (v) => violations.push(v));
  await page.addInitScript(() => {
    document.addEventListener("securitypolicyviolation", (e) =>
      window.__cspViolation(`${e.violatedDirective} blocked ${e.blockedURI || "inline"} (${e.sourceFile}:${e.lineNumber})`),
    );
  });
  page.on("console", (msg) => {
    if (/Content.Security.Policy/i.test(msg.text())) violations.push(`console: ${msg.text()}`);
  });
  await page.goto(`${base}/s/${surveyId}?PROLIFIC_PID=csp-check&STUDY_ID=s&SESSION_ID=x`);
  await page.getByRole("checkbox").check({ timeout: 60_000 });
  await page.getByRole("button", { name: "Start" }).click();
  steps.push("consent");
  await page.getByRole("button", { name: "Begin the study" }).click({ timeout: 60_000 });
  steps.push("begin");
  await page.locator("canvas").first().waitFor({ timeout: 60_000 });
  steps.push("canvas");
  await page.waitForTimeout(8000); // the set's files load and play
  await page.goto(`${base}/admin/login`);
  await page.getByRole("button", { name: "Log in" }).waitFor();
  steps.push("admin-login");
} finally {
  await browser.close();
}
console.log(JSON.stringify({ steps, violations }));
