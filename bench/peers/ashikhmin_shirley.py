"""The Ashikhmin–Shirley BRDF as a Mitsuba 3 BSDF plugin, written from the paper's equations
(../shared/MODEL.md restates them) and not from lobe's code, so that Mitsuba can render lobe's
scenes with the same material: an independent path tracer (its own cameras, intersection,
light sampling, MIS and sampler) over the same BRDF. same_brdf.py compares the images.

Eq. numbers are the paper's. Two-sided, as lobe's surfaces are: a back-side query is mirrored
to the front. The tangent u follows lobe's rules for meshes and quads without texture
coordinates: "around" an axis (u = axis × n, the default for meshes) or "along" a direction
(its projection onto the tangent plane, the default for quads). Float32 throughout, so meant
for moderate exponents (up to ~1e4); lobe's own module handles the numerical extremes."""

import math

import drjit as dr
import mitsuba as mi


def triple(text):
    v = [float(x) for x in str(text).split()]
    return v * 3 if len(v) == 1 else v


class AshikhminShirley(mi.BSDF):
    def __init__(self, props):
        mi.BSDF.__init__(self, props)
        rd = triple(props["rd"])
        self.rs = mi.Color3f(*triple(props["rs"]))
        self.rd = mi.Color3f(*rd)
        self.nu = float(props["nu"])
        self.nv = float(props["nv"])
        self.metal = all(x == 0 for x in rd)
        rule, *axis = str(props["tangent"]).split()
        if rule not in ("around", "along") or len(axis) != 3:
            raise ValueError(f"tangent = {props['tangent']!r}: expected 'around X Y Z' or 'along X Y Z'")
        self.around = rule == "around"
        self.axis = mi.Vector3f(*[float(x) for x in axis])
        # The lobe with this probability, cosine sampling otherwise (a one-sample mixture);
        # a metal needs no cosine samples.
        self.w_lobe = 1.0 if self.metal else 0.5
        flags = mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.FrontSide | mi.BSDFFlags.BackSide | mi.BSDFFlags.Anisotropic
        if not self.metal:
            flags |= mi.BSDFFlags.DiffuseReflection
        self.m_components = [flags]
        self.m_flags = flags

    # --- the frame -------------------------------------------------------------------------

    def tangent(self, si):
        """u in the shading frame's coordinates (its z is 0): v = n × u = (-u.y, u.x, 0).

        Where the rule gives no tangent (the axis along n, as on a box's top under "around
        y"), lobe's own choice: the frame of Duff et al. 2017 ("Building an Orthonormal Basis,
        Revisited") about the shading normal turned toward the viewer, in world space. The
        shading frame's own first axis had stood in for it; on a triangle mesh without texture
        coordinates that follows the triangle's edges, so the two renderers' glossy closed
        Cornell boxes differed by 0.4 % in image mean (docs/performance.md)."""
        a = si.to_local(self.axis)
        t = mi.Vector2f(a.y, -a.x) if self.around else mi.Vector2f(a.x, a.y)
        length = dr.norm(t)
        ok = length > 1e-12
        n = si.to_world(mi.Vector3f(0.0, 0.0, dr.select(si.wi.z < 0, -1.0, 1.0)))
        sign = dr.copysign(1.0, n.z)
        k = -1.0 / (sign + n.z)
        u = si.to_local(mi.Vector3f(1.0 + sign * n.x * n.x * k, sign * n.x * n.y * k, -sign * n.x))
        duff = dr.normalize(mi.Vector2f(u.x, u.y))
        return dr.select(ok, t / dr.select(ok, length, 1.0), duff)

    @staticmethod
    def front(si, wo):
        """wi and wo mirrored to the front side when the query comes from the back."""
        back = si.wi.z < 0
        wi = mi.Vector3f(si.wi.x, si.wi.y, dr.abs(si.wi.z))
        return wi, mi.Vector3f(wo.x, wo.y, dr.select(back, -wo.z, wo.z)), back

    # --- the BRDF ----------------------------------------------------------------------------

    def half(self, wi, wo, u):
        """k·h and (n·h)^(nu cos²φ + nv sin²φ), which value and density share (eqs. 2, 4, 6)."""
        h = dr.normalize(wi + wo)
        hu = h.x * u.x + h.y * u.y
        hv = -h.x * u.y + h.y * u.x
        s2 = hu * hu + hv * hv
        e = dr.select(s2 > 0, (self.nu * hu * hu + self.nv * hv * hv) / dr.select(s2 > 0, s2, 1.0), 0.0)
        return dr.dot(wi, h), dr.power(dr.maximum(h.z, 0.0), e)

    def rho(self, wi, wo, kh, power):
        schlick = self.rs + (1.0 - self.rs) * dr.power(1.0 - kh, 5.0)  # eq. 3
        spec = math.sqrt((self.nu + 1) * (self.nv + 1)) / (8 * math.pi) * power \
            / (kh * dr.maximum(wi.z, wo.z)) * schlick  # eq. 2
        if self.metal:
            return spec
        fade = lambda c: 1.0 - dr.power(1.0 - 0.5 * c, 5.0)
        diffuse = 28.0 / (23.0 * math.pi) * self.rd * (1.0 - self.rs) * fade(wi.z) * fade(wo.z)  # eq. 5
        return spec + diffuse

    def density(self, wo, kh, power):
        """The mixture's density: the lobe's p_h(h) / (4 k·h) (eqs. 6 and 8) and cosine's."""
        lobe = math.sqrt((self.nu + 1) * (self.nv + 1)) / (2 * math.pi) * power / (4 * kh)
        return self.w_lobe * lobe + (1 - self.w_lobe) * (dr.maximum(wo.z, 0.0) / math.pi)

    def sample_half(self, xi, u):
        """Eqs. 9 and 10 over the four quadrants, in the shading frame's coordinates."""
        q = dr.floor(4 * xi.x)
        t = 4 * xi.x - q
        mirrored = (q == 1) | (q == 3)
        t = dr.select(mirrored, 1 - t, t)
        phi1 = dr.atan2(math.sqrt(self.nu + 1) * dr.sin(0.5 * math.pi * t), math.sqrt(self.nv + 1) * dr.cos(0.5 * math.pi * t))
        phi = dr.select(q == 0, phi1, dr.select(q == 1, math.pi - phi1, dr.select(q == 2, math.pi + phi1, 2 * math.pi - phi1)))
        c, s = dr.cos(phi), dr.sin(phi)
        cos_theta = dr.power(1 - xi.y, 1 / (self.nu * c * c + self.nv * s * s + 1))
        sin_theta = dr.safe_sqrt(1 - cos_theta * cos_theta)
        a, b = sin_theta * c, sin_theta * s
        return mi.Vector3f(a * u.x - b * u.y, a * u.y + b * u.x, cos_theta)

    # --- Mitsuba's interface -----------------------------------------------------------------

    def eval_pdf(self, ctx, si, wo, active=True):
        wi, wo_f, _ = self.front(si, wo)
        kh, power = self.half(wi, wo_f, self.tangent(si))
        ok = active & (wi.z > 0) & (wo_f.z > 0)
        return dr.select(ok, self.rho(wi, wo_f, kh, power) * wo_f.z, 0.0), dr.select(ok, self.density(wo_f, kh, power), 0.0)

    def eval(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[0]

    def pdf(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[1]

    def sample(self, ctx, si, sample1, sample2, active=True):
        wi, _, back = self.front(si, mi.Vector3f(0, 0, 1))
        u = self.tangent(si)
        h = self.sample_half(sample2, u)
        lobe_wo = 2 * dr.dot(wi, h) * h - wi  # eq. 7
        cosine_wo = mi.warp.square_to_cosine_hemisphere(sample2)
        wo_f = dr.select(sample1 < self.w_lobe, lobe_wo, cosine_wo)
        ok = active & (wi.z > 0) & (wo_f.z > 0)
        kh, power = self.half(wi, wo_f, u)
        pdf = self.density(wo_f, kh, power)
        bs = mi.BSDFSample3f()
        bs.wo = mi.Vector3f(wo_f.x, wo_f.y, dr.select(back, -wo_f.z, wo_f.z))
        bs.pdf = dr.select(ok, pdf, 0.0)
        bs.eta = 1.0
        bs.sampled_type = mi.UInt32(+mi.BSDFFlags.GlossyReflection)
        bs.sampled_component = mi.UInt32(0)
        weight = dr.select(ok & (pdf > 0), self.rho(wi, wo_f, kh, power) * wo_f.z / dr.select(pdf > 0, pdf, 1.0), 0.0)
        return bs, weight

    def traverse(self, callback):
        pass

    def parameters_changed(self, keys):
        pass

    def to_string(self):
        return f"AshikhminShirley[rs={self.rs}, rd={self.rd}, nu={self.nu}, nv={self.nv}]"


def register():
    mi.register_bsdf("ashikhmin_shirley", lambda props: AshikhminShirley(props))
