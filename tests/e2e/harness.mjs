// Starts the real jitterlab server for the browser tests and the viewer benchmark: a fresh
// SQLite database in a temp folder, the demo bundle published into it, a researcher account,
// and `jitterlab serve` on a free port. stop() ends the server and removes the folder.
import { spawn, spawnSync } from "node:child_process";
import { existsSync, mkdtempSync, readFileSync, rmSync } from "node:fs";
import { createServer } from "node:net";
import { tmpdir } from "node:os";
import { join, resolve } from "node:path";

export const REPO = resolve(import.meta.dirname, "..", "..");
export const ADMIN = { username: "e2e-researcher", password: "e2e-password-1" };
export const CHROMIUM = "/usr/bin/chromium";
// Headless Chromium on these machines: no sandbox as root, no network chatter, SwiftShader (software) GL.
export const CHROMIUM_ARGS = [
  "--no-sandbox",
  "--disable-gpu",
  "--disable-quic",
  "--no-first-run",
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
  "--use-angle=swiftshader",
  "--enable-unsafe-swiftshader",
];

function jitterlabCommand() {
  const bin = join(REPO, ".venv", "bin", "jitterlab");
  if (existsSync(bin)) return [bin];
  return [join(REPO, ".venv", "bin", "python"), "-m", "jitterlab.cli"];
}

function freePort() {
  return new Promise((res, rej) => {
    const srv = createServer();
    srv.unref();
    srv.on("error", rej);
    srv.listen(0, "127.0.0.1", () => {
      const { port } = srv.address();
      srv.close(() => res(port));
    });
  });
}

function run(cmd, args, env, cwd = REPO) {
  const r = spawnSync(cmd, args, { cwd, env, encoding: "utf8" });
  if (r.status !== 0) {
    throw new Error(`${[cmd, ...args].join(" ")} failed (exit ${r.status}):\n${r.stderr || r.stdout}`);
  }
  return r.stdout;
}

async function waitFor(url, child, timeoutMs) {
  const until = Date.now() + timeoutMs;
  let last = "";
  while (Date.now() < until) {
    if (child.exitCode !== null) throw new Error(`the server exited with code ${child.exitCode} before answering`);
    try {
      const r = await fetch(url);
      if (r.ok) return;
      last = `HTTP ${r.status}`;
    } catch (err) {
      last = String(err);
    }
    await new Promise((r) => setTimeout(r, 250));
  }
  throw new Error(`the server did not answer ${url} within ${timeoutMs} ms (${last})`);
}

export function bundlePath(bundle) {
  return resolve(REPO, bundle ?? process.env.JITTERLAB_E2E_BUNDLE ?? "build/demo");
}

/**
 * The app as the tests and the benchmark need it: built from the current sources into
 * web/dist-test with the test hooks (`window.__jitterlab`), which production builds leave out.
 */
export function buildTestApp() {
  const out = join(REPO, "web", "dist-test");
  const vite = join(REPO, "node_modules", ".bin", "vite");
  run(vite, ["build", "--outDir", out, "--emptyOutDir", "--logLevel", "warn"], {
    ...process.env,
    VITE_TEST_HOOKS: "1",
  }, join(REPO, "web"));
  return out;
}

/**
 * @param {{ bundle?: string, surveyId?: string, webDist?: string }} [opts] webDist: an app already built by
 *   buildTestApp (several servers share one build)
 * @returns {Promise<{ baseURL: string, databaseUrl: string, surveyId: string, stop: () => Promise<void> }>}
 */
