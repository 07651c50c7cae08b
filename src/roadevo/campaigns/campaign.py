"""Campaigns: named config variants × seeds from one spec file, their post-evaluation, and an
aggregate per variant with 95 % intervals.

A campaign directory DIR holds one ordinary run directory per variant and seed,
``DIR/VARIANT/seed-S`` (readable by every other command), the resolved spec
(``campaign.toml``: every variant's full config, the seeds, the post-steps) and the aggregate
(``runs.csv``, ``aggregate.csv``, ``aggregate.md``, ``aggregate.png``). Rerunning the same
command skips finished runs and resumes interrupted ones exactly; a spec that resolves
differently from the saved one is refused with what changed, since its runs would no longer
be what the directory says they are. The post-steps of a run go into the run directory
(``test1/``, ``test2/``), computed by the task that evolved it.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import asdict, dataclass, field
from dataclasses import replace as dc_replace
from pathlib import Path

from roadevo.campaigns.multirun import Backend, PlannedRun, RunSummary, execute_runs
from roadevo.campaigns.post_steps import PostSteps, post_done
from roadevo.campaigns.runs_csv import RUNS_CSV, runs_csv_row
from roadevo.config import ExperimentConfig, _build, config_from_dict, config_to_dict, field_docs, load_config, merge_overrides
from roadevo.errors import CampaignError, ConfigError, OutputError, RunDirError
from roadevo.evaluation.outcomes import FOLLOWER_FITNESS, SOLVED_PCT, wilson_interval
from roadevo.evolution.rundir import run_dir_name
from roadevo.trial.fitness import BLIND_DRIVER_CEILING, ESCAPE_WINDOW

SPEC_FILE = "campaign.toml"
"""The resolved spec, saved in the campaign directory when it starts."""
AGGREGATE_CSV, AGGREGATE_MD, AGGREGATE_PNG = "aggregate.csv", "aggregate.md", "aggregate.png"

Z95 = 1.959963984540054
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
         2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042)
"""Student t 97.5 % quantiles for 1..30 degrees of freedom."""

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")


# --- the spec ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CampaignSettings:
    """The ``[campaign]`` table."""

    base: str = ""
    """Base config TOML file, relative to the spec file ('': roadevo's default, the paper's
    experiment under the lab reading at the scene contrast 0.6; e.g. 'readings/lab.toml' for the
    lab reading at 0.2, 'readings/first.toml' for another reading). The spec's own ``[base]`` table overrides it, and each variant overrides that."""
    seeds: tuple[int, ...] = (1,)
    """Seeds every variant is evolved with: one run directory ``DIR/VARIANT/seed-S`` each."""


@dataclass(frozen=True)
class CampaignSpec:
    """A resolved spec: every variant's full config (seed excluded), the seeds and the post-steps."""

    source: str
    seeds: tuple[int, ...]
    variants: dict[str, dict] = field(default_factory=dict)
    post: PostSteps = PostSteps()

    def resolved(self) -> dict:
        """What identifies the campaign (saved as campaign.toml, compared on every rerun)."""
        return {"seeds": list(self.seeds), "post": asdict(self.post), "variants": self.variants}

    def run_config(self, variant: str, seed: int) -> ExperimentConfig:
        return config_from_dict({**self.variants[variant], "seed": seed}, f"{self.source} [variants.{variant}] seed {seed}")


def _read_toml(path: Path, what: str) -> dict:
    try:
        return tomllib.loads(path.read_text())
    except OSError as e:
        raise CampaignError(f"{path}: cannot read {what} ({e.strerror})") from None
    except tomllib.TOMLDecodeError as e:
        raise CampaignError(f"{path}: not valid TOML ({e})") from None


