//! The only place that names rayon: deterministic parallel helpers.
//!
//! Float reductions use fixed-size chunks folded in order, so results are bit-identical for
//! any thread count.

/// Chunk length of deterministic reductions (independent of the pool size).
pub const CHUNK: usize = 4096;

/// Maps `f` over `items` in parallel, preserving order.
pub fn map<T, U, F>(items: &[T], f: F) -> Vec<U>
where
    T: Sync,
    U: Send,
    F: Fn(&T) -> U + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        items.par_iter().map(f).collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        items.iter().map(f).collect()
    }
}

/// Maps `f` over `(index, item)` of `items` in parallel, consuming them and preserving order:
/// what each item owns is dropped as soon as `f` is done with it, so a conversion of large
/// items does not hold the input and the output whole at once.
pub fn map_owned<T, U, F>(items: Vec<T>, f: F) -> Vec<U>
where
    T: Send,
    U: Send,
    F: Fn(usize, T) -> U + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        items
            .into_par_iter()
            .enumerate()
            .map(|(i, t)| f(i, t))
            .collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        items
            .into_iter()
            .enumerate()
            .map(|(i, t)| f(i, t))
            .collect()
    }
}

/// Maps `f` over `0..n` in parallel, preserving order.
pub fn map_range<U, F>(n: usize, f: F) -> Vec<U>
where
    U: Send,
    F: Fn(usize) -> U + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        (0..n).into_par_iter().map(f).collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        (0..n).map(f).collect()
    }
}

/// Sum of `f(i)` over `0..n`, in fixed chunks of [`CHUNK`] whose partial sums are added in
/// order: bit-identical for any thread count.
pub fn chunked_sum<F>(n: usize, f: F) -> f64
where
    F: Fn(usize) -> f64 + Sync + Send,
{
    let n_chunks = n.div_ceil(CHUNK);
    let partials = map_range(n_chunks, |c| {
        let mut s = 0.0;
        for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
            s += f(i);
        }
        s
    });
    partials.into_iter().fold(0.0, |a, b| a + b)
}

/// Number of threads of the current pool.
pub fn current_threads() -> usize {
    #[cfg(feature = "parallel")]
    {
        rayon::current_num_threads()
    }
    #[cfg(not(feature = "parallel"))]
    {
        1
    }
}

/// A rayon pool of `n` threads for `Engine::with_thread_pool`.
pub fn thread_pool(
    n: usize,
) -> Result<std::sync::Arc<rayon::ThreadPool>, rayon::ThreadPoolBuildError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map(std::sync::Arc::new)
}
