//! Primitives and their ray intersections: watertight triangles and the analytic sphere,
//! open cylinder and parallelogram ("quad"). A scene models a sphere as a sphere.

use glam::{Vec2, Vec3, Vec3A, Vec4};
use obvhs::aabb::Aabb;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    Triangle([Vec3; 3]),
    Sphere {
        center: Vec3,
        radius: f32,
    },
    /// An open tube from `base` along the unit `axis` for `height`.
    Cylinder {
        base: Vec3,
        axis: Vec3,
        height: f32,
        radius: f32,
    },
    /// The parallelogram corner + s·edge1 + t·edge2, s, t in [0, 1].
    Quad {
        corner: Vec3,
        edge1: Vec3,
        edge2: Vec3,
    },
}

/// Where on a primitive a ray landed, before any shading data is looked up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub p: Vec3,
    /// Unit geometric normal: outward for analytic shapes, (v1 - v0) × (v2 - v0) for triangles.
    pub ng: Vec3,
    /// Barycentrics (b1, b2) for a triangle; (s, t) for a quad; (φ/2π, height) otherwise.
    pub uv: Vec2,
    /// How far a ray leaving `p` must start off the surface to clear its rounding error:
    /// proportional to the magnitude of the values `p` was computed from.
    pub offset: f32,
}

/// Relative size of the self-intersection offset: ~250 ulps of the coordinates involved,
/// against rounding errors of a few ulps in the reconstructed hit points.
pub(crate) const OFFSET_SCALE: f32 = 1.5e-5;

impl obvhs::Boundable for Primitive {
    fn aabb(&self) -> Aabb {
        let (lo, hi) = self.bounds();
        Aabb::new(lo.into(), hi.into())
    }
}

/// The box around all of `primitives`; inverted (lower > upper) when there are none.
pub fn bounds_of(primitives: impl IntoIterator<Item = Primitive>) -> (Vec3, Vec3) {
    primitives.into_iter().map(|p| p.bounds()).fold((Vec3::MAX, Vec3::MIN), |(lo, hi), (l, h)| (lo.min(l), hi.max(h)))
}

impl Primitive {
    pub fn bounds(&self) -> (Vec3, Vec3) {
        match *self {
            Primitive::Triangle([a, b, c]) => (a.min(b).min(c), a.max(b).max(c)),
            Primitive::Sphere { center, radius } => (center - radius, center + radius),
            Primitive::Cylinder { base, axis, height, radius } => {
                // The two end circles' bounds: radius · sqrt(1 - axis_i²) per axis.
                let top = base + axis * height;
                let extent = radius * (Vec3::ONE - axis * axis).max(Vec3::ZERO).map(f32::sqrt);
                (base.min(top) - extent, base.max(top) + extent)
            }
            Primitive::Quad { corner, edge1, edge2 } => {
                let (b, c, d) = (corner + edge1, corner + edge2, corner + edge1 + edge2);
                (corner.min(b).min(c).min(d), corner.max(b).max(c).max(d))
            }
        }
    }

    pub fn area(&self) -> f32 {
        match *self {
            Primitive::Triangle([a, b, c]) => 0.5 * (b - a).cross(c - a).length(),
            Primitive::Sphere { radius, .. } => 4.0 * std::f32::consts::PI * radius * radius,
            Primitive::Cylinder { height, radius, .. } => std::f32::consts::TAU * radius * height,
            Primitive::Quad { edge1, edge2, .. } => edge1.cross(edge2).length(),
        }
    }

    /// The ray parameter of the first intersection in (tmin, tmax), or infinity.
    #[inline]
    pub fn intersect(&self, ray: &Ray, tmin: f32, tmax: f32) -> f32 {
        let (o, d) = (Vec3::from(ray.o), Vec3::from(ray.d));
        let t = match *self {
            Primitive::Triangle(v) => intersect_triangle(v, ray, &Shear::new(ray)).map_or(f32::INFINITY, |(t, _)| t),
            Primitive::Sphere { center, radius } => intersect_sphere(center, radius, o, d, tmin, tmax),
            Primitive::Cylinder { base, axis, height, radius } => {
                intersect_cylinder(base, axis, height, radius, o, d, tmin, tmax)
            }
            Primitive::Quad { corner, edge1, edge2 } => intersect_quad(corner, edge1, edge2, o, d, tmin, tmax),
        };
        if t > tmin && t < tmax { t } else { f32::INFINITY }
    }

