//! The threads of a step: each rank's rayon pool (sized by `sph-solve run --threads`), and the
//! two shapes of parallel work the passes use. With a pool of one thread the work runs in order
//! on the calling thread, so its data stays in that core's cache; the results never depend on
//! the number of threads (every element is computed by the same arithmetic in either case).

use rayon::prelude::*;

/// Elements per block of [`for_each_block`] at least (fewer blocks than this per thread cost
/// more in hand-offs than they gain).
const MIN_BLOCK: usize = 4096;

/// `f` on every task, on the threads of the current rayon pool (in order on the calling thread
/// when the pool has one).
pub fn for_each_task<T: Send>(tasks: &mut [T], f: impl Fn(&mut T) + Sync + Send) {
    if rayon::current_num_threads() == 1 {
        tasks.iter_mut().for_each(f);
    } else {
        tasks.par_iter_mut().for_each(f);
    }
}

/// `f(offset, block)` on consecutive blocks of `slice` (`offset`: the index of the block's
/// first element), on the threads of the current rayon pool (the whole slice at once on the
/// calling thread when the pool has one).
pub fn for_each_block<T: Send>(slice: &mut [T], f: impl Fn(usize, &mut [T]) + Sync + Send) {
    let threads = rayon::current_num_threads();
    if threads == 1 || slice.len() < 2 * MIN_BLOCK {
        f(0, slice);
        return;
    }
    let block = slice.len().div_ceil(4 * threads).max(MIN_BLOCK);
    slice
        .par_chunks_mut(block)
        .enumerate()
        .for_each(|(k, b)| f(k * block, b));
}