def spec_from_dict(data: dict, source: str, base_dir: Path = Path(".")) -> CampaignSpec:
    """Validate a spec (as read from TOML); errors name ``source`` and the key."""
    known = ("campaign", "base", "variants", "post")
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise CampaignError(f"{source}: unknown table or key '{unknown[0]}' (a spec has: {', '.join(known)})")
    try:
        settings = _build(CampaignSettings, data.get("campaign", {}), "campaign.", source)
        post = _build(PostSteps, data.get("post", {}), "post.", source)
    except ConfigError as e:
        raise CampaignError(str(e)) from None
    if not settings.seeds:
        raise CampaignError(f"{source}: 'campaign.seeds' must name at least one seed")
    if len(set(settings.seeds)) != len(settings.seeds):
        raise CampaignError(f"{source}: 'campaign.seeds' = {list(settings.seeds)} repeats a seed")
    for key in ("test1_top", "test2_roads"):
        if getattr(post, key) < 0:
            raise CampaignError(f"{source}: 'post.{key}' = {getattr(post, key)} must be >= 0")
    if post.test2_sensor_preset not in ("precise", "standard", "fast", "run"):
        raise CampaignError(f"{source}: 'post.test2_sensor_preset' = {post.test2_sensor_preset!r} is not one of "
                            "'precise', 'standard', 'fast', 'run'")
    base: dict = {}
    if settings.base:
        path = (base_dir / settings.base)
        base = _read_toml(path, "the base config ('campaign.base')")
        load_config(path)  # its own errors, naming its file
        base.pop("roadevo_version", None)
    inline = data.get("base", {})
    if not isinstance(inline, dict):
        raise CampaignError(f"{source}: 'base' must be a table of config overrides, got {inline!r}")
    base = merge_overrides(base, inline)
    variants_in = data.get("variants", {})
    if not isinstance(variants_in, dict) or not variants_in:
        raise CampaignError(f"{source}: no variants: add at least one table [variants.NAME] (it may be empty: the base config)")
    variants = {}
    for name, over in variants_in.items():
        where = f"{source} [variants.{name}]"
        if not _NAME.match(name):
            raise CampaignError(f"{where}: a variant name must be a directory name of letters, digits, '_', '.', '+', '-'")
        if not isinstance(over, dict):
            raise CampaignError(f"{where}: must be a table of config overrides, got {over!r}")
        for table, label in ((inline, f"{source} [base]"), (over, where)):
            if "seed" in table:
                raise CampaignError(f"{label}: 'seed' is set per run by 'campaign.seeds'; remove it")
        cfg = config_from_dict({**merge_overrides(base, over), "seed": settings.seeds[0]}, where)
        for s in settings.seeds:
            config_from_dict({**config_to_dict(cfg), "seed": s}, f"{source} 'campaign.seeds'")
        resolved = config_to_dict(cfg)
        del resolved["seed"]
        variants[name] = resolved
    return CampaignSpec(source, tuple(settings.seeds), variants, post)


def load_spec(path: str | Path) -> CampaignSpec:
    """Read and validate a campaign spec file; errors name the file and the key."""
    path = Path(path)
    return spec_from_dict(_read_toml(path, "campaign spec"), str(path), path.parent)


