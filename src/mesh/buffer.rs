//! Zero-filled arrays for the mesh stages' big outputs, backed by transparent huge pages where
//! the kernel offers them.
//!
//! A fresh multi-megabyte allocation is mapped lazily: its first touch faults once per 4 KiB
//! page. Asking
//! for huge pages (`madvise(MADV_HUGEPAGE)`, honoured when the system's THP mode is `always`
//! or `madvise`) before the first touch makes that one fault per 2 MiB. Nothing else changes:
//! same bytes, same allocator, an ordinary `Vec` the caller owns and frees.

use rayon::prelude::*;
use std::alloc::{alloc_zeroed, handle_alloc_error, Layout};

/// Element types whose all-zero bit pattern is a valid value (`0`, `0.0`, arrays of them).
///
/// # Safety
/// Implementors must be valid when every byte is zero.
pub(crate) unsafe trait Zeroable: Copy {}
// SAFETY: integers and arrays of integers are valid for every bit pattern.
unsafe impl Zeroable for u8 {}
unsafe impl Zeroable for u32 {}
unsafe impl Zeroable for u64 {}
unsafe impl Zeroable for [u32; 3] {}

/// Below this many bytes the advice is not worth a system call (and the allocation is
/// usually served from the heap, already touched).
const HUGE_MIN: usize = 1 << 20;
/// The huge page size advised for (x86-64 and aarch64 with 4 KiB base pages).
const HUGE: usize = 2 << 20;

/// A `Vec` of `len` zeros (`vec![0; len]`, through the global allocator's zeroed path, so
/// untouched pages stay lazy), with huge pages asked for its whole 2 MiB-aligned interior when
/// it is at least 1 MiB. Cost: one `calloc` and at most one `madvise`; the pages are paid for
/// when first written, as with `vec!`.
pub(crate) fn zeroed<T: Zeroable>(len: usize) -> Vec<T> {
    let layout = Layout::array::<T>(len).expect("allocation size overflows");
    if layout.size() < HUGE_MIN {
        return vec![zero_value::<T>(); len];
    }
    // SAFETY: the layout has a non-zero size (at least HUGE_MIN bytes).
    let ptr = unsafe { alloc_zeroed(layout) };
    if ptr.is_null() {
        handle_alloc_error(layout);
    }
    advise_huge(ptr, layout.size());
    // SAFETY: `ptr` was allocated by the global allocator with the layout of `[T; len]`
    // (exactly what `Vec` itself allocates), and all-zero bytes are valid `T`s (`Zeroable`).
    unsafe { Vec::from_raw_parts(ptr.cast::<T>(), len, len) }
}

/// A `Vec` of `len` copies of `value` with huge pages asked for as in [`zeroed`], written in
/// parallel (fixed chunks), so the first touch of its pages is spread over the threads too.
/// Cost: O(len), parallel; one `madvise`.
pub(crate) fn filled<T: Copy + Send + Sync>(len: usize, value: T) -> Vec<T> {
    let mut v: Vec<T> = Vec::with_capacity(len);
    let bytes = len * std::mem::size_of::<T>();
    if bytes >= HUGE_MIN {
        advise_huge(v.as_mut_ptr().cast::<u8>(), bytes);
    }
    v.par_extend(rayon::iter::repeat_n(value, len).with_min_len(1 << 14));
    v
}

/// The all-zero `T`.
#[inline]
fn zero_value<T: Zeroable>() -> T {
    // SAFETY: `Zeroable` guarantees the all-zero bit pattern is a valid `T`.
    unsafe { std::mem::zeroed() }
}

/// `madvise(MADV_HUGEPAGE)` over the 2 MiB-aligned pages inside `[ptr, ptr + size)`. Advice
/// only: a refusal (no THP, another OS) leaves ordinary pages, so the result is ignored.
fn advise_huge(ptr: *mut u8, size: usize) {
    #[cfg(target_os = "linux")]
    {
        let start = (ptr as usize).next_multiple_of(HUGE);
        let end = (ptr as usize + size) / HUGE * HUGE;
        if end > start {
            // SAFETY: the range lies inside one live allocation of ours; MADV_HUGEPAGE
            // changes no contents and no protection.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (ptr, size);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeroed_buffers_are_zero_and_ordinary_vecs() {
        for len in [0usize, 1, 1000, (HUGE_MIN / 4) + 12345, 3 * HUGE / 4] {
            let mut v: Vec<u32> = zeroed(len);
            assert_eq!(v.len(), len);
            assert!(v.iter().all(|&x| x == 0));
            v.push(7); // grows like any Vec (realloc through the same allocator)
            assert_eq!(v[len], 7);
        }
        let t: Vec<[u32; 3]> = zeroed(HUGE_MIN / 12 + 1);
        assert!(t.iter().all(|x| *x == [0; 3]));
        for len in [0usize, 5, HUGE_MIN / 8 + 3] {
            let f = filled(len, (7u32, -1.5f64));
            assert_eq!(f.len(), len);
            assert!(f.iter().all(|&x| x == (7, -1.5)));
        }
    }
}
