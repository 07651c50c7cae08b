"""The experiment config: one set of typed dataclasses, a docstring per field.

The defaults are the paper's experiment. A TOML file may override any subset;
unknown keys, wrong types and out-of-range values are refused before any work, with
the key named. The resolved config (with the package version) is saved with every
result, and reloading it reproduces the run.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import typing
from dataclasses import dataclass, field
from pathlib import Path

from roadevo.camera.camera import Camera
from roadevo.camera.colour_space import COLOUR_SPACES, DEFAULT_COLOUR_SPACE
from roadevo.camera.sensor import PRESETS
from roadevo.controller.ctrnn import LEGACY_GENE_KEYS, GeneRanges, genome_length
from roadevo.errors import ConfigError
from roadevo.optim import OPTIMIZER_NAMES, OptimizerConfig
from roadevo.optim.ga_operators import SELECTION_SCHEMES, GAParams
from roadevo.robot.kinematics import RobotParams
from roadevo.scene.road import DEFAULT_TILE_ANGLES, ON_ROAD_RADIUS_M, TILE_ANGLE_READINGS
from roadevo.scene.texture import DEFAULT_SCENE_CONTRAST
from roadevo.trial.engine import PERCEPTION_MODES
from roadevo.trial.fitness import FitnessParams


@dataclass(frozen=True)
class EnvironmentConfig:
    """How the environments of each generation are drawn (new ones every generation)."""

    scenes: tuple[int, ...] = (1, 2, 3)
    """Colour scenes of Table 1 each road is shown in."""
    roads_per_generation: int = 2
    """New roads per generation: the first starts with a left bend, the second with a right, alternating."""
    tiles: int = 20
    """Tiles per road."""
    bound_deg: float = 20.0
    """Angle per tile drawn from U(−bound, +bound) (paper: "initially ±20°")."""
    tile_angles: str = DEFAULT_TILE_ANGLES
    """How that angle is read: 'cumulative' (each tile turns by it from the last tile's heading;
    READING.md) or 'absolute' (it is the tile's heading off the first tile: a road that wanders
    about a straight line). The runs' reading also shapes Test I's random roads and Test II's."""
    start_heading_deg: float = 30.0
    """Start heading drawn from U(−x, +x) relative to the first tile."""
    texture_seed: int = 0
    """Seed of the procedural textures (fixed: the scenes' look does not change between generations)."""
    scene_contrast: float = DEFAULT_SCENE_CONTRAST
    """H − L of Table 1, which the paper does not give: each informative channel's road/ground
    difference in the colour scenes (H and L lie symmetric about the noise channel's mean 0.5).
    0.6 from roadevo 0.2.0 on (H = 0.8, L = 0.2); the lab reading file and the runs of 0.1.0
    use 0.2 (docs/paper-map.md, "Defaults"). Test I's colour scenes follow the evaluated run's
    value."""


@dataclass(frozen=True)
class TrialConfig:
    """One trial."""

    max_steps: int = 180
    """Steps of 0.2 s before a trial ends (paper: 180 = 36 s)."""
    on_road_radius_m: float = ON_ROAD_RADIUS_M
    """Radius of the circles approximating the tiles in the on-road check."""
    perception: str = "dynamic"
    """Colour perception: 'dynamic' (α, β, γ from the network every step, the paper),
    'grey' (fixed 1/3 each) or 'fixed' (the network's initial α, β, γ held for life: set by the genes)."""
    sensor_preset: str = "standard"
    """Fast-sensor fidelity preset: 'standard' (meets the fidelity contract in the colour
    scenes), 'precise' (in every scene; 5-7x slower; Test II's default) or 'fast'."""
    noise_amplitude: float = 1.0
    """Width of the noise channel's draws, independent per grid cell and step:
    U(0.5 − a/2, 0.5 + a/2). 1 (U(0, 1), the harshest reading of the paper's "randomly
    varied with noise") is the default; smaller values are milder readings."""
    colour_space: str = DEFAULT_COLOUR_SPACE
    """Beyond the paper (its future work): the components α, β, γ weight. 'rgb' (the camera's
    R, G, B, the paper), 'ycbcr' (BT.601 luma and chroma, full range) or 'opponent'
    (red–green, yellow–blue, intensity); each an affine map of the cell's mean R, G, B into
    [0, 1], applied after the noise channel (roadevo.camera.colour_space)."""
    reversal_neuron: bool = False
    """Beyond the paper (its Discussion's proposal): give the network an eighth output neuron
    that, while it fires above 0.5, reverses every sensor value (v → 1 − v), so that one
    evolved strategy may serve a road lighter or darker than its ground. Adds 6 genes (249 in
    all; the paper's 243 keep their places). It follows ``perception``: updated every step
    when 'dynamic', held at its start value otherwise."""


