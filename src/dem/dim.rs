//! Dimension abstraction: one source for 2-D and 3-D.
//!
//! The core (particles, contact laws, neighbour search, integration) is
//! generic over [`Dim`] and monomorphised twice, in the manner rapier
//! compiles one source for two dimensions. In 2-D positions are `DVec2` and
//! spin is a scalar about z; in 3-D positions are `DVec3` and spin a vector.
//! The contact laws are the sphere laws in both cases (docs/spec/physics.md §1.6).

use glam::{DVec2, DVec3};
use serde::{Serialize, de::DeserializeOwned};
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// Operations the core needs from a translational vector.
pub trait Vector:
    Copy
    + Send
    + Sync
    + Debug
    + Default
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + Serialize
    + DeserializeOwned
    + 'static
{
    const ZERO: Self;
    const DIM: usize;
    fn dot(self, o: Self) -> f64;
    fn length_squared(self) -> f64 {
        self.dot(self)
    }
    fn length(self) -> f64 {
        self.length_squared().sqrt()
    }
    /// Component `k` (0 = x, 1 = y, 2 = z).
    fn get(self, k: usize) -> f64;
    fn set(&mut self, k: usize, v: f64);
    /// The components, zero-padded to three (a fixed-size copy the
    /// compiler unrolls, where a loop over `get` may stay a loop).
    fn to_array3(self) -> [f64; 3];
    /// The first `DIM` components of `a`.
    fn from_array3(a: [f64; 3]) -> Self;
    fn is_finite(self) -> bool;
    /// Every component with its sign bit XORed with bit 63 of `mask` (0:
    /// unchanged; 1 << 63: negated). For any non-NaN value this is
    /// bitwise a multiplication by ±1.0, in one integer operation per
    /// component rather than a conversion and a multiplication.
    #[inline(always)]
    fn flip_sign(self, mask: u64) -> Self {
        Self::from_array3(self.to_array3().map(|x| f64::from_bits(x.to_bits() ^ mask)))
    }
    /// Component-wise min and max (for bounding boxes).
    fn min(self, o: Self) -> Self;
    fn max(self, o: Self) -> Self;
    /// Append the bit patterns of every component (for state digests).
    fn bits(self, out: &mut Vec<u64>) {
        for k in 0..Self::DIM {
            out.push(self.get(k).to_bits());
        }
    }
}

/// Operations the core needs from an angular quantity (spin, torque).
pub trait Angular:
    Copy
    + Send
    + Sync
    + Debug
    + Default
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
    + AddAssign
    + Serialize
    + DeserializeOwned
    + 'static
{
    const ZERO: Self;
    fn is_finite(self) -> bool;
    fn bits(self, out: &mut Vec<u64>);
}

impl Vector for DVec2 {
    const ZERO: Self = DVec2::ZERO;
    const DIM: usize = 2;
    #[inline(always)]
    fn dot(self, o: Self) -> f64 {
        DVec2::dot(self, o)
    }
    #[inline(always)]
    fn get(self, k: usize) -> f64 {
        self[k]
    }
    #[inline(always)]
    fn set(&mut self, k: usize, v: f64) {
        self[k] = v;
    }
    #[inline(always)]
    fn to_array3(self) -> [f64; 3] {
        [self.x, self.y, 0.0]
    }
    #[inline(always)]
    fn from_array3(a: [f64; 3]) -> Self {
        DVec2::new(a[0], a[1])
    }
    fn is_finite(self) -> bool {
        DVec2::is_finite(self)
    }
    fn min(self, o: Self) -> Self {
        DVec2::min(self, o)
    }
    fn max(self, o: Self) -> Self {
        DVec2::max(self, o)
    }
}

