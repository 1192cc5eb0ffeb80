"""The web page (`aispo serve`, the `web` extra): upload a frame or pick the bundled example, see the preview
panels and the point cloud, download the output set.

The page reads its files with the command line's readers (`aispo.inputs`: the same units, masks and errors,
shown on the page), completes with one `DepthCompleter` loaded at start, and writes the same output set as
`aispo complete` (`aispo.outputs.write_output_set`) into a fresh folder per request.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from .inputs import InputError, Notes, read_depth, read_mask, read_rgb

EXAMPLE = Path(__file__).resolve().parents[2] / "tests" / "testdata" / "cleargrasp-real-d435"
EXAMPLE_ID = "000000080"
CLOUD_POINTS = 60_000  # what the 3-D view shows (a subsample); cloud.ply in the download has them all


def example_files(folder: Path = EXAMPLE) -> dict[str, str] | None:
    """The shipped ClearGrasp D435 frame's files (RGB, raw depth, mask, intrinsics), or None in an install
    without the source tree's test data."""
    files = {"rgb": folder / f"{EXAMPLE_ID}-transparent-rgb-img.jpg",
             "depth": folder / f"{EXAMPLE_ID}-transparent-depth-img.exr",
             "mask": folder / f"{EXAMPLE_ID}-mask.png", "intrinsics": folder / "camera_intrinsics.yaml"}
    return {k: str(v) for k, v in files.items()} if all(p.is_file() for p in files.values()) else None


def _display_cloud(cloud: Path, path: Path) -> Path:
    """A subsample of the output set's cloud.ply, mirrored to the viewer's y-up axes, as a PLY for gradio's
    Model3D: the page shows the cloud it offers for download."""
    from .geometry import read_ply, write_ply

    points, colours = read_ply(cloud)
    if len(points) > CLOUD_POINTS:
        keep = np.random.default_rng(0).choice(len(points), CLOUD_POINTS, replace=False)
        points, colours = points[keep], colours[keep]
    write_ply(path, points * np.array([1, -1, -1], np.float32), colours)
    return path


def complete_files(completer, rgb_file: str, depth_file: str, mask_file: str | None, intrinsics_file: str | None,
                   depth_scale: float | None) -> dict:
    """One request: read and check the files, complete, write the output set. Returns the paths the page
    shows and offers, and a summary; an `InputError` names what is wrong with which file."""
    from .data.intrinsics import read_intrinsics
    from .outputs import write_completion

    if not rgb_file or not depth_file:
        raise InputError("give a colour image and a depth file (or load the example)")
    notes = Notes([])
    rgb, raw = read_rgb(rgb_file), read_depth(depth_file, depth_scale)
    if raw.shape != rgb.shape[:2]:
        raise InputError(f"the depth is {raw.shape[1]}x{raw.shape[0]} but the colour image is "
                         f"{rgb.shape[1]}x{rgb.shape[0]}; align the depth to the colour image first")
    mask = read_mask(mask_file, raw.shape, notes) if mask_file else None
    K = read_intrinsics(intrinsics_file, raw.shape) if intrinsics_file else None
    result = completer.complete(rgb, raw, mask)  # the output set back-projects, once
    out = Path(tempfile.mkdtemp(prefix="aispo-web-")) / "outputs"
    summary = {"rgb": Path(rgb_file).name, "depth": Path(depth_file).name, "size": list(raw.shape),
               **completer.settings()}
    write_completion(out, rgb, raw, result, K, summary)
    shown = {"preview": str(out / "preview.png"), "files": sorted(str(p) for p in out.iterdir()), "cloud": None}
    if (out / "cloud.ply").is_file():
        shown["cloud"] = str(_display_cloud(out / "cloud.ply", out.parent / "view.ply"))
    changed = float(((result.depth != raw) & (result.depth > 0)).mean())
    mask_text = {"given": "your mask", "predicted": "the segmenter's mask", "none": "no mask (holes only)"}
    shown["summary"] = "\n".join([f"**{raw.shape[1]}x{raw.shape[0]}**, completed with "
                                  f"{mask_text[result.mask_source]} ({result.mask.mean():.1%} of the frame); "
                                  f"{changed:.1%} of the pixels filled or corrected{_how(completer)}.",
                                  *notes.lines])
    return shown


def _how(completer) -> str:
    """How the network ran, as `aispo complete` records it in summary.json."""
    settings = completer.settings()
    ways = [text for name, text in (("flip_average", "averaged with the mirrored frame"),
                                    ("support_plane", "support-plane cap on"),
                                    ("see_through", "see-through widening of a predicted mask on")) if settings[name]]
    return f" ({'; '.join(ways)})" if ways else ""


def build_app(completer, title: str = "AISPO: depth for transparent and shiny objects"):
    """The gradio Blocks page around one loaded `DepthCompleter`."""
    import gradio as gr

    example = example_files()

    def run(rgb_file, depth_file, mask_file, intrinsics_file, depth_scale):
        try:
            shown = complete_files(completer, rgb_file, depth_file, mask_file, intrinsics_file,
                                   float(depth_scale) if depth_scale else None)
        except (InputError, ValueError) as err:
            raise gr.Error(str(err)) from None
        return shown["preview"], shown["cloud"], shown["files"], shown["summary"]

    with gr.Blocks(title=title) as app:
        gr.Markdown(f"## {title}\nUpload an RGB-D frame (depth aligned to colour) or load the example; the mask "
                    "of the transparent/specular objects is optional.")
        with gr.Row():
            rgb = gr.File(label="colour image (PNG/JPEG)", type="filepath", elem_id="rgb")
            depth = gr.File(label="raw depth (16-bit PNG mm, EXR or NPY metres)", type="filepath", elem_id="depth")
            mask = gr.File(label="mask (optional)", type="filepath", elem_id="mask")
            intrinsics = gr.File(label="intrinsics (optional: YAML, txt, npy, json)", type="filepath",
                                 elem_id="intrinsics")
        with gr.Row():
            scale = gr.Number(label="metres per unit of an integer depth image (0: millimetres)", value=0,
                              minimum=0, elem_id="scale")
            load = gr.Button("Load the example (RealSense D435, clear plastic)", elem_id="load-example",
                             interactive=example is not None)
            go = gr.Button("Complete", variant="primary", elem_id="complete")
        summary = gr.Markdown(elem_id="summary")
        preview = gr.Image(label="preview", type="filepath", elem_id="preview")
        with gr.Row():
            cloud = gr.Model3D(label="point cloud", elem_id="cloud")
            files = gr.File(label="outputs", file_count="multiple", elem_id="outputs")
        if example is not None:
            load.click(lambda: (example["rgb"], example["depth"], example["mask"], example["intrinsics"]),
                       outputs=[rgb, depth, mask, intrinsics])
        go.click(run, inputs=[rgb, depth, mask, intrinsics, scale], outputs=[preview, cloud, files, summary])
    return app