def _flatten(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def spec_changes(saved: dict, now: dict) -> list[tuple[str, str]]:
    """What differs between two resolved specs: (dotted key, a line saying how) per key."""
    a, b = _flatten(saved), _flatten(now)
    changes = []
    for key in sorted(set(a) | set(b)):
        if key not in b:
            changes.append((key, f"{key}: {a[key]!r} is gone"))
        elif key not in a:
            changes.append((key, f"{key}: new, {b[key]!r}"))
        elif a[key] != b[key]:
            changes.append((key, f"{key}: was {a[key]!r}, now {b[key]!r}"))
    return changes


def _resolved_toml(spec: CampaignSpec) -> str:
    import tomli_w

    from roadevo import __version__

    return tomli_w.dumps({"roadevo_version": __version__, **spec.resolved()})


def extension_changes(saved: dict, now: dict) -> tuple[list[str], list[str]]:
    """The changes between two resolved specs, split into (extensions, others). An extension
    continues the same runs further: a variant's ``generations`` raised, seeds added (none
    removed), post-steps changed. Anything else would make the saved runs another campaign's."""
    a, b = _flatten(saved), _flatten(now)
    extensions, others = [], []
    for key, line in spec_changes(saved, now):
        both = key in a and key in b
        grows = (both and key.startswith("variants.") and key.endswith(".generations")
                 and isinstance(a[key], int) and isinstance(b[key], int) and b[key] > a[key])
        more_seeds = both and key == "seeds" and set(a[key]) <= set(b[key])
        (extensions if grows or more_seeds or key.startswith("post.") else others).append(line)
    return extensions, others


def saved_and_current_spec(spec: CampaignSpec, out: Path) -> tuple[dict, dict]:
    """The spec saved in campaign directory ``out`` and ``spec`` resolved, both through TOML
    (so that the comparison sees the types the file can hold), without the version stamp."""
    import tomli_w

    saved = _read_toml(out / SPEC_FILE, "the saved campaign spec")
    now = tomllib.loads(_resolved_toml(spec))
    for d in (saved, now):
        d.pop("roadevo_version", None)
    # every variant as today's config reads it: a field added to roadevo since the spec was
    # saved takes its default, which keeps the saved runs' meaning, and is no change
    for d, source in ((saved, out / SPEC_FILE), (now, spec.source)):
        variants = d.get("variants")
        if isinstance(variants, dict):
            d["variants"] = tomllib.loads(tomli_w.dumps({name: config_to_dict(config_from_dict(
                variant, f"{source} [variants.{name}]")) for name, variant in variants.items()}))
    return saved, now


def claim_directory(spec: CampaignSpec, out: Path) -> list[str]:
    """Save the resolved spec in a new campaign directory, or check an existing one holds the
    same campaign; CampaignError listing every change otherwise. A spec that only extends the
    saved one (:func:`extension_changes`) replaces it: returns those changes (else [])."""
    path = out / SPEC_FILE
    if path.exists():
        extensions, others = extension_changes(*saved_and_current_spec(spec, out))
        if others:
            changes = others + extensions
            raise CampaignError(f"{path}: {spec.source} no longer describes the campaign in {out} "
                                f"({len(changes)} change{'s' * (len(changes) > 1)}):\n  " + "\n  ".join(changes) +
                                "\nrerun the spec it was started with, or give another --out (a spec may only extend "
                                "a campaign: raise generations, add seeds, change post-steps)")
        if extensions:
            from roadevo.evolution.rundir import atomic_write_bytes

            atomic_write_bytes(path, _resolved_toml(spec).encode())
        return extensions
    if out.exists() and any(out.iterdir()):
        raise CampaignError(f"{out}: not empty and holds no {SPEC_FILE}: not a campaign directory; give another --out")
    try:
        out.mkdir(parents=True, exist_ok=True)
        from roadevo.evolution.rundir import atomic_write_bytes

        atomic_write_bytes(path, _resolved_toml(spec).encode())
    except OSError as e:
        raise OutputError(f"{out}: cannot create the campaign directory ({e.strerror})") from None
    return []


# --- planning and running -------------------------------------------------------------------------


def run_dir(out: Path, variant: str, seed: int) -> Path:
    return out / variant / run_dir_name(seed)


def campaign_plan(spec: CampaignSpec, out: Path) -> tuple[list[PlannedRun], set[int], list[int]]:
    """The runs, the indices of those finished (evolution and post-steps), and the generations
    each has recorded. Seed by seed, every variant of a seed before the next seed: the order
    in which they start, so that a campaign stopped half-way has about as many runs of every
    variant to compare (a screen read before it ends)."""
    from roadevo.evolution.rundir import CHECKPOINT_FILE, GENERATIONS_FILE

    post = asdict(spec.post) if (spec.post.test1_top or spec.post.test2_roads) else None
    plan, finished, done = [], set(), []
    for seed in spec.seeds:
        for variant in spec.variants:
            d = run_dir(out, variant, seed)
            run_cfg = spec.run_config(variant, seed)
            cfg = config_to_dict(run_cfg)
            run = PlannedRun(len(plan), f"{variant}/{run_dir_name(seed)}", seed, d, cfg, post)
            rows = (d / GENERATIONS_FILE).read_text().count("\n") - 1 if (d / GENERATIONS_FILE).exists() else 0
            done.append(max(rows, 0))
            # the archived check reads the run's records: only for a run otherwise finished
            if rows == cfg["generations"] and post_done(d, spec.post) and ((d / CHECKPOINT_FILE).exists() or _archived(d, run_cfg)):
                finished.add(run.index)
            plan.append(run)
    return plan, finished, done


def _archived(run: Path, cfg: ExperimentConfig) -> bool:
    """Whether ``run`` is a finished run kept without its checkpoints; a damaged one is not (its
    own execution then names the problem, and the other runs go on)."""
    from roadevo.evolution.rundir import archived_state

    try:
        return archived_state(run, cfg) is not None
    except RunDirError:
        return False


@dataclass(frozen=True)
class CampaignResult:
    out: Path
    summaries: dict[str, list[RunSummary]]
    """Per variant, its runs' summaries in seed order (finished runs skipped this time included)."""
    files: tuple[Path, ...]


def parse_seed_list(text: str) -> list[int]:
    """Seeds as a command line writes them: numbers and inclusive ranges, comma-separated
    (``201-205,207``), in ascending order. ValueError saying which part is wrong."""
    seeds: set[int] = set()
    for part in text.split(","):
        lo, sep, hi = part.strip().partition("-")
        try:
            first, last = int(lo), int(hi) if sep else int(lo)
        except ValueError:
            raise ValueError(f"{part.strip()!r} is not a seed or a range of seeds such as 201-210") from None
        if last < first:
            raise ValueError(f"{part.strip()!r}: the range ends before it starts")
        seeds.update(range(first, last + 1))
    return sorted(seeds)


def run_campaign(spec: CampaignSpec, out: str | Path, backend: Backend = Backend(), quiet: bool = False,
                 seeds: list[int] | None = None) -> CampaignResult:
    """Run (or continue) the campaign of ``spec`` in ``out`` on ``backend``, then write its aggregate.

    ``seeds``: only the runs of these of the spec's seeds, this time (a campaign shared out
    between machines or sessions, each taking some seeds into the same directory). Until every
    run of the campaign is finished, the aggregate is then that of the runs finished so far,
    in ``out/so-far/`` (as ``--so-far`` writes it); the summaries are those of the chosen runs."""
    out = Path(out).absolute()  # tasks on other nodes get absolute paths into the shared storage
    if seeds is not None:
        unknown = sorted(set(seeds) - set(spec.seeds))
        if unknown or not seeds:
            raise CampaignError(f"{spec.source}: seed(s) {', '.join(map(str, unknown)) or '(none)'} not among the campaign's "
                                f"seeds ({', '.join(map(str, spec.seeds))})")
    extensions = claim_directory(spec, out)
    if not quiet and extensions:
        print(f"{out}: extending the campaign:\n  " + "\n  ".join(extensions))
    plan, finished, done = campaign_plan(spec, out)
    if not quiet and finished:
        print(f"{out}: {len(finished)} of {len(plan)} runs finished already")
    chosen = [run for run in plan if seeds is None or run.seed in seeds]
    if not quiet and len(chosen) < len(plan):
        print(f"{out}: this time the {len(chosen)} runs of seed(s) {', '.join(map(str, seeds))} only")
    # the chosen runs, numbered afresh: the executor's progress and skips count them alone
    executed = execute_runs([dc_replace(run, index=k) for k, run in enumerate(chosen)], backend, quiet=quiet, desc="campaign",
                            skip={k for k, run in enumerate(chosen) if run.index in finished},
                            progress_done=[done[run.index] for run in chosen])
    summaries: dict[str, list[RunSummary]] = {v: [] for v in spec.variants}
    for k, run in enumerate(chosen):
        variant = run.label.split("/")[0]
        summaries[variant].append(executed.get(k) or summary_of(run.out, run.seed))
    if len(chosen) == len(plan) or len(campaign_plan(spec, out)[1]) == len(plan):
        files = write_aggregate(spec, out)
    else:
        files = aggregate_so_far(spec, out)
    if not quiet:
        print(files[2].read_text(), end="")
        print(f"wrote {', '.join(str(f) for f in files)}")
    return CampaignResult(out, summaries, files)


SO_FAR_DIR = "so-far"
"""Where ``--so-far`` writes the aggregate of a campaign's finished runs."""


def aggregate_so_far(spec: CampaignSpec, out: str | Path) -> tuple[Path, ...]:
    """The aggregate of the runs of the campaign in ``out`` finished so far (evolved and
    post-evaluated), in ``out/so-far/``; it starts nothing and changes no run, so it may be
    called while the campaign runs. ``spec`` must be the one the campaign runs with."""
    out = Path(out)
    path = out / SPEC_FILE
    if not path.exists():
        raise CampaignError(f"{out}: holds no {SPEC_FILE}: not a campaign directory")
    changes = [line for _, line in spec_changes(*saved_and_current_spec(spec, out))]
    if changes:
        raise CampaignError(f"{path}: {spec.source} is not the spec of the campaign in {out}:\n  " + "\n  ".join(changes))
    plan, finished, _ = campaign_plan(spec, out)
    only = {(run.label.split("/")[0], run.seed) for run in plan if run.index in finished}
    (out / SO_FAR_DIR).mkdir(exist_ok=True)
    heading = f"{len(only)} of {len(plan)} runs finished (evolved and post-evaluated) when this was written.\n\n"
    return write_aggregate(spec, out, only, out / SO_FAR_DIR, heading)


def summary_of(run: Path, seed: int) -> RunSummary:
    """The summary of a finished run, from its files."""
    from roadevo.evolution.rundir import read_generations

    rows = read_generations(run)
    best = max(rows, key=lambda r: r["best_fitness"])
    return RunSummary(seed, run, len(rows), rows[-1]["best_fitness"], best["best_fitness"], best["generation"], 0)


# --- the aggregate ----------------------------------------------------------------------------------


def t975(df: int) -> float:
    """Student t 97.5 % quantile (table to 30 degrees of freedom, then the Cornish-Fisher term)."""
    if df < 1:
        return math.nan
    return _T975[df - 1] if df <= len(_T975) else Z95 + (Z95**3 + Z95) / (4 * df)


def mean_interval(values: list[float], bounds: tuple[float, float] = (-math.inf, math.inf)) -> tuple[float, float, float]:
    """(mean, low, high): the 95 % t interval of the mean (nan bounds for fewer than 2 values),
    cut to ``bounds``, the range the values can take (a mean of percentages is not below 0)."""
    if not values:
        return math.nan, math.nan, math.nan
    m = sum(values) / len(values)
    if len(values) < 2:
        return m, math.nan, math.nan
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1))
    h = t975(len(values) - 1) * sd / math.sqrt(len(values))
    return m, max(m - h, bounds[0]), min(m + h, bounds[1])


