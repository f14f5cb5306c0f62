//! A careful hand-written implementation of car_2r's objects on nalgebra: the reference the
//! generated code must beat. Each angle's sin and cos come from one `sin_cos` (std), every
//! object is computed in the body frame and turned by R(θ) once, and b and ∇H are simplified
//! by hand (derivations below), not differentiated by a program.
//!
//! Body frame: the arm's tip P = (d + l1 c1 + l2 c12, l1 s1 + l2 s12), the heading rate
//! ω = v sin φ / l, the forward speed of the body frame's origin v cos φ.

use nmm::runtime::nalgebra::{Matrix2, Matrix2x1, Matrix2x4, SMatrix, SVector, Vector2};

/// l, d, l1, l2.
pub type Params = [f64; 4];

/// The configuration's trigonometry and the arm's geometry in the body frame.
struct Body {
    /// cos θ, sin θ.
    rotation: Matrix2<f64>,
    /// cos φ, sin φ.
    phi: (f64, f64),
    /// The tip P.
    tip: Vector2<f64>,
    /// The second link (l2 c12, l2 s12).
    link2: Vector2<f64>,
}

impl Body {
    #[inline(always)]
    fn new(q: &SVector<f64, 6>, k: &Params) -> Body {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let (st, ct) = q[4].sin_cos();
        let phi = q[5].sin_cos();
        let link2 = Vector2::new(k[3] * c12, k[3] * s12);
        let tip = Vector2::new(k[1] + k[2] * c1 + link2.x, k[2] * s1 + link2.y);
        Body { rotation: Matrix2::new(ct, -st, st, ct), phi: (phi.1, phi.0), tip, link2 }
    }

    /// ∂P/∂θ1 = (−P_y, P_x − d) and ∂P/∂θ2 = (−l2 s12, l2 c12).
    #[inline(always)]
    fn jm(&self, k: &Params) -> Matrix2<f64> {
        Matrix2::new(-self.tip.y, -self.link2.y, self.tip.x - k[1], self.link2.x)
    }

    /// J_p G_p per unit v: (cos φ, 0) + (sin φ / l) (−P_y, P_x).
    #[inline(always)]
    fn jpgp(&self, k: &Params) -> Vector2<f64> {
        let turn = self.phi.1 / k[0];
        Vector2::new(self.phi.0 - turn * self.tip.y, turn * self.tip.x)
    }

    /// ∂(J_p G_p)/∂φ per unit v: (−sin φ, 0) + (cos φ / l) (−P_y, P_x).
    #[inline(always)]
    fn djpgp_dphi(&self, k: &Params) -> Vector2<f64> {
        let turn = self.phi.0 / k[0];
        Vector2::new(-self.phi.1 - turn * self.tip.y, turn * self.tip.x)
    }

    /// b in the body frame. With Ṗ and P̈ the tip's velocity and acceleration from the arm
    /// alone (constant joint rates): b = P̈ + 2ω S Ṗ − ω² P + (0, ω v cos φ), S the rotation
    /// by π/2, from differentiating w = (v cos φ, 0) + ω S P + Ṗ once more.
    #[inline(always)]
    fn b(&self, u_m: &SVector<f64, 2>, v: f64, k: &Params) -> Vector2<f64> {
        let (r1, r12) = (u_m[0], u_m[0] + u_m[1]);
        let link1 = Vector2::new(self.tip.x - k[1] - self.link2.x, self.tip.y - self.link2.y);
        let p_dot = Vector2::new(-(link1.y * r1 + self.link2.y * r12), link1.x * r1 + self.link2.x * r12);
        let p_ddot = -(link1 * (r1 * r1) + self.link2 * (r12 * r12));
        let omega = v * self.phi.1 / k[0];
        let (twice, squared) = (2.0 * omega, omega * omega);
        Vector2::new(
            p_ddot.x - twice * p_dot.y - squared * self.tip.x,
            p_ddot.y + twice * p_dot.x - squared * self.tip.y + omega * v * self.phi.0,
        )
    }
}

/// t = (x, y) + R(θ) P.
#[inline]
pub fn f(q: &SVector<f64, 6>, k: &Params) -> Vector2<f64> {
    let b = Body::new(q, k);
    Vector2::new(q[2], q[3]) + b.rotation * b.tip
}

/// J̄ = R(θ) (∂P/∂θ1, ∂P/∂θ2, J_p G_p).
#[inline]
pub fn jbar(q: &SVector<f64, 6>, k: &Params) -> SMatrix<f64, 2, 3> {
    let b = Body::new(q, k);
    let jm = b.jm(k);
    let body = SMatrix::<f64, 2, 3>::from_columns(&[jm.column(0).into_owned(), jm.column(1).into_owned(), b.jpgp(k)]);
    b.rotation * body
}

/// G_p = (cos θ cos φ, sin θ cos φ, sin φ / l).
#[inline]
pub fn gp(q: &SVector<f64, 6>, k: &Params) -> SMatrix<f64, 3, 1> {
    let (st, ct) = q[4].sin_cos();
    let (sp, cp) = q[5].sin_cos();
    SMatrix::<f64, 3, 1>::new(ct * cp, st * cp, sp / k[0])
}