impl Vector for DVec3 {
    const ZERO: Self = DVec3::ZERO;
    const DIM: usize = 3;
    #[inline(always)]
    fn dot(self, o: Self) -> f64 {
        DVec3::dot(self, o)
    }
    #[inline(always)]
    fn get(self, k: usize) -> f64 {
        self[k]
    }
    #[inline(always)]
    fn set(&mut self, k: usize, v: f64) {
        self[k] = v;
    }
    #[inline(always)]
    fn to_array3(self) -> [f64; 3] {
        self.to_array()
    }
    #[inline(always)]
    fn from_array3(a: [f64; 3]) -> Self {
        DVec3::from_array(a)
    }
    fn is_finite(self) -> bool {
        DVec3::is_finite(self)
    }
    fn min(self, o: Self) -> Self {
        DVec3::min(self, o)
    }
    fn max(self, o: Self) -> Self {
        DVec3::max(self, o)
    }
}

impl Angular for f64 {
    const ZERO: Self = 0.0;
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    fn bits(self, out: &mut Vec<u64>) {
        out.push(self.to_bits());
    }
}

impl Angular for DVec3 {
    const ZERO: Self = DVec3::ZERO;
    fn is_finite(self) -> bool {
        DVec3::is_finite(self)
    }
    fn bits(self, out: &mut Vec<u64>) {
        <DVec3 as Vector>::bits(self, out)
    }
}

/// A spatial dimension: the vector and angular types and the two cross
/// products that connect them.
pub trait Dim: Copy + Default + Send + Sync + Debug + 'static {
    type V: Vector;
    type A: Angular;
    const NAME: &'static str;
    fn from3(v: DVec3) -> Self::V;
    fn to3(v: Self::V) -> DVec3;
    fn ang_from3(w: DVec3) -> Self::A;
    fn ang_to3(w: Self::A) -> DVec3;
    /// ω × r.
    fn cross_av(w: Self::A, r: Self::V) -> Self::V;
    /// r × f.
    fn cross_vv(r: Self::V, f: Self::V) -> Self::A;
}

/// Sphere centres in the x–y plane; spin about z.
#[derive(Debug, Clone, Copy, Default)]
pub struct Dim2;

/// Full 3-D.
#[derive(Debug, Clone, Copy, Default)]
pub struct Dim3;

impl Dim for Dim2 {
    type V = DVec2;
    type A = f64;
    const NAME: &'static str = "2d";
    fn from3(v: DVec3) -> DVec2 {
        v.truncate()
    }
    fn to3(v: DVec2) -> DVec3 {
        v.extend(0.0)
    }
    fn ang_from3(w: DVec3) -> f64 {
        w.z
    }
    fn ang_to3(w: f64) -> DVec3 {
        DVec3::new(0.0, 0.0, w)
    }
    #[inline(always)]
    fn cross_av(w: f64, r: DVec2) -> DVec2 {
        DVec2::new(-w * r.y, w * r.x)
    }
    #[inline(always)]
    fn cross_vv(r: DVec2, f: DVec2) -> f64 {
        r.x * f.y - r.y * f.x
    }
}

impl Dim for Dim3 {
    type V = DVec3;
    type A = DVec3;
    const NAME: &'static str = "3d";
    fn from3(v: DVec3) -> DVec3 {
        v
    }
    fn to3(v: DVec3) -> DVec3 {
        v
    }
    fn ang_from3(w: DVec3) -> DVec3 {
        w
    }
    fn ang_to3(w: DVec3) -> DVec3 {
        w
    }
    #[inline(always)]
    fn cross_av(w: DVec3, r: DVec3) -> DVec3 {
        w.cross(r)
    }
    #[inline(always)]
    fn cross_vv(r: DVec3, f: DVec3) -> DVec3 {
        r.cross(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 2-D cross products are the z components of the 3-D ones.
    #[test]
    fn planar_cross_products_match_3d() {
        let r = DVec2::new(0.3, -1.2);
        let f = DVec2::new(2.0, 0.7);
        let w = 1.7;
        let r3 = Dim2::to3(r);
        let f3 = Dim2::to3(f);
        let w3 = Dim2::ang_to3(w);
        assert_eq!(Dim2::cross_vv(r, f), r3.cross(f3).z);
        let c = Dim2::cross_av(w, r);
        let c3 = w3.cross(r3);
        assert!((c.x - c3.x).abs() < 1e-15 && (c.y - c3.y).abs() < 1e-15);
    }
}