    /// The hit point for a ray known to hit at `t`, recomputed from the surface itself
    /// (barycentrics, or a projection onto the sphere or tube) rather than o + t·d, so its
    /// error scales with the point's magnitude, not with the ray's length.
    pub fn hit(&self, o: Vec3, d: Vec3, t: f32) -> Hit {
        match *self {
            Primitive::Triangle(v) => {
                let ray = Ray::new(o, d);
                triangle_hit(v, intersect_triangle(v, &ray, &Shear::new(&ray)).map_or(Vec2::ZERO, |(_, b)| b))
            }
            Primitive::Sphere { center, radius } => {
                let n = (o + t * d - center).normalize();
                let phi = n.z.atan2(n.x).rem_euclid(std::f32::consts::TAU);
                let magnitude = center.abs().max_element() + radius;
                Hit {
                    p: center + radius * n,
                    ng: n,
                    uv: Vec2::new(phi / std::f32::consts::TAU, n.y),
                    offset: OFFSET_SCALE * magnitude,
                }
            }
            Primitive::Cylinder { base, axis, height, radius } => {
                let q = o + t * d - base;
                let h = q.dot(axis);
                let n = (q - h * axis).normalize();
                let magnitude = base.abs().max_element() + height + radius;
                Hit { p: base + h * axis + radius * n, ng: n, uv: Vec2::new(0.0, h), offset: OFFSET_SCALE * magnitude }
            }
            Primitive::Quad { corner, edge1, edge2 } => {
                quad_hit([corner, edge1, edge2], quad_coordinates(edge1, edge2, edge1.cross(edge2), o + t * d - corner))
            }
        }
    }
}

/// The point of triangle `v` at barycentrics `b` = (b1, b2).
#[inline]
pub fn triangle_point(v: [Vec3; 3], b: Vec2) -> Vec3 {
    v[0] * (1.0 - b.x - b.y) + v[1] * b.x + v[2] * b.y
}

/// The hit on triangle `v` at barycentrics `b` = (b1, b2).
#[inline]
pub fn triangle_hit(v: [Vec3; 3], b: Vec2) -> Hit {
    let magnitude = v[0].abs().max(v[1].abs()).max(v[2].abs()).max_element();
    Hit {
        p: triangle_point(v, b),
        ng: (v[1] - v[0]).cross(v[2] - v[0]).normalize(),
        uv: b,
        offset: OFFSET_SCALE * magnitude,
    }
}

/// The point of the quad (corner, edge1, edge2) at (s, t).
#[inline]
pub fn quad_point([corner, edge1, edge2]: [Vec3; 3], st: Vec2) -> Vec3 {
    corner + st.x * edge1 + st.y * edge2
}

/// The hit on the quad (corner, edge1, edge2) at (s, t).
#[inline]
pub fn quad_hit(q: [Vec3; 3], st: Vec2) -> Hit {
    let (ng, offset) = quad_normal_and_offset(q);
    Hit { p: quad_point(q, st), ng, uv: st, offset }
}

/// A quad's unit normal and its hits' offset, the same at every point of it.
fn quad_normal_and_offset([corner, edge1, edge2]: [Vec3; 3]) -> (Vec3, f32) {
    let magnitude = corner.abs().max_element() + edge1.abs().max_element() + edge2.abs().max_element();
    (edge1.cross(edge2).normalize(), OFFSET_SCALE * magnitude)
}

/// A ray, as the intersection tests take it.
///
/// Its vectors are 16-byte `Vec3A`s: with 12-byte `Vec3`s the ray was copied in 8- and 4-byte
/// pieces and read back as 16-byte vectors, a load the store buffer cannot forward, and those
/// stalls were the hottest instructions of `Accel::intersect` (docs/performance.md).
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub o: Vec3A,
    pub d: Vec3A,
}

impl Ray {
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Ray { o: o.into(), d: d.into() }
    }
}

