//! Curvature speed benchmark: geodesic spheres of ~10k, ~100k and ~1M vertices, quadric
//! 2-ring (the `fast` preset), `balanced`, `accurate` and cotan; median wall time of
//! repeats, the rayon thread count, and the extra memory per vertex.
//!
//! Memory is measured with a counting global allocator (this binary only): the peak of live
//! heap bytes during `estimate` minus the live bytes before it (mesh excluded), divided by
//! the vertex count. `cpu_s` is the mean process CPU time per run (all threads). Run:
//! `cargo bench --bench curvature_speed [-- --quick]`.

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
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        // Forward to calloc so zeroed pages stay lazy, as without the counter.
        let p = unsafe { System.alloc_zeroed(l) };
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

/// Process CPU time (user + system, all threads) in seconds from /proc/self/stat (Linux);
/// 0 elsewhere. Reported beside wall time because the machine may be shared: on an idle
/// machine wall ~= cpu / threads.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the parenthesised command name; utime and stime are the 12th and 13th.
    let rest = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0 // USER_HZ is 100 on Linux
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let threads = rayon::current_num_threads();
    println!("curvature_speed: rayon threads = {threads}");
    println!(
        "{:>9} {:>10} {:>10} {:>10} {:>10} {:>11} {:>9}",
        "vertices", "setting", "median_s", "min_s", "cpu_s", "us/vertex", "B/vertex"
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
            let cpu0 = cpu_seconds();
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
            let cpu = (cpu_seconds() - cpu0) / repeats as f64;
            times.sort_by(|a, b| a.total_cmp(b));
            let med = times[times.len() / 2];
            println!(
                "{:>9} {:>10} {:>10.4} {:>10.4} {:>10.3} {:>11.3} {:>9.0}",
                n,
                name,
                med,
                times[0],
                cpu,
                med / n as f64 * 1e6,
                extra as f64 / n as f64
            );
        }
    }
}
