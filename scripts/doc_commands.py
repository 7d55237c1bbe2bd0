#!/usr/bin/env python3
"""Runs the fenced ```sh blocks of README.md and docs/**/*.md as written.

    scripts/doc_commands.py --build BUILD_DIR [--data DIR] [--timeout S] [--list] [FILE[:LINE]...]

Each page's blocks run in document order in one fresh folder of their own (a
later block may use what an earlier one wrote), through `bash -e -o pipefail`.
That folder holds a link to every top-level entry of the source tree
(scripts/, configs/, ...) and `build` -> BUILD_DIR, so `build/bin/vsgrasp` and
`scripts/...` resolve as they do at the repository's root.

Which blocks run (docs/testing.md, "Commands in the docs"):
  - a block whose fence is directly preceded by `<!-- not run: REASON -->` is
    skipped, and REASON is printed;
  - a block that uses $VSGRASP_DATA runs when the datasets are there (--data,
    else $VSGRASP_DATA, else ../shared/data beside the source tree), and is
    skipped with a message naming the folder otherwise;
  - every other block runs.
Placeholder syntax (`[--option]`, `...`) is an error in any block, run or not:
the docs show commands one can paste.

Exit status 0 when every block that ran succeeded; 1 otherwise, naming the
file:line of each failing block (the first failure first) with its output's end.
"""
import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FENCE_OPEN = re.compile(r"^(`{3,})sh\s*$")
NOT_RUN = re.compile(r"^<!--\s*not run:\s*(.*?)\s*-->\s*$")
USES_DATA = re.compile(r"\$\{?VSGRASP_DATA\b")
# "[--json]", "[--only pcl]", a bare "..." argument: syntax for a reader, not for bash.
PLACEHOLDER = re.compile(r"\[--|(^|\s)\.\.\.(\s|$)")
BUILT_TOOL = re.compile(r"\bbuild/bin/([A-Za-z0-9_.-]+)")
OUTPUT_TAIL_LINES = 30


class Block:
    def __init__(self, page, line, text, not_run):
        self.page, self.line, self.text, self.not_run = page, line, text, not_run

    def where(self):
        return f"{self.page}:{self.line}"


def blocks_of(root, page):
    """The ```sh blocks of one page; line is the fence's (1-based)."""
    lines = (root / page).read_text(encoding="utf-8").splitlines()
    found, i = [], 0
    while i < len(lines):
        m = FENCE_OPEN.match(lines[i])
        if not m:
            i += 1
            continue
        close = m.group(1)
        end = i + 1
        while end < len(lines) and not lines[end].startswith(close):
            end += 1
        if end == len(lines):
            raise SystemExit(f"doc_commands: {page}:{i + 1}: unclosed ```sh block")
        marker = NOT_RUN.match(lines[i - 1]) if i > 0 else None
        found.append(Block(page, i + 1, "\n".join(lines[i + 1:end]) + "\n", marker.group(1) if marker else None))
        i = end + 1
    return found


def default_pages(root):
    pages = [Path("README.md")] if (root / "README.md").is_file() else []
    pages += sorted(p.relative_to(root) for p in (root / "docs").rglob("*.md"))
    return [str(p) for p in pages]


def data_folder(arg, root):
    for candidate in (arg, os.environ.get("VSGRASP_DATA"), str(root.parent / "shared" / "data")):
        if candidate and Path(candidate).is_dir():
            return str(Path(candidate).resolve())
    return None


def make_workdir(parent, root, build, page):
    """A folder that looks like the repository's root, with build/ -> the build."""
    work = Path(tempfile.mkdtemp(prefix=re.sub(r"[^A-Za-z0-9]+", "_", page) + ".", dir=parent))
    for entry in root.iterdir():
        if entry.name == ".git" or entry.name.startswith("build"):
            continue
        (work / entry.name).symlink_to(entry.resolve())
    (work / "build").symlink_to(build.resolve())
    return work


