//! A sparse configuration's checkpoint: what it knows beyond its lattice
//! ([`SparseLattice`]'s `# Storage`), saved and checked on the way back in.

use serde::{Deserialize, Serialize};

use super::{Draws, Lattice, Pool, SparseLattice, find};
use crate::error::{Error, Result};

/// What a sparse configuration knows beyond its lattice, as a checkpoint saves it: the
/// rows known whole, the list of single known numbers in its order with their values,
/// the generator outputs buffered for single draws, and the values a law that is not
/// cheap drew ahead.
#[derive(Debug, Serialize)]
pub(crate) struct KnownRef<'a> {
    dense_rows: usize,
    list: &'a [u32],
    values: Vec<f64>,
    pending: &'a [u64],
    #[serde(skip_serializing_if = "<[f64]>::is_empty")]
    drawn_ahead: &'a [f64],
}

/// [`KnownRef`] read back, checked by [`SparseLattice::from_known`].
#[derive(Debug, Deserialize)]
pub(crate) struct Known {
    dense_rows: usize,
    list: Vec<u32>,
    values: Vec<f64>,
    pending: Vec<u64>,
    /// Absent in checkpoints written before the pool (and when it is empty).
    #[serde(default)]
    drawn_ahead: Vec<f64>,
}

impl<D> SparseLattice<D> {
    /// What a checkpoint saves beyond the lattice.
    pub(crate) fn known(&self) -> KnownRef<'_> {
        let (per_row, w) = (self.lattice.width() + 2, self.lattice.width());
        let values = self
            .known
            .iter()
            .map(|&e| {
                let (n, b) = (e as usize / per_row, e as usize % per_row);
                if b >= w {
                    self.lattice.walls[n][b - w]
                } else if n < self.block {
                    // A stale entry: the value is the block's.
                    self.lattice.q[n * self.lattice.stride + b]
                } else {
                    let list = &self.rows_q[2 * n + b % 2];
                    find(list, b).map_or(0.5, |k| list[k].1)
                }
            })
            .collect();
        KnownRef {
            dense_rows: self.block,
            list: &self.known,
            values,
            pending: self.draws.pending(),
            drawn_ahead: self.pool.pending(),
        }
    }

    /// `lattice`'s storage with what a checkpoint saved beyond it: rows
    /// `0..dense_rows` known whole, the list with its values (listed numbers below the
    /// block are the list's stale entries) and the buffered outputs.
    ///
    /// # Errors
    ///
    /// [`Error::Corrupt`] if `block` is beyond the lattice, an index is outside the
    /// lattice's numbers or repeated, a value (known or drawn ahead) is outside
    /// `[0, 1]`, or more outputs or values are pending than the buffers hold.
    pub(crate) fn from_known(lattice: Lattice<D>, saved: Known) -> Result<Self> {
        let Known {
            dense_rows: block,
            list: known,
            values,
            pending,
            drawn_ahead,
        } = saved;
        let corrupt = |m: String| Error::corrupt("sparse configuration", m);
        let mut s = Self::with_storage(lattice);
        s.draws = Draws::with_pending(&pending)?;
        s.pool = Pool::with_pending(&drawn_ahead)?;
        let (rows, per_row, w) = (s.lattice.rows(), s.lattice.width() + 2, s.lattice.width());
        if block > rows {
            return Err(corrupt(format!(
                "dense block of {block} rows in a lattice of {rows} rows"
            )));
        }
        s.block = block;
        if values.len() != known.len() {
            return Err(corrupt(format!(
                "{} known numbers but {} values",
                known.len(),
                values.len()
            )));
        }
        let mut below = Vec::new();
        for (&e, &value) in known.iter().zip(&values) {
            let e = e as usize;
            let (n, b) = (e / per_row, e % per_row);
            if n >= rows {
                return Err(corrupt(format!(
                    "number index {e} is beyond the lattice's {} numbers",
                    rows * per_row
                )));
            }
            if n < block {
                s.stale += 1;
                below.push(e);
                continue;
            }
            if s.single_known(n, b) {
                return Err(corrupt(format!("number index {e} is listed twice")));
            }
            if !(0.0..=1.0).contains(&value) {
                return Err(corrupt(format!(
                    "known number {e} has the value {value}, outside [0, 1]"
                )));
            }
            s.touch(n);
            s.bits[n * s.words + b / 64] |= 1 << (b % 64);
            if b >= w {
                s.lattice.walls[n][b - w] = value;
            } else {
                s.rows_q[2 * n + b % 2].push((b as u32, value));
            }
        }
        for list in &mut s.rows_q {
            list.sort_unstable_by_key(|&(j, _)| j);
        }
        // Stale entries (below the block) must not repeat either.
        below.sort_unstable();
        if let Some(pair) = below.windows(2).find(|pair| pair[0] == pair[1]) {
            return Err(corrupt(format!("number index {} is listed twice", pair[0])));
        }
        s.known = known;
        Ok(s)
    }
}
