//! Pareto front of (time, error) points: the settings no other setting beats on both.

/// Marks the points on the Pareto front of `(time, error)` pairs, both to be minimised.
///
/// A point is on the front when no other point has `time <=` and `error <=` with at least one
/// strictly smaller. Exact ties (same time and error) are all on the front. Points with a
/// non-finite coordinate are never on the front and never dominate. Returns one flag per point.
/// Costs O(n log n).
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<bool> {
    let mut order: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].0.is_finite() && points[i].1.is_finite())
        .collect();
    // Sweep by increasing time, then increasing error: a point is on the front iff its error
    // is below every error seen at strictly smaller time, or equal to the best at equal time.
    order.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
    });
    let mut front = vec![false; points.len()];
    let mut best_error = f64::INFINITY;
    let mut k = 0;
    while k < order.len() {
        // Group equal times: only the smallest error of the group can be on the front.
        let t = points[order[k]].0;
        let group_best = points[order[k]].1;
        let mut end = k;
        while end < order.len() && points[order[end]].0 == t {
            end += 1;
        }
        if group_best < best_error {
            for &i in &order[k..end] {
                if points[i].1 == group_best {
                    front[i] = true;
                }
            }
            best_error = group_best;
        }
        k = end;
    }
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    /// True when `a` dominates `b`: no worse in both coordinates and better in one.
    fn dominates(a: (f64, f64), b: (f64, f64)) -> bool {
        a.0 <= b.0 && a.1 <= b.1 && (a.0 < b.0 || a.1 < b.1)
    }

    /// Brute-force definition the sweep must agree with.
    fn brute(points: &[(f64, f64)]) -> Vec<bool> {
        (0..points.len())
            .map(|i| {
                let p = points[i];
                p.0.is_finite()
                    && p.1.is_finite()
                    && !points
                        .iter()
                        .any(|&q| q.0.is_finite() && q.1.is_finite() && dominates(q, p))
            })
            .collect()
    }

    #[test]
    fn matches_brute_force_on_random_sets_with_ties() {
        let mut state = 0x9e3779b97f4a7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % 8) as f64 // few distinct values -> many ties
        };
        for _ in 0..500 {
            let n = 1 + (next() as usize) * 3;
            let pts: Vec<(f64, f64)> = (0..n).map(|_| (next(), next())).collect();
            assert_eq!(pareto_front(&pts), brute(&pts), "{pts:?}");
        }
    }

    #[test]
    fn non_finite_points_are_excluded() {
        let pts = [(1.0, f64::NAN), (2.0, 1.0), (f64::INFINITY, 0.0)];
        assert_eq!(pareto_front(&pts), vec![false, true, false]);
    }
}
