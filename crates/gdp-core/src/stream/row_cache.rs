//! Rows that consecutive passes of a stream share: each pass's rows (log-mel frames, Whisper's stem
//! rows) reused from the pass before wherever both computed them the same.
//!
//! Consecutive passes overlap by all but a hop. A row that depends only on audio lying inside both
//! passes (away from their edges, where padding reaches) is the same in both, so only a hop's rows
//! and a few at each end are computed. Which rows are so is the caller's to say (`inner`), and a
//! `key` that must match bit for bit (the stem's running peak).

use std::ops::{Range, RangeInclusive};

use ndarray::{s, Array2};

use crate::error::Result;

/// The last pass's rows.
struct Cached {
    /// Absolute index of `rows`' first row.
    start: usize,
    /// Absolute indices of the rows that any other pass with the same key computes the same.
    inner: RangeInclusive<usize>,
    key: u32,
    /// `[n, C]`
    rows: Array2<f32>,
}

#[derive(Default)]
pub struct RowCache {
    last: Option<Cached>,
}

impl RowCache {
    /// A pass's `n` rows `[n, C]`, the first at absolute index `start`: those in this pass's `inner`
    /// rows (absolute, inclusive) that are also in the last pass's, with the same `key`, copied from
    /// it; the rest by `compute`, given pass-relative ranges (at most two calls: before and after
    /// the rows copied).
    pub fn rows(
        &mut self,
        start: usize,
        n: usize,
        inner: Option<RangeInclusive<usize>>,
        key: u32,
        mut compute: impl FnMut(Range<usize>) -> Result<Array2<f32>>,
    ) -> Result<Array2<f32>> {
        let shared = self
            .last
            .as_ref()
            .filter(|last| n > 0 && last.key == key)
            .zip(inner.as_ref())
            .and_then(|(last, here)| {
                let lo = *here.start().max(last.inner.start()).max(&start);
                let hi = (*here.end().min(last.inner.end())).min(start + n - 1);
                (lo <= hi).then_some((lo, hi, last))
            });
        let rows = match shared {
            Some((lo, hi, last)) => {
                let mut rows = Array2::zeros((n, last.rows.ncols()));
                let (lo_here, hi_here) = (lo - start, hi - start);
                if lo_here > 0 {
                    rows.slice_mut(s![..lo_here, ..])
                        .assign(&compute(0..lo_here)?);
                }
                rows.slice_mut(s![lo_here..=hi_here, ..])
                    .assign(&last.rows.slice(s![lo - last.start..=hi - last.start, ..]));
                if hi_here + 1 < n {
                    rows.slice_mut(s![hi_here + 1.., ..])
                        .assign(&compute(hi_here + 1..n)?);
                }
                rows
            }
            None => compute(0..n)?,
        };
        self.last = inner.map(|inner| Cached {
            start,
            inner,
            key,
            rows: rows.clone(),
        });
        Ok(rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Passes moving forward by any hop, of any length, with any edges and keys: every row
        /// handed out is the pass's own. An inner row's value depends only on its index and the
        /// key, an edge row's on the pass too, so a row copied where it should not be shows.
        #[test]
        fn every_row_is_the_pass_s_own(
            passes in proptest::collection::vec((0usize..6, 1usize..12, 0usize..4, 0usize..4, 0u32..2), 1..20)
        ) {
            let mut cache = RowCache::default();
            let mut start = 0;
            for (id, &(hop, n, lead, tail, key)) in passes.iter().enumerate() {
                start += hop;
                let inner = (lead + tail < n).then(|| start + lead..=start + n - 1 - tail);
                let value = |abs: usize| match &inner {
                    Some(r) if r.contains(&abs) => (abs * 10 + key as usize) as f32,
                    _ => -((abs * 1000 + id) as f32) - 1.0,
                };
                let rows = cache
                    .rows(start, n, inner.clone(), key, |r| {
                        Ok(Array2::from_shape_fn((r.len(), 3), |(i, _)| value(start + r.start + i)))
                    })
                    .unwrap();
                let want = Array2::from_shape_fn((n, 3), |(i, _)| value(start + i));
                prop_assert_eq!(rows, want);
            }
        }
    }

    /// Row `i` (absolute) is `[i, i]`, except where a pass's edge would change it: the cache must
    /// only ever copy inner rows, and the rows it hands out are always the pass's own.
    #[test]
    fn only_the_rows_both_passes_share_are_copied() {
        let mut cache = RowCache::default();
        let mut computed = 0;
        for (start, n, key) in [
            (0, 10, 1),
            (3, 10, 1),
            (6, 10, 1),
            (9, 10, 2),
            (12, 4, 2),
            (40, 10, 2),
        ] {
            let inner = (n >= 5).then(|| start + 2..=start + n - 3);
            let rows = cache
                .rows(start, n, inner, key, |r| {
                    computed += r.len();
                    Ok(Array2::from_shape_fn((r.len(), 2), |(i, _)| {
                        (start + r.start + i) as f32
                    }))
                })
                .unwrap();
            let want = Array2::from_shape_fn((n, 2), |(i, _)| (start + i) as f32);
            assert_eq!(rows, want, "pass from {start}");
        }
        // Passes 2 and 3 reuse rows 5..=7 and 8..=10 (3 each); the key changes at pass 4; pass 5 has
        // no inner rows; the last pass overlaps nothing.
        assert_eq!(computed, 10 + 7 + 7 + 10 + 4 + 10);
    }
}
