"""The grasp benchmark loop: frames x targets x friction grid x trial seeds, for one or more depth methods.

Planning (frames in worker processes, results in frame order): per frame, run each depth method once,
back-project the target's masked depth, propose grasps, prepare the collision assets (cached). Execution:
trials in worker processes (one pybullet client each), results in plan order, one JSON line per trial
appended as it arrives. A rerun with the same --json file resumes: finished trials are kept, a torn last
line (interrupted write) is dropped.

Targets no depth method can be judged on get one "skipped" record per trial key, with the reason, and are
excluded from the rates: those whose true geometry at the grasp height does not fit the open gripper with
5 mm to spare on each side (wider than 7 cm),
those the camera does not see (fewer than 20 pixels in the instance mask), and those that are not at rest in
simulation as saved (they move > 1 cm while the scene settles, e.g. a lying cylinder that rolls).
"""

from __future__ import annotations

import contextlib
import json
import multiprocessing
import os
import sys
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from .. import atomic
from ..geometry import backproject_world_labelled
from ..methods import checked_depth, get_method
from . import frames as frames_mod
from .decomposition import default_cache_dir
from .gripper import MAX_OPENING_M, hand_urdf
from .planner import plan_grasps
from .proposer import MIN_POINTS, PROPOSERS, Grasp, NoProposal, antipodal, top_down
from .scene import decompose_meshes, narrowest_top_width, prepare_assets, world_mesh
from .stats import clustered_paired_p, mcnemar_exact, p_text, wilson_interval
from .trial import PhysicsParams, TrialSpec, run_trial, settle_shifts, trial_seed

KEY_FIELDS = ("method", "proposer", "frame", "object_id", "friction", "trial")
PAIR_FIELDS = ("proposer", "frame", "object_id", "friction", "trial")
# One object's trials (its friction grid and seeds) share the method's depth map and mostly its grasp: the unit
# of the clustered test (`aispo.grasp.stats.clustered_paired_p`).
CLUSTER_FIELDS = PAIR_FIELDS[:3]
NON_LAMBERTIAN = ("transparent", "specular")
# A target is judged only if its true top width leaves this much room per side in the open gripper: execution
# noise (up to 6 mm at 3 sigma) and ~1 mm collision margins put a fingertip on the rim of anything wider.
# Measured on 16 engine frames: GT-depth success was 0.55 on transparent targets with the bare 8 cm rule,
# nearly all failures on 7.3-7.9 cm objects whose rim a finger landed on.
FIT_MARGIN_M = 0.005
GRASPABLE_WIDTH_M = MAX_OPENING_M - 2 * FIT_MARGIN_M
# A target whose mask reaches this close to the image border is partly out of view: a robot would look again
# before grasping it. Measured on 40 grasp frames with true depth: the 6dof planner's approach collisions on
# diffuse boxes were fingertips landing on the part of a box beyond the frame's edge.
BORDER_PX = 2


@dataclass
class BenchConfig:
    root: Path
    methods: list[str] = field(default_factory=lambda: ["gt"])
    checkpoint: Path | None = None
    trials: int = 1
    seed: int = 0
    frictions: tuple[float, ...] = (0.3, 0.5, 1.0)
    proposer: str = "top-down"
    workers: int = 2
    cache_dir: Path = field(default_factory=default_cache_dir)
    collision: str = "auto"
    physics: PhysicsParams = field(default_factory=PhysicsParams)
    max_frames: int | None = None
    json_path: Path | None = None
    progress: bool = True

    def __post_init__(self) -> None:
        if self.proposer not in PROPOSERS:
            raise ValueError(f"proposer must be one of {PROPOSERS}, got {self.proposer!r}")
        if self.trials < 1:
            raise ValueError(f"trials must be >= 1, got {self.trials}")
        if not self.frictions or any(not 0 < f <= 10 for f in self.frictions):
            raise ValueError(f"frictions must be in (0, 10], got {self.frictions}")


def record_key(record: dict) -> tuple:
    return tuple(record[k] for k in KEY_FIELDS)


