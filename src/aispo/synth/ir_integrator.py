"""The IR integrator of the simulated active-stereo camera (a Mitsuba `SamplingIntegrator`).

What a RealSense IR camera sees is mostly its own projector's dots. The integrator does next-event
estimation towards the projector at every non-delta surface, with shadow rays that pass through dielectrics
weighted by the Fresnel transmittance 1 - F at each interface (evaluated as entering, so that total internal
reflection does not appear) and stop at anything opaque: the pattern then lands on the table *behind*
glass, which is why real sensors measure the background through glass. (Mitsuba's `path` integrator stops
shadow rays at glass and turns glass into a hole.) Camera paths follow specular and glossy bounces only;
a diffuse hit ends the path after the projector term and a dim ambient term (room IR).

`glass_scatter` (0 = off; one value per shape registry index, so that thin plastic can differ from glass) gives
a glass surface a Lambertian reflectance for the projector's light: a camera ray that meets glass adds
`glass_scatter / pi * cos * E` of the projector's irradiance E there before it refracts on. It is an effective
albedo for whatever makes the dots visible *on* a real bottle (dust, scratches, mould lines, the projector's glints
that a delta light in a delta reflection cannot sample); the light is not taken from the transmitted part. Where
the table is right behind the glass its brighter pattern seen through wins the match; against a far background
the glass's own pattern can, as on a real D435. A shape can have a neck (`neck_plane`, per shape registry index:
the points p with n . p > d): there the surface scatters `neck_scatter` instead, the glass's draw on a plastic
bottle's thick threaded neck finish whose body does not scatter.

`ir_albedo` (per shape registry index, 0 = none) is a Lambertian albedo an opaque surface adds for the projector's
light and the room's IR on top of its colour's: a dye that looks black but reflects near-IR, as many do.
"""

from __future__ import annotations

from types import ModuleType

IR_MAX_DEPTH = 8  # camera path vertices: a thin-walled glass needs 4 interfaces to reach the table
SHADOW_INTERFACES = 6
NO_NECK = 1e9  # a neck plane offset no point reaches


mi: ModuleType | None = None  # set by ir_integrator_class: @dr.syntax re-compiles `sample` against
dr: ModuleType | None = None  # this module's globals, so mitsuba/drjit must be globals, not closures
_CLASS: type | None = None


