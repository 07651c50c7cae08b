"""The README and docs/*.md point only at files the repository holds.

Results are committed the small way (.gitignore leaves most per-run figures in the working
tree where they were made), so a figure or table a page shows can exist on the machine that
wrote the page and be missing from every clone. CI runs on a clean clone, where this fails.
"""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

# [text](target) and ![alt](target), without the URLs and in-page anchors
LINK = re.compile(r"\]\(([^)\s]+)\)")
# `docs/...`-style paths written in code spans
CODE_PATH = re.compile(r"`((?:docs|experiments|benchmarks|src|tests)/[^`\s]+)`")
# a command's variables and globs, and placeholders such as seed-S or CONFIGURATION
NOT_A_PATH = re.compile(r"[$*{<…\[]|(^|/)[A-Z_]+(/|$)|-[A-Z](/|$)")


def links(page: Path) -> list[str]:
    return [t for t in LINK.findall(page.read_text()) if not re.match(r"[a-z]+:", t) and not t.startswith("#")]


def code_paths(page: Path) -> list[str]:
    return [t.split(":")[0].rstrip(".,") for t in CODE_PATH.findall(page.read_text()) if not NOT_A_PATH.search(t)]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_link_and_image_points_at_a_file_of_the_repository(page):
    missing = [t for t in links(page) if not (page.parent / t.split("#")[0]).exists()]
    assert not missing, f"{page.relative_to(ROOT)} links to files the repository lacks: {missing}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_repository_path_in_code_exists(page):
    missing = [t for t in code_paths(page) if not (ROOT / t).exists()]
    assert not missing, f"{page.relative_to(ROOT)} names paths the repository lacks: {missing}"


def test_the_checks_see_links_paths_and_placeholders(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("![a figure](results/x.png) [a page](other.md#part) [web](https://example.org) [here](#top)\n"
                    "`docs/results/a/table.md` `docs/results/$T/x.md` `docs/results/lab/seed-S` "
                    "`experiments/run.py:main` `docs/results/CONFIGURATION/`\n")
    assert links(page) == ["results/x.png", "other.md#part"]
    assert code_paths(page) == ["docs/results/a/table.md", "experiments/run.py"]


# paths written plainly in --help text, which argparse wraps at spaces, never inside a path
HELP_PATH = re.compile(r"(?<![\w/.-])((?:docs|experiments|benchmarks)/[\w./-]*\w)")


def help_paths(text: str) -> list[str]:
    return [t for t in HELP_PATH.findall(text) if not NOT_A_PATH.search(t)]


def test_every_repository_path_in_the_command_line_help_exists():
    import argparse

    from roadevo.cli.main import build_parser

    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    texts = {"roadevo": parser.format_help(), **{f"roadevo {name}": p.format_help() for name, p in commands.items()}}
    named = {t for text in texts.values() for t in help_paths(text)}
    assert {"experiments/reliable-0.6.toml", "experiments/reliable.toml", "docs/readings.md"} <= named
    missing = {cmd: [t for t in help_paths(text) if not (ROOT / t).exists()] for cmd, text in texts.items()}
    assert not any(missing.values()), f"--help names paths the repository lacks: { {c: m for c, m in missing.items() if m} }"


def test_the_help_check_sees_paths_and_not_urls():
    assert help_paths("see docs/results.md, or --config experiments/readings/first.toml. "
                      "https://x.org/docs/a.md runs/docs/x") == ["docs/results.md", "experiments/readings/first.toml"]


def test_every_campaign_spec_is_in_campaigns_md_s_table():
    """docs/campaigns.md's table of campaigns names every spec in experiments/, so that a new
    campaign is not found only by reading results.md."""
    table = (ROOT / "docs" / "campaigns.md").read_text()
    specs = sorted((ROOT / "experiments").glob("*.campaign.toml"))
    assert specs
    missing = [s.name for s in specs if f"(../experiments/{s.name})" not in table]
    assert not missing, f"docs/campaigns.md, 'The campaigns of results.md': no row for {missing}"


SCRIPT = re.compile(r"(?<![\w/])((?:experiments|benchmarks)/[\w./-]+\.(?:py|sh|toml))")


def bash_block_problems(page: Path) -> list[str]:
    """The page's ```bash blocks that bash cannot parse, and the scripts and specs they name that
    the repository lacks (the blocks as experiments/rerun_documented_commands.py reads them)."""
    import subprocess

    from helpers import load_experiment

    problems = []
    for block in load_experiment("rerun_documented_commands").blocks(page.read_text()):
        text = "\n".join(block.commands)
        parsed = subprocess.run(["bash", "-n"], input=text, capture_output=True, text=True)
        if parsed.returncode:
            problems.append(f"line {block.line}: {parsed.stderr.strip()}")
        problems += [f"line {block.line}: no {path}" for path in SCRIPT.findall(text)
                     if not NOT_A_PATH.search(path) and not (ROOT / path).exists()]
    return problems


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_bash_block_parses_and_names_scripts_that_exist(page):
    problems = bash_block_problems(page)
    assert not problems, f"{page.relative_to(ROOT)}: {problems}"


def test_the_bash_block_check_sees_bad_syntax_and_missing_scripts(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("## A\n\n```bash\npython experiments/summarise_test1.py r --out o\n```\n\n"
                    "```bash\npython experiments/no_such_script.py\nfor s in 1 2; do echo $s\n```\n")
    problems = bash_block_problems(page)
    assert len(problems) == 2 and "no experiments/no_such_script.py" in problems[1]
    assert problems[0].startswith("line 7: ") and "syntax error" in problems[0]
