//! Singularity-robust right pseudoinverses of wide matrices given as column blocks.
//!
//! For M = (M_1 M_2 M_3) with σ rows, the Gram matrix G = Σ M_i M_iᵀ (σ × σ) is diagonalised
//! (Householder tridiagonalisation and implicit QL, [`symmetric_eigen`]), G = U Λ Uᵀ, and
//! M† y = Mᵀ (G + Δ)⁻¹ y with Δ = U diag(δ_i) Uᵀ:
//! - numerical filtering (Maciejewski and Klein, the paper's \[17\]): damping only along the
//!   singular directions whose singular value σ_i = sqrt(λ_i) is below `epsilon`, growing as it
//!   falls, δ_i = λ_max² (1 − (σ_i/ε)²). With one small singular value (the usual case) this is
//!   exactly their filter on the smallest singular direction;
//! - damped least squares: δ_i = λ² for every direction.
//!
//! Working on the σ × σ Gram matrix keeps everything fixed-size and allocation-free.

use crate::sqrt::sqrt;
use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OMatrix, OVector, RealField, U1};

/// How a pseudoinverse is regularised near singularities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Regularization<T> {
    /// Numerical filtering: damping `lambda_max²` at σ = 0, fading to none at σ = `epsilon`.
    Filtering {
        /// σ below which the filter damps.
        epsilon: T,
        /// Damping factor at σ = 0.
        lambda_max: T,
    },
    /// Damped least squares with a constant damping factor.
    Damped {
        /// The damping factor λ.
        lambda: T,
    },
}

impl<T: RealField + Copy> Regularization<T> {
    /// The largest gain σ/(σ² + δ(σ)) of the regularised inverse over every singular value
    /// σ ≥ 0: ‖M† y‖ ≤ gain_bound · ‖y‖ however close M is to losing rank.
    ///
    /// Filtering: for σ ≥ ε the gain is 1/σ ≤ 1/ε. Below ε it is σ/(aσ² + λ²) with
    /// a = 1 − λ²/ε²; if a ≤ 0 it grows up to ε (gain 1/ε), otherwise it peaks at σ* = λ/√a
    /// with gain 1/(2λ√a) when σ* < ε. Damped least squares: σ/(σ² + λ²) ≤ 1/(2λ).
    pub fn gain_bound(&self) -> T {
        let two: T = nalgebra::convert(2.0);
        match *self {
            Regularization::Filtering { epsilon, lambda_max } => {
                let a = T::one() - (lambda_max * lambda_max) / (epsilon * epsilon);
                let edge = T::one() / epsilon;
                if a > T::zero() && lambda_max / sqrt(a) < epsilon {
                    edge.max(T::one() / (two * lambda_max * sqrt(a)))
                } else {
                    edge
                }
            }
            Regularization::Damped { lambda } => T::one() / (two * lambda),
        }
    }
}

/// Facts about one inversion, reported with every control step. Only what the inversion
/// computed anyway is stored; σ_min and sqrt(det) are derived on demand, so a control step
/// that does not look at them pays nothing for them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InversionReport<T> {
    /// σ_min², or for a 2×2 Gram matrix its half trace, from which σ_min² follows.
    smallest: T,
    half_trace: bool,
    /// det M Mᵀ, the product of the squared singular values.
    gram_det: T,
    /// Whether damping changed the inverse.
    pub filtered: bool,
}

impl<T: RealField + Copy> InversionReport<T> {
    /// The report of a step that did not invert anything.
    pub fn none() -> Self {
        InversionReport { smallest: T::zero(), half_trace: false, gram_det: T::zero(), filtered: false }
    }

    /// σ_min², the smallest eigenvalue of M Mᵀ.
    pub fn sigma_min_squared(&self) -> T {
        if !self.half_trace {
            return self.smallest.max(T::zero());
        }
        // λ_min = det / λ_max, λ_max = m + sqrt(m² − det): no cancellation when λ_min is small.
        let m = self.smallest;
        let large = m + sqrt((m * m - self.gram_det).max(T::zero()));
        if large > T::zero() {
            (self.gram_det / large).max(T::zero())
        } else {
            T::zero()
        }
    }

    /// Smallest singular value of M.
    pub fn sigma_min(&self) -> T {
        sqrt(self.sigma_min_squared())
    }

    /// det M Mᵀ.
    pub fn gram_det(&self) -> T {
        self.gram_det.max(T::zero())
    }

