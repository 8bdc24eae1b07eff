//! Element paths: length, analytic ∂l/∂q, and the moment an element's tension exerts
//! (DESIGN "Force elements", paper eqs. 24-25).
//!
//! For a point distal to joint j, `∂p/∂q_j = ω̂_j × (p − c_j)`; the length of a polyline is
//! `Σ ‖p_{i+1} − p_i‖`, so `∂l/∂q_j = Σ e_i · (∂p_{i+1}/∂q_j − ∂p_i/∂q_j)` with unit
//! segment directions `e_i`. Nothing here allocates.

use nalgebra::Vector3;

use crate::cpu::mul_add;
use crate::kinematics::{transform_point, Pose};
use crate::model::Path;
use crate::simd::Simd;
use crate::spec::Frame;

/// Geometry of one element at one pose.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PathKinematics {
    pub length: f64,
    /// `∂l/∂(qa, qs)`; the moment arms are `−∂l/∂q`.
    pub dl_dq: [f64; 2],
    /// Moment about the reference point, per newton of tension, that the element exerts on
    /// the bodies distal to the tibia (talus and foot), in `O`.
    pub moment_per_newton: Vector3<f64>,
}

impl PathKinematics {
    /// `r = −∂l/∂q` (m): positive for the ankle means a dorsiflexor, for the subtalar an invertor.
    pub fn moment_arms(&self) -> [f64; 2] {
        [-self.dl_dq[0], -self.dl_dq[1]]
    }
    pub fn lengthening_speed(&self, qdot: [f64; 2]) -> f64 {
        mul_add(self.dl_dq[1], qdot[1], self.dl_dq[0] * qdot[0])
    }
}

/// Velocity coefficients `(∂p/∂qa, ∂p/∂qs)` of a point at current position `p` on `frame`.
#[inline]
fn point_partials(pose: &Pose, frame: Frame, p: &Vector3<f64>) -> [Vector3<f64>; 2] {
    match frame {
        Frame::Tibia => [Vector3::zeros(), Vector3::zeros()],
        Frame::Talus => [
            pose.ankle_axis.cross(&(p - pose.ankle_origin)),
            Vector3::zeros(),
        ],
        Frame::Foot => [
            pose.ankle_axis.cross(&(p - pose.ankle_origin)),
            pose.subtalar_axis.cross(&(p - pose.subtalar_origin)),
        ],
    }
}

/// Length, ∂l/∂q and unit moment of `path` at `pose`, about `reference_point`.
/// Only segments that cross a joint are evaluated; same-body segments add a constant length.
pub fn evaluate(path: &Path, pose: &Pose, reference_point: &Vector3<f64>) -> PathKinematics {
    let mut out = PathKinematics {
        length: path.fixed_length,
        ..PathKinematics::default()
    };
    for (a, b) in &path.crossings {
        let pa = transform_point(pose, a.frame, &a.position);
        let pb = transform_point(pose, b.frame, &b.position);
        let seg = pb - pa;
        let len = seg.norm();
        let e = seg / len;
        out.length += len;
        let da = point_partials(pose, a.frame, &pa);
        let db = point_partials(pose, b.frame, &pb);
        for j in 0..2 {
            out.dl_dq[j] += e.dot(&(db[j] - da[j]));
        }
        // Tension pulls `a` towards `b` and `b` towards `a`; only distal bodies count.
        if a.frame != Frame::Tibia {
            out.moment_per_newton += (pa - reference_point).cross(&e);
        }
        if b.frame != Frame::Tibia {
            out.moment_per_newton -= (pb - reference_point).cross(&e);
        }
    }
    out
}

/// Current positions of all points (for plots and exports; allocates).
pub fn points(path: &Path, pose: &Pose) -> Vec<Vector3<f64>> {
    path.points
        .iter()
        .map(|p| transform_point(pose, p.frame, &p.position))
        .collect()
}

/// Which bodies a joint-crossing segment connects (proximal end first).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Span {
    TibiaTalus,
    TibiaFoot,
    TalusFoot,
}