/// ∂G_p/∂φ = (−cos θ sin φ, −sin θ sin φ, cos φ / l).
#[inline]
pub fn dgp_dphi(q: &SVector<f64, 6>, k: &Params) -> SMatrix<f64, 3, 1> {
    let (st, ct) = q[4].sin_cos();
    let (sp, cp) = q[5].sin_cos();
    SMatrix::<f64, 3, 1>::new(-ct * sp, -st * sp, cp / k[0])
}

/// A = R(θ) (∂P/∂θ1, ∂P/∂θ2, J_p G_p, v ∂(J_p G_p)/∂φ).
#[inline]
pub fn a(q: &SVector<f64, 6>, u_p: &SVector<f64, 1>, k: &Params) -> Matrix2x4<f64> {
    let b = Body::new(q, k);
    let jm = b.jm(k);
    let body = Matrix2x4::from_columns(&[
        jm.column(0).into_owned(),
        jm.column(1).into_owned(),
        b.jpgp(k),
        b.djpgp_dphi(k) * u_p[0],
    ]);
    b.rotation * body
}

/// b = R(θ) b_body.
#[inline]
pub fn b(q: &SVector<f64, 6>, u_m: &SVector<f64, 2>, u_p: &SVector<f64, 1>, k: &Params) -> Vector2<f64> {
    let body = Body::new(q, k);
    body.rotation * body.b(u_m, u_p[0], k)
}

/// The three 2×2 minors of the body-frame J̄ = (a1 a2 a3): det J̄ J̄ᵀ is the sum of their
/// squares (Cauchy–Binet), so H needs no Gram matrix.
#[inline(always)]
fn minors(b: &Body, k: &Params) -> ([Vector2<f64>; 3], [f64; 3]) {
    let jm = b.jm(k);
    let cols = [jm.column(0).into_owned(), jm.column(1).into_owned(), b.jpgp(k)];
    (cols, [cross(&cols[0], &cols[1]), cross(&cols[0], &cols[2]), cross(&cols[1], &cols[2])])
}

#[inline(always)]
fn cross(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// H = sqrt(m12² + m13² + m23²); it does not depend on the pose.
#[inline]
pub fn h(q: &SVector<f64, 6>, k: &Params) -> f64 {
    let b = Body::new(q, k);
    let (_, m) = minors(&b, k);
    (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt()
}

/// ∇H = (Σ m ∂m/∂q) / H over (θ1, θ2, x, y, θ, φ): exact zeros for the pose. With S the
/// rotation by π/2: ∂a1/∂θ1 = S (P − (d, 0)), ∂a1/∂θ2 = ∂a2/∂θ1 = ∂a2/∂θ2 = S a2,
/// ∂a3/∂θi = (sin φ / l) × the same of (−P_y, P_x), ∂a3/∂φ = (−sin φ, 0) + (cos φ / l)(−P_y, P_x).
#[inline]
pub fn grad_h(q: &SVector<f64, 6>, k: &Params) -> SVector<f64, 6> {
    let b = Body::new(q, k);
    let ([a1, a2, a3], m) = minors(&b, k);
    let h = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
    let turn = b.phi.1 / k[0];
    let s = |v: Vector2<f64>| Vector2::new(-v.y, v.x);
    let s_a2 = s(a2);
    // ∂a/∂θ1 and ∂a/∂θ2 for a1, a2, a3.
    let d1 = [s(a1), s_a2, s(a1) * turn];
    let d2 = [s_a2, s_a2, s_a2 * turn];
    let dphi = b.djpgp_dphi(k);
    let dm = |d: &[Vector2<f64>; 3]| {
        let d12 = cross(&d[0], &a2) + cross(&a1, &d[1]);
        let d13 = cross(&d[0], &a3) + cross(&a1, &d[2]);
        let d23 = cross(&d[1], &a3) + cross(&a2, &d[2]);
        (m[0] * d12 + m[1] * d13 + m[2] * d23) / h
    };
    let g_phi = (m[1] * cross(&a1, &dphi) + m[2] * cross(&a2, &dphi)) / h;
    SVector::<f64, 6>::from([dm(&d1), dm(&d2), 0.0, 0.0, 0.0, g_phi])
}

/// f, J_m, J_p G_p, A_φ and b together, as the fused acceleration terms.
#[inline]
pub fn acceleration_terms(
    q: &SVector<f64, 6>,
    u_m: &SVector<f64, 2>,
    u_p: &SVector<f64, 1>,
    k: &Params,
) -> (Vector2<f64>, Matrix2<f64>, Matrix2x1<f64>, Matrix2x1<f64>, Vector2<f64>) {
    let b = Body::new(q, k);
    let r = b.rotation;
    (
        Vector2::new(q[2], q[3]) + r * b.tip,
        r * b.jm(k),
        r * b.jpgp(k),
        r * (b.djpgp_dphi(k) * u_p[0]),
        r * b.b(u_m, u_p[0], k),
    )
}
