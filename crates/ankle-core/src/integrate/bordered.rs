//! Bordered block-diagonal LU: a few dense "border" unknowns coupled to many small blocks.
//!
//! The ankle's iteration matrix has this shape: the four joint states couple to everything,
//! while each ligament branch (1×1) and each muscle's fibre length and activation (2×2) couple
//! only to themselves and to the joints. Eliminating the blocks leaves a border Schur
//! complement, so factor and solve cost O(n) instead of O(n³).

use super::linalg::{lu_factor, lu_solve, LuScalar, Singular};

/// Largest border handled (stack scratch in the solve).
pub const MAX_BORDER: usize = 8;

/// The sparsity a system promises for its Jacobian: entries between non-border unknowns of
/// different blocks are zero. A block is `[i, i]` (1×1) or `[i, j]` (2×2).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Structure {
    pub border: Vec<usize>,
    pub blocks: Vec<[usize; 2]>,
}

impl Structure {
    /// Every index in exactly one place, border small enough (it may be empty: block diagonal).
    pub fn is_valid(&self, n: usize) -> bool {
        if self.border.len() > MAX_BORDER {
            return false;
        }
        let mut seen = vec![false; n];
        let mut mark = |i: usize| {
            if i >= n || seen[i] {
                return false;
            }
            seen[i] = true;
            true
        };
        for &b in &self.border {
            if !mark(b) {
                return false;
            }
        }
        for &[i, j] in &self.blocks {
            if !mark(i) || (i != j && !mark(j)) {
                return false;
            }
        }
        seen.iter().all(|&s| s)
    }
}

/// Factors of a bordered block-diagonal matrix.
#[derive(Debug, Clone)]
pub struct BorderedLu<T> {
    n: usize,
    structure: Structure,
    /// Inverse of each 1×1 block `(i, 1/a_ii)` and each 2×2 block `(i, j, row-major inverse)`,
    /// kept apart so the solve loops carry no branch.
    single_inv: Vec<(usize, T)>,
    pair_inv: Vec<(usize, usize, [T; 4])>,
    /// Row i of `W = E⁻¹ A[blocks, border]` (rows of border unknowns unused).
    w: Vec<[T; MAX_BORDER]>,
    /// The nonzero entries `(i, q, W[i, q])` of W: what the back-substitution reads (the
    /// ankle's activation rows and the fibre rows' joint-rate columns are zero).
    w_entries: Vec<(usize, usize, T)>,
    /// The nonzero entries `(p, i, A[border p, i])` of the border rows outside the border:
    /// the only ones the Schur complement and the solve need (the joint-angle rows of the
    /// ankle's matrix have none).
    coupling: Vec<(usize, usize, T)>,
    /// LU of the Schur complement (nb × nb) and its pivots.
    schur: Vec<T>,
    piv: Vec<usize>,
}

impl<T: LuScalar> BorderedLu<T> {
    pub fn new(n: usize, structure: Structure) -> Self {
        let nb = structure.border.len();
        let zero = T::from(0.0);
        let singles = structure.blocks.iter().filter(|b| b[0] == b[1]).count();
        Self {
            n,
            single_inv: Vec::with_capacity(singles),
            pair_inv: Vec::with_capacity(structure.blocks.len() - singles),
            w: vec![[zero; MAX_BORDER]; n],
            w_entries: Vec::with_capacity(nb * n),
            coupling: Vec::with_capacity(nb * n),
            schur: vec![zero; nb * nb],
            piv: vec![0; nb],
            structure,
        }
    }

    /// The pattern this factorisation reads.
    pub fn structure(&self) -> &Structure {
        &self.structure
    }

    /// Factor the n×n row-major matrix `a`.
    pub fn factor(&mut self, a: &[T]) -> Result<(), Singular> {
        let n = self.n;
        self.factor_entries(|i, j| a[i * n + j])
    }

