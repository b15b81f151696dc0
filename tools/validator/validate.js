#!/usr/bin/env node
// Runs the Khronos glTF validator (npm gltf-validator, pinned in package-lock.json) over
// the .glb / .gltf files named on the command line:
//     node tools/validator/validate.js FILE...
// Prints one line per file with its error, warning, info and hint counts, then every
// error and warning; exits 1 when any file has an error or a warning (infos and hints
// are allowed), 2 on bad usage or an unreadable file.
'use strict';

const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

async function validateFile(file) {
  const data = fs.readFileSync(file);
  const report = await validator.validateBytes(new Uint8Array(data), {
    uri: path.basename(file),
    maxIssues: 0,
    writeTimestamp: false,
    externalResourceFunction: (uri) =>
      fs.promises.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri))),
  });
  const issues = report.issues;
  console.log(`${file}: ${issues.numErrors} errors, ${issues.numWarnings} warnings, ` +
              `${issues.numInfos} infos, ${issues.numHints} hints`);
  for (const m of issues.messages) {
    // severity: 0 error, 1 warning, 2 info, 3 hint
    const level = ['error', 'warning', 'info', 'hint'][m.severity];
    if (m.severity <= 1 || process.env.INS_VALIDATE_VERBOSE) {
      console.log(`  ${level} ${m.code} ${m.pointer || ''}: ${m.message}`);
    }
  }
  return issues.numErrors + issues.numWarnings === 0;
}

async function main() {
  const files = process.argv.slice(2);
  if (files.length === 0) {
    console.error('usage: validate.js FILE...');
    process.exit(2);
  }
  let ok = true;
  for (const file of files) {
    try {
      ok = (await validateFile(file)) && ok;
    } catch (e) {
      console.error(`validate.js: ${file}: ${e && e.message ? e.message : e}`);
      process.exit(2);
    }
  }
  process.exit(ok ? 0 : 1);
}

main();