    /// sqrt(det M Mᵀ), the product of the singular values.
    pub fn sqrt_det(&self) -> T {
        sqrt(self.gram_det())
    }
}

/// The regularised inverse of a Gram matrix: apply with [`GramInverse::solve`].
pub struct GramInverse<T: RealField + Copy, N: Dim>
where
    DefaultAllocator: Allocator<N, N>,
{
    inverse: OMatrix<T, N, N>,
    /// What the inversion did: σ_min, sqrt(det), whether it filtered.
    pub report: InversionReport<T>,
}

/// Eigen-decomposition of a symmetric matrix: (values, vectors), m = V diag(values) Vᵀ with
/// V orthogonal. Householder reduction to tridiagonal form, then the implicit QL method with
/// Wilkinson shifts (the EISPACK procedures tred2 and tql2): about 9 n³ operations, against the
/// 20–40 n³ of cyclic Jacobi sweeps. Each eigenvalue gets at most 30 QL iterations, so it
/// always terminates, also on NaN (which it passes on); the eigenvalues come unordered.
pub fn symmetric_eigen<T: RealField + Copy, N: Dim>(m: &OMatrix<T, N, N>) -> (OVector<T, N>, OMatrix<T, N, N>)
where
    DefaultAllocator: Allocator<N, N> + Allocator<N>,
{
    let (dim, _) = m.shape_generic();
    let n = dim.value();
    let mut v = m.clone();
    let mut d = OVector::<T, N>::zeros_generic(dim, U1);
    let mut e = OVector::<T, N>::zeros_generic(dim, U1);
    if n == 0 {
        return (d, v);
    }
    tridiagonalize(&mut v, &mut d, &mut e);
    tridiagonal_ql(&mut v, &mut d, &mut e);
    (d, v)
}

/// sqrt(a² + b²) without overflow or underflow in the squares.
fn hypot<T: RealField + Copy>(a: T, b: T) -> T {
    let (a, b) = (a.abs(), b.abs());
    let (big, small) = if a > b { (a, b) } else { (b, a) };
    if big == T::zero() {
        return T::zero();
    }
    let r = small / big;
    big * sqrt(T::one() + r * r)
}

/// Householder reduction of the symmetric `v` (n ≥ 1) to tridiagonal form: the diagonal in
/// `d`, the subdiagonal in `e[1..]`, and `v` overwritten with the orthogonal transformation.
fn tridiagonalize<T: RealField + Copy, N: Dim>(v: &mut OMatrix<T, N, N>, d: &mut OVector<T, N>, e: &mut OVector<T, N>)
where
    DefaultAllocator: Allocator<N, N> + Allocator<N>,
{
    let n = d.len();
    for j in 0..n {
        d[j] = v[(n - 1, j)];
    }
    for i in (1..n).rev() {
        // Scale to avoid under/overflow.
        let mut scale = T::zero();
        let mut h = T::zero();
        for k in 0..i {
            scale += d[k].abs();
        }
        if scale == T::zero() {
            e[i] = d[i - 1];
            for j in 0..i {
                d[j] = v[(i - 1, j)];
                v[(i, j)] = T::zero();
                v[(j, i)] = T::zero();
            }
        } else {
            // The Householder vector.
            for k in 0..i {
                d[k] /= scale;
                h += d[k] * d[k];
            }
            let mut f = d[i - 1];
            let mut g = sqrt(h);
            if f > T::zero() {
                g = -g;
            }
            e[i] = scale * g;
            h -= f * g;
            d[i - 1] = f - g;
            for j in 0..i {
                e[j] = T::zero();
            }
            // Apply the similarity transformation to the remaining columns.
            for j in 0..i {
                f = d[j];
                v[(j, i)] = f;
                g = e[j] + v[(j, j)] * f;
                for k in j + 1..i {
                    g += v[(k, j)] * d[k];
                    e[k] += v[(k, j)] * f;
                }
                e[j] = g;
            }
            f = T::zero();
            for j in 0..i {
                e[j] /= h;
                f += e[j] * d[j];
            }
            let hh = f / (h + h);
            for j in 0..i {
                e[j] -= hh * d[j];
            }
            for j in 0..i {
                f = d[j];
                g = e[j];
                for k in j..i {
                    v[(k, j)] -= f * e[k] + g * d[k];
                }
                d[j] = v[(i - 1, j)];
                v[(i, j)] = T::zero();
            }
        }
        d[i] = h;
    }
    // Accumulate the transformations.
    for i in 0..n - 1 {
        v[(n - 1, i)] = v[(i, i)];
        v[(i, i)] = T::one();
        let h = d[i + 1];
        if h != T::zero() {
            for k in 0..=i {
                d[k] = v[(k, i + 1)] / h;
            }
            for j in 0..=i {
                let mut g = T::zero();
                for k in 0..=i {
                    g += v[(k, i + 1)] * v[(k, j)];
                }
                for k in 0..=i {
                    v[(k, j)] -= g * d[k];
                }
            }
        }
        for k in 0..=i {
            v[(k, i + 1)] = T::zero();
        }
    }
    for j in 0..n {
        d[j] = v[(n - 1, j)];
        v[(n - 1, j)] = T::zero();
    }
    v[(n - 1, n - 1)] = T::one();
    e[0] = T::zero();
}