def ir_integrator_class(mitsuba: ModuleType, drjit: ModuleType) -> type:
    """The integrator class for the active Mitsuba variant (classes can only be built after set_variant)."""
    global mi, dr, _CLASS
    if _CLASS is not None:
        return _CLASS
    mi, dr = mitsuba, drjit

    class ActiveStereoIR(mi.SamplingIntegrator):
        def __init__(self, props=None):
            super().__init__(props if props is not None else mi.Properties())
            self.projector = None  # a `projector` emitter, outside the scene (the RGB camera must not see it)
            self.eta = mi.Float(1.0)  # relative IOR per shape registry index
            self.ambient = mi.Float(0.0)
            self.lamp_ir = mi.Float(0.0)  # IR share of the room's lamps and windows (glints on glass/metal)
            self.glass_scatter = mi.Float(0.0)  # per shape registry index: glass's albedo for the projector
            self.neck_plane = mi.Float(0.0, 0.0, 0.0, NO_NECK)  # per shape index (nx, ny, nz, d), flattened
            self.neck_scatter = mi.Float(0.0)
            self.ir_albedo = mi.Float(0.0)  # per shape registry index: near-IR albedo added to an opaque surface

        @dr.syntax
        def sample(self, scene, sampler, ray, medium=None, active=True):
            ctx = mi.BSDFContext()
            ray = mi.Ray3f(ray)
            beta = mi.Float(1.0)
            radiance = mi.Float(0.0)
            active = mi.Bool(active)
            depth = mi.UInt32(0)
            projector, eta_table, ambient, lamp_ir = self.projector, self.eta, self.ambient, self.lamp_ir
            scatter_table, neck_table, neck_scatter = self.glass_scatter, self.neck_plane, self.neck_scatter
            ir_albedo_table = self.ir_albedo
            environment = scene.environment()
            while dr.hint(active, label="active-stereo IR", include=[sampler]):
                si = scene.ray_intersect(ray, active)
                # Lamps and windows (the area light, the environment's bright spots) seen directly or in a
                # reflection: view-dependent glints that differ between the two IR cameras.
                lamp = si.emitter(scene, active).eval(si, active)
                if environment is not None:
                    sky = environment.eval(si, active & ~si.is_valid())
                    lamp = dr.select(si.is_valid(), lamp, sky)
                radiance += dr.select(active, beta * lamp_ir * (lamp[0] + lamp[1] + lamp[2]) / 3.0, 0.0)
                active &= si.is_valid()
                bsdf = si.bsdf(ray)
                smooth = active & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
                shape_index = dr.reinterpret_array(mi.UInt32, si.shape)
                glass_scatter = dr.gather(mi.Float, scatter_table, shape_index, active)
                neck = dr.gather(mi.Vector4f, neck_table, shape_index, active)
                in_neck = active & (dr.dot(mi.Vector3f(neck.x, neck.y, neck.z), si.p) > neck.w)
                glass_scatter = dr.select(in_neck, neck_scatter, glass_scatter)
                on_glass = active & mi.has_flag(bsdf.flags(), mi.BSDFFlags.DeltaTransmission) & (glass_scatter > 0)
                lit = smooth | on_glass
                ds, emitted = projector.sample_direction(si, sampler.next_2d(), lit)
                transmittance = mi.Float(1.0)
                shadow_ray = si.spawn_ray_to(ds.p)
                shadow = mi.Bool(lit)
                crossed = mi.UInt32(0)
                while dr.hint(shadow, label="shadow through glass"):
                    hit = scene.ray_intersect(shadow_ray, shadow)
                    blocked = shadow & hit.is_valid()
                    glass = blocked & mi.has_flag(hit.bsdf().flags(), mi.BSDFFlags.DeltaTransmission)
                    eta = dr.gather(mi.Float, eta_table, dr.reinterpret_array(mi.UInt32, hit.shape), glass)
                    cos_i = dr.abs(dr.dot(hit.n, dr.normalize(shadow_ray.d)))
                    fresnel = mi.fresnel(cos_i, eta)[0]
                    transmittance = dr.select(blocked & ~glass, 0.0, transmittance)
                    transmittance = dr.select(glass, transmittance * (1.0 - fresnel), transmittance)
                    crossed += 1
                    shadow = glass & (crossed < SHADOW_INTERFACES)
                    shadow_ray = hit.spawn_ray_to(ds.p)
                f = bsdf.eval(ctx, si, si.to_local(ds.d), smooth)
                direct = (f[0] * emitted[0] + f[1] * emitted[1] + f[2] * emitted[2]) / 3.0
                radiance += dr.select(smooth, beta * direct * transmittance, 0.0)
                scattered = glass_scatter * dr.inv_pi * dr.abs(dr.dot(si.n, ds.d)) * \
                    (emitted[0] + emitted[1] + emitted[2]) / 3.0
                radiance += dr.select(on_glass, beta * scattered * transmittance, 0.0)
                ir_albedo = dr.gather(mi.Float, ir_albedo_table, shape_index, active)
                radiance += dr.select(smooth & (ir_albedo > 0), beta * ir_albedo * transmittance * dr.inv_pi *
                                      dr.abs(dr.dot(si.n, ds.d)) * (emitted[0] + emitted[1] + emitted[2]) / 3.0, 0.0)
                albedo = bsdf.eval_diffuse_reflectance(si, active)
                radiance += dr.select(active, beta * ambient * ((albedo[0] + albedo[1] + albedo[2]) / 3.0 + ir_albedo),
                                      0.0)
                sample, weight = bsdf.sample(ctx, si, sampler.next_1d(), sampler.next_2d(), active)
                beta *= (weight[0] + weight[1] + weight[2]) / 3.0
                ray = si.spawn_ray(si.to_world(sample.wo))
                depth += 1
                active &= ~mi.has_flag(sample.sampled_type, mi.BSDFFlags.Diffuse) & (beta > 0) & \
                    (depth < IR_MAX_DEPTH)
            return mi.Spectrum(radiance), mi.Bool(True), []

        def aov_names(self):
            return []

        def to_string(self):
            return "ActiveStereoIR[]"

    _CLASS = ActiveStereoIR
    return ActiveStereoIR