def variant_aggregate(variant: str, rows: list[dict]) -> dict:
    """One row of aggregate.csv: proportions as % with Wilson 95 % intervals; best Test I of the
    variant (Wilson over its agent's trials) and the mean over runs of each run's best (t interval)."""
    n = len(rows)
    k = sum(r["escaped"] for r in rows)
    lo, hi = wilson_interval(k, n)
    out = {"variant": variant, "runs": n, "escaped": k, "escaped_pct": 100.0 * k / n if n else math.nan,
           "escaped_lo": 100 * lo, "escaped_hi": 100 * hi}
    f = sum(r["follower"] for r in rows)
    lo, hi = wilson_interval(f, n)
    out.update({"followers": f, "followers_pct": 100.0 * f / n if n else math.nan, "followers_lo": 100 * lo,
                "followers_hi": 100 * hi})
    tested = [r for r in rows if r["test1_agent"] != ""]
    solved = sum(r["solves_all_scenes"] for r in tested)
    lo, hi = wilson_interval(solved, len(tested))
    out.update({"test1_runs": len(tested), "solved": solved if tested else "",
                "solved_pct": 100.0 * solved / len(tested) if tested else math.nan, "solved_lo": 100 * lo, "solved_hi": 100 * hi})
    if tested:
        top = max(tested, key=lambda r: (r["test1_success_pct"], -r["seed"]))
        lo, hi = wilson_interval(top["test1_successes"], top["test1_trials"])
        m, mlo, mhi = mean_interval([r["test1_success_pct"] for r in tested], bounds=(0.0, 100.0))
        out.update({"best_test1_run": f"{variant}/{run_dir_name(top['seed'])}", "best_test1_agent": top["test1_agent"],
                    "best_test1_pct": top["test1_success_pct"], "best_test1_lo": 100 * lo, "best_test1_hi": 100 * hi,
                    "mean_best_test1_pct": m, "mean_best_test1_lo": mlo, "mean_best_test1_hi": mhi})
    else:
        out.update({"best_test1_run": "", "best_test1_agent": "", "best_test1_pct": math.nan, "best_test1_lo": math.nan,
                    "best_test1_hi": math.nan, "mean_best_test1_pct": math.nan, "mean_best_test1_lo": math.nan,
                    "mean_best_test1_hi": math.nan})
    return out


