"""Synthetic RGB-D data engine: procedural tabletop scenes rendered with Mitsuba 3, and a simulated
active-stereo depth camera (projector dot pattern, IR pair, OpenCV SGBM, firmware-like filtering).

Modules: `meshes` (watertight primitives), `objects` (object families and their shape splits),
`materials` (appearance sampling), `scene` (scene sampling), `mitsuba_setup` (variant and LLVM checks),
`render` (persistent Mitsuba scene: RGB, ground truth, IR), `sensor` (stereo depth), `writer` (frame
files), `generate` (the loop), `cli` (`aispo synth`).
"""
