//! A dense linear assignment solver: Jonker-Volgenant (1987), shortest augmenting paths with
//! its column reduction, reduction transfer and augmenting row reduction as the start.
//!
//! [`solve`] finds, for a square cost matrix, the permutation of least total cost;
//! [`solve_rectangular`], for a matrix with fewer rows than columns, the least-cost way to
//! give every row its own column, without padding the matrix square (a 2 x 100,000 matrix
//! padded would be 80 GB). The allocators build on them (maximisation and refusals are
//! theirs). Plain `f64` arithmetic, no allocation beyond a few vectors of the sides' lengths.

/// No row or column: a slot of the partial assignment not yet filled.
const NONE: usize = usize::MAX;

/// The least-cost assignment of a square matrix: `row_to_col[i]` is row `i`'s column.
///
/// `costs` is row-major, `n * n` finite numbers (not checked here; the allocators give only
/// finite ones). Deterministic: ties are broken by position.
pub fn solve(n: usize, costs: &[f64]) -> Vec<usize> {
    debug_assert_eq!(costs.len(), n * n);
    if n == 0 {
        return Vec::new();
    }
    let mut s = State { v: vec![0.0f64; n], x: vec![NONE; n], y: vec![NONE; n] };
    let matches = column_reduction(n, costs, &mut s);
    let mut free = reduction_transfer(n, costs, &matches, &mut s);
    // The step budget bounds the float edge case where prices creep down by tiny amounts.
    let mut budget = 16 * n + 64;
    for _ in 0..2 {
        free = augmenting_row_reduction(n, costs, free, &mut budget, &mut s);
    }
    augmentation(n, costs, &free, &mut s);
    s.x
}

/// What the phases hand on: the column prices and the partial assignment both ways.
struct State {
    /// Each column's price (the dual variable).
    v: Vec<f64>,
    /// Row -> column, or [`NONE`].
    x: Vec<usize>,
    /// Column -> row, or [`NONE`].
    y: Vec<usize>,
}

/// Column reduction, reading the matrix row by row: each column is priced at its least cost
/// and given to that row if the row has no cheaper column yet. Returns how many columns had
/// each row as their least.
fn column_reduction(n: usize, costs: &[f64], s: &mut State) -> Vec<u32> {
    let State { v, x, y } = s;
    let mut col_min = costs[..n].to_vec();
    let mut col_arg = vec![0usize; n];
    for i in 1..n {
        let row = &costs[i * n..(i + 1) * n];
        for j in 0..n {
            if row[j] < col_min[j] {
                col_min[j] = row[j];
                col_arg[j] = i;
            }
        }
    }
    let mut matches = vec![0u32; n];
    for j in (0..n).rev() {
        v[j] = col_min[j];
        let i = col_arg[j];
        matches[i] += 1;
        if matches[i] == 1 {
            x[i] = j;
            y[j] = i;
        } else if v[j] < v[x[i]] {
            let j1 = x[i];
            x[i] = j;
            y[j] = i;
            y[j1] = NONE;
        }
    }
    matches
}

/// Reduction transfer: a row that was the least of exactly one column lowers that column's
/// price by its margin over the row's next best. Returns the rows left free, in order.
fn reduction_transfer(n: usize, costs: &[f64], matches: &[u32], s: &mut State) -> Vec<usize> {
    let State { v, x, .. } = s;
    let mut free: Vec<usize> = Vec::with_capacity(n);
    for i in 0..n {
        if matches[i] == 0 {
            free.push(i);
        } else if matches[i] == 1 {
            let j1 = x[i];
            let row = &costs[i * n..(i + 1) * n];
            let mut min = f64::INFINITY;
            for j in 0..n {
                if j != j1 {
                    let h = row[j] - v[j];
                    if h < min {
                        min = h;
                    }
                }
            }
            if min.is_finite() {
                v[j1] -= min;
            }
        }
    }
    free
}

/// One pass of augmenting row reduction over the free rows: each takes its least reduced
/// cost column, displacing that column's row, which tries again at once when the price fell.
/// Each step keeps every assigned row on a least reduced cost; a step spends one of `budget`,
/// and rows met with none left stay free. Returns the rows still free, in order.
fn augmenting_row_reduction(
    n: usize,
    costs: &[f64],
    mut queue: Vec<usize>,
    budget: &mut usize,
    s: &mut State,
) -> Vec<usize> {
    let State { v, x, y } = s;
    let mut k = 0;
    let mut next_free = Vec::with_capacity(queue.len());
    while k < queue.len() {
        let i = queue[k];
        k += 1;
        if *budget == 0 {
            next_free.push(i);
            continue;
        }
        *budget -= 1;
        let row = &costs[i * n..(i + 1) * n];
        let mut umin = row[0] - v[0];
        let mut j1 = 0;
        let mut usubmin = f64::INFINITY;
        let mut j2 = NONE;
        for j in 1..n {
            let h = row[j] - v[j];
            if h < usubmin {
                if h >= umin {
                    usubmin = h;
                    j2 = j;
                } else {
                    usubmin = umin;
                    umin = h;
                    j2 = j1;
                    j1 = j;
                }
            }
        }
        let mut i0 = y[j1];
        let decrease = usubmin - umin;
        if decrease > 0.0 && decrease.is_finite() {
            v[j1] -= decrease;
        } else if i0 != NONE && j2 != NONE {
            j1 = j2;
            i0 = y[j2];
        }
        x[i] = j1;
        y[j1] = i;
        if i0 != NONE {
            x[i0] = NONE;
            if decrease > 0.0 && decrease.is_finite() {
                // Try the displaced row again at once.
                k -= 1;
                queue[k] = i0;
            } else {
                next_free.push(i0);
            }
        }
    }
    next_free
}

