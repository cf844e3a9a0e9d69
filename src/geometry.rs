//! Primitives and their ray intersections: watertight triangles and the analytic sphere,
//! open cylinder and parallelogram ("quad"). A scene models a sphere as a sphere.

use glam::{Vec2, Vec3, Vec3A};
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
    pub fn intersect(&self, ray: &TestRay, tmin: f32, tmax: f32) -> f32 {
        let (o, d) = (Vec3::from(ray.o), Vec3::from(ray.d));
        let t = match *self {
            Primitive::Triangle(v) => intersect_triangle(v, ray, &Shear::new(ray)).map_or(f32::INFINITY, |h| h.t),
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
                let ray = TestRay::new(o, d);
                triangle_hit(v, intersect_triangle(v, &ray, &Shear::new(&ray)).map_or(Vec2::ZERO, |h| h.b))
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
pub(crate) fn quad_normal_and_offset([corner, edge1, edge2]: [Vec3; 3]) -> (Vec3, f32) {
    let magnitude = corner.abs().max_element() + edge1.abs().max_element() + edge2.abs().max_element();
    (edge1.cross(edge2).normalize(), OFFSET_SCALE * magnitude)
}

/// A ray to trace: the points o + t·d for t in (0, tmax), d a unit vector. What lights make
/// for shadow rays and the bench's batches hold; `Accel` takes its parts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    pub tmax: f32,
}

/// A ray as the intersection tests take it, its extent given to each test apart.
///
/// Its vectors are 16-byte `Vec3A`s: with 12-byte `Vec3`s the ray was copied in 8- and 4-byte
/// pieces and read back as 16-byte vectors, a load the store buffer cannot forward, and those
/// stalls were the hottest instructions of `Accel::intersect` (docs/steps.md).
#[derive(Clone, Copy, Debug)]
pub struct TestRay {
    pub o: Vec3A,
    pub d: Vec3A,
}

impl TestRay {
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        TestRay { o: o.into(), d: d.into() }
    }
}

/// What the watertight triangle test needs of a ray, made once a ray rather than once a
/// triangle, and only for a ray that reaches a triangle: the axis permutation that makes the
/// largest direction component z (x and y swapped when it is negative, which keeps the
/// winding) and the shear that maps the direction to +z (Woop, Benthin, Wald, JCGT 2013, §3).
#[derive(Clone, Copy, Debug)]
pub struct Shear {
    /// (sx, sy, sz) of the paper, in the permuted axes.
    pub(crate) s: Vec3A,
    /// The permutation (kx, ky, kz), as its row of `Shear::AXES`: `intersect_triangle`
    /// dispatches on it to a copy with constant indices, and `Triangle4` reads the axes from
    /// the row as it gathers. A row number, not the triple, so that the dispatch is one jump
    /// through a table where matching the triple compared its bytes arm by arm (~8
    /// instructions a triangle packet).
    pub(crate) case: u8,
}

impl Shear {
    /// The permutations (kx, ky, kz), by kz and the sign of d[kz] (kx and ky swapped when it
    /// is negative, to keep the winding); `case` numbers them in this order.
    pub(crate) const AXES: [[u8; 3]; 6] = [[1, 2, 0], [2, 1, 0], [2, 0, 1], [0, 2, 1], [0, 1, 2], [1, 0, 2]];

    #[inline]
    pub fn new(ray: &TestRay) -> Self {
        // The permutation from the table: no modulo, swap or branch on the sign, and the
        // direction's components read from an array (1.6 % of a bunny render's instructions).
        let d = Vec3::from(ray.d);
        let kz = d.abs().max_position();
        let v = d.to_array();
        let case = 2 * kz + usize::from(v[kz] < 0.0);
        let [kx, ky, kz] = Self::AXES[case].map(usize::from);
        // One vector division for the three, each lane rounded as a scalar one.
        let s = Vec3A::new(v[kx], v[ky], 1.0) / Vec3A::splat(v[kz]);
        Shear { s, case: case as u8 }
    }
}

/// Where a ray meets a triangle: its t and the barycentrics (b1, b2) of v1 and v2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    pub t: f32,
    pub b: Vec2,
}

/// Watertight ray–triangle intersection (Woop, Benthin, Wald, JCGT 2013): rays through a
/// shared edge or vertex hit at least one of the triangles sharing it. Returns t and the
/// barycentrics (b1, b2) of v1 and v2. Edge functions that land exactly on 0 are redone in
/// f64, as the paper prescribes.
#[inline]
pub fn intersect_triangle(v: [Vec3; 3], ray: &TestRay, shear: &Shear) -> Option<TriangleHit> {
    // One monomorphised copy per permutation, so every axis index below is a constant.
    // The arms in `Shear::AXES`'s order.
    match shear.case {
        0 => woop::<1, 2, 0>(v, ray, shear),
        1 => woop::<2, 1, 0>(v, ray, shear),
        2 => woop::<2, 0, 1>(v, ray, shear),
        3 => woop::<0, 2, 1>(v, ray, shear),
        4 => woop::<0, 1, 2>(v, ray, shear),
        _ => woop::<1, 0, 2>(v, ray, shear),
    }
}

