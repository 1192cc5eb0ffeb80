"""The persistent Mitsuba scene: RGB (path tracing + OIDN), ground truth by ray casting, and IR images.

One scene with fixed object slots is built once per process; `set_scene` only rewrites buffers (vertices,
textures, poses), so Dr.Jit's kernels are compiled once and reused (rebuilding a scene costs ~2 s of
compilation per sample). Unused slots hold a tiny triangle far below the table.

IR images use our own wavefront integrator (`render_ir_pair`): next-event estimation towards the dot projector
with shadow rays that *pass through* dielectrics weighted by the Fresnel transmittance (1 - F), so the
projector pattern lands on the table behind glass as it does for a real camera (Mitsuba's `path` integrator
blocks projector light at glass, which turns glass into a hole). Camera paths follow only specular and
glossy bounces; diffuse surfaces end a path after the projector and ambient terms.
"""

from __future__ import annotations

import contextlib

import numpy as np

from . import materials
from .ir_integrator import NO_NECK, ir_integrator_class
from .mitsuba_setup import load_mitsuba
from .scene import Camera, Instance, Scene

HIDDEN_TRIANGLE = np.array([[0, 0, -100], [0.001, 0, -100], [0, 0.001, -100]], np.float32)
OPENCV_TO_MITSUBA = np.diag([-1.0, -1.0, 1.0, 1.0])  # Mitsuba cameras: x left, y up, z forward
TABLE_HALF_M = 3.0
WALL_SIZE_M = (6.0, 3.0)