/// Augmentation: for each free row, a shortest augmenting path (Dijkstra on reduced costs),
/// then the prices of the settled columns updated and the path flipped.
fn augmentation(n: usize, costs: &[f64], free: &[usize], s: &mut State) {
    let State { v, x, y } = s;
    let mut d = vec![0.0f64; n];
    let mut pred = vec![0usize; n];
    let mut collist: Vec<usize> = (0..n).collect();
    for &free_row in free {
        let row = &costs[free_row * n..(free_row + 1) * n];
        for j in 0..n {
            d[j] = row[j] - v[j];
            pred[j] = free_row;
            collist[j] = j;
        }
        let mut low = 0;
        let mut up = 0;
        let mut last = 0;
        let mut min = 0.0;
        let end_of_path;
        'search: loop {
            if up == low {
                last = low;
                min = d[collist[up]];
                up += 1;
                // As in Jonker and Volgenant's code: the scan's start is fixed when it begins,
                // while `up` grows inside it.
                #[allow(clippy::mut_range_bound)]
                for k in up..n {
                    let j = collist[k];
                    let h = d[j];
                    if h <= min {
                        if h < min {
                            up = low;
                            min = h;
                        }
                        collist[k] = collist[up];
                        collist[up] = j;
                        up += 1;
                    }
                }
                for &j in &collist[low..up] {
                    if y[j] == NONE {
                        end_of_path = j;
                        break 'search;
                    }
                }
            }
            let j1 = collist[low];
            low += 1;
            let i = y[j1];
            let row_i = &costs[i * n..(i + 1) * n];
            let h = row_i[j1] - v[j1] - min;
            let mut k = up;
            while k < n {
                let j = collist[k];
                let v2 = row_i[j] - v[j] - h;
                if v2 < d[j] {
                    pred[j] = i;
                    if v2 == min {
                        if y[j] == NONE {
                            end_of_path = j;
                            // Prices of the columns scanned so far are updated below.
                            break 'search;
                        }
                        collist[k] = collist[up];
                        collist[up] = j;
                        up += 1;
                    }
                    d[j] = v2;
                }
                k += 1;
            }
        }
        // Update the prices of the columns whose distances were settled.
        for &j1 in &collist[..last] {
            v[j1] += d[j1] - min;
        }
        // Flip the alternating path.
        let mut j = end_of_path;
        loop {
            let i = pred[j];
            y[j] = i;
            let next = x[i];
            x[i] = j;
            if i == free_row {
                break;
            }
            j = next;
        }
    }
}

