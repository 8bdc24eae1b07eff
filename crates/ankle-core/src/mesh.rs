//! Bone surface meshes: VTK XML PolyData (`.vtp`, ASCII arrays, as OpenSim ships them), STL
//! (binary or ASCII, what CT/MRI segmentation tools export) and Wavefront `.obj`; triangles only
//! (polygons are fanned). Sizes are checked before allocating.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use crate::error::{AnkleError, Result};

/// Most triangles one mesh may have (a CT bone surface decimated for viewing has ~10⁵).
pub const MAX_TRIANGLES: usize = 2_000_000;
/// Most vertices one mesh may have.
pub const MAX_VERTICES: usize = 2_000_000;

/// A triangle mesh in the coordinates of its file (metres unless the caller scales it).
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// Read a mesh file by its extension (`.vtp`, `.stl`, `.obj`, any case).
    pub fn from_file(path: &Path, max_bytes: u64) -> Result<Mesh> {
        let bytes = crate::text::read_bytes(path, max_bytes)?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        let name = path.display().to_string();
        match ext.as_str() {
            "vtp" => parse_vtp(&text_of(&bytes, &name)?, &name),
            "stl" => parse_stl(&bytes, &name),
            "obj" => parse_obj(&text_of(&bytes, &name)?, &name),
            _ => Err(AnkleError::input(
                name,
                "unknown mesh format (expected .vtp, .stl or .obj)",
            )),
        }
    }

    /// `p ↦ R p + t` applied to every vertex (a rigid placement or a scaling).
    pub fn transformed(&self, r: &Matrix3<f64>, t: &Vector3<f64>) -> Mesh {
        let vertices = self
            .vertices
            .iter()
            .map(|v| {
                let p = r * Vector3::from(*v) + t;
                [p.x, p.y, p.z]
            })
            .collect();
        Mesh {
            vertices,
            triangles: self.triangles.clone(),
        }
    }

    /// Distance from `p` to the nearest vertex (landmark checks).
    pub fn nearest_vertex_distance(&self, p: &[f64; 3]) -> f64 {
        self.vertices
            .iter()
            .map(|v| (Vector3::from(*v) - Vector3::from(*p)).norm())
            .fold(f64::INFINITY, f64::min)
    }

    fn checked(self, name: &str) -> Result<Mesh> {
        if self.vertices.is_empty() || self.triangles.is_empty() {
            return Err(AnkleError::input(name, "the mesh has no triangles"));
        }
        if let Some(v) = self
            .vertices
            .iter()
            .find(|v| v.iter().any(|c| !c.is_finite()))
        {
            return Err(AnkleError::input(
                name,
                format!("non-finite vertex coordinate {v:?}"),
            ));
        }
        let n = self.vertices.len() as u32;
        if let Some((i, t)) = self
            .triangles
            .iter()
            .enumerate()
            .find(|(_, t)| t.iter().any(|&k| k >= n))
        {
            return Err(AnkleError::input(
                name,
                format!(
                    "triangle {i} refers to vertex {} of {n}",
                    t.iter().max().unwrap_or(&0)
                ),
            ));
        }
        Ok(self)
    }
}

fn text_of(bytes: &[u8], name: &str) -> Result<String> {
    std::str::from_utf8(bytes)
        .map(|s| crate::text::strip_bom(s).to_string())
        .map_err(|e| {
            AnkleError::input(
                name,
                format!("not UTF-8 text (byte {} is invalid)", e.valid_up_to()),
            )
        })
}

fn too_many(name: &str, what: &str, n: usize, max: usize) -> Result<()> {
    if n > max {
        return Err(AnkleError::input(
            name,
            format!("{n} {what} (at most {max} are read)"),
        ));
    }
    Ok(())
}

fn numbers<T: std::str::FromStr>(text: &str, name: &str, what: &str) -> Result<Vec<T>> {
    text.split_ascii_whitespace()
        .map(|t| {
            t.parse::<T>()
                .map_err(|_| AnkleError::input(name, format!("{what}: not a number: {t:?}")))
        })
        .collect()
}

