//! Batch outputs written in place: the caller owns one flat column per
//! output (numpy arrays preallocated by Python), each with a fixed number of
//! scalars per user, and every user's result goes straight into its rows.
//! Nothing per user is collected first, so a batch allocates only its task
//! list; users are split into tasks of `chunk` consecutive users, each user
//! computed by the same function, so the bits do not depend on `chunk` or
//! on the thread count.

use crate::dd::DD;
use rayon::prelude::*;

/// Output columns, by scalar type. Column `c` of a type holds
/// `width[c]` scalars per user (a double-double counts as 2 f64).
#[derive(Default)]
pub struct Cols<'a> {
    pub f64s: Vec<&'a mut [f64]>,
    pub i8s: Vec<&'a mut [i8]>,
    pub u8s: Vec<&'a mut [u8]>,
    pub bools: Vec<&'a mut [bool]>,
    pub i32s: Vec<&'a mut [i32]>,
}

/// Scalars per user of each column of a `Cols`, in the same order.
#[derive(Clone, Debug, Default)]
pub struct Widths {
    pub f64s: Vec<usize>,
    pub i8s: Vec<usize>,
    pub u8s: Vec<usize>,
    pub bools: Vec<usize>,
    pub i32s: Vec<usize>,
}

/// The rows of one task's users: user `j` of the task owns
/// `col[j * width .. (j + 1) * width]` of every column.
pub struct Rows<'a> {
    cols: Cols<'a>,
    widths: &'a Widths,
}

impl Rows<'_> {
    /// Double-double values into f64 column `c` as (hi, lo) pairs.
    #[inline]
    pub fn dd(&mut self, c: usize, j: usize, v: impl IntoIterator<Item = DD>) {
        let w = self.widths.f64s[c];
        let row = &mut self.cols.f64s[c][j * w..(j + 1) * w];
        for (pair, d) in row.chunks_exact_mut(2).zip(v) {
            pair[0] = d.hi;
            pair[1] = d.lo;
        }
    }

    /// One f64 into column `c` (of width 1).
    #[inline]
    pub fn f64(&mut self, c: usize, j: usize, v: f64) {
        self.cols.f64s[c][j * self.widths.f64s[c]] = v;
    }

    /// f64 values into column `c` (its width values per user).
    #[inline]
    pub fn f64s(&mut self, c: usize, j: usize, v: impl IntoIterator<Item = f64>) {
        let w = self.widths.f64s[c];
        self.cols.f64s[c][j * w..(j + 1) * w].iter_mut().zip(v).for_each(|(o, x)| *o = x);
    }

    #[inline]
    pub fn i8(&mut self, c: usize, j: usize, v: impl IntoIterator<Item = i8>) {
        let w = self.widths.i8s[c];
        self.cols.i8s[c][j * w..(j + 1) * w].iter_mut().zip(v).for_each(|(o, x)| *o = x);
    }

    #[inline]
    pub fn u8(&mut self, c: usize, j: usize, v: impl IntoIterator<Item = u8>) {
        let w = self.widths.u8s[c];
        self.cols.u8s[c][j * w..(j + 1) * w].iter_mut().zip(v).for_each(|(o, x)| *o = x);
    }

    #[inline]
    pub fn i32(&mut self, c: usize, j: usize, v: impl IntoIterator<Item = i32>) {
        let w = self.widths.i32s[c];
        self.cols.i32s[c][j * w..(j + 1) * w].iter_mut().zip(v).for_each(|(o, x)| *o = x);
    }

    #[inline]
    pub fn bools(&mut self, c: usize, j: usize, v: impl IntoIterator<Item = bool>) {
        let w = self.widths.bools[c];
        self.cols.bools[c][j * w..(j + 1) * w].iter_mut().zip(v).for_each(|(o, x)| *o = x);
    }
}

fn check<T>(kind: &str, cols: &[&mut [T]], widths: &[usize], n: usize) -> Result<(), String> {
    if cols.len() != widths.len() {
        return Err(format!("{} {kind} output columns given, {} expected", cols.len(), widths.len()));
    }
    for (i, (c, &w)) in cols.iter().zip(widths).enumerate() {
        if c.len() != n * w {
            return Err(format!("{kind} output column {i}: {} scalars, expected {n} elements x {w}", c.len()));
        }
    }
    Ok(())
}