    /// Factor the matrix whose entry (i, j) is `entry(i, j)`; only the entries of the
    /// structure are read. Allocates nothing.
    pub fn factor_entries(&mut self, entry: impl Fn(usize, usize) -> T) -> Result<(), Singular> {
        let nb = self.structure.border.len();
        let border = &self.structure.border;
        let ok = |v: f64| v > 0.0 && v.is_finite();
        self.single_inv.clear();
        self.pair_inv.clear();
        self.w_entries.clear();
        // W's zeros are where a block's rows have no border entry (kept out of the solve).
        let zero = T::from(0.0);
        for &[i, j] in &self.structure.blocks {
            if i == j {
                let e = entry(i, i);
                if !ok(e.magnitude()) {
                    return Err(Singular { column: i });
                }
                let inv = T::from(1.0) / e;
                self.single_inv.push((i, inv));
                for (c, &col) in border.iter().enumerate() {
                    let x = entry(i, col);
                    if x.is_zero() {
                        self.w[i][c] = zero;
                    } else {
                        let v = inv * x;
                        self.w[i][c] = v;
                        self.w_entries.push((i, c, v));
                    }
                }
            } else {
                let (p, q, r, s) = (entry(i, i), entry(i, j), entry(j, i), entry(j, j));
                let det = p * s - q * r;
                if !ok(det.magnitude()) {
                    return Err(Singular { column: i });
                }
                let d = T::from(1.0) / det;
                let m = [s * d, -(q * d), -(r * d), p * d];
                self.pair_inv.push((i, j, m));
                // Row j of the inverse is zero in column i when a_ji = 0 (the ankle's
                // activation rows): then w_j is zero wherever a_j,col is.
                let lower = !r.is_zero();
                for (c, &col) in border.iter().enumerate() {
                    let (x, y) = (entry(i, col), entry(j, col));
                    if x.is_zero() && y.is_zero() {
                        self.w[i][c] = zero;
                        self.w[j][c] = zero;
                        continue;
                    }
                    let (wi, wj) = (m[0] * x + m[1] * y, m[2] * x + m[3] * y);
                    self.w[i][c] = wi;
                    self.w[j][c] = wj;
                    self.w_entries.push((i, c, wi));
                    if lower || !y.is_zero() {
                        self.w_entries.push((j, c, wj));
                    }
                }
            }
        }
        self.coupling.clear();
        for (p, &row) in border.iter().enumerate() {
            for &[i, j] in &self.structure.blocks {
                for idx in [i, j].into_iter().take(if i == j { 1 } else { 2 }) {
                    let v = entry(row, idx);
                    if !v.is_zero() {
                        self.coupling.push((p, idx, v));
                    }
                }
            }
            for (q, &col) in border.iter().enumerate() {
                self.schur[p * nb + q] = entry(row, col);
            }
        }
        for &(p, i, v) in &self.coupling {
            let row = &mut self.schur[p * nb..(p + 1) * nb];
            for (s, w) in row.iter_mut().zip(&self.w[i]) {
                *s = *s - v * *w;
            }
        }
        lu_factor(&mut self.schur, &mut self.piv, nb)
    }

