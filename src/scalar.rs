//! The scalar bound every physics kernel is written against.
//!
//! Kinematics, facet laws and the residual are generic over `T: Scalar`. The bound is satisfied by
//! `f64` and by num-dual's static dual numbers ([`DualSVec64<N>`](num_dual::DualSVec64)), so the
//! same code yields values (f64), exact directional derivatives (forward-mode AD) and finite
//! differences (f64 again, perturbed inputs).
//!
//! Branching rule: kernels branch on the real part ([`re`]) and never on derivative parts, so every
//! scalar type follows the same branch for the same input and derivatives are those of the active
//! branch.
//!
//! ```
//! use ldpm::scalar::{Scalar, lift, re};
//! use num_dual::DualSVec64;
//!
//! fn f<T: Scalar>(x: T) -> T { x * x + lift::<T>(3.0) * x }
//! let x = DualSVec64::<1>::from_re(2.0).derivative(0);
//! let y = f(x);
//! assert_eq!(re(y), 10.0);
//! assert_eq!(y.eps.unwrap_generic(nalgebra::U1, nalgebra::U1)[0], 7.0);
//! assert_eq!(f(2.0_f64), 10.0);
//! ```

use num_dual::{DualNum, DualStruct};

/// Real scalars and static dual numbers over `f64`.
pub trait Scalar: DualNum<Primitive = f64> + Copy + Send + Sync + 'static {}

impl<T> Scalar for T where T: DualNum<Primitive = f64> + Copy + Send + Sync + 'static {}

/// The real (value) part of a scalar.
#[inline(always)]
pub fn re<T: Scalar>(x: T) -> f64 {
    DualStruct::re(&x)
}

/// A constant lifted into the scalar type (derivative parts zero).
#[inline(always)]
pub fn lift<T: Scalar>(x: f64) -> T {
    T::from(x)
}

/// Zero of the scalar type.
#[inline(always)]
pub fn zero<T: Scalar>() -> T {
    T::from(0.0)
}

/// `max` decided on real parts; the derivative is that of the selected argument.
#[inline(always)]
pub fn max_re<T: Scalar>(a: T, b: T) -> T {
    if re(a) >= re(b) { a } else { b }
}

/// `min` decided on real parts; the derivative is that of the selected argument.
#[inline(always)]
pub fn min_re<T: Scalar>(a: T, b: T) -> T {
    if re(a) <= re(b) { a } else { b }
}
