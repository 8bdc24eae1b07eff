//! Distance from a point to a triangle mesh (closest point on a triangle, Ericson 2005, 5.1.5).

use nalgebra::Vector3;

use crate::mesh::Mesh;

type V = Vector3<f64>;

fn closest_on_triangle(p: &V, a: &V, b: &V, c: &V) -> V {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// Distance from `p` to the nearest point of the mesh surface (same units as the mesh).
pub fn distance_to_mesh(mesh: &Mesh, p: &[f64; 3]) -> f64 {
    let p = V::from(*p);
    let v = |k: u32| V::from(mesh.vertices[k as usize]);
    mesh.triangles
        .iter()
        .map(|t| (closest_on_triangle(&p, &v(t[0]), &v(t[1]), &v(t[2])) - p).norm())
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn tri() -> Mesh {
        Mesh {
            vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2]],
        }
    }

    #[test]
    fn above_the_face_edge_and_corner() {
        assert!((distance_to_mesh(&tri(), &[0.2, 0.2, 0.5]) - 0.5).abs() < 1e-15);
        assert!((distance_to_mesh(&tri(), &[0.5, -1.0, 0.0]) - 1.0).abs() < 1e-15);
        assert!((distance_to_mesh(&tri(), &[-3.0, -4.0, 0.0]) - 5.0).abs() < 1e-15);
    }

    proptest! {
        /// The closest point is no farther than any sampled point of the triangle.
        #[test]
        fn no_sampled_point_of_the_triangle_is_closer(
            p in prop::array::uniform3(-2.0f64..2.0),
            s in 0.0f64..1.0, t in 0.0f64..1.0,
        ) {
            let (s, t) = if s + t > 1.0 { (1.0 - s, 1.0 - t) } else { (s, t) };
            let q = V::new(s, t, 0.0);
            prop_assert!(distance_to_mesh(&tri(), &p) <= (q - V::from(p)).norm() + 1e-12);
        }
    }
}
