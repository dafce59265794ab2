//! Wall-clock timing of repeated runs, summarised by the median.

use std::time::Instant;

/// Runs `f` `repeats` times (at least once) and returns the last result with the wall-clock
/// seconds of every run, in run order.
///
/// The first run is timed like the others (no warm-up is discarded): the caller decides how
/// many repeats make the median robust. Propagates the first error `f` returns.
pub fn time_runs<T, E>(
    repeats: u32,
    mut f: impl FnMut() -> Result<T, E>,
) -> Result<(T, Vec<f64>), E> {
    let repeats = repeats.max(1);
    let mut seconds = Vec::with_capacity(repeats as usize);
    let mut last = None;
    for _ in 0..repeats {
        let start = Instant::now();
        let value = f()?;
        seconds.push(start.elapsed().as_secs_f64());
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
        let (v, t) = time_runs::<_, ()>(4, || {
            calls += 1;
            Ok(calls)
        })
        .unwrap();
        assert_eq!((v, t.len()), (4, 4));
        assert!(t.iter().all(|s| *s >= 0.0));
        let mut calls = 0;
        let r: Result<(u32, _), &str> = time_runs(5, || {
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
