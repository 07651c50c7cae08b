"""experiments/rerun_documented_commands.py: a page's bash blocks become commands, the ones that
evolve or post-evaluate are left out, and what each block changes is listed against it."""

import subprocess

from helpers import load_experiment

rerun = load_experiment("rerun_documented_commands")

PAGE = '''# Results

## A campaign

```bash
roadevo campaign experiments/x.campaign.toml --out docs/results/x \\
    --workers 2
A=docs/results/x
python experiments/summarise_test1.py $A/seed-* \\
    --out $A/summary   # a comment with a "quote
python -c "
import csv  # it's a comment in the program
print('a')"
for s in 1 2; do roadevo test1 $A/seed-$s --out $A/t; done
GENERATIONS=2000 experiments/screen_readings.sh runs/screen lab
for s in 1 2; do
  python experiments/compare_runs.py $A/seed-$s $A/seed-$s; done
```

Text, and a block of another language:

```toml
# not a heading
seed = 1
```

### Later

<!-- not rerun: needs the uncommitted runs/screen -->
```bash
python experiments/summarise_screen.py runs/screen --out docs/results/screen
```

```bash
python experiments/paired_test1.py docs/results/x/summary/runs.csv --baseline a
```
'''


def test_blocks_are_split_into_commands_under_their_headings():
    first, skipped, second = rerun.blocks(PAGE)
    assert skipped.not_rerun == "needs the uncommitted runs/screen" and first.not_rerun == second.not_rerun == ""
    fences = [n for n, line in enumerate(PAGE.splitlines(), start=1) if line == "```bash"]
    assert (first.line, first.section) == (fences[0], "A campaign") and (second.line, second.section) == (fences[2], "Later")
    assert len(first.commands) == 7  # the loop over two lines is one command
    assert first.commands[2] == "python experiments/summarise_test1.py $A/seed-* \\\n    --out $A/summary   # a comment with a \"quote"
    assert first.commands[3].startswith('python -c "\nimport csv') and first.commands[3].endswith("print('a')\"")
    assert second.commands == ("python experiments/paired_test1.py docs/results/x/summary/runs.csv --baseline a",)


def test_commands_that_evolve_or_post_evaluate_are_left_out():
    first, _, _ = rerun.blocks(PAGE)
    kept = rerun.kept(first)
    assert kept == [first.commands[i] for i in (1, 2, 3, 6)]
    assert rerun.kept(rerun.Block(line=1, section="s", commands=("# only a comment", "echo a"))) == ["echo a"]
    assert kept[-1] == "for s in 1 2; do\n  python experiments/compare_runs.py $A/seed-$s $A/seed-$s; done"
    assert not any("roadevo" in c or ".sh" in c for c in kept)
    for command in ("roadevo evolve --out r", "python experiments/start_from_shorter_runs.py s.toml",
                    "x=1; roadevo test2 r:5", "bash experiments/replicate.sh"):
        assert rerun.LEFT_OUT.search(command), command
    for command in ("python experiments/colour_perception.py r --out p", "python -c \"print('roadevo campaign')\""):
        assert not rerun.LEFT_OUT.search(command), command
    loop = rerun.Block(line=1, section="s", commands=tuple(rerun.commands(
        ["for s in 1 2; do", "  roadevo test1 r/seed-$s --out t", "done", "echo kept"])))
    assert rerun.kept(loop) == ["echo kept"]  # the loop whole, not a loop without its body
    heredoc = rerun.commands(["python - <<PY", "print({'a': 1})", "PY", "echo after"])
    assert heredoc == ["python - <<PY\nprint({'a': 1})\nPY", "echo after"]


def test_what_each_block_changes_is_listed_against_it(tmp_path, monkeypatch, capsys):
    repo = tmp_path / "repo"
    (repo / "docs").mkdir(parents=True)
    (repo / "docs" / "kept.txt").write_text("old\n")
    (repo / "docs" / "wider.csv").write_text("a,b\n1,2\n3,4\n")
    (repo / "docs" / "other.csv").write_text("a,b\n1,2\n3,4\n")
    for args in (["init", "-q"], ["add", "."], ["-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "x"]):
        subprocess.run(["git", *args], cwd=repo, check=True)
    page = repo / "page.md"
    page.write_text("## One\n\n```bash\necho new > docs/kept.txt\n```\n\n## Two\n\n```bash\n"
                    "echo made > docs/made.txt\necho again > docs/kept.txt\n```\n\n## Three\n\n```bash\n"
                    "X=docs/after.txt\necho broken >&2; false\necho ran > $X\n```\n\n## Four\n\n"
                    "<!-- not rerun: a template -->\n```bash\necho never > docs/never.txt\n```\n")
    monkeypatch.setattr(rerun, "ROOT", repo)
    assert rerun.main([str(page)]) == 1
    out = capsys.readouterr().out
    one, two, three, four = out.strip().split("\n\n")
    assert four.endswith("(Four): not rerun, as the page says: a template") and not (repo / "docs" / "never.txt").exists()
    assert "(One): ok" in one and one.endswith("1 files changed\n  docs/kept.txt: changed")
    # the second block writes kept.txt again: it counts against that block too
    assert "(Two): ok" in two and "2 files changed" in two and "docs/kept.txt" in two and "docs/made.txt" in two
    # every command runs, the failing one is named with what it wrote
    assert "(Three): 1 of 3 commands exited non-zero" in three and "docs/after.txt: new" in three
    assert "broken\n  rerun_documented_commands: exit 1 from command 2: echo broken >&2; false" in three
    assert "docs/made.txt: new" in two and "docs/kept.txt: changed" in two
    (repo / "docs" / "wider.csv").write_text("a,b,c\n1,2,x\n3,4,y\n")
    (repo / "docs" / "other.csv").write_text("a,b\n1,2\n3,5\n5,6\n")
    assert rerun.describe_change("docs/wider.csv") == "the same values in the columns both have; columns added: c"
    assert rerun.describe_change("docs/other.csv") == "2 rows, now 3; values differ in 1 rows (from line 3)"