/// VTK XML PolyData with ASCII `Points` and `Polys` (connectivity + offsets); `name` is used in
/// errors.
pub fn parse_vtp_text(text: &str, name: &str) -> Result<Mesh> {
    parse_vtp(text, name)
}

fn parse_vtp(text: &str, name: &str) -> Result<Mesh> {
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| AnkleError::input(name, format!("not XML: {e}")))?;
    let piece = doc
        .descendants()
        .find(|n| n.has_tag_name("Piece"))
        .ok_or_else(|| AnkleError::input(name, "no PolyData Piece"))?;
    let array = |parent: &str, array_name: Option<&str>| {
        piece
            .children()
            .find(|n| n.has_tag_name(parent))
            .and_then(|p| {
                p.children().find(|n| {
                    n.has_tag_name("DataArray")
                        && array_name.is_none_or(|a| n.attribute("Name") == Some(a))
                })
            })
    };
    let ascii = |n: roxmltree::Node, what: &str| -> Result<String> {
        if n.attribute("format") != Some("ascii") {
            return Err(AnkleError::input(
                name,
                format!("{what}: only ASCII DataArrays are read"),
            ));
        }
        Ok(n.text().unwrap_or("").to_string())
    };
    let points = array("Points", None).ok_or_else(|| AnkleError::input(name, "no Points"))?;
    let coords: Vec<f64> = numbers(&ascii(points, "Points")?, name, "Points")?;
    if coords.len() % 3 != 0 {
        return Err(AnkleError::input(
            name,
            "Points: the count is not a multiple of 3",
        ));
    }
    too_many(name, "vertices", coords.len() / 3, MAX_VERTICES)?;
    let conn_node = array("Polys", Some("connectivity"))
        .ok_or_else(|| AnkleError::input(name, "no Polys connectivity"))?;
    let off_node = array("Polys", Some("offsets"))
        .ok_or_else(|| AnkleError::input(name, "no Polys offsets"))?;
    let conn: Vec<u32> = numbers(&ascii(conn_node, "connectivity")?, name, "connectivity")?;
    let offsets: Vec<usize> = numbers(&ascii(off_node, "offsets")?, name, "offsets")?;
    too_many(name, "polygon indices", conn.len(), 3 * MAX_TRIANGLES)?;
    let mut triangles = Vec::new();
    let mut start = 0usize;
    for (i, &end) in offsets.iter().enumerate() {
        if end < start || end > conn.len() {
            return Err(AnkleError::input(
                name,
                format!("offsets[{i}] = {end} is out of order or past the connectivity"),
            ));
        }
        fan(&conn[start..end], &mut triangles);
        start = end;
    }
    let vertices = coords.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    Mesh {
        vertices,
        triangles,
    }
    .checked(name)
}

/// A convex polygon's fan of triangles.
fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    for k in 1..poly.len().saturating_sub(1) {
        out.push([poly[0], poly[k], poly[k + 1]]);
    }
}

fn parse_stl(bytes: &[u8], name: &str) -> Result<Mesh> {
    // A binary STL's size is 84 + 50 n; ASCII files start with "solid" (binary ones may too).
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() == 84 + 50 * n {
            too_many(name, "triangles", n, MAX_TRIANGLES)?;
            let mut vertices = Vec::with_capacity(3 * n);
            for t in 0..n {
                let rec = &bytes[84 + 50 * t + 12..84 + 50 * t + 48];
                for v in rec.chunks_exact(12) {
                    let f =
                        |k: usize| f32::from_le_bytes([v[k], v[k + 1], v[k + 2], v[k + 3]]) as f64;
                    vertices.push([f(0), f(4), f(8)]);
                }
            }
            return Mesh {
                triangles: (0..n as u32)
                    .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
                    .collect(),
                vertices,
            }
            .checked(name);
        }
    }
    let text = text_of(bytes, name)?;
    let mut vertices = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_ascii_whitespace();
        if words.next() == Some("vertex") {
            let v: Vec<f64> = numbers(
                &words.collect::<Vec<_>>().join(" "),
                name,
                &format!("line {}", i + 1),
            )?;
            if v.len() != 3 {
                return Err(AnkleError::input(
                    name,
                    format!("line {}: a vertex needs 3 coordinates", i + 1),
                ));
            }
            too_many(name, "vertices", vertices.len() + 1, 3 * MAX_TRIANGLES)?;
            vertices.push([v[0], v[1], v[2]]);
        }
    }
    if vertices.len() % 3 != 0 {
        return Err(AnkleError::input(
            name,
            "an ASCII STL facet without 3 vertices",
        ));
    }
    let n = (vertices.len() / 3) as u32;
    Mesh {
        triangles: (0..n).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect(),
        vertices,
    }
    .checked(name)
}

