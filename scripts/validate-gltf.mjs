// Runs the Khronos glTF validator (npm `gltf-validator`) on each file given and prints one JSON line
// per file: {"file", "errors", "warnings", "messages": [first error/warning messages]}.
// Exit status 1 when any file has errors. Usage: node scripts/validate-gltf.mjs a.glb b.gltf
// The package is found through NODE_PATH (scripts/install-gltf-validator.sh prints it).
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import path from "node:path";

const require = createRequire(import.meta.url);
const validator = require("gltf-validator");
let failed = false;
for (const file of process.argv.slice(2)) {
  const report = await validator.validateBytes(new Uint8Array(readFileSync(file)), {
    uri: file,
    externalResourceFunction: (uri) =>
      Promise.resolve(new Uint8Array(readFileSync(path.resolve(path.dirname(file), decodeURIComponent(uri))))),
  });
  const messages = report.issues.messages.filter((m) => m.severity <= 1).slice(0, 8).map((m) => `${m.code} ${m.pointer ?? ""}: ${m.message}`);
  console.log(JSON.stringify({ file, errors: report.issues.numErrors, warnings: report.issues.numWarnings, messages }));
  failed ||= report.issues.numErrors > 0;
}
process.exit(failed ? 1 : 0);