@dataclass(frozen=True)
class RunConfig:
    """Bookkeeping of a run."""

    checkpoint_seconds: float = 30.0
    """Wall-clock seconds between atomic checkpoints (a kill loses at most this much work)."""
    threads: int = 0
    """Numba threads (0: all cores)."""


@dataclass(frozen=True)
class ExperimentConfig:
    """Everything that defines an evolutionary run. Defaults: the paper's experiment."""

    seed: int = 1
    """Master seed: initial population, environments and breeding all derive from it."""
    generations: int = 2000
    """Generations to evolve (paper: 2000)."""
    ga: GAParams = field(default_factory=GAParams)
    environments: EnvironmentConfig = field(default_factory=EnvironmentConfig)
    trial: TrialConfig = field(default_factory=TrialConfig)
    robot: RobotParams = field(default_factory=RobotParams)
    fitness: FitnessParams = field(default_factory=FitnessParams)
    genes: GeneRanges = field(default_factory=GeneRanges)
    camera: Camera = field(default_factory=Camera)
    run: RunConfig = field(default_factory=RunConfig)
    optimizer: OptimizerConfig = field(default_factory=OptimizerConfig)

    @property
    def n_genes(self) -> int:
        """The genes of the run's networks: 243, or 249 with the reversal neuron."""
        return genome_length(self.trial.reversal_neuron)


# (low, high) inclusive bounds of numeric fields, by dotted key
RANGES: dict[str, tuple[float, float]] = {
    "seed": (0, 2**63 - 1),
    "generations": (1, 10**7),
    "ga.population": (2, 10**5),
    "ga.elites": (0, 10**5),
    "ga.parents": (1, 10**5),
    "ga.crossover_rate": (0.0, 1.0),
    "ga.mutation_rate": (0.0, 1.0),
    "ga.mutation_sigma": (0.0, 10.0),
    "environments.roads_per_generation": (1, 1000),
    "environments.tiles": (3, 10000),
    "environments.bound_deg": (0.0, 180.0),
    "environments.start_heading_deg": (0.0, 180.0),
    "environments.texture_seed": (0, 2**63 - 1),
    "environments.scene_contrast": (0.0, 1.0),
    "trial.max_steps": (1, 10**6),
    "trial.on_road_radius_m": (0.01, 100.0),
    "trial.noise_amplitude": (0.0, 1.0),
    "robot.max_wheel_speed_mm_s": (1e-3, 1e5),
    "robot.track_m": (1e-3, 100.0),
    "robot.step_s": (1e-4, 10.0),
    "robot.body_radius_m": (1e-3, 100.0),
    "fitness.distance_reward": (0.0, 1e9),
    "fitness.normaliser_steps": (1, 10**6),
    "fitness.first_tile_factor": (0.0, 100.0),
    "fitness.stayed_on_road_factor": (0.0, 100.0),
    "fitness.worst_scene_weight": (0.0, 1.0),
    "fitness.worst_scene_from_generation": (0, 10**7),
    "camera.width": (5, 10000),
    "camera.height": (5, 10000),
    "camera.hfov_deg": (1.0, 170.0),
    "camera.pitch_deg": (-89.0, 89.0),
    "camera.mount_height_m": (0.01, 100.0),
    "camera.forward_offset_m": (-100.0, 100.0),
    "camera.near_m": (1e-4, 100.0),
    "camera.far_m": (0.1, 1e5),
    "camera.grid": (1, 100),
    "run.checkpoint_seconds": (0.0, 1e6),
    "run.threads": (0, 4096),
    "optimizer.cma_es.population": (2, 10**5),
    "optimizer.cma_es.sigma": (1e-6, 10.0),
    "optimizer.snes.population": (2, 10**5),
    "optimizer.snes.sigma": (1e-6, 10.0),
    "optimizer.snes.mean_learning_rate": (0.0, 100.0),
    "optimizer.snes.sigma_learning_rate": (0.0, 100.0),
    "optimizer.restart.after_flat_generations": (0, 10**7),
    "optimizer.restart.flat_std": (0.0, 1e9),
}
CHOICES: dict[str, tuple] = {
    "trial.perception": tuple(PERCEPTION_MODES),
    "trial.sensor_preset": tuple(PRESETS),
    "trial.colour_space": tuple(COLOUR_SPACES),
    "ga.selection": SELECTION_SCHEMES,
    "optimizer.name": OPTIMIZER_NAMES,
    "environments.tile_angles": TILE_ANGLE_READINGS,
    "optimizer.cma_es.start": ("uniform", "centre"),
    "optimizer.snes.start": ("uniform", "centre"),
}


