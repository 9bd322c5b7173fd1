// Independent check of HumanPT weld job files with Ajv (JSON Schema draft 2020-12):
//   node check_weld_job.mjs <weld_job.schema.json> <job.json>...
// Each job must be valid against the schema. To show that the validator rejects what the schema
// forbids, a copy of the first job with one fault at a time (a missing member, a bad checksum,
// an unknown member, a wrong type, an unknown break reason, an arc without its radius, when the
// job has an arc) must each be refused.
// Exit 0 pass, 1 fail, 77 skip (the npm packages are not installed).
import fs from "node:fs";

let Ajv2020;
try {
  Ajv2020 = (await import("ajv/dist/2020.js")).default;
} catch (e) {
  console.log(`SKIP: npm packages missing in tests/system/weld_job_js (run tools/setup.sh --with-test-tools): ${e.message}`);
  process.exit(77);
}

const [schemaFile, ...jobFiles] = process.argv.slice(2);
if (!schemaFile || jobFiles.length === 0) {
  console.error("usage: node check_weld_job.mjs <weld_job.schema.json> <job.json>...");
  process.exit(1);
}
// Strict, except for Ajv's own lint that every name in a "required" of an if/then branch be
// declared in that branch: the schema declares the arc's members once, beside the line's.
const ajv = new Ajv2020({ allErrors: true, strict: true, strictRequired: false });
const validate = ajv.compile(JSON.parse(fs.readFileSync(schemaFile, "utf8")));

let failed = 0;
let passed = 0;
const firstJob = JSON.parse(fs.readFileSync(jobFiles[0], "utf8"));
for (const file of jobFiles) {
  const job = JSON.parse(fs.readFileSync(file, "utf8"));
  if (validate(job)) {
    const points = job.segments.reduce((n, s) => n + s.points.length, 0);
    console.log(`valid: ${file}: ${job.segments.length} segment(s), ${points} points`);
    passed++;
  } else {
    console.error(`INVALID: ${file}: ${ajv.errorsText(validate.errors)}`);
    failed++;
  }
}

const faults = {
  "a point without its speed": (j) => delete j.segments[0].points[1].speed_mm_s,
  "a checksum of 63 digits": (j) => (j.source.path_sha256 = j.source.path_sha256.slice(1)),
  "an unknown member in a corner or primitive": (j) => (j.segments[0].primitives[0].colour = "red"),
  "a position of two numbers": (j) => (j.segments[0].points[0].position_mm = [1, 2]),
  "a travel angle given as text": (j) => (j.segments[0].points[0].travel_deg = "10"),
  "a negative speed": (j) => (j.segments[0].points[2].speed_mm_s = -1),
  "an unknown break reason": (j) => j.breaks.push({ after_segment: 0, reason: "lunch", start_time_s: 1, end_time_s: 2 }),
  "a format of another name": (j) => (j.format = "weld_job"),
  "an arc without its radius": (j) => {
    const arc = j.segments.flatMap((s) => s.primitives).find((p) => p.kind === "arc");
    if (!arc) return false;  // a job of lines only (the demo's short segment)
    delete arc.radius_mm;
  },
  "a line with an arc's centre": (j) => (j.segments[0].primitives[0].centre_mm = [0, 0, 0]),
};
for (const [what, fault] of Object.entries(faults)) {
  const j = structuredClone(firstJob);
  if (fault(j) === false) {
    console.log(`not tried: ${what}: the first job has nothing to break so`);
    continue;
  }
  if (validate(j)) {
    console.error(`NOT REFUSED: ${what}`);
    failed++;
  } else {
    console.log(`refused as it should be: ${what}: ${ajv.errorsText(validate.errors).slice(0, 120)}`);
    passed++;
  }
}
console.log(`weld job schema check: ${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