/// The implicit QL method on the tridiagonal (d, e[1..]) from [`tridiagonalize`]: the
/// eigenvalues into `d`, the eigenvectors accumulated into `v`.
fn tridiagonal_ql<T: RealField + Copy, N: Dim>(v: &mut OMatrix<T, N, N>, d: &mut OVector<T, N>, e: &mut OVector<T, N>)
where
    DefaultAllocator: Allocator<N, N> + Allocator<N>,
{
    let n = d.len();
    for i in 1..n {
        e[i - 1] = e[i];
    }
    e[n - 1] = T::zero();
    let two: T = nalgebra::convert(2.0);
    let eps = T::default_epsilon();
    let mut f = T::zero();
    let mut tst1 = T::zero();
    for l in 0..n {
        // The first negligible subdiagonal element at or after l (e[n − 1] is zero).
        tst1 = tst1.max(d[l].abs() + e[l].abs());
        let mut m = l;
        while m + 1 < n && e[m].abs() > eps * tst1 {
            m += 1;
        }
        if m > l {
            for _ in 0..30 {
                // The implicit shift.
                let g = d[l];
                let mut p = (d[l + 1] - g) / (two * e[l]);
                let mut r = hypot(p, T::one());
                if p < T::zero() {
                    r = -r;
                }
                d[l] = e[l] / (p + r);
                d[l + 1] = e[l] * (p + r);
                let dl1 = d[l + 1];
                let mut h = g - d[l];
                for i in l + 2..n {
                    d[i] -= h;
                }
                f += h;
                // The implicit QL transformation.
                p = d[m];
                let (mut c, mut c2, mut c3) = (T::one(), T::one(), T::one());
                let el1 = e[l + 1];
                let (mut s, mut s2) = (T::zero(), T::zero());
                for i in (l..m).rev() {
                    c3 = c2;
                    c2 = c;
                    s2 = s;
                    let g = c * e[i];
                    h = c * p;
                    r = hypot(p, e[i]);
                    e[i + 1] = s * r;
                    s = e[i] / r;
                    c = p / r;
                    p = c * d[i] - s * g;
                    d[i + 1] = h + s * (c * g + s * d[i]);
                    for k in 0..n {
                        let vk = v[(k, i + 1)];
                        v[(k, i + 1)] = s * v[(k, i)] + c * vk;
                        v[(k, i)] = c * v[(k, i)] - s * vk;
                    }
                }
                p = -s * s2 * c3 * el1 * e[l] / dl1;
                e[l] = s * p;
                d[l] = c * p;
                if e[l].abs() <= eps * tst1 || !e[l].is_finite() {
                    break;
                }
            }
        }
        d[l] += f;
        e[l] = T::zero();
    }
}

/// The damping δ(σ) that `reg` adds along a singular direction with singular value σ.
fn damping<T: RealField + Copy>(reg: Regularization<T>, sigma: T) -> T {
    damping_squared(reg, sigma * sigma)
}

/// δ as a function of σ²: λ_max² (1 − σ²/ε²) below ε, no square root needed.
fn damping_squared<T: RealField + Copy>(reg: Regularization<T>, sigma2: T) -> T {
    match reg {
        Regularization::Filtering { epsilon, lambda_max } if sigma2 < epsilon * epsilon => {
            lambda_max * lambda_max * (T::one() - sigma2 / (epsilon * epsilon))
        }
        Regularization::Filtering { .. } => T::zero(),
        Regularization::Damped { lambda } => lambda * lambda,
    }
}