def _type_name(tp) -> str:
    return getattr(tp, "__name__", str(tp))


def _convert(value, tp, key: str, source: str):
    """Check ``value`` against the annotation ``tp``; return it in that type."""
    origin = typing.get_origin(tp)
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{source}: '{key}' must be a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{key}[{i}]", source) for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{source}: '{key}' must be a list of {len(args)} values, got {len(value)}")
        return tuple(_convert(v, a, f"{key}[{i}]", source) for i, (v, a) in enumerate(zip(value, args)))
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{source}: '{key}' must be true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{source}: '{key}' must be an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigError(f"{source}: '{key}' must be a finite number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{source}: '{key}' must be a string, got {value!r}")
        return value
    raise ConfigError(f"{source}: '{key}' has unsupported type {_type_name(tp)}")


def _build(cls, data: dict, prefix: str, source: str):
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: '{prefix.rstrip('.')}' must be a table, got {data!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(f"{source}: unknown key '{prefix}{unknown[0]}' (known in this table: {', '.join(fields)})")
    kwargs = {}
    for name, value in data.items():
        key = prefix + name
        tp = hints[name]
        if dataclasses.is_dataclass(tp):
            kwargs[name] = _build(tp, value, key + ".", source)
            continue
        v = _convert(value, tp, key, source)
        if key in RANGES:
            lo, hi = RANGES[key]
            for item in v if isinstance(v, tuple) else (v,):
                if not lo <= item <= hi:
                    raise ConfigError(f"{source}: '{key}' = {item!r} is out of range [{lo}, {hi}]")
        if key in CHOICES and v not in CHOICES[key]:
            raise ConfigError(f"{source}: '{key}' = {v!r} is not one of {', '.join(map(repr, CHOICES[key]))}")
        kwargs[name] = v
    return cls(**kwargs)


def _check_consistency(cfg: ExperimentConfig, source: str) -> None:
    ga = cfg.ga
    if ga.elites >= ga.population:
        raise ConfigError(f"{source}: 'ga.elites' = {ga.elites} must be smaller than 'ga.population' = {ga.population}")
    if ga.parents > ga.population:
        raise ConfigError(f"{source}: 'ga.parents' = {ga.parents} must not exceed 'ga.population' = {ga.population}")
    if cfg.optimizer.snes.population % 2:
        raise ConfigError(f"{source}: 'optimizer.snes.population' = {cfg.optimizer.snes.population} must be even (mirrored samples)")
    for i, s in enumerate(cfg.environments.scenes):
        if s not in (1, 2, 3):
            raise ConfigError(f"{source}: 'environments.scenes[{i}]' = {s} is not a colour scene (1, 2 or 3)")
    if not cfg.environments.scenes:
        raise ConfigError(f"{source}: 'environments.scenes' must name at least one scene")
    cam = cfg.camera
    if cam.width % cam.grid or cam.height % cam.grid:
        raise ConfigError(f"{source}: 'camera.width' and 'camera.height' must be multiples of 'camera.grid'")
    if cam.grid != 5:
        raise ConfigError(f"{source}: 'camera.grid' must be 5: the network has 25 sensor neurons")
    for f in dataclasses.fields(cfg.genes):
        lo, hi = getattr(cfg.genes, f.name)
        if not lo <= hi:
            raise ConfigError(f"{source}: 'genes.{f.name}' must be [low, high] with low <= high, got {[lo, hi]}")
    lo, hi = cfg.genes.tau
    if not 0 < lo <= hi:
        raise ConfigError(f"{source}: 'genes.tau' must satisfy 0 < low <= high, got {cfg.genes.tau}")
    if lo < cfg.robot.step_s:
        raise ConfigError(f"{source}: 'genes.tau' low = {lo} is below 'robot.step_s' = {cfg.robot.step_s}: forward Euler would be unstable")


def _expand_legacy_gene_keys(genes: dict, source: str) -> dict:
    """A ``[genes]`` table of a config written before ranges were per layer: ``weight`` (``bias``)
    stands for all three weight (bias) ranges, so the recorded runs still load as they were."""
    genes = dict(genes)
    for legacy, per_layer in LEGACY_GENE_KEYS.items():
        if legacy not in genes:
            continue
        clash = [k for k in per_layer if k in genes]
        if clash:
            raise ConfigError(f"{source}: 'genes.{legacy}' (one range for all layers) and 'genes.{clash[0]}' "
                              f"are both given; use the per-layer keys only")
        value = genes.pop(legacy)
        genes.update({k: value for k in per_layer})
    return genes


SAVED_BEFORE_DEFAULT_CHANGED = {("ga", "selection"): "linear-ranking", ("environments", "scene_contrast"): 0.2}
"""Fields whose default has changed or may change, with the value they had before they were
written into saved configs: a run directory's ``config.toml`` (a complete config, marked by
``roadevo_version``) that lacks one was saved before the field existed and ran with this value.
``ga.selection`` became a field, defaulting to 'linear-ranking', before the lab reading became
the default; ``environments.scene_contrast`` became one at 0.2, the value fixed in the code
before it, and its default moved to 0.6 in roadevo 0.2.0 (docs/paper-map.md, "Defaults")."""


def _fill_fields_saved_before(data: dict) -> dict:
    for (table, key), value in SAVED_BEFORE_DEFAULT_CHANGED.items():
        section = data.get(table)
        if isinstance(section, dict) and key not in section:
            data[table] = {**section, key: value}
    return data


def config_from_dict(data: dict, source: str = "<config>") -> ExperimentConfig:
    """Validate a (possibly partial) nested dict against :class:`ExperimentConfig`. A saved config
    (one with ``roadevo_version``) keeps the meaning it had when it was written
    (:data:`SAVED_BEFORE_DEFAULT_CHANGED`)."""
    data = _in_todays_terms(data, source)
    cfg = _build(ExperimentConfig, data, "", source)
    _check_consistency(cfg, source)
    return cfg


def _in_todays_terms(data: dict, source: str) -> dict:
    """A config dict as today's fields say it: a saved config's record-keeping version dropped
    and the fields saved before a default changed filled in; legacy gene keys expanded."""
    data = dict(data)
    if data.pop("roadevo_version", None) is not None:  # written into saved configs for the record
        data = _fill_fields_saved_before(data)
    if isinstance(data.get("genes"), dict):
        data["genes"] = _expand_legacy_gene_keys(data["genes"], source)
    return data


def _read_toml(p: Path) -> dict:
    try:
        return tomllib.loads(p.read_text())
    except OSError as e:
        raise ConfigError(f"{p}: cannot read config ({e.strerror})") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{p}: not valid TOML ({e})") from None


def load_config(path: str | Path) -> ExperimentConfig:
    """Read and validate a TOML config; errors name the file and the key."""
    p = Path(path)
    return config_from_dict(_read_toml(p), str(p))


def merge_overrides(base: dict, over: dict) -> dict:
    """``base`` with ``over`` laid on top, table by table (a later value wins)."""
    out = dict(base)
    for k, v in over.items():
        out[k] = merge_overrides(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def load_configs(paths: list[str | Path]) -> ExperimentConfig:
    """The default config with each TOML file laid over it in order (a later file wins), e.g. a
    reading and then a control: ``[experiments/readings/first.toml, experiments/fixed-colour.toml]``.
    Each file is validated on its own first, so an error names the file at fault."""
    cfg = ExperimentConfig()
    for path in paths:
        p = Path(path)
        data = _in_todays_terms(_read_toml(p), str(p))
        config_from_dict(data, str(p))  # the file alone, so that its own errors name it
        cfg = config_from_dict(merge_overrides(config_to_dict(cfg), data), str(p))
    return cfg


def config_to_dict(cfg) -> dict:
    """Nested plain dict (tuples as lists) of a config dataclass."""
    out = {}
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        if dataclasses.is_dataclass(v):
            out[f.name] = config_to_dict(v)
        elif isinstance(v, tuple):
            out[f.name] = list(v)
        else:
            out[f.name] = v
    return out


def config_to_toml(cfg: ExperimentConfig) -> str:
    import tomli_w

    from roadevo import __version__

    return tomli_w.dumps({"roadevo_version": __version__, **config_to_dict(cfg)})


def replace(cfg: ExperimentConfig, **changes) -> ExperimentConfig:
    """A copy with top-level fields changed, validated like a file."""
    data = config_to_dict(cfg)
    data.update(changes)
    return config_from_dict(data, "<command line>")


def field_docs(cls) -> list[tuple[str, str, object, str]]:
    """(dotted key, type, default, docstring) of every leaf field, read from the attribute
    docstrings in the source, for docs/configuration.md (``python -m roadevo.config``)."""
    import ast
    import inspect
    import textwrap

    def docs_of(c):
        tree = ast.parse(textwrap.dedent(inspect.getsource(c)))
        body = tree.body[0].body
        out = {}
        for a, b in zip(body, body[1:]):
            if isinstance(a, ast.AnnAssign) and isinstance(b, ast.Expr) and isinstance(getattr(b, "value", None), ast.Constant):
                out[a.target.id] = " ".join(str(b.value.value).split())
        return out

    rows = []

    def walk(c, instance, prefix):
        docs = docs_of(c)
        hints = typing.get_type_hints(c)
        for f in dataclasses.fields(c):
            value = getattr(instance, f.name)
            if dataclasses.is_dataclass(value):
                walk(type(value), value, prefix + f.name + ".")
            else:
                rows.append((prefix + f.name, _type_name(hints[f.name]) if not typing.get_origin(hints[f.name]) else str(hints[f.name]), value, docs.get(f.name, "")))

    walk(cls, cls(), "")
    return rows


def config_markdown() -> str:
    lines = [
        "# Configuration",
        "",
        "Every field of `roadevo evolve --config FILE.toml`, its default (the paper's experiment,",
        "READING.md where the paper is silent) and its meaning. A file overrides any subset, in",
        "TOML tables named like the first part of the key (`[ga]`, `[trial]`, ...). Unknown keys,",
        "wrong types and out-of-range values are refused before any work, naming the key.",
        "`roadevo evolve --print-config` prints the full default as TOML.",
        "",
        "Generated by `python -m roadevo.config > docs/configuration.md`.",
        "",
        "| key | type | default | range | meaning |",
        "|---|---|---|---|---|",
    ]
    for key, tp, default, doc in field_docs(ExperimentConfig):
        rng = RANGES.get(key)
        rng = f"[{rng[0]}, {rng[1]}]" if rng else (" / ".join(map(repr, CHOICES[key])) if key in CHOICES else "")
        lines.append(f"| `{key}` | {tp.replace('|', '/')} | `{default!r}` | {rng} | {doc.replace('|', '/')} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(config_markdown(), end="")