    /// Solve A x = b in place.
    pub fn solve_in_place(&self, b: &mut [T]) {
        let nb = self.structure.border.len();
        let zero = T::from(0.0);
        // y = E⁻¹ b on the blocks.
        for &(i, inv) in &self.single_inv {
            b[i] = inv * b[i];
        }
        for &(i, j, m) in &self.pair_inv {
            let (x, y) = (b[i], b[j]);
            b[i] = m[0] * x + m[1] * y;
            b[j] = m[2] * x + m[3] * y;
        }
        // Border: S x_B = b_B − A[B, blocks] y.
        let mut r = [zero; MAX_BORDER];
        for (p, &row) in self.structure.border.iter().enumerate() {
            r[p] = b[row];
        }
        for &(p, i, v) in &self.coupling {
            r[p] = r[p] - v * b[i];
        }
        lu_solve(&self.schur, &self.piv, nb, &mut r[..nb]);
        for (p, &row) in self.structure.border.iter().enumerate() {
            b[row] = r[p];
        }
        // Back-substitute the blocks: x = y − W x_B.
        for &(i, q, v) in &self.w_entries {
            b[i] = b[i] - v * r[q];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::linalg::RealLu;
    use nalgebra::{Complex, DMatrix};

    /// A random bordered matrix: border {0, 3}, blocks [1,5], [2,2], [4,6].
    fn sample(seed: u64) -> (DMatrix<f64>, Structure) {
        let n = 7;
        let s = Structure {
            border: vec![0, 3],
            blocks: vec![[1, 5], [2, 2], [4, 6]],
        };
        let mut x = seed;
        let mut rnd = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut m = DMatrix::zeros(n, n);
        let in_block = |i: usize, j: usize| {
            s.blocks
                .iter()
                .any(|&[a, b]| (i == a || i == b) && (j == a || j == b))
        };
        for i in 0..n {
            for j in 0..n {
                if s.border.contains(&i) || s.border.contains(&j) || in_block(i, j) {
                    m[(i, j)] = rnd();
                }
            }
            m[(i, i)] += 3.0;
        }
        (m, s)
    }

    #[test]
    fn matches_dense_lu_real_and_complex() {
        for seed in 1..20 {
            let (m, s) = sample(seed);
            assert!(s.is_valid(7));
            let n = 7;
            let flat: Vec<f64> = (0..n * n).map(|k| m[(k / n, k % n)]).collect();
            let mut lu = BorderedLu::new(n, s.clone());
            lu.factor(&flat).unwrap();
            let mut dense = RealLu::new(n);
            dense.factor(&m).unwrap();
            let b: Vec<f64> = (0..n).map(|i| i as f64 - 2.0).collect();
            let (mut x1, mut x2) = (b.clone(), b.clone());
            lu.solve_in_place(&mut x1);
            dense.solve_in_place(&mut x2);
            for i in 0..n {
                assert!((x1[i] - x2[i]).abs() < 1e-12, "{x1:?} vs {x2:?}");
            }
            let shift = Complex::new(1.5, -0.7);
            let cflat: Vec<Complex<f64>> = flat
                .iter()
                .enumerate()
                .map(|(k, v)| {
                    Complex::new(-v, 0.0)
                        + if k % (n + 1) == 0 {
                            shift
                        } else {
                            Complex::new(0.0, 0.0)
                        }
                })
                .collect();
            let mut clu = BorderedLu::new(n, s);
            clu.factor(&cflat).unwrap();
            let mut cb: Vec<Complex<f64>> = b.iter().map(|v| Complex::new(*v, 1.0)).collect();
            let orig = cb.clone();
            clu.solve_in_place(&mut cb);
            // Residual of the complex system.
            for i in 0..n {
                let mut s = Complex::new(0.0, 0.0);
                for j in 0..n {
                    s += cflat[i * n + j] * cb[j];
                }
                assert!((s - orig[i]).norm() < 1e-12);
            }
        }
    }

    /// Structural zeros as in the ankle's matrix (an activation-like row with no fibre or
    /// border entry, a block row without one border column, a border row with no couplings)
    /// are skipped by the factors, not mistaken for values.
    #[test]
    fn structural_zeros_match_dense_lu() {
        for seed in 1..20 {
            let (mut m, s) = sample(seed);
            let n = 7;
            // Block [1, 5]: row 5 depends on itself only.
            m[(5, 1)] = 0.0;
            m[(5, 0)] = 0.0;
            m[(5, 3)] = 0.0;
            // Block [2, 2] does not depend on border unknown 0.
            m[(2, 0)] = 0.0;
            // Border row 0 couples to no block.
            for j in [1, 2, 4, 5, 6] {
                m[(0, j)] = 0.0;
            }
            let flat: Vec<f64> = (0..n * n).map(|k| m[(k / n, k % n)]).collect();
            let mut lu = BorderedLu::new(n, s);
            lu.factor(&flat).unwrap();
            let mut dense = RealLu::new(n);
            dense.factor(&m).unwrap();
            let b: Vec<f64> = (0..n).map(|i| 1.0 + i as f64 * 0.5).collect();
            let (mut x1, mut x2) = (b.clone(), b.clone());
            lu.solve_in_place(&mut x1);
            dense.solve_in_place(&mut x2);
            for i in 0..n {
                assert!((x1[i] - x2[i]).abs() < 1e-12, "{x1:?} vs {x2:?}");
            }
        }
    }

    /// With no border the matrix is block diagonal (a prescribed motion's).
    #[test]
    fn empty_border_is_block_diagonal() {
        let s = Structure {
            border: vec![],
            blocks: vec![[0, 2], [1, 1]],
        };
        assert!(s.is_valid(3));
        #[rustfmt::skip]
        let a = [2.0, 0.0, 0.5,
                 0.0, 4.0, 0.0,
                 -1.0, 0.0, 3.0];
        let mut lu = BorderedLu::new(3, s);
        lu.factor(&a).unwrap();
        let mut x = [1.0, 2.0, 3.0];
        lu.solve_in_place(&mut x);
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| a[i * 3 + j] * x[j]).sum();
            assert!((r - [1.0, 2.0, 3.0][i]).abs() < 1e-14);
        }
    }

    #[test]
    fn invalid_structures_are_rejected() {
        let s = Structure {
            border: vec![0],
            blocks: vec![[1, 1]],
        };
        assert!(!s.is_valid(3));
        let s = Structure {
            border: vec![0],
            blocks: vec![[1, 1], [1, 2]],
        };
        assert!(!s.is_valid(3));
    }
}