def plan(config: BenchConfig) -> tuple[list[TrialSpec], list[dict]]:
    """All trial specs (not yet run) and the records that need no simulation (skipped targets), in frame order.
    Frames are planned in `config.workers` processes (each loads the depth methods once); the result is the
    same for any number of workers."""
    decompose_meshes(frames_mod.mesh_paths(config.root, config.max_frames), config.cache_dir, config.collision,
                     config.workers, config.progress)
    count = frames_mod.frame_count(frames_mod.open_frames(config.root), config.max_frames)
    specs: list[TrialSpec] = []
    skipped: list[dict] = []
    for frame_specs, frame_skipped in tqdm(_planned_frames(config, count), total=count, desc="planning frames",
                                           unit="frame", disable=not config.progress):
        specs += frame_specs
        skipped += frame_skipped
    return specs, skipped


def _in_order(func: Callable, items: Sequence, workers: int, initializer: Callable | None = None,
              initargs: tuple = (), chunksize: int = 1) -> Iterable:
    """`func` over `items`, results in order: in this process for one worker or one item, else in `workers`
    spawned processes (pybullet and torch are not fork-safe); `initializer(*initargs)` runs first in each."""
    if workers <= 1 or len(items) < 2:
        if initializer is not None:
            initializer(*initargs)
        yield from map(func, items)
        return
    with multiprocessing.get_context("spawn").Pool(workers, initializer, initargs) as pool:
        yield from pool.imap(func, items, chunksize=chunksize)


def _planned_frames(config: BenchConfig, count: int) -> Iterable[tuple[list[TrialSpec], list[dict]]]:
    try:
        yield from _in_order(_plan_frame, range(count), config.workers, _start_planner,
                             (config, min(config.workers, count)))
    finally:
        _PLANNER.clear()  # planned in this process: the depth networks are not needed any more


_PLANNER: dict = {}  # per process: the config, the dataset, the depth methods and the hand's URDF


def _start_planner(config: BenchConfig, workers: int) -> None:
    """Loads what planning a frame needs, once per process; a network method gets this process's share of the
    cores (two networks on two threads each would fight over two cores)."""
    methods = {name: get_method(name, config.checkpoint) for name in config.methods}
    if workers > 1 and "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(max(1, (os.cpu_count() or 1) // workers))
    _PLANNER.update(config=config, dataset=frames_mod.open_frames(config.root), methods=methods,
                    urdf=str(hand_urdf(config.cache_dir)))


def _plan_frame(index: int) -> tuple[list[TrialSpec], list[dict]]:
    """The trial specs and skip records of frame `index`: every method's depth, cloud and candidates per target."""
    config, methods, urdf = _PLANNER["config"], _PLANNER["methods"], _PLANNER["urdf"]
    dataset = _PLANNER["dataset"]
    name, frame = dataset.entries[index].id, dataset[index]
    objects = frames_mod.scene_objects(frame)
    assets = tuple(prepare_assets(objects, config.cache_dir, config.collision))
    widths = {obj.id: narrowest_top_width(world_mesh(obj)) for obj in objects}  # true geometry
    seen = {obj.id: frame.instances == obj.id for obj in objects}
    shifts = {f: settle_shifts(assets, f, config.physics) for f in config.frictions}
    specs: list[TrialSpec] = []
    skipped: list[dict] = []
    for method_name, method in methods.items():
        depth = checked_depth(method_name, method(frame), frame)
        cloud = backproject_world_labelled(depth, frame.K, frame.extra["camera_pose"], frame.instances)
        for obj in objects:
            key = {"method": method_name, "proposer": config.proposer, "frame": name, "object_id": obj.id,
                   "material": obj.material, "category": obj.category, "true_width_m": widths[obj.id],
                   "visible_px": int(seen[obj.id].sum()), "at_border": touches_border(seen[obj.id])}
            grasps, reason = _propose(config.proposer, cloud, frame.extra["camera_pose"][:3, 3], obj.id)
            for friction in config.frictions:
                for t in range(config.trials):
                    full = dict(key, friction=friction, trial=t, seed=trial_seed(config.seed, name, obj.id, t))
                    why = _not_judgeable(full, shifts[friction][obj.id], config.physics)
                    if why:
                        skipped.append(_skip_record(full, why, config.physics))
                    else:
                        specs.append(TrialSpec(full, grasps, reason, obj.id, assets, urdf, config.physics))
    return specs, skipped