impl<T: RealField + Copy, N: Dim> GramInverse<T, N>
where
    DefaultAllocator: Allocator<N, N> + Allocator<N>,
{
    /// Regularised inverse of the Gram matrix `gram` = M Mᵀ.
    #[inline]
    pub fn new(gram: &OMatrix<T, N, N>, reg: Regularization<T>) -> Self {
        let (dim, _) = gram.shape_generic();
        if dim.value() == 2 {
            return Self::closed_form_2(gram, reg);
        }
        let (values, vectors) = symmetric_eigen(gram);
        // Rounding can leave eigenvalues of a PSD matrix slightly negative.
        let values = values.map(|l| l.max(T::zero()));
        let mut inverse_values = OVector::<T, N>::zeros_generic(dim, U1);
        let mut filtered = false;
        let mut smallest = T::max_value().unwrap_or(T::one());
        let mut det = T::one();
        for i in 0..dim.value() {
            let sigma = sqrt(values[i]);
            smallest = smallest.min(values[i]);
            det *= values[i];
            let delta = damping(reg, sigma);
            filtered |= delta > T::zero();
            let d = values[i] + delta;
            inverse_values[i] = if d > T::zero() { T::one() / d } else { T::zero() };
        }
        let inverse = &vectors * OMatrix::from_diagonal(&inverse_values) * vectors.transpose();
        GramInverse { inverse, report: InversionReport { smallest, half_trace: false, gram_det: det, filtered } }
    }

    /// The 2×2 case (planar tasks) in closed form, without iterations or trigonometry:
    /// eigenvalues (a+c)/2 ± sqrt(((a−c)/2)² + b²), the eigenvector of the smaller one from a
    /// row of G − λI, and the inverse of G + Δ by the 2×2 formula.
    #[inline]
    fn closed_form_2(gram: &OMatrix<T, N, N>, reg: Regularization<T>) -> Self {
        let half: T = nalgebra::convert(0.5);
        let (a, b, c) = (gram[(0, 0)], gram[(0, 1)], gram[(1, 1)]);
        let mean = (a + c) * half;
        let gram_det = a * c - b * b;
        // Both eigenvalues are at least ε² iff G − ε² I has a non-negative trace and
        // determinant: then filtering cannot engage, and no square root is needed.
        let clear = match reg {
            Regularization::Filtering { epsilon, .. } => {
                let e2 = epsilon * epsilon;
                let (p, r) = (a - e2, c - e2);
                p + r >= T::zero() && p * r - b * b >= T::zero()
            }
            Regularization::Damped { .. } => false,
        };
        let (g00, g01, g11, filtered) = if clear { (a, b, c, false) } else { Self::damped_2(a, b, c, mean, reg) };
        let det = g00 * g11 - g01 * g01;
        let (dim, _) = gram.shape_generic();
        let mut inverse = OMatrix::<T, N, N>::zeros_generic(dim, dim);
        if det > T::zero() {
            let r = T::one() / det;
            inverse[(0, 0)] = g11 * r;
            inverse[(0, 1)] = -g01 * r;
            inverse[(1, 0)] = -g01 * r;
            inverse[(1, 1)] = g00 * r;
        }
        let report = InversionReport { smallest: mean, half_trace: true, gram_det, filtered };
        GramInverse { inverse, report }
    }

    /// G + Δ for a 2×2 Gram matrix (a, b; b, c), and whether Δ ≠ 0.
    fn damped_2(a: T, b: T, c: T, mean: T, reg: Regularization<T>) -> (T, T, T, bool) {
        let half: T = nalgebra::convert(0.5);
        let radius = sqrt((a - c) * half * ((a - c) * half) + b * b);
        let (small, large) = ((mean - radius).max(T::zero()), (mean + radius).max(T::zero()));
        let (d_small, d_large) = (damping_squared(reg, small), damping_squared(reg, large));
        let filtered = d_small > T::zero() || d_large > T::zero();
        // G + Δ = G + d_small v vᵀ + d_large w wᵀ with (v, w) the eigenvectors. Both terms
        // together are d_large I + (d_small − d_large) v vᵀ.
        let (mut g00, mut g01, mut g11) = (a + d_large, b, c + d_large);
        if d_small != d_large {
            // v is orthogonal to the better-conditioned row of G − λ_small I.
            let (r0, r1) = ((a - small, b), (b, c - small));
            let (vx, vy) =
                if r0.0 * r0.0 + r0.1 * r0.1 >= r1.0 * r1.0 + r1.1 * r1.1 { (-r0.1, r0.0) } else { (-r1.1, r1.0) };
            let norm2 = vx * vx + vy * vy;
            let (vx, vy) = if norm2 > T::zero() {
                let n = sqrt(norm2);
                (vx / n, vy / n)
            } else {
                (T::one(), T::zero())
            };
            let k = d_small - d_large;
            g00 += k * vx * vx;
            g01 += k * vx * vy;
            g11 += k * vy * vy;
        }
        (g00, g01, g11, filtered)
    }

    /// (G + Δ)⁻¹ y.
    pub fn solve(&self, y: &OVector<T, N>) -> OVector<T, N> {
        &self.inverse * y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix3, Vector2};

    #[test]
    fn the_gain_bound_holds_for_every_singular_value() {
        for reg in [
            Regularization::Filtering { epsilon: 0.2, lambda_max: 0.2 },
            Regularization::Filtering { epsilon: 0.2, lambda_max: 0.05 },
            Regularization::Filtering { epsilon: 0.1, lambda_max: 0.5 },
            Regularization::Damped { lambda: 0.1 },
        ] {
            let bound = reg.gain_bound();
            let mut worst: f64 = 0.0;
            for k in 0..=20000 {
                let sigma = k as f64 * 1e-4;
                let g = GramInverse::new(&Matrix2::new(sigma * sigma, 0.0, 0.0, 1.0), reg);
                // Gain along the first direction: σ · (σ² + δ)⁻¹.
                worst = worst.max(sigma * g.solve(&Vector2::new(1.0, 0.0))[0]);
            }
            assert!(worst <= bound * (1.0 + 1e-12), "{reg:?}: gain {worst} above bound {bound}");
            assert!(worst >= bound * 0.999, "{reg:?}: bound {bound} not tight (gain {worst})");
        }
    }

    #[test]
    fn the_closed_form_2x2_agrees_with_the_eigen_decomposition() {
        // Compare with the general path, written out here on the eigen-decomposition.
        let regs = [
            Regularization::Filtering { epsilon: 0.2, lambda_max: 0.2 },
            Regularization::Filtering { epsilon: 2.0, lambda_max: 0.3 },
            Regularization::Damped { lambda: 0.1 },
        ];
        let mut s = 1u64;
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for k in 0..2000 {
            let m = nalgebra::Matrix2x3::from_fn(|_, _| next()) * if k % 3 == 0 { 0.05 } else { 1.0 };
            let g = m * m.transpose();
            for reg in regs {
                let fast = GramInverse::new(&g, reg);
                let (values, vectors) = symmetric_eigen(&g);
                let inv_values = values.map(|l| {
                    let l = l.max(0.0);
                    let d = l + damping(reg, nalgebra::ComplexField::sqrt(l));
                    if d > 0.0 {
                        1.0 / d
                    } else {
                        0.0
                    }
                });
                let slow = vectors * Matrix2::from_diagonal(&inv_values) * vectors.transpose();
                assert!((fast.inverse - slow).norm() <= 1e-9 * slow.norm().max(1.0), "{g} {reg:?}");
                let smallest = values.min().max(0.0);
                assert!((fast.report.sigma_min() - nalgebra::ComplexField::sqrt(smallest)).abs() < 1e-7);
            }
        }
    }

    /// `m` diagonalised: V diag(λ) Vᵀ = m, V orthogonal, and λ (sorted) nalgebra's eigenvalues.
    fn check_eigen<const N: usize>(m: &nalgebra::SMatrix<f64, N, N>, reference: &[f64]) {
        let (values, vectors) = symmetric_eigen(m);
        let scale = m.norm().max(1e-300);
        let rebuilt = vectors * nalgebra::SMatrix::<f64, N, N>::from_diagonal(&values) * vectors.transpose();
        assert!((rebuilt - m).norm() <= 1e-13 * scale, "{m}: rebuilt {rebuilt}");
        let identity = nalgebra::SMatrix::<f64, N, N>::identity();
        assert!((vectors.transpose() * vectors - identity).norm() <= 1e-13, "{m}: not orthogonal");
        let mut ours: [f64; N] = values.into();
        let mut theirs = reference.to_vec();
        ours.sort_by(f64::total_cmp);
        theirs.sort_by(f64::total_cmp);
        assert_eq!(theirs.len(), N);
        for (a, b) in ours.iter().zip(&theirs) {
            assert!((a - b).abs() <= 1e-13 * scale, "{m}: eigenvalues {ours:?} against {theirs:?}");
        }
    }

    #[test]
    fn the_eigen_decomposition_holds_for_every_size_and_for_degenerate_matrices() {
        // nalgebra's own eigenvalues as the reference.
        macro_rules! check {
            ($m:expr) => {{
                let m = $m;
                check_eigen(&m, nalgebra::SymmetricEigen::new(m).eigenvalues.as_slice());
            }};
        }
        let mut s = 5u64;
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..300 {
            // Symmetric of each size, Gram matrices of full and of deficient rank.
            let a = nalgebra::SMatrix::<f64, 7, 7>::from_fn(|_, _| next());
            check!(a + a.transpose());
            let b = nalgebra::SMatrix::<f64, 6, 9>::from_fn(|_, _| next());
            check!(b * b.transpose());
            let c = nalgebra::SMatrix::<f64, 6, 3>::from_fn(|_, _| next());
            check!(c * c.transpose());
            let d = nalgebra::SMatrix::<f64, 3, 3>::from_fn(|_, _| next());
            check!(d * d.transpose() * 1e-9);
            check!(nalgebra::SMatrix::<f64, 1, 1>::new(next()));
            let e = nalgebra::SMatrix::<f64, 4, 4>::from_fn(|_, _| next());
            check!(e + e.transpose());
        }
        check!(nalgebra::SMatrix::<f64, 5, 5>::zeros());
        check!(nalgebra::SMatrix::<f64, 6, 6>::identity());
        check!(Matrix3::from_diagonal(&nalgebra::Vector3::new(2.0, 2.0, -1.0)));
        // Already tridiagonal, and a repeated eigenvalue off the diagonal.
        check!(Matrix3::new(2.0, 1.0, 0.0, 1.0, 2.0, 1.0, 0.0, 1.0, 2.0));
        check!(Matrix3::new(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0));
        // NaN comes out as NaN, and the decomposition ends.
        let (values, _) = symmetric_eigen(&Matrix3::new(1.0, f64::NAN, 0.0, f64::NAN, 1.0, 0.0, 0.0, 0.0, 1.0));
        assert!(values.iter().any(|v| v.is_nan()));
    }

    #[test]
    fn a_small_symmetric_matrix_is_diagonalised() {
        let m = Matrix3::new(4.0, 1.0, -2.0, 1.0, 3.0, 0.5, -2.0, 0.5, 5.0);
        let (values, vectors) = symmetric_eigen(&m);
        let rebuilt = vectors * Matrix3::from_diagonal(&values) * vectors.transpose();
        assert!((rebuilt - m).norm() < 1e-12);
        assert!((vectors.transpose() * vectors - Matrix3::identity()).norm() < 1e-12);
    }

    #[test]
    fn without_damping_it_is_the_inverse_and_filtering_only_acts_below_epsilon() {
        let g = Matrix2::new(2.0, 0.5, 0.5, 1.0);
        let y = Vector2::new(0.3, -0.7);
        let exact = g.try_inverse().unwrap() * y;
        let plain = GramInverse::new(&g, Regularization::Filtering { epsilon: 0.1, lambda_max: 0.5 });
        assert!(!plain.report.filtered && (plain.solve(&y) - exact).norm() < 1e-12);
        let det: f64 = g.determinant();
        assert!((plain.report.sqrt_det() - nalgebra::ComplexField::sqrt(det)).abs() < 1e-12);
        // A rank-one Gram matrix: the smallest singular value is 0, damping is λ_max².
        let singular = Matrix2::new(1.0, 1.0, 1.0, 1.0);
        let f = GramInverse::new(&singular, Regularization::Filtering { epsilon: 0.1, lambda_max: 0.5 });
        assert!(f.report.filtered && f.report.sigma_min() < 1e-8);
        let s = f.solve(&Vector2::new(1.0, -1.0));
        // Along the null direction (1, -1)/√2 the inverse is 1/λ_max² = 4: bounded.
        assert!((s - Vector2::new(4.0, -4.0)).norm() < 1e-9, "{s}");
        let d = GramInverse::new(&singular, Regularization::Damped { lambda: 0.5 });
        assert!(d.report.filtered && (d.solve(&Vector2::new(1.0, -1.0)) - Vector2::new(4.0, -4.0)).norm() < 1e-9);
    }
}
