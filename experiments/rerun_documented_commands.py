"""Rerun the analysis commands of a results page and say which committed files they change:
the check that every committed table and figure is what its documented command makes now.

    python experiments/rerun_documented_commands.py docs/results.md [--section TEXT] [--dry-run]

Each ```bash block of the page runs as one bash script from the repository root, in page order,
with the commands that evolve or post-evaluate left out (``roadevo campaign``, ``evolve``,
``test1``, ``test2``, ``experiments/start_from_shorter_runs.py``, ``fresh_suites.py``,
``hand_steering_test1.py``, ``compare_optimizers.py`` and the shell scripts of experiments/: they take hours, or need checkpoints a clone does not have, and
their outputs are committed), and the blocks the page marks with ``<!-- not rerun: REASON -->``
on the line before the fence. A command's continuation lines and a ``python -c "..."`` over
several lines go with it. After each block the files under ``docs/`` that git sees changed
or new are listed against that block, so that a stale table is found with the command that
should have made it. The commands write where the page says, in this working tree: commit
what is right, restore the rest (``git checkout -- docs``). Every command of a block runs, and
those that exit non-zero are named with the end of what they wrote on stderr (a check such as
compare_runs.py exits 1 where runs differ). Exit status 1 when any command did.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import re
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LEFT_OUT = re.compile(r"(^|;\s*|\bdo\s+)(\w+=\S*\s+)*(roadevo\s+(campaign|evolve|test1|test2)\b"
                      r"|python\s+experiments/(start_from_shorter_runs|fresh_suites|hand_steering_test1|compare_optimizers)\.py"
                      r"|(bash\s+)?experiments/\S+\.sh\b)")
"""A command that evolves or post-evaluates, at the start of a shell command."""


@dataclass(frozen=True)
class Block:
    """One ```bash block of the page."""

    line: int
    """Its first line in the page (the fence)."""
    section: str
    """The heading it is under."""
    commands: tuple[str, ...]
    """Its shell commands, each with its continuation lines."""
    not_rerun: str = ""
    """Why the page says it is not to be rerun (``<!-- not rerun: REASON -->`` on the line
    before its fence), or ''."""


NOT_RERUN = re.compile(r"\s*<!--\s*not rerun:(.*?)-->\s*$")


def blocks(text: str) -> list[Block]:
    """The page's ```bash blocks, in order."""
    out, section, lines, start, other_fence, previous, reason = [], "", None, 0, False, "", ""
    for number, line in enumerate(text.splitlines(), start=1):
        marker = NOT_RERUN.match(previous)
        previous = line
        if other_fence:  # a block of another language: its "#" lines are no headings
            other_fence = line.strip() != "```"
        elif lines is None:
            if line.startswith("#"):
                section = line.lstrip("#").strip()
            elif line.strip() == "```bash":
                lines, start, reason = [], number, marker.group(1).strip() if marker else ""
            elif line.startswith("```"):
                other_fence = True
        elif line.strip() == "```":
            out.append(Block(line=start, section=section, commands=tuple(commands(lines)), not_rerun=reason))
            lines = None
        else:
            lines.append(line)
    return out


def commands(lines: list[str]) -> list[str]:
    """Lines joined into shell commands: a line ending in a backslash goes on, and so do an
    open double quote (a ``python -c`` program over several lines), an open loop and a here
    document (``python - <<PY`` ... ``PY``)."""
    out, current = [], []
    for line in lines:
        current.append(line)
        joined = "\n".join(current)
        if line.endswith("\\") or _open_quote(joined) or _open_loop(joined) or _open_heredoc(joined):
            continue
        out.append(joined)
        current = []
    if current:
        out.append("\n".join(current))
    return out


def _open_quote(text: str) -> bool:
    """Whether ``text`` leaves a double quote open, outside single quotes and comments."""
    quote = None
    i = 0
    while i < len(text):
        c = text[i]
        if quote is None and c == "#" and (i == 0 or text[i - 1] in " \t\n"):
            while i < len(text) and text[i] != "\n":
                i += 1
            continue
        if c == "\\" and quote != "'":
            i += 2
            continue
        if c in "\"'" and quote in (None, c):
            quote = None if quote == c else c
        i += 1
    return quote == '"'


def _open_heredoc(text: str) -> bool:
    """Whether a here document that ``text`` opens has not reached its closing word."""
    lines = text.split("\n")
    for number, line in enumerate(lines):
        for match in re.finditer(r"<<-?\s*['\"]?(\w+)['\"]?", line):
            if not any(later.strip() == match.group(1) for later in lines[number + 1:]):
                return True
    return False


def _is_loop(text: str) -> bool:
    return re.match(r"\s*(for|while|until)\s", text) is not None


def _open_loop(text: str) -> bool:
    """Whether a shell loop that ``text`` starts has not reached its ``done``."""
    return _is_loop(text) and len(re.findall(r"\bdo\b", text)) > len(re.findall(r"\bdone\b", text))


def kept(block: Block) -> list[str]:
    """The block's commands without those that evolve or post-evaluate (a loop is left out
    whole when its body has one)."""
    def left_out(command: str) -> bool:
        lines = command.split("\n")
        if not _is_loop(command):  # only its first line names the program
            lines = lines[:1]
        return any(LEFT_OUT.search(line.lstrip()) for line in lines)

    def comment(command: str) -> bool:
        return all(not line.strip() or line.lstrip().startswith("#") for line in command.split("\n"))

    return [c for c in block.commands if not comment(c) and not left_out(c)]


def changed_files(under: str = "docs") -> dict[str, str]:
    """Files under ``under`` that git sees modified or untracked (not ignored), with a digest of
    each one's content (so that a file a second block changes again counts against it too)."""
    result = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all", "--", under],
                            cwd=ROOT, capture_output=True, text=True, check=True)
    out = {}
    for line in result.stdout.splitlines():
        path = line[3:]
        file = ROOT / path
        out[path] = hashlib.sha256(file.read_bytes()).hexdigest() if file.is_file() else "deleted"
    return out