/// Segments per chunk: the kernels work on fixed-width lanes, which the compiler maps onto
/// vector registers (sqrt and division included).
const LANES: usize = 4;
type Lane = [f64; LANES];

/// `LANES` segments of one span: neutral-pose coordinates of the proximal and distal ends.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Chunk {
    proximal: [Lane; 3],
    distal: [Lane; 3],
}

/// The joint-crossing segments of one span in chunks; unused lanes of the last chunk hold a
/// unit segment whose results nobody reads.
#[derive(Debug, Clone, PartialEq, Default)]
struct SpanGroup {
    chunks: Vec<Chunk>,
    len: usize,
}

impl SpanGroup {
    fn push(&mut self, proximal: &Vector3<f64>, distal: &Vector3<f64>) {
        let lane = self.len % LANES;
        if lane == 0 {
            self.chunks.push(Chunk {
                proximal: [[0.0; LANES]; 3],
                distal: [[1.0; LANES], [0.0; LANES], [0.0; LANES]],
            });
        }
        let c = self.chunks.last_mut().expect("pushed above");
        for k in 0..3 {
            c.proximal[k][lane] = proximal[k];
            c.distal[k][lane] = distal[k];
        }
        self.len += 1;
    }
    fn len(&self) -> usize {
        self.len
    }
}

/// Per-segment results of one chunk.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct ChunkResults {
    length: Lane,
    dl_dqa: Lane,
    dl_dqs: Lane,
    moment: [Lane; 3],
}

/// Every segment's results, flat: segment `chunk · LANES + lane`, then one zero slot (the
/// crossing of an element that crosses no joint).
#[derive(Debug, Clone, PartialEq, Default)]
struct SegmentResults {
    length: Vec<f64>,
    dl_dqa: Vec<f64>,
    dl_dqs: Vec<f64>,
    moment: [Vec<f64>; 3],
}

/// Every element's joint-crossing segments in one table, for the right-hand side.
///
/// Gives the same [`PathKinematics`] as [`evaluate`] with less work per segment: with `d` the
/// unit pull on a distal point `p` and `w_j = ω̂_j × (r − c_j)` (r the reference point),
/// `d·(ω̂_j × (p − c_j)) = ω̂_j·((p − r) × d) + d·w_j`, so one cross product per segment gives
/// both the moment and ∂l/∂q. A talus-foot segment moves rigidly with qa, so it adds nothing
/// to ∂l/∂qa nor to the moment on talus + foot (its pulls on the two cancel).
#[derive(Debug, Clone, PartialEq)]
pub struct PathTable {
    groups: [SpanGroup; 3],
    results: SegmentResults,
    /// Per element: its constant same-body length and its first crossing's segment (the
    /// zero slot if it has none); then `(element, segment)` of every further crossing, in
    /// order, so the sums run in the order of the path.
    fixed: Vec<f64>,
    first: Vec<usize>,
    further: Vec<(usize, usize)>,
}