/// What the watertight triangle test needs of a ray, made once a ray rather than once a
/// triangle, and only for a ray that reaches a triangle: the axis permutation that makes the
/// largest direction component z (x and y swapped when it is negative, which keeps the
/// winding) and the shear that maps the direction to +z (Woop, Benthin, Wald, JCGT 2013, §3).
#[derive(Clone, Copy, Debug)]
pub struct Shear {
    /// (sx, sy, sz) of the paper, in the permuted axes.
    s: Vec3A,
    /// The permutation (kx, ky, kz): `intersect_triangle` dispatches on it to a copy with
    /// constant indices, `Triangle4` indexes its lanes with it at run time.
    axes: [u8; 3],
}

impl Shear {
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        // (kx, ky, kz) from a table by kz and the sign of d[kz] (kx and ky swapped when it is
        // negative, to keep the winding): no modulo, swap or branch on the sign, and the
        // direction's components read from an array (1.6 % of a bunny render's instructions).
        const AXES: [[u8; 3]; 6] = [[1, 2, 0], [2, 1, 0], [2, 0, 1], [0, 2, 1], [0, 1, 2], [1, 0, 2]];
        let d = Vec3::from(ray.d);
        let kz = d.abs().max_position();
        let v = d.to_array();
        let axes = AXES[2 * kz + usize::from(v[kz] < 0.0)];
        let [kx, ky, kz] = axes.map(usize::from);
        // One vector division for the three, each lane rounded as a scalar one.
        let s = Vec3A::new(v[kx], v[ky], 1.0) / Vec3A::splat(v[kz]);
        Shear { s, axes }
    }
}

/// Watertight ray–triangle intersection (Woop, Benthin, Wald, JCGT 2013): rays through a
/// shared edge or vertex hit at least one of the triangles sharing it. Returns t and the
/// barycentrics (b1, b2) of v1 and v2. Edge functions that land exactly on 0 are redone in
/// f64, as the paper prescribes.
#[inline]
pub fn intersect_triangle(v: [Vec3; 3], ray: &Ray, shear: &Shear) -> Option<(f32, Vec2)> {
    // One monomorphised copy per permutation, so every axis index below is a constant.
    match shear.axes {
        [1, 2, 0] => woop::<1, 2, 0>(v, ray, shear),
        [2, 1, 0] => woop::<2, 1, 0>(v, ray, shear),
        [2, 0, 1] => woop::<2, 0, 1>(v, ray, shear),
        [0, 2, 1] => woop::<0, 2, 1>(v, ray, shear),
        [0, 1, 2] => woop::<0, 1, 2>(v, ray, shear),
        _ => woop::<1, 0, 2>(v, ray, shear),
    }
}

#[inline(always)]
fn woop<const KX: usize, const KY: usize, const KZ: usize>(
    v: [Vec3; 3],
    ray: &Ray,
    shear: &Shear,
) -> Option<(f32, Vec2)> {
    let (sx, sy, sz) = (shear.s.x, shear.s.y, shear.s.z);
    let o = Vec3::from(ray.o);
    let rel = |p: Vec3| {
        let q = p - o;
        Vec3::new(q[KX] - sx * q[KZ], q[KY] - sy * q[KZ], sz * q[KZ])
    };
    let (a, b, c) = (rel(v[0]), rel(v[1]), rel(v[2]));
    let (mut e0, mut e1, mut e2) = (b.x * c.y - b.y * c.x, c.x * a.y - c.y * a.x, a.x * b.y - a.y * b.x);
    if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
        let cross = |p: Vec3, q: Vec3| (p.x as f64 * q.y as f64 - p.y as f64 * q.x as f64) as f32;
        (e0, e1, e2) = (cross(b, c), cross(c, a), cross(a, b));
    }
    if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
        return None;
    }
    let det = e0 + e1 + e2;
    if det == 0.0 {
        return None;
    }
    let t_scaled = e0 * a.z + e1 * b.z + e2 * c.z;
    let t = t_scaled / det;
    (t > 0.0 && t.is_finite()).then(|| (t, Vec2::new(e1 / det, e2 / det)))
}

/// Up to four triangles in SIMD lanes, as the indices of their vertices in the mesh's shared
/// positions ([vertex][lane]), tested against one ray at once by the same watertight test,
/// step for step, as `intersect_triangle`: the lanes give bit-identical t. Unused lanes
/// repeat the last triangle. Indices rather than vertex copies: 48 bytes a packet instead of
/// 144, and the shading data's look-up for free; gathering the vertices costs ~5–10 % of the
/// ray rate on the bench scenes (docs/performance.md).
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub struct Triangle4 {
    index: [[u32; 4]; 3],
}

