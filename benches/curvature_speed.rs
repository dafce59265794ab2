//! Curvature speed benchmark: geodesic spheres of ~10k, ~100k and ~1M vertices, quadric
//! 2-ring (the `fast` preset), `balanced`, `accurate` and cotan; median wall time of
//! repeats, the rayon thread count, and the extra memory per vertex.
//!
//! Memory is measured with a counting global allocator (this binary only): the peak of live
//! heap bytes during `estimate` minus the live bytes before it (mesh excluded), divided by
//! the vertex count. Run: `cargo bench --bench curvature_speed [-- --quick]`.

use curvbake::curvature::{estimate, Method, Options, Preset};
use curvbake::mesh::shapes::geodesic_sphere;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::Instant;

struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = LIVE.fetch_add(l.size(), Relaxed) + l.size();
            PEAK.fetch_max(now, Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        LIVE.fetch_sub(l.size(), Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let q = unsafe { System.realloc(p, l, new) };
        if !q.is_null() {
            if new >= l.size() {
                let now = LIVE.fetch_add(new - l.size(), Relaxed) + new - l.size();
                PEAK.fetch_max(now, Relaxed);
            } else {
                LIVE.fetch_sub(l.size() - new, Relaxed);
            }
        }
        q
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let threads = rayon::current_num_threads();
    println!("curvature_speed: rayon threads = {threads}");
    println!(
        "{:>9} {:>10} {:>11} {:>11} {:>11} {:>9}",
        "vertices", "setting", "median_s", "min_s", "us/vertex", "B/vertex"
    );
    let freqs: &[u32] = if quick { &[32, 100] } else { &[32, 100, 316] };
    let settings: Vec<(&str, Options)> = vec![
        ("fast", Preset::Fast.options()),
        (
            "cotan",
            Options {
                method: Method::Cotan,
                ..Preset::Fast.options()
            },
        ),
        ("balanced", Preset::Balanced.options()),
        ("accurate", Preset::Accurate.options()),
    ];
    for &f in freqs {
        let s = geodesic_sphere(f, 1.0);
        let n = s.mesh.positions.len();
        for (name, opts) in &settings {
            let repeats = if n > 500_000 { 5 } else { 9 };
            let mut times = Vec::new();
            let mut extra = 0usize;
            for _ in 0..repeats {
                let base = LIVE.load(Relaxed);
                PEAK.store(base, Relaxed);
                let t0 = Instant::now();
                let c = estimate(&s.mesh, opts).expect("valid mesh");
                times.push(t0.elapsed().as_secs_f64());
                extra = extra.max(PEAK.load(Relaxed) - base);
                assert_eq!(c.mean.len(), n);
                drop(c);
            }
            times.sort_by(|a, b| a.total_cmp(b));
            let med = times[times.len() / 2];
            println!(
                "{:>9} {:>10} {:>11.4} {:>11.4} {:>11.3} {:>9.0}",
                n,
                name,
                med,
                times[0],
                med / n as f64 * 1e6,
                extra as f64 / n as f64
            );
        }
    }
}