impl PathTable {
    /// The table of `paths`, in order (one element per path).
    pub fn new<'a>(paths: impl IntoIterator<Item = &'a Path>) -> Self {
        let mut groups: [SpanGroup; 3] = Default::default();
        // (element, span, position in its group) of every crossing.
        let mut placed = Vec::new();
        let mut fixed = Vec::new();
        for (element, path) in paths.into_iter().enumerate() {
            fixed.push(path.fixed_length);
            for (a, b) in &path.crossings {
                let (p, d) = if a.frame <= b.frame { (a, b) } else { (b, a) };
                let span = match (p.frame, d.frame) {
                    (Frame::Tibia, Frame::Talus) => Span::TibiaTalus,
                    (Frame::Tibia, Frame::Foot) => Span::TibiaFoot,
                    (Frame::Talus, Frame::Foot) => Span::TalusFoot,
                    _ => unreachable!("a crossing joins two different bodies"),
                };
                let g = &mut groups[span as usize];
                placed.push((element, span as usize, g.len()));
                g.push(&p.position, &d.position);
            }
        }
        let chunks = groups.each_ref().map(|g| g.chunks.len());
        let offsets = [0, chunks[0], chunks[0] + chunks[1]];
        let slots = chunks.iter().sum::<usize>() * LANES;
        let (mut first, mut further) = (Vec::new(), Vec::new());
        for element in 0..fixed.len() {
            let mut segments = placed
                .iter()
                .filter(|c| c.0 == element)
                .map(|&(_, g, i)| offsets[g] * LANES + i);
            first.push(segments.next().unwrap_or(slots));
            further.extend(segments.map(|k| (element, k)));
        }
        let zeros = || vec![0.0; slots + 1];
        Self {
            groups,
            results: SegmentResults {
                length: zeros(),
                dl_dqa: zeros(),
                dl_dqs: zeros(),
                moment: [zeros(), zeros(), zeros()],
            },
            fixed,
            first,
            further,
        }
    }

    pub fn len(&self) -> usize {
        self.fixed.len()
    }

    pub fn is_empty(&self) -> bool {
        self.fixed.is_empty()
    }

    /// Kinematics of every element at `pose` about `reference_point`, into `out` (one per
    /// element, in table order). Runs the AVX2 build of the same code where the CPU has it
    /// (the same operations, so the results are bit for bit the same).
    pub fn evaluate(
        &mut self,
        pose: &Pose,
        reference_point: &Vector3<f64>,
        out: &mut [PathKinematics],
    ) {
        self.evaluate_with(pose, reference_point, out, true);
    }

    /// [`Self::evaluate`]; without `moments` the elements' `moment_per_newton` is left
    /// stale (the state derivative needs only lengths and ∂l/∂q).
    pub fn evaluate_with(
        &mut self,
        pose: &Pose,
        reference_point: &Vector3<f64>,
        out: &mut [PathKinematics],
        moments: bool,
    ) {
        self.evaluate_on(Simd::detect(), pose, reference_point, out, moments);
    }

    crate::simd::dispatch! {
        /// [`Self::evaluate_with`] in the given build (the same results in every build: four
        /// segments per instruction in the vector builds).
        pub fn evaluate_on(
            &mut self: PathTable,
            simd,
            pose: &Pose,
            reference_point: &Vector3<f64>,
            out: &mut [PathKinematics],
            moments: bool,
        ) => evaluate_portable
    }

    #[inline(always)]
    fn evaluate_portable(
        &mut self,
        pose: &Pose,
        reference_point: &Vector3<f64>,
        out: &mut [PathKinematics],
        moments: bool,
    ) {
        let r = *reference_point;
        let (ua, us) = (pose.ankle_axis, pose.subtalar_axis);
        let axes = Axes {
            r,
            ua,
            us,
            wa: ua.cross(&(r - pose.ankle_origin)),
            ws: us.cross(&(r - pose.subtalar_origin)),
        };
        let talus = Rigid::of(&pose.talus);
        let foot = Rigid::of(&pose.foot);
        if moments {
            self.spans::<true>(&axes, &talus, &foot);
            self.gather::<true>(out);
        } else {
            self.spans::<false>(&axes, &talus, &foot);
            self.gather::<false>(out);
        }
    }

    /// Every chunk's segment results; the unit moments only with `MOMENTS`.
    #[inline(always)]
    fn spans<const MOMENTS: bool>(&mut self, axes: &Axes, talus: &Rigid, foot: &Rigid) {
        let res = &mut self.results;
        let [mx, my, mz] = &mut res.moment;
        let mut slots = res
            .length
            .chunks_exact_mut(LANES)
            .zip(res.dl_dqa.chunks_exact_mut(LANES))
            .zip(res.dl_dqs.chunks_exact_mut(LANES))
            .zip(mx.chunks_exact_mut(LANES))
            .zip(my.chunks_exact_mut(LANES))
            .zip(mz.chunks_exact_mut(LANES));
        for (span, g) in [Span::TibiaTalus, Span::TibiaFoot, Span::TalusFoot]
            .into_iter()
            .zip(&self.groups)
        {
            for (c, (((((l, a), s), m0), m1), m2)) in g.chunks.iter().zip(slots.by_ref()) {
                let r = match span {
                    Span::TibiaTalus => span_kernel::<false, true, false>(c, talus, talus, axes),
                    Span::TibiaFoot => span_kernel::<false, true, true>(c, foot, foot, axes),
                    Span::TalusFoot => span_kernel::<true, false, true>(c, talus, foot, axes),
                };
                l.copy_from_slice(&r.length);
                a.copy_from_slice(&r.dl_dqa);
                s.copy_from_slice(&r.dl_dqs);
                if MOMENTS {
                    m0.copy_from_slice(&r.moment[0]);
                    m1.copy_from_slice(&r.moment[1]);
                    m2.copy_from_slice(&r.moment[2]);
                }
            }
        }
    }

    /// Each element's sums over its segments' results, in path order (first crossing, then
    /// the further ones).
    #[inline(always)]
    fn gather<const MOMENTS: bool>(&self, out: &mut [PathKinematics]) {
        let r = &self.results;
        // One length for all, so one bounds check serves every field.
        let n = r.length.len();
        let (len, da, ds) = (&r.length[..n], &r.dl_dqa[..n], &r.dl_dqs[..n]);
        let m = [&r.moment[0][..n], &r.moment[1][..n], &r.moment[2][..n]];
        for ((o, &k), &fixed) in out.iter_mut().zip(&self.first).zip(&self.fixed) {
            o.length = fixed + len[k];
            o.dl_dq = [0.0 + da[k], 0.0 + ds[k]];
            if MOMENTS {
                o.moment_per_newton = Vector3::new(0.0 + m[0][k], 0.0 + m[1][k], 0.0 + m[2][k]);
            }
        }
        for &(e, k) in &self.further {
            let o = &mut out[e];
            o.length += len[k];
            o.dl_dq[0] += da[k];
            o.dl_dq[1] += ds[k];
            if MOMENTS {
                o.moment_per_newton += Vector3::new(m[0][k], m[1][k], m[2][k]);
            }
        }
    }
}