def _pct(v, lo=None, hi=None) -> str:
    if v == "" or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if lo is None or not math.isfinite(lo):
        return f"{v:.1f}"
    return f"{v:.1f} [{lo:.1f}, {hi:.1f}]"


def aggregate_markdown(aggregates: list[dict]) -> str:

    lines = [
        "| variant | runs | escaped the blind driver, % [95 % CI] | road followers, % [95 % CI] | "
        "solve all three scenes, % [95 % CI] | best Test I agent | its success, % [95 % CI] | "
        "mean of the runs' best Test I, % [95 % CI] |",
        "|---|---:|---|---|---|---|---|---|",
    ]
    for a in aggregates:
        solved = (f"{a['solved']} of {a['test1_runs']}: {_pct(a['solved_pct'], a['solved_lo'], a['solved_hi'])}"
                  if a["test1_runs"] else "– (no Test I)")
        lines.append(f"| {a['variant']} | {a['runs']} | {a['escaped']} of {a['runs']}: "
                     f"{_pct(a['escaped_pct'], a['escaped_lo'], a['escaped_hi'])} | {a['followers']} of {a['runs']}: "
                     f"{_pct(a['followers_pct'], a['followers_lo'], a['followers_hi'])} | {solved} | "
                     f"{a['best_test1_run'] + ' (' + a['best_test1_agent'] + ')' if a['best_test1_agent'] else '–'} | {_pct(a['best_test1_pct'], a['best_test1_lo'], a['best_test1_hi'])} | "
                     f"{_pct(a['mean_best_test1_pct'], a['mean_best_test1_lo'], a['mean_best_test1_hi'])} |")
    lines += [
        "",
        f"*Escaped the blind driver*: the best fitness, averaged over the last {ESCAPE_WINDOW} generations, above "
        f"{BLIND_DRIVER_CEILING:g} (the blind full-speed driver scores about 250–330); *road followers*: that average above "
        f"{FOLLOWER_FITNESS:g} (the rules of `roadevo.evaluation.outcomes`). *Solves all three scenes*: the run's "
        f"best Test I agent succeeds in at least {SOLVED_PCT:g} % of each colour scene's 75 trials. Proportions: Wilson "
        "score intervals; the mean over runs: Student t interval. Made by `roadevo campaign`.",
    ]
    return "\n".join(lines) + "\n"