FAILED_MARK = "rerun_documented_commands: exit"


def block_script(commands: list[str]) -> str:
    """One bash script of ``commands`` that runs every one of them, whatever the others do,
    says on stderr which exited non-zero (a check such as compare_runs.py exits 1 on a
    difference) and exits with how many did."""
    lines = ["__failed=0"]
    for number, command in enumerate(commands, start=1):
        first = command.split("\n", 1)[0][:80].replace("'", "")
        lines += ["{", command, f"}} || {{ echo '{FAILED_MARK} '$?' from command {number}: {first}' >&2; "
                  "__failed=$((__failed + 1)); }"]
    lines.append("exit $__failed")
    return "\n".join(lines)


def describe_change(path: str) -> str:
    """How a changed file differs from its committed version: for a CSV, whether the values of
    the columns both have are the same (the script has gained or lost columns since) or which
    rows differ; otherwise only whether it is new."""
    committed = subprocess.run(["git", "show", f"HEAD:{path}"], cwd=ROOT, capture_output=True)
    if committed.returncode != 0:
        return "new"
    if not path.endswith(".csv") or not (ROOT / path).is_file():
        return "changed"
    old = list(csv.DictReader(io.StringIO(committed.stdout.decode())))
    new = list(csv.DictReader(io.StringIO((ROOT / path).read_text())))
    old_columns, new_columns = list(old[0]) if old else [], list(new[0]) if new else []
    shared = [c for c in old_columns if c in new_columns]
    differing = [i for i, (a, b) in enumerate(zip(old, new), start=2) if any(a[c] != b[c] for c in shared)]
    parts = []
    if len(old) != len(new):
        parts.append(f"{len(old)} rows, now {len(new)}")
    if differing:
        parts.append(f"values differ in {len(differing)} rows (from line {differing[0]})")
    elif shared:
        parts.append("the same values in the columns both have")
    if added := [c for c in new_columns if c not in old_columns]:
        parts.append(f"columns added: {', '.join(added)}")
    if dropped := [c for c in old_columns if c not in new_columns]:
        parts.append(f"columns dropped: {', '.join(dropped)}")
    return "; ".join(parts) or "changed"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("page", type=Path, help="a results page, e.g. docs/results.md")
    ap.add_argument("--section", help="only the blocks under headings that contain this text")
    ap.add_argument("--dry-run", action="store_true", help="print what would run, and run nothing")
    args = ap.parse_args(argv)
    if not args.page.is_file():
        raise SystemExit(f"{args.page}: no such page")
    chosen = [b for b in blocks(args.page.read_text()) if args.section is None or args.section in b.section]
    if not chosen:
        raise SystemExit(f"{args.page}: no ```bash block" + (f" under a heading with {args.section!r}" if args.section else ""))
    before = {} if args.dry_run else changed_files()
    if before:
        print(f"already changed before any block ran (not counted against a block): {len(before)} files")
    failed = 0
    for block in chosen:
        script = kept(block)
        where = f"{args.page}:{block.line} ({block.section})"
        if block.not_rerun:
            print(f"\n{where}: not rerun, as the page says: {block.not_rerun}")
            continue
        if not script:
            print(f"\n{where}: nothing to rerun")
            continue
        if args.dry_run:
            print(f"\n{where}:\n" + "\n".join(script))
            continue
        start = time.perf_counter()
        run = subprocess.run(["bash", "-c", block_script(script)], cwd=ROOT, capture_output=True, text=True)
        seconds = time.perf_counter() - start
        now = changed_files()
        new = sorted(path for path, digest in now.items() if before.get(path) != digest)
        before = now
        status = "ok" if run.returncode == 0 else f"{run.returncode} of {len(script)} commands exited non-zero"
        status = status if not run.returncode or FAILED_MARK in run.stderr else f"the script failed (exit {run.returncode})"
        failed += run.returncode != 0
        print(f"\n{where}: {status}, {seconds:.0f} s, {len(new)} files changed", flush=True)
        for path in new:
            print(f"  {path}: {describe_change(path)}")
        errors = run.stderr.strip().splitlines()
        marks = [line for line, text in enumerate(errors) if text.startswith(FAILED_MARK)]
        for line in marks:
            print("  " + "\n  ".join(errors[max(0, line - 3):line + 1]))
        if run.returncode != 0 and not marks:  # bash itself refused the script
            print("  " + "\n  ".join(errors[-3:]))
    if failed:
        print(f"\n{failed} of {len(chosen)} blocks had a command that exited non-zero", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
