//! Preconditioned conjugate gradients for the pressure equation.
//!
//! The pressure system of [`solver`](super::solver) is a symmetric,
//! strictly diagonally dominant M-matrix with at most six off-diagonal
//! entries per row (one per face), so it is stored as fixed-width rows and
//! solved by CG with an incomplete-Cholesky IC(0)
//! preconditioner (the reference code's choice, docs/spec/physics.md §2.2). Written
//! here rather than taken from a sparse crate because the matrix changes
//! every gas step (a direct factorisation would be redone each time), the
//! stencil is fixed-width, and the loops are sequential so the result is
//! bitwise the same for any thread count; the whole solver is a page.

/// Row-stored symmetric matrix with at most [`WIDTH`] off-diagonals per row.
#[derive(Debug, Default, Clone)]
pub struct StencilMatrix {
    pub diag: Vec<f64>,
    /// Column of each off-diagonal (u32::MAX = unused slot).
    pub col: Vec<[u32; WIDTH]>,
    /// Off-diagonal values (the matrix entry is −coef).
    pub coef: Vec<[f64; WIDTH]>,
}

/// Off-diagonal slots per row.
pub const WIDTH: usize = 6;

/// Outcome of one solve.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolveReport {
    pub iterations: u32,
    /// Max-norm of the final residual.
    pub residual: f64,
    /// Max-norm of the initial residual.
    pub initial_residual: f64,
    pub converged: bool,
}

impl StencilMatrix {
    pub fn clear(&mut self) {
        self.diag.clear();
        self.col.clear();
        self.coef.clear();
    }

    pub fn len(&self) -> usize {
        self.diag.len()
    }

    pub fn is_empty(&self) -> bool {
        self.diag.is_empty()
    }

    /// y = A x.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        for r in 0..self.len() {
            let mut s = self.diag[r] * x[r];
            for k in 0..WIDTH {
                let c = self.col[r][k];
                if c != u32::MAX {
                    s -= self.coef[r][k] * x[c as usize];
                }
            }
            y[r] = s;
        }
    }
}

/// Scratch vectors and the IC(0) factor, kept between solves.
#[derive(Debug, Default, Clone)]
pub struct Pcg {
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    /// IC(0) pivots: the preconditioner is (L D⁻¹ Lᵀ) with L's diagonal
    /// `piv` and L's off-diagonals the matrix's lower part.
    piv: Vec<f64>,
}

impl Pcg {
    /// IC(0) of a 5/7-point M-matrix reduces to modified pivots
    /// d_i = a_ii − Σ_{j<i, j~i} a_ij² / d_j (no fill-in).
    fn factor(&mut self, a: &StencilMatrix) {
        let n = a.len();
        self.piv.clear();
        self.piv.resize(n, 0.0);
        for i in 0..n {
            let mut d = a.diag[i];
            for k in 0..WIDTH {
                let j = a.col[i][k];
                if j != u32::MAX && (j as usize) < i {
                    let c = a.coef[i][k];
                    d -= c * c / self.piv[j as usize];
                }
            }
            // Diagonal dominance keeps d > 0; guard against round-off.
            self.piv[i] = d.max(1e-300 * a.diag[i].abs()).max(f64::MIN_POSITIVE);
        }
    }

    /// z = M⁻¹ r with M = (D + L) D⁻¹ (D + Lᵀ), L the strict lower part.
    fn precondition(&mut self, a: &StencilMatrix) {
        let n = a.len();
        // Forward: (D + L) y = r.
        for i in 0..n {
            let mut s = self.r[i];
            for k in 0..WIDTH {
                let j = a.col[i][k];
                if j != u32::MAX && (j as usize) < i {
                    s += a.coef[i][k] * self.z[j as usize];
                }
            }
            self.z[i] = s / self.piv[i];
        }
        // Backward: (D + Lᵀ) z = D y.
        for i in (0..n).rev() {
            let mut s = 0.0;
            for k in 0..WIDTH {
                let j = a.col[i][k];
                if j != u32::MAX && (j as usize) > i {
                    s += a.coef[i][k] * self.z[j as usize];
                }
            }
            self.z[i] += s / self.piv[i];
        }
    }

