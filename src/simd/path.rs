//! The names of the paths (a leaf: the error type names them without depending on the
//! SIMD layer).

/// A path the crate's hot loops can run on.
///
/// Every path gives the same bits as [`Kernel::Scalar`], the definition; they differ
/// only in speed. [`Kernel::detected`] is the fastest this CPU has, and the default of
/// every [`Propagator`](crate::Propagator).
///
/// # Example
///
/// ```
/// use arching::{Kernel, Lattice, Params, Propagator};
/// use rand::SeedableRng;
///
/// let params = Params::builder().with_alpha(0.85).build()?;
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// let lattice = Lattice::uniform(&params, &mut rng)?;
/// let default = Propagator::new(&params).propagate(&lattice, 1.0)?;
/// for kernel in Kernel::available() {
///     let mut on = Propagator::new(&params).with_kernel(kernel)?;
///     assert_eq!(on.propagate(&lattice, 1.0)?, default, "{kernel}");
/// }
/// # Ok::<(), arching::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Kernel {
    /// Plain Rust, compiled for the target's baseline (any CPU): the definition every
    /// other path matches.
    Scalar,
    /// x86-64 with AVX2 (most x86-64 CPUs since 2013).
    Avx2,
    /// x86-64 with AVX-512 F, DQ and VL (Intel since Skylake-SP, AMD since Zen 4).
    Avx512,
    /// aarch64 with NEON (every aarch64 CPU: Apple Silicon, Graviton, ...).
    Neon,
}