/// A body's pose as plain numbers (row-major rotation, translation) for the kernels.
struct Rigid {
    rotation: [[f64; 3]; 3],
    translation: [f64; 3],
}

impl Rigid {
    fn of(iso: &nalgebra::IsometryMatrix3<f64>) -> Self {
        let m = iso.rotation.matrix();
        let t = iso.translation.vector;
        Self {
            rotation: [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]),
            translation: [t.x, t.y, t.z],
        }
    }
    /// The chunk's points (x, y, z lanes) moved by this pose.
    #[inline(always)]
    fn apply(&self, p: &[Lane; 3]) -> [Lane; 3] {
        let (m, t) = (&self.rotation, &self.translation);
        let mut out = [[0.0; LANES]; 3];
        for (k, o) in out.iter_mut().enumerate() {
            for l in 0..LANES {
                o[l] = mul_add(
                    m[k][2],
                    p[2][l],
                    mul_add(m[k][1], p[1][l], mul_add(m[k][0], p[0][l], t[k])),
                );
            }
        }
        out
    }
}

/// Reference point, joint axes and `w_j = ω̂_j × (r − c_j)` at the current pose.
struct Axes {
    r: Vector3<f64>,
    ua: Vector3<f64>,
    us: Vector3<f64>,
    wa: Vector3<f64>,
    ws: Vector3<f64>,
}

