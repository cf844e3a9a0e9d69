//! From a ray hit to what the BRDF needs: the shading normal, the tangent frame (u, v, n)
//! by the shape's rule, and the material.
//!
//! Policy for shading versus geometric normals (one, used everywhere): surfaces are
//! two-sided, so both normals are first turned to the side the ray came from. If the
//! shading normal then still faces away from the viewer (an interpolated normal bent past
//! the silhouette), this hit uses the geometric normal instead — no black fringes. Light
//! only arrives, and paths only continue, on the geometric normal's side (wi·ng > 0): no
//! light leaks through a surface whatever its shading normals say.

use crate::accel::Intersection;
use crate::brdf::Material;
use crate::geometry::Hit;
use crate::scene::{Scene, TangentRule};
use glam::{Vec2, Vec3};

/// An orthonormal right-handed frame: u × v = n.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub u: Vec3,
    pub v: Vec3,
    pub n: Vec3,
}

impl Frame {
    /// Any frame around `n` (Duff et al., "Building an Orthonormal Basis, Revisited", 2017):
    /// enough for isotropic materials, which need no tangent.
    pub fn from_normal(n: Vec3) -> Self {
        let sign = 1f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let u = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let v = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Self { u, v, n }
    }

    /// The frame with u along `tangent` made orthogonal to `n` (Gram–Schmidt); any frame when
    /// the tangent is (nearly) parallel to n, as at the pole of a sphere.
    pub fn from_normal_tangent(n: Vec3, tangent: Vec3) -> Self {
        match (tangent - tangent.dot(n) * n).try_normalize() {
            Some(u) if u.is_finite() => Self { u, v: n.cross(u), n },
            _ => Self::from_normal(n),
        }
    }

    pub fn to_local(&self, w: Vec3) -> Vec3 {
        Vec3::new(w.dot(self.u), w.dot(self.v), w.dot(self.n))
    }

    pub fn to_world(&self, l: Vec3) -> Vec3 {
        l.x * self.u + l.y * self.v + l.z * self.n
    }
}

/// A shaded surface point.
#[derive(Clone, Copy, Debug)]
pub struct ShadingPoint<'a> {
    pub hit: Hit,
    /// The geometric normal, turned toward the incoming ray.
    pub ng: Vec3,
    pub frame: Frame,
    /// The material at this hit: the scene's, not a copy (copying it at every hit cost the
    /// Cornell box 2.2 % of its instructions), or on a textured mesh the caller's slot, where
    /// `shade` wrote the material with this hit's texels for its reflectances.
    pub material: &'a Material,
}

impl Scene {
    /// Shades the hit `isect` (at `hit`) of a ray travelling along `d`; a textured mesh's
    /// material with this hit's texels goes into `textured`. The slot is the caller's so that
    /// the shading point itself holds no material: holding an `Option<Material>` to lend from,
    /// it was built in memory, 1.6 % of the closed room's instructions.
    // Inlined into the path loop (integrator.rs says why).
    #[inline(always)]
    pub fn shade<'a>(
        &'a self,
        isect: &Intersection,
        hit: Hit,
        d: Vec3,
        textured: &'a mut Option<Material>,
    ) -> ShadingPoint<'a> {
        let shape = &self.shapes[self.accel.group(isect) as usize];
        let material = &self.materials[shape.material as usize];
        let mesh = shape.mesh.map(|m| &self.meshes[m as usize]);
        // The hit triangle's vertices within its mesh.
        let triangle = mesh.zip(self.accel.vertex_index(isect)).map(|(m, v)| v.map(|i| i - m.first_vertex));
        let bary = |values: &[Vec3], t: [u32; 3]| {
            values[t[0] as usize] * (1.0 - hit.uv.x - hit.uv.y)
                + values[t[1] as usize] * hit.uv.x
                + values[t[2] as usize] * hit.uv.y
        };
        let mut ns = match (mesh, triangle) {
            (Some(m), Some(t)) if !m.normals.is_empty() => bary(&m.normals, t).try_normalize().unwrap_or(hit.ng),
            _ => hit.ng,
        };
        let mut ng = hit.ng;
        if ng.dot(d) > 0.0 {
            ng = -ng;
            ns = -ns;
        }
        if ns.dot(d) >= 0.0 {
            ns = ng;
        }
        let frame = if material.needs_tangent() {
            let tangent = match shape.tangent {
                TangentRule::Around(axis) => axis.cross(ns),
                TangentRule::Along(dir) => dir,
                TangentRule::Uv => match (mesh, triangle) {
                    (Some(m), Some(t)) if !m.tangents.is_empty() => bary(&m.tangents, t),
                    _ => Vec3::ZERO,
                },
            };
            let tangent = rotate_about(tangent, ns, shape.rotation);
            Frame::from_normal_tangent(ns, tangent)
        } else {
            Frame::from_normal(ns)
        };
        // Only a textured mesh pays for texture coordinates and look-ups (its load checked that
        // it has coordinates).
        let material = match (shape.maps.any(), mesh, triangle) {
            (true, Some(m), Some(t)) => {
                let uv = m.uvs[t[0] as usize] * (1.0 - hit.uv.x - hit.uv.y)
                    + m.uvs[t[1] as usize] * hit.uv.x
                    + m.uvs[t[2] as usize] * hit.uv.y;
                let texel = |map: Option<u32>| map.map(|i| self.textures[i as usize].eval(uv));
                textured.insert(material.with_reflectances(texel(shape.maps.rs), texel(shape.maps.rd)))
            }
            _ => material,
        };
        ShadingPoint { hit, ng, frame, material }
    }
}

/// Rotates `t` about the unit `n` by the angle whose (cos, sin) is `rotation`.
fn rotate_about(t: Vec3, n: Vec3, rotation: Vec2) -> Vec3 {
    if rotation == Vec2::X { t } else { rotation.x * t + rotation.y * n.cross(t) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_orthonormal_and_right_handed_everywhere() {
        for n in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.3, -0.4, 0.866).normalize(),
            Vec3::new(1e-7, 0.0, -1.0).normalize(),
        ] {
            for f in [
                Frame::from_normal(n),
                Frame::from_normal_tangent(n, Vec3::Y),
                Frame::from_normal_tangent(n, n),
                Frame::from_normal_tangent(n, Vec3::ZERO),
            ] {
                assert!((f.u.length() - 1.0).abs() < 1e-5 && (f.v.length() - 1.0).abs() < 1e-5, "{f:?}");
                assert!(f.u.dot(f.v).abs() < 1e-5 && f.u.dot(f.n).abs() < 1e-5 && f.v.dot(f.n).abs() < 1e-5, "{f:?}");
                assert!((f.u.cross(f.v) - f.n).length() < 1e-5, "{f:?}");
                let w = Vec3::new(0.2, 0.5, -0.3);
                assert!((f.to_world(f.to_local(w)) - w).length() < 1e-5);
            }
        }
    }

    #[test]
    fn rotation_turns_the_tangent_about_the_normal() {
        let r = rotate_about(Vec3::X, Vec3::Z, Vec2::new(0.0, 1.0));
        assert!((r - Vec3::Y).length() < 1e-6);
    }
}