export async function startServer(opts = {}) {
  const bundle = bundlePath(opts.bundle);
  if (!existsSync(join(bundle, "manifest.json"))) {
    throw new Error(`${bundle}/manifest.json is missing: run \`make bundle\` (jitterlab build survey_configs/demo.yaml --out build/demo)`);
  }
  const webDist = opts.webDist ?? buildTestApp();
  const dir = mkdtempSync(join(tmpdir(), "jitterlab-e2e-"));
  const databaseUrl = `sqlite:///${join(dir, "e2e.sqlite3")}`;
  const env = { ...process.env, DATABASE_URL: databaseUrl, JITTERLAB_SECRET_KEY: "e2e-only-secret", JITTERLAB_WEB_DIST: webDist };
  const [cmd, ...pre] = jitterlabCommand();
  run(cmd, [...pre, "publish", bundle], env);
  run(cmd, [...pre, "admin", "create", "--username", ADMIN.username, "--password", ADMIN.password], env);
  const port = await freePort();
  const child = spawn(cmd, [...pre, "serve", "--port", String(port), "--host", "127.0.0.1"], {
    cwd: dir,
    env,
    stdio: ["ignore", "ignore", "pipe"],
  });
  let stderr = "";
  child.stderr.on("data", (d) => {
    stderr = (stderr + d).slice(-4000);
  });
  const baseURL = `http://127.0.0.1:${port}`;
  const surveyId = opts.surveyId ?? "demo";
  try {
    await waitFor(`${baseURL}/api/v1/surveys/${surveyId}`, child, 60_000);
  } catch (err) {
    child.kill("SIGTERM");
    rmSync(dir, { recursive: true, force: true });
    throw new Error(`${err.message}\n${stderr}`);
  }
  const stop = async () => {
    if (child.exitCode === null) {
      const exited = new Promise((r) => child.once("exit", r));
      child.kill("SIGTERM");
      await Promise.race([exited, new Promise((r) => setTimeout(r, 5000))]);
      if (child.exitCode === null) child.kill("SIGKILL");
    }
    rmSync(dir, { recursive: true, force: true });
  };
  return { baseURL, databaseUrl, surveyId, stop };
}

/** `jitterlab build` of `config` (relative to the repository) into build/e2e/<name>: command, arguments, folder. */
function buildCommand(config) {
  const out = join(REPO, "build", "e2e", config.split("/").pop().replace(/\.ya?ml$/, ""));
  const [cmd, ...pre] = jitterlabCommand();
  return { cmd, args: [...pre, "build", join(REPO, config), "--out", out], out };
}

function e2eEnv(databaseUrl) {
  return { ...process.env, DATABASE_URL: databaseUrl, JITTERLAB_SECRET_KEY: "e2e-only-secret" };
}

/** Publish the bundle in `dir` into `databaseUrl`; returns the survey id (from its manifest). */
export function publish(dir, databaseUrl) {
  const [cmd, ...pre] = jitterlabCommand();
  run(cmd, [...pre, "publish", dir], e2eEnv(databaseUrl));
  return JSON.parse(readFileSync(join(dir, "manifest.json"), "utf8")).survey_id;
}

/**
 * Build `config` (a survey config, relative to the repository) into build/e2e/<name> and publish it
 * into the running suite's database; returns the survey id (from the built manifest).
 */
export function buildAndPublish(config, databaseUrl) {
  const { cmd, args, out } = buildCommand(config);
  run(cmd, args, e2eEnv(databaseUrl));
  return publish(out, databaseUrl);
}

/**
 * Build `config` into build/e2e/<name> in a process of its own, so that the caller can start servers
 * meanwhile; resolves to the bundle's folder.
 */
export function buildInBackground(config) {
  const { cmd, args, out } = buildCommand(config);
  return new Promise((res, rej) => {
    const child = spawn(cmd, args, {
      cwd: REPO,
      stdio: ["ignore", "ignore", "pipe"],
    });
    let stderr = "";
    child.stderr.on("data", (d) => {
      stderr = (stderr + d).slice(-4000);
    });
    child.on("error", rej);
    child.on("exit", (code) => (code === 0 ? res(out) : rej(new Error(`jitterlab build ${config} failed (exit ${code}):\n${stderr}`))));
  });
}
