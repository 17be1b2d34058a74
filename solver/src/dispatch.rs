//! The one place where a case's dimension and kernel become type parameters: everything below
//! it is monomorphized for `(D, K)`; everything above it talks to the case.

use crate::case::KernelChoice;
use crate::kernel::{Kernel, Quintic, Wendland};

/// Work to run with the dimension and kernel of a case as type parameters.
pub trait Typed {
    type Output;
    fn call<const D: usize, K: Kernel<D>>(self) -> Self::Output;
}

/// Run `work` for a `dimension` (2, else 3) and kernel.
pub fn with_dimension_and_kernel<T: Typed>(
    dimension: usize,
    kernel: KernelChoice,
    work: T,
) -> T::Output {
    match (dimension, kernel) {
        (2, KernelChoice::Wendland) => work.call::<2, Wendland>(),
        (2, KernelChoice::Quintic) => work.call::<2, Quintic>(),
        (_, KernelChoice::Wendland) => work.call::<3, Wendland>(),
        (_, KernelChoice::Quintic) => work.call::<3, Quintic>(),
    }
}