impl Triangle4 {
    /// Packs 1 to 4 triangles, given by vertex indices.
    pub fn new(triangles: &[[u32; 3]]) -> Self {
        let lane = |i: usize| triangles[i.min(triangles.len() - 1)];
        Self { index: std::array::from_fn(|k| std::array::from_fn(|i| lane(i)[k])) }
    }

    /// Lane `lane`'s vertex indices.
    pub fn vertex_index(&self, lane: usize) -> [u32; 3] {
        self.index.map(|k| k[lane])
    }

    pub fn triangle(&self, positions: &[Vec3], lane: usize) -> [Vec3; 3] {
        self.vertex_index(lane).map(|i| positions[i as usize])
    }

    /// Vertex `k` of the four lanes, axis by axis. (Written lane by lane: gathering with
    /// `array::map` compiled to code that cost the bunny 20 % of its ray rate.)
    #[inline(always)]
    fn gather(&self, positions: &[Vec3], k: usize) -> [Vec4; 3] {
        let p: [Vec3; 4] = std::array::from_fn(|lane| positions[self.index[k][lane] as usize]);
        [
            Vec4::new(p[0].x, p[1].x, p[2].x, p[3].x),
            Vec4::new(p[0].y, p[1].y, p[2].y, p[3].y),
            Vec4::new(p[0].z, p[1].z, p[2].z, p[3].z),
        ]
    }

    /// The nearest triangle hit in (0, tmax): its lane, t and barycentrics (b1, b2); the
    /// first of equals, so a repeated triangle never shadows its original.
    #[inline]
    pub fn intersect(&self, positions: &[Vec3], ray: &Ray, shear: &Shear, tmax: f32) -> Option<(usize, f32, Vec2)> {
        let [kx, ky, kz] = shear.axes.map(usize::from);
        let (o, s) = (ray.o.to_array(), shear.s);
        let rel = |p: &[Vec4; 3]| {
            let qz = p[kz] - Vec4::splat(o[kz]);
            (
                p[kx] - Vec4::splat(o[kx]) - Vec4::splat(s.x) * qz,
                p[ky] - Vec4::splat(o[ky]) - Vec4::splat(s.y) * qz,
                Vec4::splat(s.z) * qz,
            )
        };
        let (a, b, c) =
            (rel(&self.gather(positions, 0)), rel(&self.gather(positions, 1)), rel(&self.gather(positions, 2)));
        let e0 = b.0 * c.1 - b.1 * c.0;
        let e1 = c.0 * a.1 - c.1 * a.0;
        let e2 = a.0 * b.1 - a.1 * b.0;
        let zero = Vec4::ZERO;
        if (e0.cmpeq(zero) | e1.cmpeq(zero) | e2.cmpeq(zero)).any() {
            // An edge through the ray exactly: the scalar test redoes it in f64.
            return (0..4)
                .filter_map(|i| intersect_triangle(self.triangle(positions, i), ray, shear).map(|(t, b)| (i, t, b)))
                .filter(|&(_, t, _)| t < tmax)
                .min_by(|x, y| x.1.total_cmp(&y.1));
        }
        let negative = e0.cmplt(zero) | e1.cmplt(zero) | e2.cmplt(zero);
        let positive = e0.cmpgt(zero) | e1.cmpgt(zero) | e2.cmpgt(zero);
        let det = e0 + e1 + e2;
        let t = (e0 * a.2 + e1 * b.2 + e2 * c.2) / det;
        // t > 0 and t < tmax also reject det = 0 (t = ±inf or NaN) and non-finite t.
        let hit = !(negative & positive) & t.cmpgt(zero) & t.cmplt(Vec4::splat(tmax.min(f32::MAX)));
        let i = nearest_lane(hit.bitmask(), t)?;
        Some((i, t[i], Vec2::new(e1[i] / det[i], e2[i] / det[i])))
    }
}