def run_block(block, work, env, timeout_s, log):
    """Runs one block; returns (ok, seconds, message)."""
    start = time.monotonic()
    with open(log, "w+b") as out:
        proc = subprocess.Popen(["bash", "-e", "-o", "pipefail", "-c", block.text], cwd=work, env=env,
                                stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
                                start_new_session=True)
        try:
            rc = proc.wait(timeout=timeout_s)
            message = "" if rc == 0 else f"exit status {rc}"
        except subprocess.TimeoutExpired:
            rc, message = None, f"still running after {timeout_s:.0f} s (the time budget of one block)"
        # Background jobs of the block (`cmd &`) end with it: the block has its own process group.
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()
        if message:
            out.seek(0)
            tail = out.read().decode("utf-8", "replace").splitlines()[-OUTPUT_TAIL_LINES:]
            message += "\n  block:\n" + "".join("    " + l + "\n" for l in block.text.splitlines())
            message += f"  last {len(tail)} lines of its output:\n" + "".join("    " + l + "\n" for l in tail)
    return rc == 0, time.monotonic() - start, message


def selected(blocks, picks):
    """FILE or FILE:LINE arguments narrow the blocks down."""
    if not picks:
        return blocks
    keep = []
    for b in blocks:
        for p in picks:
            page, _, line = p.partition(":")
            if b.page == page and (not line or int(line) == b.line):
                keep.append(b)
                break
    return keep


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", required=True, help="the build folder (build/bin/vsgrasp inside)")
    ap.add_argument("--source", default=str(Path(__file__).resolve().parent.parent), help="the source tree")
    ap.add_argument("--data", help="the datasets folder ($VSGRASP_DATA)")
    ap.add_argument("--timeout", type=float, default=120, help="seconds one block may take (default 120)")
    ap.add_argument("--list", action="store_true", help="list the blocks and what would happen to each")
    ap.add_argument("picks", nargs="*", help="pages (README.md, docs/x.md) or page:line of one block")
    a = ap.parse_args()
    root, build = Path(a.source).resolve(), Path(a.build).resolve()
    if not (build / "bin" / "vsgrasp").is_file():
        raise SystemExit(f"doc_commands: {build}/bin/vsgrasp: not built")
    pages = sorted({p.partition(":")[0] for p in a.picks}) if a.picks else default_pages(root)
    blocks = selected([b for page in pages for b in blocks_of(root, page)], a.picks)
    data = data_folder(a.data, root)

    failures, ran, skipped = [], 0, 0
    for b in blocks:
        bad = [l for l in b.text.splitlines() if PLACEHOLDER.search(l.split("#", 1)[0])]
        if bad:
            failures.append((b, "placeholder syntax, not a command one can paste: " + bad[0].strip()))
    env = dict(os.environ)
    if data:
        env["VSGRASP_DATA"] = data
    scratch = Path(tempfile.mkdtemp(prefix="vsgrasp-doc-commands."))
    workdirs = {}
    started = time.monotonic()
    try:
        for b in blocks:
            if b.not_run is not None or (USES_DATA.search(b.text) and not data):
                why = b.not_run if b.not_run is not None else \
                    "uses $VSGRASP_DATA and there is no datasets folder (--data, $VSGRASP_DATA or ../shared/data)"
                print(f"skip {b.where()}: {why}")
                skipped += 1
                continue
            if a.list:
                print(f"run  {b.where()}")
                continue
            missing = sorted({t for t in BUILT_TOOL.findall(b.text) if not (build / "bin" / t).is_file()})
            if missing:
                print(f"FAIL {b.where()}: not built", flush=True)
                failures.append((b, f"build/bin/{missing[0]} is not built: build the whole tree, or pick other pages"))
                continue
            if b.page not in workdirs:
                workdirs[b.page] = make_workdir(scratch, root, build, b.page)
            ok, seconds, message = run_block(b, workdirs[b.page], env, a.timeout, scratch / "block.log")
            ran += 1
            print(f"{'ok  ' if ok else 'FAIL'} {b.where()} ({seconds:.1f} s)", flush=True)
            if not ok:
                failures.append((b, message))
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    if not a.list:
        print(f"doc_commands: {ran} blocks run, {skipped} skipped, {len(failures)} failed, "
              f"{time.monotonic() - started:.0f} s")
    failures.sort(key=lambda f: blocks.index(f[0]))  # the first failing block first
    for b, message in failures:
        print(f"doc_commands: {b.where()}: {message}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
