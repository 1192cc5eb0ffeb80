"""The generation loop: which frames to render, seeds, resuming, worker processes and progress.

Frame `i` of a run is view `i % views` of scene `i // views`. Everything about it derives from
(seed, split, scene id, view), so the same command renders the same frames whatever the number of workers,
and a resumed run skips frames whose JSON exists. Workers take every W-th scene, so no two
processes ever write the same frame.
"""

from __future__ import annotations

import dataclasses
import json
import multiprocessing as mp
import os
import queue
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import atomic
from . import objects, writer
from . import scene as scene_module
from .sensor import StereoConfig

RUN_FILE = "synth_run.json"  # the settings of the run, per split folder; a resume must match them
SPLIT_CODE = {"train": 0, "val": 1, "test": 2}
# Settings added after runs were first recorded, with the value those runs were made with.
SETTINGS_ADDED_LATER = {"scenes": "tabletop", "denoise": "high"}
STEREO_ADDED_LATER = {"sgbm_mode": "sgbm", "glass_scatter": [0.0, 0.0], "thin_plastic_scatter": None,
                      "neck_scatter": None}
# Recipe fields are added with a default that draws as before (dark objects, clear glass, haze, ...): a field that
# a run's record lacks takes its default there, so that the run still resumes when the recipe has it at that value.
RECIPE_DEFAULTS = {f.name: scene_module.json_ready(f.default) for f in dataclasses.fields(scene_module.Recipe)
                      if f.default is not dataclasses.MISSING}
SCATTER_RANGES = ("glass_scatter", "thin_plastic_scatter", "neck_scatter")  # StereoConfig's albedo ranges
DENOISE_QUALITIES = ("high", "balanced", "fast")