/// Up to four parallelograms in SIMD lanes, tested as `intersect_quad` tests one, operation
/// for operation (so bit-identical), with the normal and its scaled inverse stored rather than
/// recomputed per ray. Unused lanes repeat the last quad.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub struct Quad4 {
    corner: [Vec4; 3],
    e1: [Vec4; 3],
    e2: [Vec4; 3],
    /// e1 × e2, and the axes `quad_axes` makes of it: a point's (s, t) is its offset from the
    /// corner dotted with them.
    n: [Vec4; 3],
    s_axis: [Vec4; 3],
    t_axis: [Vec4; 3],
    /// A hit's unit normal and offset (`quad_hit`'s), which every point of a quad shares.
    ng: [Vec4; 3],
    offset: Vec4,
}

type V4 = [Vec4; 3];

#[inline(always)]
fn dot4(a: &V4, b: &V4) -> Vec4 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Quad4 {
    /// Packs 1 to 4 quads, given as (corner, edge1, edge2).
    pub fn new(quads: &[[Vec3; 3]]) -> Self {
        let lane = |i: usize| quads[i.min(quads.len() - 1)];
        let pack = |f: &dyn Fn([Vec3; 3]) -> Vec3| -> V4 {
            std::array::from_fn(|axis| Vec4::from_array(std::array::from_fn(|i| f(lane(i))[axis])))
        };
        Self {
            corner: pack(&|q| q[0]),
            e1: pack(&|q| q[1]),
            e2: pack(&|q| q[2]),
            n: pack(&|q| q[1].cross(q[2])),
            s_axis: pack(&|q| quad_axes(q[1], q[2], q[1].cross(q[2]))[0]),
            t_axis: pack(&|q| quad_axes(q[1], q[2], q[1].cross(q[2]))[1]),
            ng: pack(&|q| quad_normal_and_offset(q).0),
            offset: Vec4::from_array(std::array::from_fn(|i| quad_normal_and_offset(lane(i)).1)),
        }
    }

    /// Lane `lane`'s hit at (s, t), as `quad_hit` makes it, its normal and offset stored.
    #[inline]
    pub fn hit(&self, lane: usize, st: Vec2) -> Hit {
        let ng = Vec3::new(self.ng[0][lane], self.ng[1][lane], self.ng[2][lane]);
        Hit { p: quad_point(self.quad(lane), st), ng, uv: st, offset: self.offset[lane] }
    }

    /// Lane `lane` as (corner, edge1, edge2).
    pub fn quad(&self, lane: usize) -> [Vec3; 3] {
        [&self.corner, &self.e1, &self.e2].map(|v| Vec3::new(v[0][lane], v[1][lane], v[2][lane]))
    }

    /// The nearest quad hit in (0, tmax): its lane, t and (s, t); the first of equals.
    #[inline]
    pub fn intersect(&self, ray: &Ray, tmax: f32) -> Option<(usize, f32, Vec2)> {
        let o: V4 = ray.o.to_array().map(Vec4::splat);
        let d: V4 = ray.d.to_array().map(Vec4::splat);
        let denom = dot4(&self.n, &d);
        let to_corner: V4 = std::array::from_fn(|i| self.corner[i] - o[i]);
        let t = dot4(&self.n, &to_corner) / denom;
        // denom = 0 gives t = ±∞ or NaN, rejected here as `intersect_quad` rejects it first.
        let ahead = t.cmpgt(Vec4::ZERO) & t.cmplt(Vec4::splat(tmax));
        let mask = ahead.bitmask();
        if mask == 0 {
            return None;
        }
        let q: V4 = std::array::from_fn(|i| o[i] + t * d[i] - self.corner[i]);
        let (s, u) = (dot4(&q, &self.s_axis), dot4(&q, &self.t_axis));
        let inside = |x: Vec4| x.cmpge(Vec4::ZERO) & x.cmple(Vec4::ONE);
        let i = nearest_lane(mask & (inside(s) & inside(u)).bitmask(), t)?;
        Some((i, t[i], Vec2::new(s[i], u[i])))
    }
}

/// The lane in `mask` with the smallest t; the first of equals.
#[inline(always)]
fn nearest_lane(mut mask: u32, t: Vec4) -> Option<usize> {
    let mut best: Option<usize> = None;
    while mask != 0 {
        let i = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        if best.is_none_or(|b| t[i] < t[b]) {
            best = Some(i);
        }
    }
    best
}

