//! The generator's lane layout, shared by the step loop and its vector copies: eight
//! lanes, the state as four words of eight lanes, and the blocks outputs go into.

/// The number of lanes: Xoshiro256++ generators run in lock step.
pub(crate) const LANES: usize = 8;

/// The lanes' states, structure of arrays: word `k` of lane `l` at `[k][l]`.
pub(crate) type State = [[u64; LANES]; 4];

/// 64 bytes that receive one step's eight outputs: eight `u64`, or their little-endian
/// bytes.
pub(crate) trait Block {
    /// Stores the eight outputs.
    fn set(&mut self, lanes: &[u64; LANES]);
    /// The block's bytes, for the vector copies: the outputs go in little-endian.
    fn bytes(&mut self) -> &mut [u8; 64];
}

impl Block for [u64; LANES] {
    #[inline]
    fn set(&mut self, lanes: &[u64; LANES]) {
        *self = *lanes;
    }
    #[inline]
    fn bytes(&mut self) -> &mut [u8; 64] {
        crate::simd::aligned::u64s_as_bytes_mut(self)
    }
}

impl Block for [u8; 64] {
    #[inline]
    fn set(&mut self, lanes: &[u64; LANES]) {
        for (b, x) in self.as_chunks_mut::<8>().0.iter_mut().zip(lanes) {
            *b = x.to_le_bytes();
        }
    }
    #[inline]
    fn bytes(&mut self) -> &mut [u8; 64] {
        self
    }
}