def _propose(proposer: str, cloud: tuple[np.ndarray, np.ndarray], viewpoint: np.ndarray,
             target: int) -> tuple[tuple[Grasp, ...], str | None]:
    """(candidates best first, None) or ((), why there is none); `cloud`: the frame's world points and their
    instance ids (`backproject_world_labelled`)."""
    points, ids = cloud
    in_target = ids == target
    try:
        if proposer == "top-down":
            return (top_down(points[in_target]),), None
        if proposer == "antipodal":
            return (antipodal(points[in_target], viewpoint),), None
        return tuple(plan_grasps(points[in_target], points[~in_target], viewpoint, fallback=True)), None
    except NoProposal as err:
        return (), str(err)


def touches_border(mask: np.ndarray, border_px: int = BORDER_PX) -> bool:
    """Does the (H, W) bool mask have a pixel within `border_px` of the image's edge?"""
    inner = np.zeros_like(mask)
    inner[border_px:-border_px, border_px:-border_px] = True
    return bool((mask & ~inner).any())


def _not_judgeable(key: dict, shift: float, physics: PhysicsParams) -> str | None:
    """Why no depth method can be judged on this target (from the true geometry and physics), or None."""
    what = f"object {key['object_id']} ({key['category']})"
    if key["true_width_m"] > GRASPABLE_WIDTH_M:
        return (f"object_too_wide: {what} is {key['true_width_m'] * 100:.1f} cm across at the grasp height; the "
                f"gripper's {MAX_OPENING_M * 100:.1f} cm opening needs {FIT_MARGIN_M * 1000:.0f} mm to spare on "
                f"each side (at most {GRASPABLE_WIDTH_M * 100:.1f} cm)")
    if key["visible_px"] < MIN_POINTS:
        return (f"not_visible: {what} covers {key['visible_px']} pixels of the frame's instance mask; "
                f"no depth method can be judged on fewer than {MIN_POINTS}")
    if key.get("at_border"):
        return (f"cut_by_border: {what} reaches the image border; part of it is out of view, where no depth "
                f"method sees it")
    if shift > physics.unstable_m:
        return (f"target_unstable: {what} moved {shift * 100:.1f} cm while the scene settled without the hand "
                f"(friction {key['friction']}); its saved pose is not at rest in simulation")
    return None


def _skip_record(key: dict, reason: str, physics: PhysicsParams) -> dict:
    return dict(key, proposal=None, physics=asdict(physics), success=False, outcome="skipped", reason=reason)


def read_records(path: Path) -> list[dict]:
    """Complete JSON lines of an earlier run; a torn last line is dropped and the file rewritten atomically."""
    if not path.is_file():
        return []
    lines = path.read_text().splitlines()
    records = []
    for number, line in enumerate(lines, start=1):
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            if number != len(lines):
                raise ValueError(f"{path}:{number}: not a JSON line (only the last line may be torn)") from None
    if len(records) != len(lines) or (lines and not path.read_text().endswith("\n")):
        atomic.write_text(path, "".join(json.dumps(r, sort_keys=True) + "\n" for r in records))
    return records


def run_bench(config: BenchConfig) -> list[dict]:
    """Plan, run (resuming from config.json_path) and return every record, in plan order."""
    specs, skipped = plan(config)
    done = {record_key(r): r for r in read_records(config.json_path)} if config.json_path else {}
    for message in sorted({r["reason"] for r in skipped}):
        tqdm.write(f"note: {message}; skipped", file=sys.stderr)
    if config.json_path:
        _check_resumable(config.json_path, done, specs, skipped)
    todo = [s for s in specs if record_key(s.key) not in done]
    new_skips = [r for r in skipped if record_key(r) not in done]
    with open(config.json_path, "a") if config.json_path else contextlib.nullcontext() as out:
        for record in new_skips:
            _emit(out, record, done)
        bar = tqdm(total=len(todo), desc="grasp trials", unit="trial", disable=not config.progress)
        for record in execute_trials(todo, config.workers):
            _emit(out, record, done)
            bar.update()
        bar.close()
    order = [record_key(s.key) for s in specs] + [record_key(r) for r in skipped]
    return [done[k] for k in order]


def _check_resumable(path: Path, done: dict, specs: list[TrialSpec], skipped: list[dict]) -> None:
    """Refuse to mix trials run under other settings into one file (their keys would collide)."""
    planned = [(s.key, asdict(s.physics)) for s in specs] + [(r, r["physics"]) for r in skipped]
    for key, physics in planned:
        old = done.get(record_key(key))
        if old is None:
            continue
        if old["seed"] != key["seed"] or old["physics"] != json.loads(json.dumps(physics)):
            raise ValueError(f"{path} holds trial {record_key(key)} run with another seed or other physics "
                             f"parameters; write this run to another --json file")