/// The roots t_near <= t_far of |q + t·d|² = r², or None. The discriminant is written as
/// r² - |q - (q·d/d·d) d|² (Hearn & Baker, as in Ray Tracing Gems ch. 7), which keeps its
/// precision for small, distant spheres and tubes where b² - ac cancels, and the roots are
/// taken as c/root and root/a to avoid the other cancellation.
fn quadratic_roots(q: Vec3, d: Vec3, radius: f32) -> Option<(f32, f32)> {
    let a = d.length_squared();
    let b = -q.dot(d);
    let perp = q + (b / a) * d;
    let disc = a * (radius * radius - perp.length_squared());
    if disc < 0.0 {
        return None;
    }
    let c = q.length_squared() - radius * radius;
    let root = b + b.signum() * disc.sqrt();
    let (t0, t1) = (c / root, root / a);
    Some(if t0 < t1 { (t0, t1) } else { (t1, t0) })
}

fn intersect_sphere(center: Vec3, radius: f32, o: Vec3, d: Vec3, tmin: f32, tmax: f32) -> f32 {
    let Some((near, far)) = quadratic_roots(o - center, d, radius) else { return f32::INFINITY };
    if near > tmin && near < tmax {
        near
    } else if far > tmin && far < tmax {
        far
    } else {
        f32::INFINITY
    }
}

#[allow(clippy::too_many_arguments)]
fn intersect_cylinder(base: Vec3, axis: Vec3, height: f32, radius: f32, o: Vec3, d: Vec3, tmin: f32, tmax: f32) -> f32 {
    // Work perpendicular to the axis: |q⊥ + t d⊥|² = r².
    let q = o - base;
    let (qa, da) = (q.dot(axis), d.dot(axis));
    let dp = d - da * axis;
    if dp.length_squared() == 0.0 {
        return f32::INFINITY; // parallel to the axis: never crosses the tube
    }
    let Some((near, far)) = quadratic_roots(q - qa * axis, dp, radius) else { return f32::INFINITY };
    for t in [near, far] {
        let h = qa + t * da;
        if t > tmin && t < tmax && (0.0..=height).contains(&h) {
            return t;
        }
    }
    f32::INFINITY
}

/// n / |n|², the normal that turns a quad's edge cross products into its (s, t). Scaled
/// first: |n|² itself overflows f32 once the edges pass ~1e10, which made this 0 and every
/// point of the quad's plane read as inside it.
fn reciprocal_normal(n: Vec3) -> Vec3 {
    let m = n.abs().max_element();
    let unit = n / m;
    unit / (unit.length_squared() * m)
}

/// The axes a and b of a quad's (s, t): a point corner + q of its plane is q = s·e1 + t·e2,
/// and s = w·(q × e2) = q·(e2 × w), t = w·(e1 × q) = q·(w × e1) for w = n / |n|², so that a
/// packet stores e2 × w and w × e1 and a ray's test takes two dot products for (s, t) where
/// it took two cross products as well.
fn quad_axes(e1: Vec3, e2: Vec3, n: Vec3) -> [Vec3; 2] {
    let w = reciprocal_normal(n);
    [e2.cross(w), w.cross(e1)]
}

/// (s, t) of the point corner + q in the quad's plane: q = s·e1 + t·e2.
fn quad_coordinates(e1: Vec3, e2: Vec3, n: Vec3, q: Vec3) -> Vec2 {
    let [a, b] = quad_axes(e1, e2, n);
    Vec2::new(q.dot(a), q.dot(b))
}

fn intersect_quad(corner: Vec3, e1: Vec3, e2: Vec3, o: Vec3, d: Vec3, tmin: f32, tmax: f32) -> f32 {
    let n = e1.cross(e2);
    let denom = n.dot(d);
    if denom == 0.0 {
        return f32::INFINITY;
    }
    let t = n.dot(corner - o) / denom;
    // Most quads a ray is tested against lie behind it or beyond its nearest hit so far.
    if !(t > tmin && t < tmax) {
        return f32::INFINITY;
    }
    let st = quad_coordinates(e1, e2, n, o + t * d - corner);
    if (0.0..=1.0).contains(&st.x) && (0.0..=1.0).contains(&st.y) { t } else { f32::INFINITY }
}