/// The least-cost assignment of every row of a `rows x cols` matrix (`rows <= cols`) to a
/// column of its own: `row_to_col[i]` is row `i`'s column.
///
/// Shortest augmenting paths with row and column potentials, one row added at a time (a
/// Dijkstra search over the columns from it): O(rows^2 x cols) time and O(cols) memory beside
/// the matrix. `costs` is row-major, `rows * cols` finite numbers. Deterministic: ties go to
/// the lowest column.
pub fn solve_rectangular(rows: usize, cols: usize, costs: &[f64]) -> Vec<usize> {
    debug_assert!(rows <= cols);
    debug_assert_eq!(costs.len(), rows * cols);
    // Column 0 of the potentials and links is a virtual column: the start of each search.
    let mut row_price = vec![0.0f64; rows + 1];
    let mut col_price = vec![0.0f64; cols + 1];
    // The row (from 1) holding each column (from 1), 0 for none.
    let mut holder = vec![0usize; cols + 1];
    let mut came_from = vec![0usize; cols + 1];
    let mut slack = vec![f64::INFINITY; cols + 1];
    let mut reached = vec![false; cols + 1];
    for row in 1..=rows {
        holder[0] = row;
        let mut col = 0usize;
        slack.fill(f64::INFINITY);
        reached.fill(false);
        loop {
            reached[col] = true;
            let from = holder[col];
            let line = &costs[(from - 1) * cols..from * cols];
            let mut delta = f64::INFINITY;
            let mut next = 0usize;
            for j in 1..=cols {
                if reached[j] {
                    continue;
                }
                let reduced = line[j - 1] - row_price[from] - col_price[j];
                if reduced < slack[j] {
                    slack[j] = reduced;
                    came_from[j] = col;
                }
                if slack[j] < delta {
                    delta = slack[j];
                    next = j;
                }
            }
            if next == 0 {
                // Only when a cost is not finite (not given here): leave the row unplaced.
                break;
            }
            for j in 0..=cols {
                if reached[j] {
                    row_price[holder[j]] += delta;
                    col_price[j] -= delta;
                } else {
                    slack[j] -= delta;
                }
            }
            col = next;
            if holder[col] == 0 {
                // A free column: flip the path back to the virtual start.
                while col != 0 {
                    let prev = came_from[col];
                    holder[col] = holder[prev];
                    col = prev;
                }
                break;
            }
        }
    }
    let mut row_to_col = vec![NONE; rows];
    for (j, &r) in holder.iter().enumerate().skip(1) {
        if r != 0 {
            row_to_col[r - 1] = j - 1;
        }
    }
    row_to_col
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(n: usize, costs: &[f64]) -> f64 {
        fn go(n: usize, costs: &[f64], row: usize, used: &mut Vec<bool>, acc: f64, best: &mut f64) {
            if row == n {
                *best = best.min(acc);
                return;
            }
            for j in 0..n {
                if !used[j] {
                    used[j] = true;
                    go(n, costs, row + 1, used, acc + costs[row * n + j], best);
                    used[j] = false;
                }
            }
        }
        let mut best = f64::INFINITY;
        go(n, costs, 0, &mut vec![false; n], 0.0, &mut best);
        best
    }

    fn total(n: usize, costs: &[f64], x: &[usize]) -> f64 {
        (0..n).map(|i| costs[i * n + x[i]]).sum()
    }

    fn is_permutation(x: &[usize]) -> bool {
        let mut seen = vec![false; x.len()];
        x.iter().all(|&j| j < x.len() && !std::mem::replace(&mut seen[j], true))
    }

    #[test]
    fn a_known_matrix_is_solved() {
        let costs = [4.0, 1.0, 3.0, 2.0, 0.0, 5.0, 3.0, 2.0, 2.0];
        let x = solve(3, &costs);
        assert_eq!(x, vec![1, 0, 2]);
        assert_eq!(total(3, &costs, &x), 5.0);
    }

    /// A xorshift generator: the tests' matrices, the same on every run.
    fn xorshift(mut seed: u64) -> impl FnMut() -> u64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        }
    }

    #[test]
    fn random_small_matrices_match_brute_force() {
        let mut next = xorshift(0x9e3779b97f4a7c15);
        for round in 0..3000 {
            let n = 1 + (next() % 7) as usize;
            // Few distinct values make ties, the hard case.
            let levels = if round % 2 == 0 { 3 } else { 1000 };
            let costs: Vec<f64> = (0..n * n).map(|_| -((next() % levels) as f64)).collect();
            let x = solve(n, &costs);
            assert!(is_permutation(&x), "{costs:?}");
            assert_eq!(total(n, &costs, &x), brute(n, &costs), "{costs:?}");
        }
    }

    fn brute_rectangular(rows: usize, cols: usize, costs: &[f64]) -> f64 {
        fn go(
            cols: usize,
            costs: &[f64],
            rows: usize,
            row: usize,
            used: &mut Vec<bool>,
            acc: f64,
            best: &mut f64,
        ) {
            if row == rows {
                *best = best.min(acc);
                return;
            }
            for j in 0..cols {
                if !used[j] {
                    used[j] = true;
                    go(cols, costs, rows, row + 1, used, acc + costs[row * cols + j], best);
                    used[j] = false;
                }
            }
        }
        let mut best = f64::INFINITY;
        go(cols, costs, rows, 0, &mut vec![false; cols], 0.0, &mut best);
        best
    }

    #[test]
    fn random_rectangular_matrices_match_brute_force() {
        let mut next = xorshift(0x2545f4914f6cdd1d);
        for round in 0..3000 {
            let rows = 1 + (next() % 5) as usize;
            let cols = rows + (next() % 4) as usize;
            let levels = if round % 2 == 0 { 3 } else { 1000 };
            let costs: Vec<f64> = (0..rows * cols).map(|_| -((next() % levels) as f64)).collect();
            let x = solve_rectangular(rows, cols, &costs);
            let mut seen = vec![false; cols];
            assert!(x.iter().all(|&j| j < cols && !std::mem::replace(&mut seen[j], true)), "{costs:?}");
            let got: f64 = (0..rows).map(|i| costs[i * cols + x[i]]).sum();
            assert_eq!(got, brute_rectangular(rows, cols, &costs), "{rows}x{cols} {costs:?}");
        }
    }

    #[test]
    fn a_long_thin_matrix_is_solved_without_padding() {
        let cols = 100_000;
        let costs: Vec<f64> = (0..2 * cols).map(|k| ((k * 7919) % 1000) as f64).collect();
        let x = solve_rectangular(2, cols, &costs);
        let best0 = (0..cols).map(|j| costs[j]).fold(f64::INFINITY, f64::min);
        assert_eq!(costs[x[0]], best0);
        assert_ne!(x[0], x[1]);
    }
}
