#!/usr/bin/python3
"""Runs `ins` on every malformed input of make_bad_inputs.py and checks each refusal:
exit status 2, exactly one line on standard error that matches the case's pattern (so it
names the problem), no sanitizer report (that would be more lines, and another status), and
the output neither created nor changed. The valid files the cases come from must be accepted.

usage: run_bad_inputs.py INS MAKE_CHECKPOINT MAKE_TOY_DATASET [CASE_NAME_REGEX]"""
import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import make_bad_inputs  # noqa: E402


def digest(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest() if os.path.exists(path) else None


def main(argv):
    ins, make_checkpoint, make_toy = argv[1:4]
    only = re.compile(argv[4]) if len(argv) > 4 else None
    work = tempfile.mkdtemp(prefix="ins-bad-input.")
    try:
        base = os.path.join(work, "base")
        os.makedirs(base)
        for name, frames in (("data", 3), ("one", 1)):
            subprocess.run(["/usr/bin/python3", make_toy, os.path.join(base, name), str(frames)], check=True)
        subprocess.run([make_checkpoint, os.path.join(base, "model.safetensors")], check=True)
        subprocess.run([make_checkpoint, os.path.join(base, "three.safetensors"), "3"], check=True)
        cases, controls = make_bad_inputs.make_cases(os.path.join(work, "cases"), base)
        failures = []
        kinds = set()
        for c in cases:
            if only and not only.search(c["name"]):
                continue
            out = c["out"]
            before = digest(out) if out else None
            t0 = time.time()
            p = subprocess.run([ins] + c["args"], capture_output=True, text=True, errors="replace")
            dt = time.time() - t0
            lines = p.stderr.splitlines()
            problems = []
            if p.returncode != 2:
                problems.append("exit %d, not 2" % p.returncode)
            if len(lines) != 1:
                problems.append("%d lines on stderr, not 1" % len(lines))
            elif not re.search(c["expect"], lines[0], re.I):
                problems.append("message does not match /%s/" % c["expect"])
            if p.stdout:
                problems.append("wrote to stdout: %r" % p.stdout[:200])
            if out and c.get("old") and digest(out) != before:
                problems.append("changed the existing output %s" % out)
            if out and not c.get("old") and os.path.exists(out):
                problems.append("created the output %s" % out)
            if out:
                # the CSV log and loss plot of a checkpoint, temporary files beside the output
                stem = os.path.splitext(out)[0]
                left = [f for f in os.listdir(os.path.dirname(out))
                        if ".tmp." in f or (c["args"][0] == "train" and f in (os.path.basename(stem) + ".csv",
                                                                                os.path.basename(stem) + ".png"))]
                if left:
                    problems.append("left files behind: %s" % left)
            status = "ok" if not problems else "FAIL: " + "; ".join(problems)
            print("%-24s %-26s %5.2fs  %s\n    stderr: %s" % (c["name"], c["what"], dt, status,
                                                               p.stderr.strip().replace("\n", "\n            ")))
            kinds.add(c["what"])
            if problems:
                failures.append(c["name"])
        for args in controls if not only else []:
            p = subprocess.run([ins] + args, capture_output=True, text=True, errors="replace")
            print("control: ins %s -> exit %d" % (" ".join(args[:2]), p.returncode))
            if p.returncode != 0:
                print("    stderr: " + p.stderr.strip())
                failures.append("control " + " ".join(args[:3]))
        n = len([c for c in cases if not only or only.search(c["name"])])
        print("bad-input: %d cases (%d kinds of damage), %d failed" % (n, len(kinds), len(failures)))
        if failures:
            print("failed: " + ", ".join(failures))
            return 1
        if not only and n < 30:
            print("bad-input: fewer than 30 cases")
            return 1
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