impl Hit {
    /// Where a ray leaving this point toward `w` starts: pushed off along the geometric
    /// normal, to the side `w` leaves by, by `offset`.
    #[inline]
    pub fn spawn_origin(&self, w: Vec3) -> Vec3 {
        let n = if self.ng.dot(w) < 0.0 { -self.ng } else { self.ng };
        self.p + self.offset * n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_analytic_shape_is_hit_where_expected() {
        let o = Vec3::new(0.0, 0.0, 5.0);
        let d = -Vec3::Z;
        let sphere = Primitive::Sphere { center: Vec3::ZERO, radius: 1.0 };
        assert!((sphere.intersect(&Ray::new(o, d), 0.0, f32::MAX) - 4.0).abs() < 1e-6);
        // From inside, the far side.
        assert!((sphere.intersect(&Ray::new(Vec3::ZERO, d), 0.0, f32::MAX) - 1.0).abs() < 1e-6);
        let tube = Primitive::Cylinder { base: Vec3::new(0.0, -1.0, 0.0), axis: Vec3::Y, height: 2.0, radius: 0.5 };
        assert!((tube.intersect(&Ray::new(o, d), 0.0, f32::MAX) - 4.5).abs() < 1e-6);
        assert_eq!(
            tube.intersect(&Ray::new(Vec3::new(0.0, 1.5, 5.0), d), 0.0, f32::MAX),
            f32::INFINITY,
            "above the open tube"
        );
        assert_eq!(
            tube.intersect(&Ray::new(Vec3::new(0.0, 5.0, 0.0), -Vec3::Y), 0.0, f32::MAX),
            f32::INFINITY,
            "down its bore"
        );
        let quad = Primitive::Quad { corner: Vec3::new(-1.0, -1.0, 0.0), edge1: Vec3::X * 2.0, edge2: Vec3::Y * 2.0 };
        assert!((quad.intersect(&Ray::new(o, d), 0.0, f32::MAX) - 5.0).abs() < 1e-6);
        assert_eq!(quad.intersect(&Ray::new(Vec3::new(1.5, 0.0, 5.0), d), 0.0, f32::MAX), f32::INFINITY);
        let h = quad.hit(o, d, 5.0);
        assert_eq!(h.ng, Vec3::Z);
        assert!((h.uv - Vec2::splat(0.5)).length() < 1e-6);
    }

    /// Quads whose edges pass ~1e10, where |e1 × e2|² overflows f32: hit inside, missed
    /// outside, by the scalar test and the packet alike (both read 0 for the reciprocal
    /// normal before it was scaled, and took every point of the plane for inside). From
    /// ~1e13 the plane distance n·(corner − o) overflows too; scene files stop at
    /// `MAX_EXTENT` long before either.
    #[test]
    fn huge_quads_are_hit_only_inside() {
        for size in [1e10f32, 1e11] {
            let q = [Vec3::new(-size, -size, 0.0), Vec3::X * 2.0 * size, Vec3::Y * 2.0 * size];
            let quad = Primitive::Quad { corner: q[0], edge1: q[1], edge2: q[2] };
            let packet = Quad4::new(&[q]);
            let d = -Vec3::Z;
            let (inside, outside) =
                (Ray::new(Vec3::new(0.5 * size, 0.0, size), d), Ray::new(Vec3::new(1.5 * size, 0.0, size), d));
            assert_eq!(quad.intersect(&inside, 0.0, f32::MAX), size, "{size}");
            assert_eq!(quad.intersect(&outside, 0.0, f32::MAX), f32::INFINITY, "{size}");
            let (_, t, uv) = packet.intersect(&inside, f32::MAX).unwrap_or_else(|| panic!("{size}: the packet misses"));
            assert!(t == size && (uv - Vec2::new(0.75, 0.5)).abs().max_element() < 1e-6, "{size}: {t} {uv}");
            assert_eq!(packet.intersect(&outside, f32::MAX), None, "{size}");
        }
    }

    #[test]
    fn tmin_and_tmax_bound_every_shape() {
        let sphere = Primitive::Sphere { center: Vec3::ZERO, radius: 1.0 };
        let (o, d) = (Vec3::new(0.0, 0.0, 5.0), -Vec3::Z);
        assert_eq!(sphere.intersect(&Ray::new(o, d), 0.0, 3.9), f32::INFINITY);
        assert!((sphere.intersect(&Ray::new(o, d), 4.5, f32::MAX) - 6.0).abs() < 1e-5);
    }

    /// A small sphere far away: the naive discriminant b² - c cancels to noise (both ~1e6
    /// against r² = 1e-4); the form used here hits exactly the rays within the radius.
    #[test]
    fn small_distant_spheres_are_hit_exactly_within_their_radius() {
        let sphere = Primitive::Sphere { center: Vec3::new(1000.0, 0.0, 0.0), radius: 0.01 };
        for k in -20..=20 {
            let y = k as f32 * 0.001;
            let o = Vec3::new(0.0, y, 0.0);
            let hit = sphere.intersect(&Ray::new(o, Vec3::X), 0.0, f32::MAX).is_finite();
            if y.abs() < 0.0095 {
                assert!(hit, "y = {y} missed");
            } else if y.abs() > 0.0105 {
                assert!(!hit, "y = {y} hit");
            }
        }
    }

    /// Rays from inside a closed mesh (an octahedron), aimed exactly at its shared edges and
    /// vertices, never slip through. (From outside, a ray through a silhouette vertex may
    /// legitimately miss.)
    #[test]
    fn triangles_are_watertight_at_shared_edges_and_vertices() {
        let v = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
        let faces = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
        let tris: Vec<[Vec3; 3]> = faces.iter().map(|f| [v[f[0]], v[f[1]], v[f[2]]]).collect();
        let mut targets: Vec<Vec3> = v.to_vec();
        for f in &faces {
            for k in 0..3 {
                for s in [0.1, 0.25, 0.5, 1.0 / 3.0, 0.9] {
                    targets.push(v[f[k]].lerp(v[f[(k + 1) % 3]], s));
                }
            }
        }
        let mut rays = 0;
        for target in targets {
            for origin in
                [Vec3::ZERO, Vec3::new(0.1, -0.05, 0.2), Vec3::new(-0.3, 0.2, 0.1), Vec3::new(0.01, 0.02, -0.4)]
            {
                let d = (target - origin).normalize();
                let ray = Ray::new(origin, d);
                assert!(
                    tris.iter().any(|&t| intersect_triangle(t, &ray, &Shear::new(&ray)).is_some()),
                    "{origin} -> {target} slipped through"
                );
                rays += 1;
            }
        }
        assert!(rays > 400);
    }

    /// Rays leaving a surface do not hit it again, near the origin and far from it.
    #[test]
    fn spawned_rays_clear_their_own_surface() {
        for scale in [1e-3f32, 1.0, 1e4] {
            let sphere = Primitive::Sphere { center: Vec3::new(3.0, -2.0, 1.0) * scale, radius: scale };
            let quad = Primitive::Quad {
                corner: Vec3::new(-5.0, 0.3, -5.0) * scale,
                edge1: Vec3::X * 10.0 * scale,
                edge2: Vec3::Z * 10.0 * scale,
            };
            for shape in [sphere, quad] {
                let mut escapes = 0;
                for i in 0..1000 {
                    let a = i as f32 * 0.618;
                    let o = Vec3::new(a.cos(), 3.0, a.sin()) * 20.0 * scale;
                    let (lo, hi) = shape.bounds();
                    let target = lo + (hi - lo) * Vec3::new((a * 3.1).fract(), 0.5, (a * 7.3).fract());
                    let d = (target - o).normalize();
                    let t = shape.intersect(&Ray::new(o, d), 0.0, f32::MAX);
                    if !t.is_finite() {
                        continue;
                    }
                    let h = shape.hit(o, d, t);
                    // Leave by the mirror direction, back toward the side the ray came from.
                    let w = d - 2.0 * d.dot(h.ng) * h.ng;
                    assert_eq!(
                        shape.intersect(&Ray::new(h.spawn_origin(w), w), 0.0, f32::MAX),
                        f32::INFINITY,
                        "{shape:?} at {}",
                        h.p
                    );
                    escapes += 1;
                }
                assert!(escapes > 100, "{shape:?}: {escapes}");
            }
        }
    }
}