#[inline(always)]
fn woop<const KX: usize, const KY: usize, const KZ: usize>(
    v: [Vec3; 3],
    ray: &TestRay,
    shear: &Shear,
) -> Option<TriangleHit> {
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
    (t > 0.0 && t.is_finite()).then(|| TriangleHit { t, b: Vec2::new(e1 / det, e2 / det) })
}

/// The roots t_near <= t_far of |q + t·d|² = r², or None. The discriminant is written as
/// r² - |q - (q·d/d·d) d|² (Hearn & Baker, as in TestRay Tracing Gems ch. 7), which keeps its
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
pub(crate) fn quad_axes(e1: Vec3, e2: Vec3, n: Vec3) -> [Vec3; 2] {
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
        assert!((sphere.intersect(&TestRay::new(o, d), 0.0, f32::MAX) - 4.0).abs() < 1e-6);
        // From inside, the far side.
        assert!((sphere.intersect(&TestRay::new(Vec3::ZERO, d), 0.0, f32::MAX) - 1.0).abs() < 1e-6);
        let tube = Primitive::Cylinder { base: Vec3::new(0.0, -1.0, 0.0), axis: Vec3::Y, height: 2.0, radius: 0.5 };
        assert!((tube.intersect(&TestRay::new(o, d), 0.0, f32::MAX) - 4.5).abs() < 1e-6);
        assert_eq!(
            tube.intersect(&TestRay::new(Vec3::new(0.0, 1.5, 5.0), d), 0.0, f32::MAX),
            f32::INFINITY,
            "above the open tube"
        );
        assert_eq!(
            tube.intersect(&TestRay::new(Vec3::new(0.0, 5.0, 0.0), -Vec3::Y), 0.0, f32::MAX),
            f32::INFINITY,
            "down its bore"
        );
        let quad = Primitive::Quad { corner: Vec3::new(-1.0, -1.0, 0.0), edge1: Vec3::X * 2.0, edge2: Vec3::Y * 2.0 };
        assert!((quad.intersect(&TestRay::new(o, d), 0.0, f32::MAX) - 5.0).abs() < 1e-6);
        assert_eq!(quad.intersect(&TestRay::new(Vec3::new(1.5, 0.0, 5.0), d), 0.0, f32::MAX), f32::INFINITY);
        let h = quad.hit(o, d, 5.0);
        assert_eq!(h.ng, Vec3::Z);
        assert!((h.uv - Vec2::splat(0.5)).length() < 1e-6);
    }

    #[test]
    fn tmin_and_tmax_bound_every_shape() {
        let sphere = Primitive::Sphere { center: Vec3::ZERO, radius: 1.0 };
        let (o, d) = (Vec3::new(0.0, 0.0, 5.0), -Vec3::Z);
        assert_eq!(sphere.intersect(&TestRay::new(o, d), 0.0, 3.9), f32::INFINITY);
        assert!((sphere.intersect(&TestRay::new(o, d), 4.5, f32::MAX) - 6.0).abs() < 1e-5);
    }

    /// A small sphere far away: the naive discriminant b² - c cancels to noise (both ~1e6
    /// against r² = 1e-4); the form used here hits exactly the rays within the radius.
    #[test]
    fn small_distant_spheres_are_hit_exactly_within_their_radius() {
        let sphere = Primitive::Sphere { center: Vec3::new(1000.0, 0.0, 0.0), radius: 0.01 };
        for k in -20..=20 {
            let y = k as f32 * 0.001;
            let o = Vec3::new(0.0, y, 0.0);
            let hit = sphere.intersect(&TestRay::new(o, Vec3::X), 0.0, f32::MAX).is_finite();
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
                let ray = TestRay::new(origin, d);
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
                    let t = shape.intersect(&TestRay::new(o, d), 0.0, f32::MAX);
                    if !t.is_finite() {
                        continue;
                    }
                    let h = shape.hit(o, d, t);
                    // Leave by the mirror direction, back toward the side the ray came from.
                    let w = d - 2.0 * d.dot(h.ng) * h.ng;
                    assert_eq!(
                        shape.intersect(&TestRay::new(h.spawn_origin(w), w), 0.0, f32::MAX),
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