/// Task `k`'s slice of every column of one type.
fn split<'a, T>(cols: Vec<&'a mut [T]>, widths: &[usize], chunk: usize, tasks: usize) -> Vec<Vec<&'a mut [T]>> {
    let mut per_task: Vec<Vec<&'a mut [T]>> = (0..tasks).map(|_| Vec::with_capacity(cols.len())).collect();
    for (col, &w) in cols.into_iter().zip(widths) {
        if w == 0 {
            per_task.iter_mut().for_each(|t| t.push(&mut []));
            continue;
        }
        for (t, part) in per_task.iter_mut().zip(col.chunks_mut(chunk * w)) {
            t.push(part);
        }
    }
    per_task
}

/// For every user i in 0..n, `write(&compute(i), rows, j)` with j the
/// user's index inside its task; in parallel, tasks of `chunk` users.
/// Err when a column's length is not n times its width.
pub fn par_fill<T, C, W>(
    n: usize,
    chunk: usize,
    cols: Cols<'_>,
    widths: &Widths,
    compute: C,
    write: W,
) -> Result<(), String>
where
    C: Fn(usize) -> T + Sync + Send,
    W: Fn(&T, &mut Rows<'_>, usize) + Sync + Send,
{
    par_fill_batched((n, chunk, 1), (cols, widths), |r, out: &mut Vec<T>| out.extend(r.map(&compute)), write)
}

/// `par_fill` for kernels that compute several consecutive users at once
/// (SIMD lanes): `compute(range, out)` pushes the results of the users in
/// `range` in order; ranges are `batch` users long (shorter at the end of
/// a task) and start at multiples of `batch` from the task's first user,
/// itself a multiple of `chunk`. The bits must not depend on the grouping
/// (every user is independent), so they depend on neither chunk nor batch.
/// `sizes` = (n, chunk, batch), `out` = the columns and their widths.
pub fn par_fill_batched<T, C, W>(
    sizes: (usize, usize, usize),
    out: (Cols<'_>, &Widths),
    compute: C,
    write: W,
) -> Result<(), String>
where
    C: Fn(std::ops::Range<usize>, &mut Vec<T>) + Sync + Send,
    W: Fn(&T, &mut Rows<'_>, usize) + Sync + Send,
{
    let ((n, chunk, batch), (cols, widths)) = (sizes, out);
    check("f64", &cols.f64s, &widths.f64s, n)?;
    check("i8", &cols.i8s, &widths.i8s, n)?;
    check("u8", &cols.u8s, &widths.u8s, n)?;
    check("bool", &cols.bools, &widths.bools, n)?;
    check("i32", &cols.i32s, &widths.i32s, n)?;
    // at most n users per task: chunk * width then never exceeds a column
    let chunk = chunk.clamp(1, n.max(1));
    let batch = batch.max(1);
    let tasks = n.div_ceil(chunk);
    let mut f = split(cols.f64s, &widths.f64s, chunk, tasks).into_iter();
    let mut i = split(cols.i8s, &widths.i8s, chunk, tasks).into_iter();
    let mut u = split(cols.u8s, &widths.u8s, chunk, tasks).into_iter();
    let mut b = split(cols.bools, &widths.bools, chunk, tasks).into_iter();
    let mut w = split(cols.i32s, &widths.i32s, chunk, tasks).into_iter();
    let parts: Vec<Rows<'_>> = (0..tasks)
        .map(|_| Rows {
            cols: Cols {
                f64s: f.next().unwrap(),
                i8s: i.next().unwrap(),
                u8s: u.next().unwrap(),
                bools: b.next().unwrap(),
                i32s: w.next().unwrap(),
            },
            widths,
        })
        .collect();
    let task = |(k, mut rows): (usize, Rows<'_>)| {
        let start = k * chunk;
        let len = chunk.min(n - start);
        let mut out = Vec::with_capacity(batch.min(len));
        for j0 in (0..len).step_by(batch) {
            let j1 = (j0 + batch).min(len);
            out.clear();
            compute(start + j0..start + j1, &mut out);
            debug_assert_eq!(out.len(), j1 - j0);
            for (j, r) in (j0..j1).zip(&out) {
                write(r, &mut rows, j);
            }
        }
    };
    if rayon::current_num_threads() == 1 {
        // one thread: the tasks on the calling thread, in order; handing each batch
        // to the pool's thread and back costs a wake-up and, on a busy machine,
        // a move to the other core with cold caches (same tasks, same bits)
        parts.into_iter().enumerate().for_each(task);
    } else {
        parts.into_par_iter().enumerate().for_each(task);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the obvious sequential loop; every chunk size and thread
    /// count must give the same columns, and bad lengths are refused.
    #[test]
    fn par_fill_equals_the_sequential_loop_for_any_chunk_and_batch() {
        let n = 1003;
        let widths = Widths { f64s: vec![4, 1], i8s: vec![2], u8s: vec![], bools: vec![1], i32s: vec![1] };
        let fill = |chunk: usize, threads: usize| {
            let (mut a, mut b, mut c, mut d) = (vec![0.0; 4 * n], vec![0.0; n], vec![0i8; 2 * n], vec![false; n]);
            let mut e = vec![0i32; n];
            let cols = Cols {
                f64s: vec![&mut a, &mut b],
                i8s: vec![&mut c],
                u8s: vec![],
                bools: vec![&mut d],
                i32s: vec![&mut e],
            };
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                par_fill(
                    n,
                    chunk,
                    cols,
                    &widths,
                    |i| i as f64,
                    |&x, r, j| {
                        r.dd(0, j, [DD::from_parts(x, 0.5), DD::from_parts(-x, 0.25)]);
                        r.f64(1, j, x * 3.0);
                        r.i8(0, j, [(x as i64 % 7) as i8, -1]);
                        r.bools(0, j, [x as i64 % 2 == 0]);
                        r.i32(0, j, [-(x as i32)]);
                    },
                )
            })
            .unwrap();
            (a, b, c, d, e)
        };
        let want_a: Vec<f64> = (0..n).flat_map(|i| [i as f64, 0.5, -(i as f64), 0.25]).collect();
        let want_b: Vec<f64> = (0..n).map(|i| 3.0 * i as f64).collect();
        let want_c: Vec<i8> = (0..n).flat_map(|i| [(i % 7) as i8, -1]).collect();
        let want_d: Vec<bool> = (0..n).map(|i| i % 2 == 0).collect();
        let want_e: Vec<i32> = (0..n).map(|i| -(i as i32)).collect();
        for (chunk, threads) in [(1, 1), (7, 2), (64, 3), (5000, 2)] {
            assert_eq!(
                fill(chunk, threads),
                (want_a.clone(), want_b.clone(), want_c.clone(), want_d.clone(), want_e.clone()),
                "chunk {chunk}"
            );
        }
        // batched kernels: any batch length gives the same columns
        for (chunk, batch) in [(7, 3), (64, 8), (1, 4)] {
            let mut a = vec![0.0; n];
            let cols = Cols { f64s: vec![&mut a], ..Default::default() };
            let w = Widths { f64s: vec![1], ..Default::default() };
            let compute = |r: std::ops::Range<usize>, out: &mut Vec<f64>| out.extend(r.map(|i| i as f64 * 3.0));
            par_fill_batched((n, chunk, batch), (cols, &w), compute, |&x, r, j| r.f64(0, j, x)).unwrap();
            assert_eq!(a, want_b, "chunk {chunk} batch {batch}");
        }
        let mut short = vec![0.0; 3];
        let cols = Cols { f64s: vec![&mut short], ..Default::default() };
        let w = Widths { f64s: vec![2], ..Default::default() };
        let err = par_fill(2, 1, cols, &w, |i| i, |_, _, _| {}).unwrap_err();
        assert!(err.contains("3 scalars, expected 2 elements x 2"), "{err}");
    }
}
