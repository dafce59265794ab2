//! Wall-clock timing of repeated runs, summarised by the median.

use std::time::Instant;

/// Runs `f` up to `max_runs` times (at least once), stopping early once the runs so far took
/// `budget_seconds` in total, and returns the last result with the wall-clock seconds of every
/// run, in run order.
///
/// The budget keeps slow settings on huge meshes from dominating a sweep (one 12 s run is
/// measured once, a 10 ms run five times). The first run is timed like the others (no warm-up
/// is discarded). Propagates the first error `f` returns.
pub fn time_runs<T, E>(
    max_runs: u32,
    budget_seconds: f64,
    mut f: impl FnMut() -> Result<T, E>,
) -> Result<(T, Vec<f64>), E> {
    let max_runs = max_runs.max(1);
    let mut seconds = Vec::with_capacity(max_runs as usize);
    let mut last = None;
    let mut total = 0.0;
    while seconds.len() < max_runs as usize && (seconds.is_empty() || total < budget_seconds) {
        let start = Instant::now();
        let value = f()?;
        let dt = start.elapsed().as_secs_f64();
        seconds.push(dt);
        total += dt;
        last = Some(value);
    }
    Ok((last.expect("at least one run"), seconds))
}

/// Median of `values` (mean of the two middle values for an even count); NaN when empty.
pub fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_odd_even_empty() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn time_runs_counts_and_propagates_errors() {
        let mut calls = 0;
        let (v, t) = time_runs::<_, ()>(4, f64::INFINITY, || {
            calls += 1;
            Ok(calls)
        })
        .unwrap();
        assert_eq!((v, t.len()), (4, 4));
        // A zero budget still runs once.
        let (_, t) = time_runs::<_, ()>(4, 0.0, || Ok(())).unwrap();
        assert_eq!(t.len(), 1);
        // Runs stop as soon as the budget is used up: every run but the last started under
        // budget, and the last one reached it (whatever the machine's speed).
        let (_, t) = time_runs::<_, ()>(100, 0.02, || {
            std::thread::sleep(std::time::Duration::from_millis(4));
            Ok(())
        })
        .unwrap();
        let before_last: f64 = t[..t.len() - 1].iter().sum();
        assert!(t.len() < 100 && before_last < 0.02 && before_last + t[t.len() - 1] >= 0.02);
        assert!(t.iter().all(|s| *s >= 0.0));
        let mut calls = 0;
        let r: Result<(u32, _), &str> = time_runs(5, f64::INFINITY, || {
            calls += 1;
            if calls == 2 {
                Err("boom")
            } else {
                Ok(calls)
            }
        });
        assert_eq!(r.unwrap_err(), "boom");
        assert_eq!(calls, 2);
    }
}