class Renderer:
    """Renders frames of `Scene`s at one RGB size (H, W).

    rgb_spp: samples per pixel of the RGB path tracer (then OIDN); max_depth: its path length.
    pattern: (P, P) float32 projector irradiance pattern; projector_fov_deg: its horizontal field of view.
    threads: Dr.Jit threads for this process (None = all cores).
    hazy_glass: transparent slots get a white scattering layer whose weight is each object's `haze` (recipes
    with `glass_haze`); off, they are plain dielectrics and render as before.
    """

    def __init__(self, size: tuple[int, int], pattern: np.ndarray, projector_fov_deg: float = 90.0,
                 rgb_spp: int = 16, max_depth: int = 16, threads: int | None = None, denoise: str = "high",
                 hazy_glass: bool = False):
        self.mi = mi = load_mitsuba(threads)
        import drjit as dr

        self.dr = dr
        self.hazy_glass = bool(hazy_glass)
        self.size = (int(size[0]), int(size[1]))
        self.rgb_spp, self.max_depth = int(rgb_spp), int(max_depth)
        self.denoise = denoise  # OIDN quality: high | balanced | fast
        self.slots = materials.slot_names()
        self.scene = mi.load_dict(self._scene_dict())
        self.params = mi.traverse(self.scene)
        self.projector = mi.load_dict({
            "type": "projector", "fov": float(projector_fov_deg), "scale": 1.0,
            "irradiance": {"type": "bitmap", "bitmap": mi.Bitmap(pattern.astype(np.float32)[..., None]),
                           "raw": True, "filter_type": "bilinear", "wrap_mode": "clamp"}})
        self.projector_params = mi.traverse(self.projector)
        # Registry index of each shape (what a hit's `shape` pointer reinterprets to) -> name.
        names = {}
        for shape in self.scene.shapes():
            names[int(dr.reinterpret_array(mi.UInt32, mi.ShapePtr(shape))[0])] = shape.id()
        self.shape_names = names
        self._light_index = next(index for index, name in names.items() if name == "light")
        self._metal_indices = [index for index, name in names.items() if name.startswith("specular_")]
        table_size = max(names) + 1
        eta = np.ones(table_size, np.float32)
        for index, name in names.items():
            if name.startswith("transparent_"):
                eta[index] = materials.slot_parameters(name, "transparent")["ior"]
        self._ir_integrator = ir_integrator_class(mi, dr)()
        self._ir_integrator.projector = self.projector
        self._ir_integrator.eta = mi.Float(eta)
        self._guides = mi.load_dict({"type": "aov", "aovs": "albedo:albedo,nn:sh_normal"})
        self._ir = None  # (IR sensor pair, its (H, W)), built on first use
        self._instance_of_shape = np.zeros(table_size, np.int32)
        self._thin_plastic_shape = np.zeros(table_size, bool)  # shapes that hold a thin-walled plastic object
        self._neck_plane = _no_necks(table_size)  # per shape: (n, d) of its neck finish's half-space
        self._ir_albedo = np.zeros(table_size, np.float32)  # per shape: the near-IR albedo its object adds
        self._haze: dict[str, float] = {}  # transparent slot -> the haze weight of its object (hazy_glass)
        self.slot_of_instance: dict[int, str] = {}

    # ---- scene construction -------------------------------------------------------------------------
    def _scene_dict(self) -> dict:
        mi = self.mi
        h, w = self.size
        scene: dict = {"type": "scene"}
        for name, material in self.slots:
            bsdf = self._bsdf(materials.slot_bsdf(name, material, self.hazy_glass))
            scene[name] = self._mesh(name, bsdf, HIDDEN_TRIANGLE, np.array([[0, 1, 2]], np.int32))
        table = self._bsdf({"type": "diffuse", "reflectance": {
            "type": "bitmap", "data": np.full((materials.TEXTURE_SIZE["table"],) * 2 + (3,), 0.5, np.float32)}})
        scene["table"] = self._mesh("table", table, *_quad(np.zeros(3), np.array([0, 0, 1.0]),
                                                           (2 * TABLE_HALF_M,) * 2)[:2])
        wall = self._bsdf({"type": "diffuse", "reflectance": {
            "type": "bitmap", "data": np.full((materials.TEXTURE_SIZE["wall"],) * 2 + (3,), 0.5, np.float32)}})
        scene["wall"] = self._mesh("wall", wall, HIDDEN_TRIANGLE, np.array([[0, 1, 2]], np.int32))
        scene["light"] = {"type": "rectangle", "to_world": mi.ScalarTransform4f().translate([0, 0, 50]),
                          "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}}}
        scene["environment"] = {"type": "envmap", "bitmap": mi.Bitmap(np.ones((32, 64, 3), np.float32)),
                                "scale": 1.0}
        scene["sensor"] = {"type": "perspective", "fov": 60.0, "fov_axis": "x", "near_clip": 0.01,
                           "far_clip": 100.0,
                           "film": {"type": "hdrfilm", "width": w, "height": h, "rfilter": {"type": "box"},
                                    "pixel_format": "rgb"},
                           "sampler": {"type": "independent"}}
        # Colour and the denoiser's guides are two renders: Mitsuba's `aov` integrator wrapped around `path`
        # runs the path tracer's kernel twice (measured: 0.40 s against 0.19 + 0.02 s for the two apart).
        scene["integrator"] = {"type": "path", "max_depth": self.max_depth}
        return scene

    def _bsdf(self, spec: dict):
        """Load a BSDF dict; numpy `data` of a bitmap becomes a linear (raw) Mitsuba bitmap."""
        spec = dict(spec)
        for key, value in list(spec.items()):
            if isinstance(value, dict) and value.get("type") == "bitmap" and "data" in value:
                value = {k: v for k, v in value.items() if k != "data"}
                spec[key] = {**value, "bitmap": self.mi.Bitmap(spec[key]["data"]), "raw": True,
                             "wrap_mode": "repeat"}
        return self.mi.load_dict(spec)

    def _mesh(self, name: str, bsdf, vertices: np.ndarray, faces: np.ndarray):
        mi = self.mi
        props = mi.Properties()
        props["bsdf"] = bsdf
        mesh = mi.Mesh(name, len(vertices), len(faces), props=props, has_vertex_normals=True,
                       has_vertex_texcoords=True)
        params = mi.traverse(mesh)
        params["vertex_positions"] = mi.Float(vertices.astype(np.float32).ravel())
        params["faces"] = mi.UInt32(faces.astype(np.uint32).ravel())
        params.update()
        return mesh

    # ---- per-scene update ---------------------------------------------------------------------------
    def set_scene(self, scene: Scene) -> None:
        """Put `scene`'s objects, textures and lights into the persistent Mitsuba scene."""
        mi, dr, p = self.mi, self.dr, self.params
        free: dict[str, list[str]] = {}
        for name, _ in self.slots:
            free.setdefault(name.rsplit("_", 1)[0], []).append(name)
        self.slot_of_instance = {}
        self._haze = {}
        filled = set()
        for inst in scene.instances:
            kind = materials.slot_kind(inst.material, inst.appearance)
            if not free[kind]:
                raise ValueError(f"scene {scene.seed}: more {kind} objects than the renderer's "
                                 f"{materials.SLOT_COUNT[inst.material]} slots")
            name = free[kind].pop(0)
            self.slot_of_instance[inst.id] = name
            filled.add(name)
            world = world_vertices(inst.shape.vertices, inst.pose)
            self._set_mesh(name, world, inst.shape.faces, _cylindrical_uv(inst.shape.vertices))
            self._set_appearance(name, inst.material, inst.appearance)
        for name, _ in self.slots:
            if name not in filled:
                self._set_mesh(name, HIDDEN_TRIANGLE, np.array([[0, 1, 2]], np.int32))
        v, f, uv = _quad(np.zeros(3), np.array([0, 0, 1.0]), (2 * TABLE_HALF_M,) * 2, scene.table_tile_m)
        self._set_mesh("table", v, f, uv)
        p["table.bsdf.reflectance.data"] = mi.TensorXf(scene.table_texture)
        if scene.wall is None:
            self._set_mesh("wall", HIDDEN_TRIANGLE, np.array([[0, 1, 2]], np.int32))
        else:
            v, f, uv = _quad(np.asarray(scene.wall["center"]) + [0, 0, WALL_SIZE_M[1] / 2 - 0.05],
                             np.asarray(scene.wall["normal"]), WALL_SIZE_M, scene.wall["tile_m"])
            self._set_mesh("wall", v, f, uv)
            p["wall.bsdf.reflectance.data"] = mi.TensorXf(scene.wall["texture"])
        light = scene.light
        to_world = _frame_towards(np.asarray(light["center"]), np.zeros(3), light["size"] / 2)
        p["light.to_world"] = mi.Transform4f(to_world)
        p["light.emitter.radiance.value"] = _opaque_color(mi, dr, light["radiance"])
        p["environment.data"] = mi.TensorXf(scene.environment)
        p["environment.scale"] = dr.opaque(mi.Float, scene.environment_scale)
        p.update()
        self._instance_of_shape[:] = 0
        self._thin_plastic_shape[:] = False
        self._neck_plane = _no_necks(len(self._neck_plane))
        self._ir_albedo[:] = 0
        by_id = {inst.id: inst for inst in scene.instances}
        for index, name in self.shape_names.items():
            for inst_id, slot in self.slot_of_instance.items():
                if slot == name:
                    self._instance_of_shape[index] = inst_id
                    self._thin_plastic_shape[index] = bool(by_id[inst_id].shape.params.get("thin_plastic"))
                    self._neck_plane[index] = neck_plane(by_id[inst_id])
                    self._ir_albedo[index] = by_id[inst_id].appearance.get("ir_albedo", 0.0)

    def _set_mesh(self, name: str, vertices: np.ndarray, faces: np.ndarray, uv: np.ndarray | None = None):
        from .meshes import vertex_normals

        mi, p = self.mi, self.params
        p[f"{name}.vertex_positions"] = mi.Float(vertices.astype(np.float32).ravel())
        p[f"{name}.faces"] = mi.UInt32(faces.astype(np.uint32).ravel())
        p[f"{name}.vertex_normals"] = mi.Float(vertex_normals(vertices, faces).ravel())
        if uv is None:
            uv = np.zeros((len(vertices), 2), np.float32)
        p[f"{name}.vertex_texcoords"] = mi.Float(uv.astype(np.float32).ravel())

    def _set_appearance(self, name: str, material: str, appearance: dict) -> None:
        mi, dr, p = self.mi, self.dr, self.params
        if material == "transparent" and self.hazy_glass:
            p[f"{name}.bsdf.bsdf_0.specular_transmittance.value"] = _opaque_color(mi, dr, appearance["tint"])
            self._haze[name] = float(appearance.get("haze", 0.0))
            p[f"{name}.bsdf.weight.value"] = dr.opaque(mi.Float, self._haze[name])
        elif material == "transparent":
            p[f"{name}.bsdf.specular_transmittance.value"] = _opaque_color(mi, dr, appearance["tint"])
        elif material == "specular":
            p[f"{name}.bsdf.alpha.value"] = dr.opaque(mi.Float, appearance["alpha"])
            p[f"{name}.bsdf.specular_reflectance.value"] = _opaque_color(mi, dr, appearance["tint"])
        elif name.startswith(materials.GLOSSY_SLOT):
            p[f"{name}.bsdf.diffuse_reflectance.data"] = mi.TensorXf(appearance["texture"])
            p[f"{name}.bsdf.alpha"] = dr.opaque(mi.Float, appearance["alpha"])
        else:
            p[f"{name}.bsdf.reflectance.data"] = mi.TensorXf(appearance["texture"])

    # ---- outputs ------------------------------------------------------------------------------------
    def render_rgb(self, camera: Camera, seed: int) -> dict[str, np.ndarray]:
        """Linear HDR colour with albedo and normal AOVs, each (H, W, 3) float32 (before denoising)."""
        mi, p = self.mi, self.params
        h, w = camera.size
        if (h, w) != self.size:
            raise ValueError(f"camera size {camera.size} differs from the renderer's {self.size}")
        fx, fy, cx, cy = camera.K[0, 0], camera.K[1, 1], camera.K[0, 2], camera.K[1, 2]
        if abs(fx - fy) > 1e-6 * fx:
            raise ValueError(f"Mitsuba's perspective camera needs square pixels, got fx={fx} fy={fy}")
        p["sensor.x_fov"] = float(np.degrees(2 * np.arctan(w / (2 * fx))))
        # Mitsuba's offsets are in film widths/heights, opposite in sign to an OpenCV principal point shift.
        p["sensor.principal_point_offset_x"] = float(-(cx - w / 2) / w)
        p["sensor.principal_point_offset_y"] = float(-(cy - h / 2) / h)
        p["sensor.to_world"] = mi.Transform4f(camera.pose @ OPENCV_TO_MITSUBA)
        p.update()
        seed = int(seed) & 0x7FFFFFFF
        color = np.array(mi.render(self.scene, spp=self.rgb_spp, seed=seed), np.float32)
        # Guides with as many samples as the colour: OIDN wants them anti-aliased the same way.
        guides = np.array(mi.render(self.scene, integrator=self._guides, spp=self.rgb_spp, seed=seed ^ 0x5A5A5A5),
                          np.float32)
        return {"color": color[..., :3], "albedo": guides[..., 0:3], "normal": guides[..., 3:6]}

    def _pixel_rays(self, pose: np.ndarray, K: np.ndarray, size: tuple[int, int]):
        """Rays from the camera centre through pixel centres: (ray, z of each unit direction)."""
        mi, dr = self.mi, self.dr
        h, w = size
        pixel = dr.arange(mi.UInt32, h * w)
        u = mi.Float(pixel % w) + 0.5
        v = mi.Float(pixel // w) + 0.5
        local = dr.normalize(mi.Vector3f((u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], 1.0))
        rotation = mi.Transform4f(pose)
        origin = mi.Point3f(*[float(c) for c in pose[:3, 3]])
        return mi.Ray3f(origin, dr.normalize(rotation @ local)), local.z

    def render_gt(self, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
        """Ground truth by one ray per pixel centre from the camera centre.

        Returns depth (H, W) float32 metres along the optical axis (0 where nothing is hit) and instance ids
        (H, W) int32 (0 = table, wall, light or nothing).
        """
        dr = self.dr
        h, w = camera.size
        ray, cos_axis = self._pixel_rays(camera.pose, camera.K, camera.size)
        hit = self.scene.ray_intersect_preliminary(ray)
        depth = dr.select(hit.is_valid(), hit.t * cos_axis, 0.0)
        shape = self._shape_index(hit)
        depth = np.array(depth, np.float32).reshape(h, w)
        shape = np.clip(shape, 0, len(self._instance_of_shape) - 1)
        instances = self._instance_of_shape[shape].reshape(h, w)
        instances[depth <= 0] = 0
        return depth, instances

    def lamp_pixels(self, rig) -> np.ndarray:
        """(H, W) bool at `rig`'s IR size: the left IR camera's pixels that see the area light or the environment,
        directly or mirrored in metal (the sensor's auto-exposure leaves them out, `sensor.expose`: a lamp's glint
        on a metal bowl seen from above set the exposure as a lamp in view did)."""
        mi = self.mi
        h, w = rig.size
        ray, _ = self._pixel_rays(rig.left_pose, rig.K, rig.size)
        hit = self.scene.ray_intersect(ray)
        lamp = self._lamp_or_sky(hit)
        on_metal = np.isin(self._shape_index(hit), self._metal_indices) & ~lamp
        mirrored = self.scene.ray_intersect(hit.spawn_ray(mi.reflect(-ray.d, hit.n)))
        return (lamp | (on_metal & self._lamp_or_sky(mirrored))).reshape(h, w)

    def _shape_index(self, hit) -> np.ndarray:
        return np.array(self.dr.reinterpret_array(self.mi.UInt32, hit.shape)).astype(np.int64)

    def _lamp_or_sky(self, hit) -> np.ndarray:
        return ~np.array(hit.is_valid()) | (self._shape_index(hit) == self._light_index)

    def render_ir_pair(self, rig, power: float, ambient: float, spp: int, seed: int, lamp_ir: float = 0.0,
                       glass_scatter: float = 0.0,
                       thin_plastic_scatter: float | None = None,
                       neck_scatter: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Linear IR radiance of the left and right cameras of `rig` (`sensor.IRRig`), each (H, W) float32.

        Both cameras render in one launch (Mitsuba's `batch` sensor: one kernel, ~30 % less than two). The
        projector sits at `rig.projector_pose` and shines its pattern with `power`; `ambient` is a dim
        uniform IR illumination (room light); `lamp_ir` scales what the scene's lamps and environment emit
        in IR; `glass_scatter` the projector light glass surfaces scatter (`ir_integrator`), and
        `thin_plastic_scatter` (None: the same) that of the thin-walled plastic objects, `neck_scatter` (None: the
        same) that of their neck finishes.
        """
        mi, dr = self.mi, self.dr
        h, w = rig.size
        if self._ir is None or self._ir[1] != (h, w):
            self._ir = (self._ir_sensors(w, h), (h, w))
        sensor = self._ir[0]
        params = mi.traverse(sensor)
        K = rig.K
        for name, pose in (("left", rig.left_pose), ("right", rig.right_pose)):
            params[f"{name}.x_fov"] = float(np.degrees(2 * np.arctan(w / (2 * K[0, 0]))))
            params[f"{name}.principal_point_offset_x"] = float(-(K[0, 2] - w / 2) / w)
            params[f"{name}.principal_point_offset_y"] = float(-(K[1, 2] - h / 2) / h)
            params[f"{name}.to_world"] = mi.Transform4f(pose @ OPENCV_TO_MITSUBA)
        params.update()
        self.projector_params["to_world"] = mi.Transform4f(rig.projector_pose @ OPENCV_TO_MITSUBA)
        self.projector_params["scale"] = dr.opaque(mi.Float, power)
        self.projector_params.update()
        self._ir_integrator.ambient = dr.opaque(mi.Float, ambient)
        self._ir_integrator.lamp_ir = dr.opaque(mi.Float, lamp_ir)
        scatter = np.full(len(self._thin_plastic_shape), glass_scatter, np.float32)
        if thin_plastic_scatter is not None:
            scatter[self._thin_plastic_shape] = thin_plastic_scatter
        self._ir_integrator.glass_scatter = mi.Float(scatter)
        self._ir_integrator.neck_plane = mi.Float(self._neck_plane.ravel())
        self._ir_integrator.neck_scatter = dr.opaque(mi.Float, glass_scatter if neck_scatter is None else neck_scatter)
        self._ir_integrator.ir_albedo = mi.Float(self._ir_albedo)
        with self._haze_off():
            image = mi.render(self.scene, sensor=sensor, integrator=self._ir_integrator, spp=int(spp),
                              seed=int(seed) & 0x7FFFFFFF)
        image = np.array(image, np.float32)[..., 0]
        return np.ascontiguousarray(image[:, :w]), np.ascontiguousarray(image[:, w:])

    @contextlib.contextmanager
    def _haze_off(self):
        """Hazy glass renders as clear glass inside: the haze stands for what brightens clear plastic in colour
        (surface scatter, reflections of a bright room), and the IR camera keeps the glass's measured returns
        (`glass_scatter`; the real PET bottles' bodies return almost nothing)."""
        hazy = [name for name, weight in self._haze.items() if weight > 0]
        if not hazy:
            yield
            return
        p = self.params
        for name in hazy:
            p[f"{name}.bsdf.weight.value"] = self.dr.opaque(self.mi.Float, 0.0)
        p.update()
        try:
            yield
        finally:
            for name in hazy:
                p[f"{name}.bsdf.weight.value"] = self.dr.opaque(self.mi.Float, self._haze[name])
            p.update()

    def _ir_sensors(self, w: int, h: int):
        """The two IR cameras as one `batch` sensor: their images side by side in one (h, 2w) film."""
        mi = self.mi

        def camera():
            return mi.load_dict({"type": "perspective", "fov": 60.0, "fov_axis": "x", "near_clip": 0.01,
                                 "far_clip": 100.0})

        return mi.load_dict({
            "type": "batch", "left": camera(), "right": camera(),
            "film": {"type": "hdrfilm", "width": 2 * w, "height": h, "rfilter": {"type": "box"},
                     "pixel_format": "luminance"},
            "sampler": {"type": "independent"}})


def _no_necks(count: int) -> np.ndarray:
    planes = np.zeros((count, 4), np.float32)
    planes[:, 3] = NO_NECK
    return planes


def neck_plane(inst: Instance) -> np.ndarray:
    """(nx, ny, nz, d): the world half-space n . p > d above the base of `inst`'s neck finish (bottles made with
    `objects.NECK_FINISH_WALL_M`), or one no point is in."""
    params = inst.shape.params
    if not params.get("neck_wall"):
        return _no_necks(1)[0]
    axis = inst.pose[:3, 2]  # the bottle's axis: object z
    base = inst.pose[:3, :3] @ np.array([0.0, 0.0, params["neck_base"]]) + inst.pose[:3, 3]
    return np.array([*axis, axis @ base], np.float32)


def _opaque_color(mi, dr, value) -> object:
    return mi.Color3f(*[dr.opaque(mi.Float, float(c)) for c in value])


def world_vertices(vertices: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Object-frame (V, 3) vertices moved by the (4, 4) object-to-world pose, float32."""
    return (vertices.astype(np.float64) @ pose[:3, :3].T + pose[:3, 3]).astype(np.float32)


def _cylindrical_uv(vertices: np.ndarray) -> np.ndarray:
    """Texture coordinates around the object's z axis (u: angle, v: height), (V, 2) float32."""
    u = (np.arctan2(vertices[:, 1], vertices[:, 0]) / (2 * np.pi) + 0.5) * 2
    v = vertices[:, 2] / 0.1
    return np.stack([u, v], 1).astype(np.float32)


def _quad(center: np.ndarray, normal: np.ndarray, size: tuple[float, float], tile_m: float = 1.0):
    """A rectangle centred at `center` facing `normal`: (vertices (4, 3), faces (2, 3), uv (4, 2))."""
    normal = normal / np.linalg.norm(normal)
    helper = np.array([0, 0, 1.0]) if abs(normal[2]) < 0.9 else np.array([1.0, 0, 0])
    a = np.cross(helper, normal)
    a /= np.linalg.norm(a)
    b = np.cross(normal, a)
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) / 2
    vertices = center + corners[:, :1] * size[0] * a + corners[:, 1:] * size[1] * b
    uv = (corners + 0.5) * np.array(size) / tile_m
    faces = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    return vertices.astype(np.float32), faces, uv.astype(np.float32)


def _frame_towards(position: np.ndarray, target: np.ndarray, half_size: float) -> np.ndarray:
    """A (4, 4) to_world for Mitsuba's rectangle (normal +z) at `position` facing `target`."""
    z = target - position
    z = z / np.linalg.norm(z)
    helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x * half_size, y * half_size, z, position
    return m
