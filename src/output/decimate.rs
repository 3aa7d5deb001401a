//! Fewer points for a plot, every extreme kept: what a viewer draws of a long series.

/// Most buckets a series is cut into: each keeps its least and its greatest sample, so a plot
/// some hundreds of pixels wide (a point or two per pixel) draws the same envelope as the
/// whole series.
pub const BUCKETS: usize = 300;

/// Samples per bucket for a series of `total` samples: 1 (every sample) up to `BUCKETS`
/// samples, else the least of 2, 5, 10, 25, 50, 125, 250, 500, 1000, 2500 and the multiples
/// of a live batch (`experiment::simulate::LIVE_BATCH`, 5000 samples) that leaves at most
/// `BUCKETS` buckets. Each divides or is a multiple of a live batch, so a series sent in
/// batches is cut where it would be whole.
pub fn bucket(total: usize) -> usize {
    const STEPS: [usize; 11] = [1, 2, 5, 10, 25, 50, 125, 250, 500, 1000, 2500];
    let batch = crate::experiment::simulate::LIVE_BATCH;
    let fits = |k: usize| total.div_ceil(k) <= BUCKETS;
    STEPS
        .into_iter()
        .chain((1..).map(|m| batch * m))
        .find(|&k| fits(k))
        .unwrap_or(total.max(1))
}

/// The indices of `v` to plot, in order, for buckets of `k` samples counted from `v`'s first:
/// each bucket's least and greatest value (once when they are one sample; the earliest of
/// equal values). `k` = 1 keeps every index. NaNs count as neither least nor greatest. A
/// series cut at multiples of `k` keeps the same samples as the whole.
pub fn indices(v: &[f64], k: usize) -> Vec<usize> {
    let n = v.len();
    if k <= 1 {
        return (0..n).collect();
    }
    let mut out: Vec<usize> = Vec::with_capacity(2 * n.div_ceil(k));
    for lo in (0..n).step_by(k) {
        let hi = (lo + k).min(n);
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if v[i] < v[imin] || v[imin].is_nan() {
                imin = i;
            }
            if v[i] > v[imax] || v[imax].is_nan() {
                imax = i;
            }
        }
        for i in [imin.min(imax), imin.max(imax)] {
            if out.last() != Some(&i) {
                out.push(i);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bucket_leaves_at_most_the_buckets_and_divides_a_batch() {
        assert_eq!(bucket(300), 1);
        assert_eq!(bucket(301), 2);
        assert_eq!(bucket(5001), 25);
        for total in [1, 599, 601, 1201, 3001, 10_001, 100_001, 1_000_001] {
            let k = bucket(total);
            assert!(total.div_ceil(k) <= BUCKETS, "{total}: {k}");
            let batch = crate::experiment::simulate::LIVE_BATCH;
            assert!(batch % k == 0 || k % batch == 0, "{total}: {k}");
        }
    }

    #[test]
    fn every_bucket_keeps_its_extremes_and_batches_change_nothing() {
        // A chirp with a spike and a NaN: the spike and each bucket's own least and greatest
        // survive, at most two a bucket; cut into live batches (on bucket boundaries), the
        // batches keep the same samples as the whole.
        let n = 10_007;
        let mut v: Vec<f64> = (0..n).map(|i| (i as f64 * i as f64 * 1e-6).sin()).collect();
        v[4321] = 7.0;
        v[99] = f64::NAN;
        let k = bucket(n);
        let keep = indices(&v, k);
        assert!(keep.len() <= 2 * n.div_ceil(k), "{}", keep.len());
        assert!(keep.windows(2).all(|w| w[0] < w[1]), "in order, no repeats");
        assert!(keep.contains(&4321));
        for lo in (0..n).step_by(k) {
            let run: Vec<f64> = (lo..(lo + k).min(n))
                .map(|i| v[i])
                .filter(|x| !x.is_nan())
                .collect();
            let kept: Vec<f64> = keep
                .iter()
                .filter(|&&i| i >= lo && i < lo + k)
                .map(|&i| v[i])
                .collect();
            let lo_v = run.iter().copied().fold(f64::INFINITY, f64::min);
            let hi_v = run.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert!(
                kept.contains(&lo_v) && kept.contains(&hi_v),
                "bucket at {lo}"
            );
        }
        let mut batched: Vec<usize> = Vec::new();
        let batch = crate::experiment::simulate::LIVE_BATCH;
        for start in (0..n).step_by(batch) {
            let part = &v[start..(start + batch).min(n)];
            batched.extend(indices(part, k).into_iter().map(|i| i + start));
        }
        assert_eq!(batched, keep);
    }
}
