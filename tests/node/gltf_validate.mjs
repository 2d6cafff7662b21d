// The Khronos glTF Validator (npm gltf-validator, the reference implementation of the spec's
// rules) on one file; prints its report's counts and each distinct error (code and place) as
// JSON.
//
//   node gltf_validate.mjs FILE.glb > report.json
import { readFileSync } from 'node:fs';
import validator from 'gltf-validator';

const [path] = process.argv.slice(2);
const report = await validator.validateBytes(new Uint8Array(readFileSync(path)), {
  maxIssues: 0, // every issue, so a file's own errors can be told from new ones
  // Textures and external files are not the exporter's; the animation is.
  externalResourceFunction: () => Promise.reject(new Error('no external resources')),
});
const issues = report.issues;
process.stdout.write(JSON.stringify({
  numErrors: issues.numErrors,
  numWarnings: issues.numWarnings,
  errors: [...new Set(issues.messages.filter((m) => m.severity === 0).map((m) => `${m.code} ${m.pointer}`))],
  warnings: [...new Set(issues.messages.filter((m) => m.severity === 1).map((m) => m.code))],
  animations: report.info?.animationCount,
}));
