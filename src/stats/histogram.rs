//! Histograms of non-negative integers with bounded memory.

// The statistics share one namespace, `stats`: each file reaches its siblings' items
// through it.
#[allow(unused_imports)]
use super::*;

/// Values below this are counted exactly, one bin each.
const LINEAR_BINS: u64 = 1024;
/// Above [`LINEAR_BINS`], each octave `[2^o, 2^(o+1))` is split into this many bins.
const SUB_BINS: u64 = 64;
const LINEAR_OCTAVE: u32 = 10; // 2^10 = LINEAR_BINS
const SUB_BITS: u32 = 6; // 2^6 = SUB_BINS

/// A histogram of non-negative integers (return times, slip heights, intervals) with
/// bounded memory.
///
/// Values below 1024 have a bin each; above, each octave `[2^o, 2^(o+1))` has 64
/// equal bins (a relative resolution better than 1/64). At most 4,480 bins exist
/// whatever the data, and [`survival`](Self::survival) is exact at every bin's lower
/// edge.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "HistogramRepr"))]
pub struct Histogram {
    counts: Vec<u64>,
    total: u64,
}

/// One bin of a [`Histogram`]: the values `lower ..= upper` and how many fell in it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Bin {
    /// The smallest value in the bin.
    pub lower: u64,
    /// The largest value in the bin.
    pub upper: u64,
    /// The number of values in the bin.
    pub count: u64,
}

saved_form! {
    /// The serialized form of a [`Histogram`], checked on the way in.
    struct HistogramRepr {
        counts: Vec<u64>,
        total: u64,
    }
    => Histogram, |r| {
        let max = Histogram::bin_of(u64::MAX) + 1;
        if r.counts.len() > max {
            return Err(Error::corrupt(
                "histogram",
                format!("{} bins: at most {max}", r.counts.len()),
            ));
        }
        let sum = r.counts.iter().try_fold(0u64, |a, &c| a.checked_add(c));
        if sum != Some(r.total) {
            return Err(Error::corrupt(
                "histogram",
                format!(
                    "total {} is not the sum of the bin counts ({})",
                    r.total,
                    sum.map_or_else(|| "over u64::MAX".to_string(), |s| s.to_string())
                ),
            ));
        }
        if r.counts.last() == Some(&0) {
            return Err(Error::corrupt(
                "histogram",
                "the last bin is empty (bins are kept only up to the last value added)",
            ));
        }
        Ok(Histogram {
            counts: r.counts,
            total: r.total,
        })
    }
}

impl Histogram {
    /// An empty histogram.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    fn bin_of(v: u64) -> usize {
        if v < LINEAR_BINS {
            v as usize
        } else {
            let o = 63 - v.leading_zeros(); // >= 10
            let sub = (v >> (o - SUB_BITS)) & (SUB_BINS - 1);
            (LINEAR_BINS + u64::from(o - LINEAR_OCTAVE) * SUB_BINS + sub) as usize
        }
    }

    fn lower_of(bin: usize) -> u64 {
        let b = bin as u64;
        if b < LINEAR_BINS {
            b
        } else {
            let o = (b - LINEAR_BINS) / SUB_BINS + u64::from(LINEAR_OCTAVE);
            let sub = (b - LINEAR_BINS) % SUB_BINS;
            (1u64 << o) + (sub << (o - u64::from(SUB_BITS)))
        }
    }

    fn upper_of(bin: usize) -> u64 {
        let b = bin as u64;
        if b < LINEAR_BINS {
            b
        } else {
            let o = (b - LINEAR_BINS) / SUB_BINS + u64::from(LINEAR_OCTAVE);
            // width - 1 first: the last bin ends exactly at u64::MAX.
            Self::lower_of(bin) + ((1u64 << (o - u64::from(SUB_BITS))) - 1)
        }
    }

    /// Adds one value. (A histogram holding `u64::MAX` values, which no run reaches,
    /// takes no more.)
    pub fn add(&mut self, v: u64) {
        if self.total == u64::MAX {
            return;
        }
        let b = Self::bin_of(v);
        if b >= self.counts.len() {
            self.counts.resize(b + 1, 0);
        }
        self.counts[b] += 1;
        self.total += 1;
    }

    /// The number of values added.
    #[must_use]
    pub fn total(&self) -> u64 {
        self.total
    }

    /// The non-empty bins, in increasing order.
    pub fn bins(&self) -> impl Iterator<Item = Bin> + '_ {
        self.counts
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .map(|(b, &count)| Bin {
                lower: Self::lower_of(b),
                upper: Self::upper_of(b),
                count,
            })
    }

    /// The number of values `>= x`: exact when `x` is the lower edge of a bin (every
    /// `x < 1024` is); otherwise the values of `x`'s own bin are left out, a lower bound
    /// off by at most that bin's count.
    #[must_use]
    pub fn count_at_least(&self, x: u64) -> u64 {
        // Bins entirely at or above x, plus the part of x's own bin that is exact.
        let b = Self::bin_of(x);
        let above: u64 = self.counts.iter().skip(b + 1).sum();
        let own = self.counts.get(b).copied().unwrap_or(0);
        if Self::lower_of(b) == x {
            above + own
        } else {
            above
        }
    }

    /// The integrated histogram `P(X >= x)` at the lower edge `x` of every non-empty
    /// bin, in increasing `x` (exact there).
    #[must_use]
    pub fn survival(&self) -> Vec<(u64, f64)> {
        let mut remaining = self.total;
        let n = self.total as f64;
        let mut out = Vec::new();
        for (b, &c) in self.counts.iter().enumerate() {
            if c > 0 {
                out.push((Self::lower_of(b), remaining as f64 / n));
                remaining -= c;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::Histogram;

    #[test]
    fn histogram_bins_cover_every_value_once() {
        let mut prev_upper = None;
        for b in 0..4000usize {
            let (lo, hi) = (Histogram::lower_of(b), Histogram::upper_of(b));
            assert!(lo <= hi);
            if let Some(u) = prev_upper {
                assert_eq!(lo, u + 1, "bin {b}");
            }
            assert_eq!(Histogram::bin_of(lo), b);
            assert_eq!(Histogram::bin_of(hi), b);
            prev_upper = Some(hi);
        }
        assert!(Histogram::bin_of(u64::MAX) < 4480);
    }
}