    /// Solve A x = b from x = 0 until ‖r‖∞ ≤ max(rtol ‖b‖∞, atol) or
    /// `max_iter` iterations.
    pub fn solve(
        &mut self,
        a: &StencilMatrix,
        b: &[f64],
        x: &mut [f64],
        rtol: f64,
        atol: f64,
        max_iter: u32,
    ) -> SolveReport {
        let n = a.len();
        for v in [&mut self.r, &mut self.z, &mut self.p, &mut self.q] {
            v.clear();
            v.resize(n, 0.0);
        }
        x[..n].fill(0.0);
        self.r.copy_from_slice(&b[..n]);
        let norm = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let r0 = norm(&self.r);
        let tol = (rtol * r0).max(atol);
        let mut rep = SolveReport {
            iterations: 0,
            residual: r0,
            initial_residual: r0,
            converged: r0 <= tol,
        };
        if rep.converged || n == 0 {
            rep.converged = true;
            return rep;
        }
        self.factor(a);
        self.precondition(a);
        self.p.copy_from_slice(&self.z);
        let mut rz = dot(&self.r, &self.z);
        for it in 1..=max_iter {
            a.apply(&self.p, &mut self.q);
            let pq = dot(&self.p, &self.q);
            if pq <= 0.0 {
                break;
            }
            let alpha = rz / pq;
            for ((xi, ri), (pi, qi)) in x[..n]
                .iter_mut()
                .zip(self.r.iter_mut())
                .zip(self.p.iter().zip(&self.q))
            {
                *xi += alpha * pi;
                *ri -= alpha * qi;
            }
            rep.iterations = it;
            rep.residual = norm(&self.r);
            if rep.residual <= tol {
                rep.converged = true;
                break;
            }
            self.precondition(a);
            let rz_new = dot(&self.r, &self.z);
            let beta = rz_new / rz;
            rz = rz_new;
            for (pi, zi) in self.p.iter_mut().zip(&self.z) {
                *pi = zi + beta * *pi;
            }
        }
        rep
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1-D Dirichlet Laplacian plus a mass term: the CG solution
    /// satisfies A x = b to the requested tolerance, and x matches a dense
    /// Gaussian elimination of the same system (1e-10).
    #[test]
    fn solves_a_laplacian() {
        let n = 40;
        let mut a = StencilMatrix::default();
        for i in 0..n {
            let mut col = [u32::MAX; WIDTH];
            let mut coef = [0.0; WIDTH];
            let mut k = 0;
            if i > 0 {
                col[k] = (i - 1) as u32;
                coef[k] = 50.0;
                k += 1;
            }
            if i + 1 < n {
                col[k] = (i + 1) as u32;
                coef[k] = 50.0;
            }
            a.diag.push(0.5 + 100.0);
            a.col.push(col);
            a.coef.push(coef);
        }
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
        let mut x = vec![0.0; n];
        let rep = Pcg::default().solve(&a, &b, &mut x, 1e-13, 0.0, 1000);
        assert!(rep.converged, "{rep:?}");
        let mut y = vec![0.0; n];
        a.apply(&x, &mut y);
        for i in 0..n {
            assert!((y[i] - b[i]).abs() < 1e-12);
        }
        // Dense elimination (Thomas algorithm) for comparison.
        let mut c = vec![0.0; n];
        let mut d = vec![0.0; n];
        for i in 0..n {
            let lower = if i > 0 { -50.0 } else { 0.0 };
            let denom = a.diag[i] - lower * if i > 0 { c[i - 1] } else { 0.0 };
            c[i] = -50.0 / denom;
            d[i] = (b[i] - lower * if i > 0 { d[i - 1] } else { 0.0 }) / denom;
        }
        let mut xd = vec![0.0; n];
        for i in (0..n).rev() {
            xd[i] = d[i] - c[i] * if i + 1 < n { xd[i + 1] } else { 0.0 };
        }
        for i in 0..n {
            assert!((x[i] - xd[i]).abs() < 1e-10, "{i}: {} vs {}", x[i], xd[i]);
        }
    }
}