def _emit(out, record: dict, done: dict) -> None:
    line = json.dumps(record, sort_keys=True)
    done[record_key(record)] = json.loads(line)  # returned records equal what a resumed run reads back
    if out:
        out.write(line + "\n")
        out.flush()


def execute_trials(specs: list[TrialSpec], workers: int) -> Iterable[dict]:
    yield from _in_order(run_trial, specs, workers, chunksize=4)


def summarize(records: list[dict], reference: str | None = None) -> dict:
    """Success per method x material, Wilson 95 % intervals, exact McNemar vs `reference` (all trials paired) and
    the same comparison with each object's trials as one cluster (`p_by_object`, the honest one when an object's
    trials fail together).

    'total' pools the transparent and specular targets (the paper's objects); diffuse ones have their own
    column only.
    """
    rows: dict[str, dict[str, list[int]]] = defaultdict(lambda: defaultdict(lambda: [0, 0]))
    outcomes: dict[str, dict[tuple, bool]] = defaultdict(dict)
    skipped: dict[str, int] = defaultdict(int)
    for r in records:
        if r["outcome"] == "skipped":
            skipped[r["reason"].split(":")[0]] += 1
            continue
        for group in (r["material"], "total") if r["material"] in NON_LAMBERTIAN else (r["material"],):
            rows[r["method"]][group][0] += int(r["success"])
            rows[r["method"]][group][1] += 1
        outcomes[r["method"]][tuple(r[k] for k in PAIR_FIELDS)] = bool(r["success"])
    table = {}
    for method, groups in rows.items():
        table[method] = {g: {"successes": k, "n": n, "rate": k / n, "ci95": wilson_interval(k, n)}
                         for g, (k, n) in sorted(groups.items())}
    tests = {}
    if reference in outcomes:
        ref = outcomes[reference]
        for method, mine in outcomes.items():
            if method == reference:
                continue
            shared = mine.keys() & ref.keys()
            only_m = sum(mine[k] and not ref[k] for k in shared)
            only_r = sum(ref[k] and not mine[k] for k in shared)
            clusters: dict[tuple, list[int]] = defaultdict(lambda: [0, 0])
            for k in sorted(shared):  # a fixed cluster order: p_by_object's seeded swaps repeat in any process
                counts = clusters[k[:len(CLUSTER_FIELDS)]]
                counts[0] += mine[k]
                counts[1] += ref[k]
            by_object = list(zip(*clusters.values())) or [(), ()]
            tests[method] = {"pairs": len(shared), "only_method": only_m, "only_reference": only_r,
                             "p_value": mcnemar_exact(only_m, only_r), "objects": len(clusters),
                             "p_by_object": clustered_paired_p(*by_object)}
    return {"table": table, "mcnemar": tests, "reference": reference, "skipped": dict(skipped)}


def format_summary(summary: dict) -> str:
    """A Markdown table: one row per method, success rate [95 % CI] (n) per material."""
    groups = sorted({g for row in summary["table"].values() for g in row}, key=lambda g: (g == "total", g))
    ref = summary["reference"]
    header = "| method | " + " | ".join(groups) + (f" | vs {ref}: McNemar p (won/lost); p by object |"
                                                   if summary["mcnemar"] else " |")
    lines = [header, "|" + "---|" * (len(groups) + 1 + bool(summary["mcnemar"]))]
    for method, row in summary["table"].items():
        cells = []
        for g in groups:
            if g in row:
                c = row[g]
                cells.append(f"{c['rate']:.2f} [{c['ci95'][0]:.2f}, {c['ci95'][1]:.2f}] (n={c['n']})")
            else:
                cells.append("–")
        if summary["mcnemar"]:
            test = summary["mcnemar"].get(method)
            cells.append(f"{p_text(test['p_value'])} ({test['only_method']}/{test['only_reference']}); "
                         f"{p_text(test['p_by_object'])}" if test else "–")
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    for why, count in sorted(summary["skipped"].items()):
        lines.append(f"\n{count} trial(s) skipped, {why.replace('_', ' ')} (not counted above).")
    return "\n".join(lines)