@dataclass(frozen=True)
class RunSettings:
    """What determines the frames of a run (apart from --n)."""

    seed: int
    split: str
    size: tuple[int, int]  # (H, W)
    views: int = 4
    # 2 spp + OIDN: 2.4 DN mean error against a 128-spp reference where 4 spp gives 2.0, under the camera
    # pipeline's own noise (1-5 DN) and JPEG; 0.08 s a frame less (docs/data-engine.md, Throughput)
    rgb_spp: int = 2
    save_ir: bool = False
    stereo: StereoConfig = field(default_factory=StereoConfig)
    scenes: str = "varied"  # scene recipe, see scene.RECIPES
    denoise: str = "fast"  # OIDN quality of the RGB denoiser

    def validate(self) -> RunSettings:
        if self.split not in objects.SPLITS:
            raise ValueError(f"unknown split {self.split!r}; expected one of {', '.join(objects.SPLITS)}")
        h, w = self.size
        if min(h, w) < 32 or max(h, w) > 2048:
            raise ValueError(f"resolution {h}x{w} is outside 32..2048 pixels per side")
        if not 1 <= self.views <= 100:
            raise ValueError(f"views per scene must be 1..100, got {self.views}")
        if self.rgb_spp < 1 or self.stereo.ir_spp < 1:
            raise ValueError("samples per pixel must be >= 1")
        if self.scenes not in scene_module.RECIPES:
            raise ValueError(f"unknown scene recipe {self.scenes!r}; expected one of {', '.join(scene_module.RECIPES)}")
        if self.denoise not in DENOISE_QUALITIES:
            raise ValueError(f"unknown denoise quality {self.denoise!r}; "
                             f"expected one of {', '.join(DENOISE_QUALITIES)}")
        for name in SCATTER_RANGES:
            bounds = getattr(self.stereo, name)
            if bounds is not None and not 0 <= bounds[0] <= bounds[1] <= 1:
                raise ValueError(f"{name.replace('_', ' ')} range must satisfy 0 <= low <= high <= 1, "
                                 f"got {bounds[0]}, {bounds[1]}")
        if self.stereo.edge_px < 0 or not self.stereo.edge_jump > 0:
            raise ValueError(f"edge holes must be >= 0 IR pixels wide at disparity steps > 0, got "
                             f"{self.stereo.edge_px} px at {self.stereo.edge_jump}")
        if self.stereo.sgbm_mode not in ("sgbm", "3way"):
            raise ValueError(f"unknown SGBM mode {self.stereo.sgbm_mode!r}; expected sgbm or 3way")
        if not 0 <= self.seed < 2 ** 32:
            raise ValueError(f"seed must be in 0..2^32-1, got {self.seed}")
        return self

    def as_json(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["size"] = list(self.size)
        for name in SCATTER_RANGES:  # JSON lists, as a recorded run reads back
            if getattr(self.stereo, name) is not None:
                d["stereo"][name] = list(getattr(self.stereo, name))
        d["recipe"] = scene_module.RECIPES[self.scenes].as_json()  # what the recipe's name stood for
        return d


@dataclass(frozen=True)
class Shard:
    """Part `index` of `count`: the scenes whose id is `index` modulo `count` (all views of a scene stay in
    one shard). Shards of one run share its settings and can be rendered on different machines."""

    index: int = 0
    count: int = 1

    @classmethod
    def parse(cls, text: str) -> Shard:
        try:
            index, count = (int(p) for p in text.split("/"))
        except ValueError:
            raise ValueError(f"shard must look like I/N (e.g. 3/16), got {text!r}") from None
        if not 0 <= index < count:
            raise ValueError(f"shard {text!r}: expected 0 <= I < N")
        return cls(index, count)

    def owns(self, frame: int, views: int) -> bool:
        return (frame // views) % self.count == self.index


def scene_seed(settings: RunSettings, scene_id: int) -> int:
    return int(np.random.SeedSequence([settings.seed, SPLIT_CODE[settings.split], scene_id]).generate_state(1)[0])


def frame_seed(settings: RunSettings, scene_id: int, view: int) -> int:
    state = np.random.SeedSequence([settings.seed, SPLIT_CODE[settings.split], scene_id, view, 1])
    return int(state.generate_state(1)[0] & 0x3FFFFFFF)


def prepare_output(out: Path, settings: RunSettings) -> Path:
    """Create OUT/<split>, check that it is writable, and record or check the run's settings."""
    split_dir = Path(out) / settings.split
    try:
        split_dir.mkdir(parents=True, exist_ok=True)
        probe = split_dir / f".write-test-{os.getpid()}"
        probe.write_text("ok")
        probe.unlink()
    except OSError as err:
        raise OSError(f"cannot write to output folder {split_dir}: {err.strerror or err}") from None
    run_file = split_dir / RUN_FILE
    wanted = settings.as_json()
    if run_file.is_file():
        try:
            # Settings added after a run was recorded take their default value there.
            existing = {**SETTINGS_ADDED_LATER, **json.loads(run_file.read_text())}
        except json.JSONDecodeError as err:
            raise ValueError(f"{run_file} is not valid JSON ({err}); delete it or use another --out") from None
        if isinstance(existing.get("stereo"), dict):
            existing["stereo"] = {**STEREO_ADDED_LATER, **existing["stereo"]}
        recipe = existing.get("recipe")
        if isinstance(recipe, dict) and "photometric" in recipe:  # recorded before the look had parameters
            used = recipe.pop("photometric")
            recipe["look"] = scene_module.json_ready(dataclasses.asdict(scene_module.LOOK_V1)) if used else None
        if "recipe" not in existing and existing["scenes"] in scene_module.RECIPES:
            existing["recipe"] = scene_module.RECIPES[existing["scenes"]].as_json()
        if isinstance(existing.get("recipe"), dict):
            existing["recipe"] = {**RECIPE_DEFAULTS, **existing["recipe"]}
        if existing != wanted:
            diff = sorted(k for k in set(existing) | set(wanted) if existing.get(k) != wanted.get(k))
            raise ValueError(f"{split_dir} holds frames made with other settings (differs in: "
                             f"{', '.join(diff)}); use the same settings to resume, or another --out")
    else:
        atomic.write_json(run_file, wanted)
    return split_dir


def missing_frames(out: Path, settings: RunSettings, n: int, shard: Shard = Shard()) -> list[int]:
    """Indices in 0..n-1 (of `shard`) whose frame JSON does not exist yet."""
    return [i for i in range(n) if shard.owns(i, settings.views)
            and not writer.is_complete(out, settings.split, i // settings.views, i % settings.views)]


def render_frames(out: Path, settings: RunSettings, indices: list[int], threads: int | None = None,
                  progress: Any = None) -> None:
    """Render and write frames `indices` in this process. progress(i, timings) is called after each frame
    with the frame index and its per-stage seconds."""
    from . import frame as frame_module
    from .render import Renderer
    from .sensor import pattern_for

    config = settings.stereo
    renderer = Renderer(settings.size, pattern_for(settings.size[1], config, settings.seed),
                        config.projector_fov_deg, rgb_spp=settings.rgb_spp, threads=threads,
                        denoise=settings.denoise,
                        hazy_glass=scene_module.recipe_of(settings.scenes).glass_haze is not None)
    generator = {"engine": "aispo.synth", "rgb_spp": settings.rgb_spp, "stereo": dataclasses.asdict(config),
                 "scenes": settings.scenes}
    loaded = None
    for i in indices:
        scene_id, view = divmod(i, settings.views)
        if loaded is None or loaded[0] != scene_id:
            scene = scene_module.sample_scene(scene_seed(settings, scene_id), settings.split, settings.size,
                                              settings.views, settings.scenes)
            renderer.set_scene(scene)
            loaded = (scene_id, scene)
        scene = loaded[1]
        writer.clean_incomplete(writer.scene_dir(out, settings.split, scene_id))
        data = frame_module.render_frame(renderer, scene, view, frame_seed(settings, scene_id, view), config)
        start = time.perf_counter()
        writer.write_frame(out, settings.split, scene_id, data, _slot_params(renderer), settings.save_ir,
                           generator)
        data.timings["write"] = time.perf_counter() - start
        if progress is not None:
            progress(i, data.timings)


def _slot_params(renderer) -> dict[int, dict]:
    from . import materials

    out = {}
    for inst_id, slot in renderer.slot_of_instance.items():
        material = slot.rsplit("_", 1)[0]
        out[inst_id] = {"slot": slot, **materials.slot_parameters(slot, material)}
    return out


def generate(out: str | Path, n: int, settings: RunSettings, workers: int = 1, show_progress: bool = True,
             shard: Shard = Shard()) -> int:
    """Render frames 0..n-1 of a run (those of `shard`) into OUT/<split>, skipping complete ones; returns how
    many were made. A finished shard records itself in OUT/<split>/shards/ (see `merge`)."""
    if not isinstance(n, int) or n < 1:
        raise ValueError(f"number of frames must be a positive integer, got {n!r}")
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    settings.validate()
    out = Path(out)
    prepare_output(out, settings)
    todo = missing_frames(out, settings, n, shard)
    owned = sum(shard.owns(i, settings.views) for i in range(n))
    from tqdm import tqdm

    bar = tqdm(total=owned, initial=owned - len(todo), desc=f"synth {settings.split}", unit="frame",
               disable=not show_progress, dynamic_ncols=True, smoothing=0.1)
    try:
        if not todo:
            return 0
        workers = min(workers, len({i // settings.views for i in todo}))
        if workers == 1:
            render_frames(out, settings, todo, progress=lambda *_: bar.update(1))
        else:
            _run_workers(out, settings, todo, workers, bar)
    finally:
        bar.close()
    _record_shard(out, settings, n, shard)
    return len(todo)


MANIFEST = "manifest.json"


def _shard_file(out: Path, settings: RunSettings, n: int, shard: Shard) -> Path:
    return Path(out) / settings.split / "shards" / f"{shard.index:04d}-of-{shard.count:04d}-n{n}.json"


def _record_shard(out: Path, settings: RunSettings, n: int, shard: Shard) -> None:
    frames = [i for i in range(n) if shard.owns(i, settings.views)]
    atomic.write_json(_shard_file(out, settings, n, shard),
                      {"shard": [shard.index, shard.count], "n": n, "frames": len(frames),
                       "settings": settings.as_json()})


def merge(out: str | Path, n: int, settings: RunSettings, shards: int) -> Path:
    """Check that every one of `shards` shards of the run finished and every frame is there, then write
    OUT/<split>/manifest.json (the settings, n and the frame list). Raises ValueError naming what is missing."""
    out = Path(out)
    split_dir = prepare_output(out, settings)
    absent = [k for k in range(shards) if not _shard_file(out, settings, n, Shard(k, shards)).is_file()]
    if absent:
        raise ValueError(f"{split_dir}: shard(s) {', '.join(f'{k}/{shards}' for k in absent[:10])} of {shards} "
                         f"have not finished (copy their folders here, or render them with --shard)")
    missing = missing_frames(out, settings, n)
    if missing:
        raise ValueError(f"{split_dir}: {len(missing)} of {n} frames are missing (first: {missing[0]})")
    frames = [f"{i // settings.views:05d}/{i % settings.views:04d}" for i in range(n)]
    path = split_dir / MANIFEST
    atomic.write_json(path, {"n": n, "shards": shards, "settings": settings.as_json(), "frames": frames})
    return path


def _run_workers(out: Path, settings: RunSettings, todo: list[int], workers: int, bar: Any) -> None:
    context = mp.get_context("spawn")  # a fresh interpreter each: Dr.Jit state must not be forked
    done: mp.Queue = context.Queue()
    threads = max(1, (os.cpu_count() or 1) // workers)
    # Whole scenes per worker: the views of a scene share its folder (and its one-off scene upload).
    parts = [[i for i in todo if (i // settings.views) % workers == k] for k in range(workers)]
    processes = [context.Process(target=_worker, args=(str(out), settings, part, threads, done, os.getpid()),
                                 name=f"aispo-synth-{k}") for k, part in enumerate(parts) if part]
    for p in processes:
        p.start()
    # Until _collect returns, an exception (a Ctrl-C sent to this process alone, not its group) stops the workers
    # too: the interpreter's exit would otherwise wait for them to render the rest. Frames are written atomically.
    failed = ["interrupted"]
    try:
        failed = _collect(done, processes, len(todo), bar)
    finally:
        for p in processes:
            if failed:
                p.terminate()
            p.join()
    bad = [p for p in processes if p.exitcode != 0]
    if failed or bad:
        detail = failed[0] if failed else f"worker {bad[0].name} exited with code {bad[0].exitcode}"
        raise RuntimeError(f"synthetic generation failed: {detail}; rerun the same command to resume")


def _collect(done: mp.Queue, processes: list, count: int, bar: Any) -> list[str]:
    """Count the workers' finished frames into `bar` until all `count` are done, a worker reports a failure
    (returned), or every worker has exited."""
    remaining = count
    while remaining:
        try:
            message = done.get(timeout=1.0)
        except queue.Empty:
            if all(not p.is_alive() for p in processes):
                break
            continue
        if isinstance(message, str):
            return [message]
        remaining -= 1
        bar.update(1)
    return []


def _worker(out: str, settings: RunSettings, indices: list[int], threads: int, done: mp.Queue,
            parent: int) -> None:
    def report(i: int, _timings: dict) -> None:
        done.put(i)
        if os.getppid() != parent:  # the parent was killed: stop instead of rendering on as an orphan
            sys.exit(1)

    try:
        render_frames(Path(out), settings, indices, threads=threads, progress=report)
    except Exception as err:  # noqa: BLE001 - any failure is reported to the parent, which stops the others
        done.put(f"{type(err).__name__}: {err}")
        sys.exit(1)