def aggregate_figure(aggregates: list[dict], path: Path) -> None:
    """Three panels, a bar per variant with its 95 % interval: escaped %, solved %, best Test I %."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    # Two-line titles: on one line they overrun each other when the figure holds few variants.
    panels = [("escaped", "escaped the blind driver\n(% of runs)"), ("solved", "solve all three scenes\n(% of runs)"),
              ("mean_best_test1", "runs' best Test I success\n(%, mean)")]
    fig = Figure(figsize=(6 + 1.6 * len(aggregates), 3.6))
    FigureCanvasAgg(fig)
    names = [a["variant"] for a in aggregates]
    x = np.arange(len(names))
    for k, (key, title) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), k + 1)
        v = np.array([a[f"{key}_pct"] for a in aggregates], dtype=float)
        lo = np.array([a[f"{key}_lo"] for a in aggregates], dtype=float)
        hi = np.array([a[f"{key}_hi"] for a in aggregates], dtype=float)
        err = np.vstack([np.nan_to_num(v - lo), np.nan_to_num(hi - v)])
        ax.bar(x, np.nan_to_num(v), yerr=err, capsize=4, color=[f"C{i % 10}" for i in range(len(names))])
        if key == "mean_best_test1":
            best = np.array([a["best_test1_pct"] for a in aggregates], dtype=float)
            ax.plot(x, best, "k^", label="best agent")
            ax.legend(loc="upper right", fontsize=7)
        ax.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
        ax.set_ylim(0, 105)
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=110)
    except OSError as e:
        raise OutputError(f"{path}: cannot write ({e.strerror})") from None


def write_aggregate(spec: CampaignSpec, out: Path, only: set[tuple[str, int]] | None = None,
                    dest: Path | None = None, heading: str = "") -> tuple[Path, ...]:
    """runs.csv (one row per run), aggregate.csv/.md (one row per variant) and aggregate.png,
    in ``dest`` (default ``out``); ``only``: the (variant, seed) runs to include (default all);
    ``heading``: a first line for aggregate.md."""
    from roadevo.analysis.tables import write_dicts

    dest = out if dest is None else dest
    runs = [runs_csv_row(v, s, run_dir(out, v, s), table_dir=dest) for v in spec.variants for s in spec.seeds
            if only is None or (v, s) in only]
    aggregates = [variant_aggregate(v, [r for r in runs if r["variant"] == v]) for v in spec.variants]
    paths = (dest / RUNS_CSV, dest / AGGREGATE_CSV, dest / AGGREGATE_MD, dest / AGGREGATE_PNG)
    write_dicts(paths[0], runs)
    write_dicts(paths[1], aggregates)
    try:
        paths[2].write_text(heading + aggregate_markdown(aggregates))
    except OSError as e:
        raise OutputError(f"{paths[2]}: cannot write ({e.strerror})") from None
    aggregate_figure(aggregates, paths[3])
    return paths


# --- documentation ------------------------------------------------------------------------------------

DOCS_BEGIN, DOCS_END = "<!-- spec-format: generated -->", "<!-- spec-format: end -->"


def spec_markdown() -> str:
    """The spec format, from the docstrings of the spec's tables and of the config (the
    generated part of docs/campaigns.md: ``python -m roadevo.campaigns.campaign docs/campaigns.md``)."""
    lines = ["| key | type | default | meaning |", "|---|---|---|---|"]
    for table, cls in (("campaign", CampaignSettings), ("post", PostSteps)):
        for key, tp, default, doc in field_docs(cls):
            lines.append(f"| `{table}.{key}` | {tp.replace('|', '/')} | `{default!r}` | {doc.replace('|', '/')} |")
    lines += ["", "`[base]` and every `[variants.NAME]` take any subset of these config keys, as nested tables "
              "(`[variants.grey.trial]` with `perception = \"grey\"`); `seed` is set per run by `campaign.seeds`:", "",
              "| config key | type | default | meaning |", "|---|---|---|---|"]
    for key, tp, default, doc in field_docs(ExperimentConfig):
        if key != "seed":
            lines.append(f"| `{key}` | {tp.replace('|', '/')} | `{default!r}` | {doc.replace('|', '/')} |")
    return "\n".join(lines) + "\n"


def update_docs(path: Path) -> str:
    """``path``'s text with its generated section replaced by :func:`spec_markdown`."""
    text = path.read_text()
    head, sep, rest = text.partition(DOCS_BEGIN)
    _, sep2, tail = rest.partition(DOCS_END)
    if not sep or not sep2:
        raise ValueError(f"{path}: no '{DOCS_BEGIN}' ... '{DOCS_END}' section")
    return f"{head}{DOCS_BEGIN}\n{spec_markdown()}{DOCS_END}{tail}"


if __name__ == "__main__":
    import sys

    target = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/campaigns.md")
    target.write_text(update_docs(target))
