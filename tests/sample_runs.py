#!/usr/bin/env python3
"""Runs the "Sample runs" of a tool's header comment as a smoke test, so the documented commands
cannot rot (as MFEM runs its examples).

The block starts at the line "// Sample runs:" and ends at the next "//" line. A command starts
with "//   " and a proheart tool's name; a line indented further (or after a trailing "\\")
continues it; "  (...)" at the end of a command is a comment. A command whose comment says
"(not run" needs data outside the repository and is only listed. The commands run in order in a
fresh folder holding a link to sample_data/, so a command may use what an earlier one wrote.

Each command must exit 0 and, when it has -o/--out, leave that output. The tool's --help and
--version must work too. Times are printed, never asserted.

    sample_runs.py tools/mesh-from-image.cpp --bin build/bin --work build/sample_runs/mesh-from-image
"""
import argparse
import os
import pathlib
import re
import shlex
import shutil
import subprocess
import sys
import time


def sample_runs(source: pathlib.Path, tools: set[str]) -> list[tuple[str, bool]]:
    """(command, runnable) pairs from the header of `source`."""
    lines = source.read_text().splitlines()
    try:
        start = lines.index("// Sample runs:")
    except ValueError:
        raise SystemExit(f"{source}: no '// Sample runs:' block")
    commands: list[list[str]] = []
    continued = False
    for line in lines[start + 1:]:
        if not line.startswith("//") or line.strip() == "//":
            break
        body = line[2:]
        text = body.strip()
        first = text.split()[0] if text else ""
        if not continued and body.startswith("   ") and not body.startswith("    ") and first in tools:
            commands.append([text])
        elif commands:
            commands[-1].append(text)
        else:
            raise SystemExit(f"{source}: sample-run line does not start with a tool: {line!r}")
        continued = text.endswith("\\")
    result = []
    for parts in commands:
        joined = " ".join(p.rstrip("\\").strip() for p in parts)
        runnable = "(not run" not in joined
        command = re.split(r"\s{2,}\(", joined)[0].strip()  # drop a trailing "  (comment)"
        result.append((command, runnable))
    if not any(r for _, r in result):
        print(f"{source.name}: every sample run needs data outside the repository")
    return result


def output_of(argv: list[str]) -> str | None:
    for i, a in enumerate(argv):
        if a in ("-o", "--out") and i + 1 < len(argv):
            return argv[i + 1]
        if a.startswith("--out="):
            return a.split("=", 1)[1]
    return None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source", type=pathlib.Path, help="tools/NAME.cpp")
    ap.add_argument("--bin", type=pathlib.Path, required=True, help="folder of the built tools")
    ap.add_argument("--work", type=pathlib.Path, required=True, help="scratch folder (emptied first)")
    args = ap.parse_args()

    repo = args.source.resolve().parent.parent
    tools = {p.stem for p in (repo / "tools").glob("*.cpp")}
    tool = args.source.stem
    runs = sample_runs(args.source, tools)

    if args.work.exists():
        shutil.rmtree(args.work)
    args.work.mkdir(parents=True)
    os.symlink(repo / "sample_data", args.work / "sample_data")
    env = dict(os.environ, PATH=f"{args.bin.resolve()}{os.pathsep}{os.environ.get('PATH', '')}")

    failures = 0
    for flag, expect in (("--help", "Usage"), ("--version", f"{tool} (proheart ")):
        r = subprocess.run([str(args.bin / tool), flag], capture_output=True, text=True)
        if r.returncode != 0 or expect not in r.stdout:
            print(f"FAIL {tool} {flag}: exit {r.returncode}, stdout {r.stdout[:200]!r}, stderr {r.stderr[:200]!r}")
            failures += 1
    for command, runnable in runs:
        if not runnable:
            print(f"not run (data outside the repository): {command}")
            continue
        argv = shlex.split(command)
        t0 = time.monotonic()
        r = subprocess.run(argv, cwd=args.work, env=env, capture_output=True, text=True)
        seconds = time.monotonic() - t0
        out = output_of(argv)
        missing = out is not None and not (args.work / out).exists()
        status = "ok" if r.returncode == 0 and not missing else "FAIL"
        print(f"{status} {seconds:6.1f} s  {command}")
        if status != "ok":
            failures += 1
            print(f"  exit {r.returncode}" + (f", output {out} missing" if missing else ""))
            print("  stdout: " + r.stdout[-2000:].replace("\n", "\n          "))
            print("  stderr: " + r.stderr[-2000:].replace("\n", "\n          "))
            break  # later commands may need this one's output
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
