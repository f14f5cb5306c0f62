//! Several angles as one value: every operation a loop over the lanes, which LLVM turns into
//! vector instructions (two f64 or four f32 per SSE2 register), so the kernels reduce and
//! evaluate a batch side by side instead of one angle after another.

use core::ops::{Add, Mul, Neg, Sub};

/// `L` floats operated on lane by lane.
#[derive(Clone, Copy)]
pub struct Lanes<T, const L: usize>(pub [T; L]);

impl<T: Copy, const L: usize> Lanes<T, L> {
    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(v: T) -> Self {
        Lanes([v; L])
    }

    #[inline(always)]
    fn zip(mut self, other: Self, f: impl Fn(T, T) -> T) -> Self {
        for (a, &b) in self.0.iter_mut().zip(&other.0) {
            *a = f(*a, b);
        }
        self
    }
}

macro_rules! lanewise {
    ($trait:ident, $method:ident) => {
        impl<T: Copy + $trait<Output = T>, const L: usize> $trait for Lanes<T, L> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                self.zip(other, |a, b| a.$method(b))
            }
        }
        impl<T: Copy + $trait<Output = T>, const L: usize> $trait<T> for Lanes<T, L> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: T) -> Self {
                self.zip(Lanes::splat(other), |a, b| a.$method(b))
            }
        }
    };
}

lanewise!(Add, add);
lanewise!(Sub, sub);
lanewise!(Mul, mul);

impl<T: Copy + Neg<Output = T>, const L: usize> Neg for Lanes<T, L> {
    type Output = Self;
    #[inline(always)]
    fn neg(mut self) -> Self {
        for a in &mut self.0 {
            *a = -*a;
        }
        self
    }
}

/// a - b as a rounded difference and its exact error (Knuth's two-sum: any magnitudes).
#[inline(always)]
pub fn two_diff<T, const L: usize>(a: Lanes<T, L>, b: Lanes<T, L>) -> (Lanes<T, L>, Lanes<T, L>)
where
    T: Copy + Add<Output = T> + Sub<Output = T>,
{
    let s = a - b;
    let bb = a - s;
    (s, (a - (s + bb)) - (b - bb))
}
