#!/usr/bin/python3
"""Runs the whole ctest suite under valgrind memcheck (docs/RELIABILITY.md).

    scripts/valgrind.py [--build DIR] [--jobs N] [--only REGEX] [--skip REGEX]
                        [--full] [--track-origins]

DIR (default build) is a configured, built tree without sanitizers (valgrind and ASan do not
mix). Every test ctest knows is run, N at a time (default 2):

- a Check suite (a test_* executable) runs in-process under valgrind (CK_FORK=no, so valgrind
  sees the test code, not a forked child);
- any other test (the command-line scripts) runs as ctest would run it, but each program of
  the build tree named on its command line (ins, make_checkpoint, ...) is replaced by a small
  wrapper that runs it under valgrind, so every `ins` the script starts is checked.

A test fails when it fails as a test, or when any of its processes reports an invalid access,
a use of uninitialised memory, or a definite or indirect leak (a full leak check). "Possibly
lost" and "still reachable" blocks are OpenMP's and OpenBLAS's thread pools, alive until exit:
not errors. A process the test kills on purpose (SIGKILL) leaves a log with no summary; its
errors up to the kill still count.

The few suites that repeat one check thousands of times (finite differences over every
tensor, PIN inverses over 10^5 points, training sweeps) read INS_TEST_LIGHT=1, which this
sets unless --full, and run fewer repetitions of the same code paths.
"""
import argparse
import concurrent.futures
import json
import os
import re
import shutil
import stat
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Lines of a memcheck log that are errors (each error's first line; leak records named).
ERROR_LINE = re.compile(
    r"==\d+== (Invalid (read|write|free)|Mismatched free|Conditional jump|Use of uninitialised"
    r"|Syscall param|Source and destination overlap|Argument .* of function .* has a fishy"
    r"|.* bytes in .* blocks are (definitely|indirectly) lost)")
SUMMARY = re.compile(r"==\d+== ERROR SUMMARY: (\d+) errors")


def memcheck_args(log, track_origins):
    args = ["valgrind", "--tool=memcheck", "--leak-check=full",
            "--show-leak-kinds=definite,indirect", "--errors-for-leak-kinds=definite,indirect",
            "--num-callers=30", "--log-file=" + log]
    if track_origins:
        args.append("--track-origins=yes")  # says where uninitialised bytes came from; 2x slower
    return args


def ctest_tests(build):
    out = subprocess.run(["ctest", "--test-dir", build, "--show-only=json-v1"],
                         check=True, capture_output=True, text=True).stdout
    for t in json.loads(out)["tests"]:
        if "command" not in t:  # ctest names no command for a test whose program is not built
            print(f"{t['name']}: its program is not built; not run", file=sys.stderr)
            continue
        props = {p["name"]: p["value"] for p in t.get("properties", [])}
        env = {}
        for kv in props.get("ENVIRONMENT", []):
            k, _, v = kv.partition("=")
            env[k] = v
        yield (t["name"], t["command"], props.get("WORKING_DIRECTORY", build), env,
               props.get("SKIP_RETURN_CODE"))


def build_programs(command, build):
    """The arguments that are executables of the build tree (not scripts, not directories)."""
    build = os.path.realpath(build)
    for i, arg in enumerate(command):
        path = os.path.realpath(arg)
        if (path.startswith(build + os.sep) and os.path.isfile(path) and os.access(path, os.X_OK)
                and open(path, "rb").read(4) == b"\x7fELF"):
            yield i, path


def make_wrapper(path, program, logs, track_origins):
    log = os.path.join(logs, os.path.basename(program) + ".%p.log")
    args = " ".join("'%s'" % a for a in memcheck_args(log, track_origins))
    with open(path, "w") as f:
        f.write("#!/bin/sh\nexec %s '%s' \"$@\"\n" % (args, program))
    os.chmod(path, os.stat(path).st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)


def scan_logs(logs):
    """(processes, killed, error lines) over every memcheck log in `logs`."""
    procs = killed = 0
    errors = []
    for name in sorted(os.listdir(logs)):
        if not name.endswith(".log"):
            continue
        text = open(os.path.join(logs, name), errors="replace").read()
        procs += 1
        found = [line for line in text.splitlines() if ERROR_LINE.match(line)]
        summary = SUMMARY.findall(text)
        if not summary:
            killed += 1
        elif int(summary[-1]) and not found:
            found = ["%s: ERROR SUMMARY %s" % (name, summary[-1])]
        errors += ["%s: %s" % (name, line.split("== ", 1)[-1]) for line in found]
    return procs, killed, errors


def run_one(test, build, out_dir, track_origins, light, timeout):
    name, command, workdir, env_props, skip_code = test
    logs = os.path.join(out_dir, name)
    shutil.rmtree(logs, ignore_errors=True)
    os.makedirs(logs)
    env = dict(os.environ, **env_props)
    env.update(OMP_NUM_THREADS="2", OPENBLAS_NUM_THREADS="1")
    if light:
        env["INS_TEST_LIGHT"] = "1"
    command = list(command)
    if os.path.basename(command[0]).startswith("test_"):
        env.update(CK_FORK="no", CK_DEFAULT_TIMEOUT="0")
        command = memcheck_args(os.path.join(logs, name + ".%p.log"), track_origins) + command
    else:
        wrappers = os.path.join(logs, "bin")
        os.makedirs(wrappers)
        for i, program in build_programs(command, build):
            command[i] = os.path.join(wrappers, os.path.basename(program))
            make_wrapper(command[i], program, logs, track_origins)
    start = time.time()
    with open(os.path.join(logs, "output.txt"), "w") as output:
        try:
            rc = subprocess.run(command, cwd=workdir, env=env, stdout=output,
                                stderr=subprocess.STDOUT, timeout=timeout).returncode
        except subprocess.TimeoutExpired:
            rc = 124  # the whole process group is not ours to kill: its children end with it

    procs, killed, errors = scan_logs(logs)
    return name, rc, rc == skip_code, time.time() - start, procs, killed, errors


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", help="run only the tests whose names match this regex")
    ap.add_argument("--skip", help="leave out the tests whose names match this regex")
    ap.add_argument("--full", action="store_true", help="full repetitions (no INS_TEST_LIGHT)")
    ap.add_argument("--track-origins", action="store_true")
    ap.add_argument("--timeout", type=float, default=3600, help="seconds per test (default 3600)")
    a = ap.parse_args()
    if not shutil.which("valgrind"):
        sys.exit("valgrind.py: valgrind is not installed (apt-get install valgrind)")
    build = os.path.abspath(a.build)
    if not os.path.isfile(os.path.join(build, "CTestTestfile.cmake")):
        sys.exit("valgrind.py: %s is not a configured build tree" % a.build)
    cache = open(os.path.join(build, "CMakeCache.txt")).read()
    if re.search(r"^INS_SANITIZE:BOOL=ON", cache, re.M):
        sys.exit("valgrind.py: %s is a sanitizer build; valgrind needs a plain one" % a.build)
    os.environ.setdefault("INS_SHARED_DATA", os.path.join(os.path.dirname(ROOT), "shared", "data"))
    tests = [t for t in ctest_tests(build)
             if (not a.only or re.search(a.only, t[0])) and not (a.skip and re.search(a.skip, t[0]))]
    out_dir = os.path.join(build, "valgrind")
    os.makedirs(out_dir, exist_ok=True)
    print("%-28s %6s %8s %6s %7s  %s" % ("test", "exit", "seconds", "procs", "killed", "memcheck"))
    failed = []
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        jobs = [pool.submit(run_one, t, build, out_dir, a.track_origins, not a.full, a.timeout) for t in tests]
        for job in concurrent.futures.as_completed(jobs):
            name, rc, skipped, seconds, procs, killed, errors = job.result()
            verdict = "%d errors" % len(errors) if errors else "skipped" if skipped else "clean"
            print("%-28s %6d %8.0f %6d %7d  %s" % (name, rc, seconds, procs, killed, verdict),
                  flush=True)
            for line in errors[:5]:
                print("    " + line)
            if (rc != 0 and not skipped) or errors:
                failed.append(name)
    print("valgrind: %d tests, %d failed%s (logs in %s)" % (
        len(tests), len(failed), ": " + " ".join(sorted(failed)) if failed else "", out_dir))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