/// One chunk of a span's segments: `MOVING_PROXIMAL` (the proximal end is on the talus, else
/// the tibia), `ANKLE`/`SUBTALAR` (the segment's length depends on qa/qs). Branch-free.
#[inline(always)]
fn span_kernel<const MOVING_PROXIMAL: bool, const ANKLE: bool, const SUBTALAR: bool>(
    c: &Chunk,
    proximal_body: &Rigid,
    distal_body: &Rigid,
    ax: &Axes,
) -> ChunkResults {
    let pa = if MOVING_PROXIMAL {
        proximal_body.apply(&c.proximal)
    } else {
        c.proximal
    };
    let pb = distal_body.apply(&c.distal);
    let mut o = ChunkResults::default();
    let (r, ua, us, wa, ws) = (ax.r, ax.ua, ax.us, ax.wa, ax.ws);
    // A talus-foot segment's pulls on talus and foot cancel.
    let sign = if MOVING_PROXIMAL { 0.0 } else { -1.0 };
    for i in 0..LANES {
        let s = [0, 1, 2].map(|k| pb[k][i] - pa[k][i]);
        let len_squared = mul_add(s[2], s[2], mul_add(s[1], s[1], s[0] * s[0]));
        let len = len_squared.sqrt();
        // √x / x: the division runs alongside the square root instead of after it.
        let inv = len * (1.0 / len_squared);
        let e = s.map(|v| v * inv);
        // The tension pulls the distal end back along −e: its moment about r is −(pb − r) × e.
        let b = [pb[0][i] - r.x, pb[1][i] - r.y, pb[2][i] - r.z];
        let mb = [
            mul_add(b[1], e[2], -b[2] * e[1]),
            mul_add(b[2], e[0], -b[0] * e[2]),
            mul_add(b[0], e[1], -b[1] * e[0]),
        ];
        // ∂l/∂q_j = u_j·(b × e) + w_j·e = (s·(u_j × b + w_j)) / l: formed before the square
        // root is ready, then one product with 1/l (not a chain through e and b × e).
        let rate = |u: &Vector3<f64>, w: &Vector3<f64>| {
            let g = [
                mul_add(u.y, b[2], mul_add(-u.z, b[1], w.x)),
                mul_add(u.z, b[0], mul_add(-u.x, b[2], w.y)),
                mul_add(u.x, b[1], mul_add(-u.y, b[0], w.z)),
            ];
            mul_add(s[2], g[2], mul_add(s[1], g[1], s[0] * g[0])) * inv
        };
        o.length[i] = len;
        o.dl_dqa[i] = if ANKLE { rate(&ua, &wa) } else { 0.0 };
        o.dl_dqs[i] = if SUBTALAR { rate(&us, &ws) } else { 0.0 };
        for (m, v) in o.moment.iter_mut().zip(mb) {
            m[i] = sign * v;
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::pose;
    use crate::Model;

    /// Every build runs the same operations (fused multiply-adds are `cpu::mul_add`, the same
    /// in each): bit for bit equal,
    /// with or without the unit moments.
    #[test]
    fn every_simd_build_agrees_bit_for_bit() {
        let m = Model::default_model();
        let paths = m
            .ligaments
            .iter()
            .map(|l| &l.path)
            .chain(m.muscles.iter().map(|x| &x.path));
        let mut table = PathTable::new(paths);
        let mut a = vec![PathKinematics::default(); table.len()];
        let mut b = a.clone();
        for k in 0..50 {
            let (qa, qs) = (-0.8 + 0.033 * k as f64, 0.4 - 0.017 * k as f64);
            let ps = pose(&m, qa, qs);
            table.evaluate_portable(&ps, &m.reference_point, &mut b, true);
            for simd in Simd::supported() {
                table.evaluate_on(simd, &ps, &m.reference_point, &mut a, true);
                assert_eq!(a, b, "{simd:?}");
                // Without the unit moments: the same lengths and ∂l/∂q, moments untouched.
                let mut c = vec![PathKinematics::default(); table.len()];
                table.evaluate_on(simd, &ps, &m.reference_point, &mut c, false);
                for (c, b) in c.iter().zip(&b) {
                    assert_eq!((c.length, c.dl_dq), (b.length, b.dl_dq), "{simd:?}");
                    assert_eq!(c.moment_per_newton, Vector3::zeros());
                }
            }
        }
    }
}
