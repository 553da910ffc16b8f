// Validate .glb files with the Khronos glTF Validator; prints one JSON line per file:
// {"file", "errors", "warnings", "infos", "messages": [first few issues]}. Exit code 1 if any file has errors.
import { readFile } from "node:fs/promises";
import { createRequire } from "node:module";

const require = createRequire(import.meta.url);
const validator = require("gltf-validator");

let failed = false;
for (const file of process.argv.slice(2)) {
  const data = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(data, { maxIssues: 50 });
  const { numErrors, numWarnings, numInfos, messages } = report.issues;
  if (numErrors > 0) failed = true;
  const brief = messages.slice(0, 10).map((m) => ({ code: m.code, severity: m.severity, pointer: m.pointer, message: m.message }));
  console.log(JSON.stringify({ file, errors: numErrors, warnings: numWarnings, infos: numInfos, messages: brief }));
}
process.exit(failed ? 1 : 0);
