//! The binary's global allocator: the system allocator for small blocks, and for large ones
//! anonymous mappings aligned to 2 MiB and marked for transparent huge pages.
//!
//! Why: a 1M-vertex bake touches about 250 MB of fresh memory (decoded arrays, the weld's keys,
//! the CSR, neighbourhood buffers, the output). With 4 KiB pages that is ~62,000 page faults
//! (each a kernel entry plus zeroing) and a TLB that covers a few MB of the positions the fit
//! reads at random. With 2 MiB pages it is ~10,000 faults and far fewer TLB misses: on the 1M
//! sphere's `--preset fast` bake the process's user time fell by about a quarter (measured;
//! README, *Speed of a whole bake*). Linux decides: with `transparent_hugepage/enabled` set to
//! `never` (or on another OS) the advice is ignored and this is plain `mmap`.
//!
//! Guarantees: a block of `size >= LARGE` bytes is its own mapping, starting on a 2 MiB
//! boundary (any alignment up to 2 MiB is met), zero-filled by the kernel (so `alloc_zeroed`
//! costs no pass), freed with `munmap`; grown or shrunk with `mremap` (no copy) while it stays
//! large. Whether a block is large is decided by the size in its `Layout` alone, which the
//! caller passes back unchanged to `dealloc` / `realloc`, so every block is freed by the path
//! that made it. Resident memory is unchanged except that a huge page is resident as a whole:
//! at most 2 MiB more per block, and the mapping's tail beyond its last 2 MiB boundary uses
//! small pages. Cost: one `mmap` + `madvise` (+ up to two `munmap` trims) per large block.
//! `CURVBAKE_HUGEPAGES=0` in the environment turns it off (see [`enabled`]).

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks of at least this many bytes get their own huge-page mapping (smaller ones would
/// waste most of a huge page).
pub const LARGE: usize = 4 << 20;
/// Alignment of large blocks: the x86-64 / AArch64 transparent huge page size.
const HUGE: usize = 2 << 20;

/// The allocator (`#[global_allocator] static A: HugePages = HugePages;` in `main.rs`).
pub struct HugePages;

#[cfg(target_os = "linux")]
mod imp {
    use super::HUGE;
    use std::ptr::null_mut;

    const PAGE: usize = 4096;

    fn round_page(n: usize) -> usize {
        n.div_ceil(PAGE) * PAGE
    }

    /// Maps `size` bytes at a 2 MiB boundary and advises huge pages; null on failure.
    pub unsafe fn map(size: usize) -> *mut u8 {
        let len = round_page(size);
        let Some(over) = len.checked_add(HUGE) else {
            return null_mut();
        };
        // SAFETY: an anonymous private mapping with no address hint aliases nothing.
        let raw = unsafe {
            libc::mmap(
                null_mut(),
                over,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
                -1,
                0,
            )
        };
        if raw == libc::MAP_FAILED {
            return null_mut();
        }
        let start = raw as usize;
        let aligned = start.next_multiple_of(HUGE);
        // SAFETY: both trims lie inside the mapping just made and outside [aligned, aligned+len).
        unsafe {
            if aligned > start {
                libc::munmap(raw, aligned - start);
            }
            let end = aligned + len;
            let over_end = start + over;
            if over_end > end {
                libc::munmap(end as *mut libc::c_void, over_end - end);
            }
            // Advice only: EINVAL (THP compiled out or disabled) leaves ordinary pages.
            libc::madvise(aligned as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
        }
        aligned as *mut u8
    }

    /// Unmaps a block made by [`map`] (or resized by [`remap`]) of `size` bytes.
    pub unsafe fn unmap(ptr: *mut u8, size: usize) {
        // SAFETY: the caller passes a live block of ours with its current size.
        unsafe {
            libc::munmap(ptr.cast(), round_page(size));
        }
    }

    /// Resizes a block of ours; may move it (contents kept); null on failure (old block kept).
    pub unsafe fn remap(ptr: *mut u8, old: usize, new: usize) -> *mut u8 {
        let (old_len, new_len) = (round_page(old), round_page(new));
        if old_len == new_len {
            return ptr;
        }
        // SAFETY: the caller passes a live block of ours with its current size.
        let p = unsafe { libc::mremap(ptr.cast(), old_len, new_len, libc::MREMAP_MAYMOVE) };
        if p == libc::MAP_FAILED {
            return null_mut();
        }
        // A moved or grown mapping keeps its VMA's huge-page advice; re-advising is harmless
        // and covers kernels that split the VMA on growth.
        // SAFETY: advice on the live mapping just returned.
        unsafe {
            libc::madvise(p, new_len, libc::MADV_HUGEPAGE);
        }
        p.cast()
    }
}

/// `CURVBAKE_HUGEPAGES=0` turns the large-block path off for the whole process (every block
/// then comes from the system allocator): for comparing, or where huge pages are unwanted.
/// Read once, without allocating (this runs inside the allocator); 0 = unread, 1 = on, 2 = off.
static MODE: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);

fn enabled() -> bool {
    use std::sync::atomic::Ordering::Relaxed;
    match MODE.load(Relaxed) {
        1 => true,
        2 => false,
        _ => {
            #[cfg(target_os = "linux")]
            // SAFETY: getenv reads the environment without allocating; the pointer is only
            // read here, before any other thread of ours could change the environment.
            let off = unsafe {
                let v = libc::getenv(c"CURVBAKE_HUGEPAGES".as_ptr());
                !v.is_null() && *v == b'0' as libc::c_char
            };
            #[cfg(not(target_os = "linux"))]
            let off = true;
            MODE.store(if off { 2 } else { 1 }, Relaxed);
            !off
        }
    }
}

/// Whether a block of this layout takes the huge-page path. The first large request fixes
/// [`enabled`] before any block is large, so the answer for a layout never changes.
fn is_large(layout: &Layout) -> bool {
    cfg!(target_os = "linux") && layout.size() >= LARGE && layout.align() <= HUGE && enabled()
}

// SAFETY: small blocks go to `System` unchanged; large blocks are private anonymous mappings
// of at least `size` bytes at 2 MiB alignment (>= every alignment accepted by `is_large`),
// and every later call identifies them by the same `is_large(layout)` test.
unsafe impl GlobalAlloc for HugePages {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        #[cfg(target_os = "linux")]
        if is_large(&layout) {
            // SAFETY: size is non-zero (>= LARGE).
            return unsafe { imp::map(layout.size()) };
        }
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        #[cfg(target_os = "linux")]
        if is_large(&layout) {
            // SAFETY: as in `alloc`; fresh anonymous pages are zero.
            return unsafe { imp::map(layout.size()) };
        }
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        #[cfg(target_os = "linux")]
        if is_large(&layout) {
            // SAFETY: a large layout means the block was mapped by `imp::map`/`remap`.
            return unsafe { imp::unmap(ptr, layout.size()) };
        }
        // SAFETY: a small layout means the block came from `System`.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY (whole body): `layout` describes the live block at `ptr`; the new layout has
        // the same alignment and `new_size > 0` (GlobalAlloc's contract).
        let new_layout = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
        match (is_large(&layout), is_large(&new_layout)) {
            (false, false) => unsafe { System.realloc(ptr, layout, new_size) },
            #[cfg(target_os = "linux")]
            (true, true) => unsafe { imp::remap(ptr, layout.size(), new_size) },
            _ => unsafe {
                // Crossing the threshold: new block from the other path, copy, free the old.
                let new = self.alloc(new_layout);
                if !new.is_null() {
                    std::ptr::copy_nonoverlapping(ptr, new, layout.size().min(new_size));
                    self.dealloc(ptr, layout);
                }
                new
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(size: usize, align: usize) -> Layout {
        Layout::from_size_align(size, align).unwrap()
    }

    #[test]
    fn large_blocks_are_aligned_zeroed_and_writable() {
        let a = HugePages;
        for &(size, align) in &[(LARGE, 8), (LARGE + 12_345, 64), (3 * LARGE + 1, 4096)] {
            let l = layout(size, align);
            unsafe {
                let p = a.alloc_zeroed(l);
                assert!(!p.is_null());
                if cfg!(target_os = "linux") {
                    assert_eq!(p as usize % HUGE, 0, "large block on a 2 MiB boundary");
                }
                assert_eq!(p as usize % align, 0);
                let s = std::slice::from_raw_parts_mut(p, size);
                assert!(s.iter().all(|&b| b == 0), "alloc_zeroed gives zeros");
                s[0] = 1;
                s[size - 1] = 2;
                assert_eq!((s[0], s[size - 1]), (1, 2));
                a.dealloc(p, l);
            }
        }
    }

    /// Growing and shrinking across the threshold keeps the contents and frees each block by
    /// the path that made it (a mismatch would abort or fault here).
    #[test]
    fn realloc_keeps_contents_across_the_threshold() {
        let a = HugePages;
        let sizes = [
            1000,
            LARGE - 1,
            LARGE,
            2 * LARGE + 7,
            LARGE + 1,
            5000,
            3 * LARGE,
            64,
        ];
        unsafe {
            let mut l = layout(sizes[0], 16);
            let mut p = a.alloc(l);
            assert!(!p.is_null());
            let fill = |p: *mut u8, n: usize| {
                for i in 0..n {
                    *p.add(i) = (i % 251) as u8;
                }
            };
            fill(p, sizes[0]);
            let mut valid = sizes[0];
            for &n in &sizes[1..] {
                let q = a.realloc(p, l, n);
                assert!(!q.is_null());
                let keep = valid.min(n);
                for i in (0..keep).step_by(997).chain(keep.saturating_sub(1)..keep) {
                    assert_eq!(*q.add(i), (i % 251) as u8, "byte {i} after realloc to {n}");
                }
                fill(q, n);
                valid = n;
                p = q;
                l = layout(n, 16);
            }
            a.dealloc(p, l);
        }
    }

    /// Through a real collection: a Vec grown by pushes past the threshold and dropped.
    #[test]
    fn vec_growth_through_the_allocator() {
        let a = HugePages;
        unsafe {
            let n = LARGE / 8 * 3;
            let l = layout(8, 8);
            let mut p = a.alloc(l) as *mut u64;
            let mut cap = 1usize;
            for i in 0..n {
                if i == cap {
                    let q = a.realloc(p.cast(), layout(cap * 8, 8), cap * 16);
                    assert!(!q.is_null());
                    p = q.cast();
                    cap *= 2;
                }
                *p.add(i) = i as u64 * 3;
            }
            assert!((0..n).all(|i| *p.add(i) == i as u64 * 3));
            a.dealloc(p.cast(), layout(cap * 8, 8));
        }
    }
}
