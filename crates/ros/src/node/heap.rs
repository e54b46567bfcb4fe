//! Returning freed heap memory to the operating system while the node runs.
//!
//! glibc's allocator keeps the pages of freed blocks that lie below the top of an arena, and
//! the node's threads (the DDS event loop above all) each allocate from arenas of their own.
//! A burst that allocates and frees tens of MiB (an input flood: four publishers' samples in
//! the DDS receive path; a renewed reliable publisher's retained samples) therefore leaves the
//! process's RSS at the burst's high-water mark, although heaptrack shows the heap itself back
//! at its size before (docs/node.md "Soak"). `MALLOC_ARENA_MAX=1` and the trim/mmap threshold
//! tunables did not change that; `malloc_trim(0)` does: since glibc 2.8 it walks every arena and
//! returns the whole free pages inside them too (`madvise(MADV_DONTNEED)`), not only the top.
//!
//! The [`HeapTrimmer`] calls it on a thread of its own every [`TRIM_PERIOD`]; a trim takes
//! the arenas' locks in turn, which the other threads wait for at most once per period (its
//! duration was not measured on its own: the soak's node ran at real time with it, lateness
//! median 50 us). On other C libraries the trimmer does nothing.

use std::sync::mpsc::{self, RecvTimeoutError, Sender};
use std::thread::JoinHandle;
use std::time::Duration;

/// How often the node returns freed heap pages (a tenth of the soak bench's RSS period).
pub const TRIM_PERIOD: Duration = Duration::from_secs(1);

/// Returns the allocator's free pages to the operating system; whether any were returned.
pub fn release_free_heap() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: malloc_trim only takes the allocator's own locks; 0 keeps no padding.
        unsafe { libc::malloc_trim(0) != 0 }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

/// Bytes the allocator has handed out and not had back (glibc's `mallinfo2`: the blocks in
/// use in every arena plus the mmapped ones); `None` on other C libraries. Unlike RSS it does
/// not count free pages the allocator keeps, so it tells growth of the live heap from
/// fragmentation. Walks every arena's bins under its lock: call it seldom (the trimmer does,
/// once a period).
pub fn heap_in_use_bytes() -> Option<u64> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallinfo2 only reads the allocator's statistics under its own locks.
        let info = unsafe { libc::mallinfo2() };
        Some((info.uordblks + info.hblkhd) as u64)
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        None
    }
}

/// A thread that calls [`release_free_heap`] every `period` until dropped, and reports
/// [`heap_in_use_bytes`] after each trim.
pub struct HeapTrimmer {
    stop: Option<Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl HeapTrimmer {
    /// Starts the thread (named `heap-trim`); `report` gets the heap in use after each trim.
    pub fn start(
        period: Duration,
        mut report: impl FnMut(Option<u64>) + Send + 'static,
    ) -> std::io::Result<Self> {
        let (stop, stopped) = mpsc::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("heap-trim".into())
            .spawn(move || {
                while let Err(RecvTimeoutError::Timeout) = stopped.recv_timeout(period) {
                    release_free_heap();
                    report(heap_in_use_bytes());
                }
            })?;
        Ok(Self {
            stop: Some(stop),
            thread: Some(thread),
        })
    }
}

impl Drop for HeapTrimmer {
    fn drop(&mut self) {
        // Dropping the sender wakes the thread at once (Disconnected).
        drop(self.stop.take());
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Taken by the tests that measure the whole process's heap or RSS.
    static BIG_ALLOCATIONS: std::sync::Mutex<()> = std::sync::Mutex::new(());

    #[test]
    fn the_trimmer_stops_at_once_when_dropped() {
        let trimmer = HeapTrimmer::start(Duration::from_secs(3600), |_| {}).unwrap();
        let t0 = std::time::Instant::now();
        drop(trimmer);
        // Not a timing test of the trim: a trimmer that waited out its period would take an hour.
        assert!(t0.elapsed() < Duration::from_secs(60));
    }

    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    #[test]
    fn the_heap_in_use_follows_live_blocks_not_freed_ones() {
        // mallinfo2 sums every arena of the process: the 64 MiB test below must not run
        // meanwhile, and the margins (12 of 16 MiB) allow for the other tests' allocations.
        let _alone = BIG_ALLOCATIONS.lock().unwrap_or_else(|e| e.into_inner());
        let (before, with_blocks, after) = std::thread::spawn(|| {
            let before = heap_in_use_bytes().unwrap();
            let blocks: Vec<Vec<u8>> = (0..16384).map(|i| vec![(i % 251) as u8; 1024]).collect();
            let with_blocks = heap_in_use_bytes().unwrap();
            drop(blocks);
            (before, with_blocks, heap_in_use_bytes().unwrap())
        })
        .join()
        .unwrap();
        let mib = |b: u64| b as f64 / 1048576.0;
        assert!(
            with_blocks > before + 12 * 1048576,
            "16 MiB of live blocks: {:.1} -> {:.1} MiB",
            mib(before),
            mib(with_blocks)
        );
        assert!(
            after + 12 * 1048576 < with_blocks,
            "the blocks freed: {:.1} -> {:.1} MiB",
            mib(with_blocks),
            mib(after)
        );
    }

    #[test]
    fn the_trimmer_reports_the_heap_after_each_trim() {
        let (tx, rx) = mpsc::channel();
        let trimmer = HeapTrimmer::start(Duration::from_millis(10), move |bytes| {
            let _ = tx.send(bytes);
        })
        .unwrap();
        let first = rx.recv_timeout(Duration::from_secs(60)).unwrap();
        drop(trimmer);
        assert_eq!(first.is_some(), heap_in_use_bytes().is_some());
    }

    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    #[test]
    fn freed_blocks_below_the_top_are_returned() {
        let _alone = BIG_ALLOCATIONS.lock().unwrap_or_else(|e| e.into_inner());
        // 64 MiB in 1 KiB blocks (below glibc's mmap threshold, so on the arena), then every
        // block freed but the last, which pins the arena's top: glibc's automatic trim cannot
        // shrink the heap, malloc_trim(0) can (the pages in the middle).
        fn rss_kib() -> u64 {
            let status = std::fs::read_to_string("/proc/self/status").unwrap();
            let line = status.lines().find(|l| l.starts_with("VmRSS:")).unwrap();
            line.split_whitespace().nth(1).unwrap().parse().unwrap()
        }
        let worker = std::thread::spawn(|| {
            let mut blocks: Vec<Vec<u8>> =
                (0..65536).map(|i| vec![(i % 251) as u8; 1024]).collect();
            let pin = blocks.pop().unwrap();
            let before_free = rss_kib();
            drop(blocks);
            release_free_heap();
            let after_trim = rss_kib();
            drop(pin);
            (before_free, after_trim)
        });
        let (before_free, after_trim) = worker.join().unwrap();
        assert!(
            before_free.saturating_sub(after_trim) > 32 * 1024,
            "RSS {before_free} KiB with the blocks, {after_trim} KiB after the trim"
        );
    }
}
