//! Small parallel scans shared by the pipeline's stages (mesh validation, accessor decoding).

use rayon::prelude::*;

/// Elements per work item of [`first_where`].
const SCAN_CHUNK: usize = 1 << 14;

/// Index of the first element satisfying `bad`, or `None`: fixed chunks are scanned in
/// parallel and the first chunk holding a match is searched again from its start, so the
/// answer is the first match, as a sequential scan finds it. (rayon's per-element
/// `position_first` pays for its coordination on every element.) Cost: O(n), parallel, no allocation.
pub(crate) fn first_where<T: Sync>(items: &[T], bad: impl Fn(&T) -> bool + Sync) -> Option<usize> {
    let c = items
        .par_chunks(SCAN_CHUNK)
        .position_first(|c| c.iter().any(&bad))?;
    let start = c * SCAN_CHUNK;
    items[start..].iter().position(bad).map(|i| start + i)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_first_match_like_a_sequential_scan() {
        let v: Vec<u32> = (0..100_000).map(|i| (i * 7919) % 100_003).collect();
        for t in [0u32, 5, 99_999, 100_002, 200_000] {
            let want = v.iter().position(|&x| x >= t && x % 3 == 0);
            assert_eq!(first_where(&v, |&x| x >= t && x % 3 == 0), want, "t {t}");
        }
        assert_eq!(first_where(&[] as &[u32], |_| true), None);
    }
}