/// Wavefront OBJ: `v x y z` and `f a b c ...` (1-based, `a/b/c` forms, negative = relative).
fn parse_obj(text: &str, name: &str) -> Result<Mesh> {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let at = || format!("line {}", i + 1);
        let mut words = line.split_ascii_whitespace();
        match words.next() {
            Some("v") => {
                let v: Vec<f64> =
                    numbers(&words.take(3).collect::<Vec<_>>().join(" "), name, &at())?;
                if v.len() != 3 {
                    return Err(AnkleError::input(
                        name,
                        format!("{}: a vertex needs 3 coordinates", at()),
                    ));
                }
                too_many(name, "vertices", vertices.len() + 1, MAX_VERTICES)?;
                vertices.push([v[0], v[1], v[2]]);
            }
            Some("f") => {
                let mut poly = Vec::new();
                for w in words {
                    let k: i64 = w.split('/').next().unwrap_or("").parse().map_err(|_| {
                        AnkleError::input(name, format!("{}: bad face index {w:?}", at()))
                    })?;
                    let idx = if k < 0 {
                        vertices.len() as i64 + k
                    } else {
                        k - 1
                    };
                    if idx < 0 || idx >= vertices.len() as i64 {
                        return Err(AnkleError::input(
                            name,
                            format!("{}: face index {k} has no vertex", at()),
                        ));
                    }
                    poly.push(idx as u32);
                }
                fan(&poly, &mut triangles);
                too_many(name, "triangles", triangles.len(), MAX_TRIANGLES)?;
            }
            _ => {}
        }
    }
    Mesh {
        vertices,
        triangles,
    }
    .checked(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_binary_stl_and_its_ascii_form_give_the_same_triangle() {
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&1u32.to_le_bytes());
        b.extend_from_slice(&[0u8; 12]);
        for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for c in v {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
        let bin = parse_stl(&b, "t.stl").unwrap();
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        assert_eq!(bin, parse_stl(ascii.as_bytes(), "t.stl").unwrap());
    }

    #[test]
    fn an_obj_quad_is_two_triangles_and_a_bad_index_names_its_line() {
        let m = parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n", "q.obj").unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        let e = parse_obj("v 0 0 0\nf 1 2 3\n", "q.obj").unwrap_err();
        assert!(e.to_string().contains("line 2"), "{e}");
    }

    #[test]
    fn the_gait2392_talus_reads_and_bad_offsets_are_refused() {
        let text = include_str!("../../../data/sources/geometry/r_talus.vtp");
        let m = parse_vtp(text, "r_talus.vtp").unwrap();
        assert_eq!((m.vertices.len(), m.triangles.len()), (99, 194));
        let bad = text.replacen(
            "<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">",
            "<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\"> 99999",
            1,
        );
        let e = parse_vtp(&bad, "r_talus.vtp").unwrap_err().to_string();
        assert!(e.contains("offsets[0]"), "{e}");
    }

    #[test]
    fn a_truncated_binary_stl_is_an_error_not_a_panic() {
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&1000u32.to_le_bytes());
        assert!(parse_stl(&b, "t.stl").is_err());
    }
}
