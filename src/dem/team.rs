//! A fixed team of threads for the step loop: the caller is member 0, `threads - 1` workers
//! are spawned once and wait for jobs by spinning (then parking when idle for a while).
//!
//! A DEM step has two short parallel stages (the pair forces and the per-grain pass, each
//! a few microseconds at N = 2600; every few steps the wall masks, every few hundred the list
//! build); a general work-stealing pool puts its idle threads to sleep between them, and
//! waking them costs as much as the stage. Here a job is
//! handed over by bumping a counter that the workers spin on, and the caller waits for the
//! workers' completion count the same way, so one fork-join costs about a cache-line transfer.
//! Every member runs the same closure with its own index; which data a member touches is
//! decided by the caller from the index alone (fixed ranges), so results never depend on
//! timing. With one thread no worker exists and jobs run inline.

use std::cell::UnsafeCell;
use std::mem::MaybeUninit;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The job being run: a closure borrowed from [`Team::run`]'s caller, who waits for all
/// members before returning, so the borrow outlives every use.
type Job = *const (dyn Fn(usize) + Sync);

struct Shared {
    /// Incremented for each job (and at shutdown); workers run a job when it changes.
    epoch: AtomicU64,
    /// Workers that finished the current job.
    done: AtomicUsize,
    /// Written by the caller before `epoch` is bumped (release), read by workers after they
    /// see the bump (acquire).
    job: UnsafeCell<Option<Job>>,
    /// Per worker: parked (or about to park) waiting for a job.
    parked: Vec<AtomicBool>,
    /// Per member: nanoseconds it spent in jobs since the last [`Team::take_busy`] (each job
    /// from its start to its end on that member, waits inside the job included).
    busy: Vec<AtomicU64>,
    panicked: AtomicBool,
    stop: AtomicBool,
}

// SAFETY: `job` is only written by the caller while no worker reads it (between the end of
// one job, when `done` says every worker finished, and the next `epoch` bump); the closure it
// points to is `Sync`.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

/// Most members of a team.
pub const MAX_THREADS: usize = 64;

/// How long an idle worker spins before it parks.
const SPIN: Duration = Duration::from_micros(300);

/// A team of `threads` members (see the module doc).
pub struct Team {
    shared: Arc<Shared>,
    workers: Vec<JoinHandle<()>>,
}

impl Team {
    /// A team of `threads` members (clamped to 1..=[`MAX_THREADS`]).
    pub fn new(threads: usize) -> std::io::Result<Self> {
        let threads = threads.clamp(1, MAX_THREADS);
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            done: AtomicUsize::new(0),
            job: UnsafeCell::new(None),
            parked: (1..threads).map(|_| AtomicBool::new(false)).collect(),
            busy: (0..threads).map(|_| AtomicU64::new(0)).collect(),
            panicked: AtomicBool::new(false),
            stop: AtomicBool::new(false),
        });
        let mut workers = Vec::new();
        for member in 1..threads {
            let sh = shared.clone();
            workers.push(
                std::thread::Builder::new()
                    .name(format!("shaker-dem-{member}"))
                    .spawn(move || worker(&sh, member))?,
            );
        }
        Ok(Self { shared, workers })
    }

    /// Run `job(member)` on every member and merge the results in member order (so an
    /// order-dependent `merge` still gives the same result for the same team size).
    pub fn reduce<R: Send>(
        &self,
        job: &(dyn Fn(usize) -> R + Sync),
        merge: impl Fn(R, R) -> R,
    ) -> R {
        let threads = self.threads();
        // one slot per member, written by that member only (nothing to initialise: a fork-join
        // costs ~0.2 us here, and 64 slots with a lock each took half as much again)
        let slots = Slots::<R>(std::array::from_fn(|_| {
            UnsafeCell::new(MaybeUninit::uninit())
        }));
        let filled: [AtomicBool; MAX_THREADS] = std::array::from_fn(|_| AtomicBool::new(false));
        self.run(&|m| {
            let r = job(m);
            // SAFETY: member m alone writes slot m, once per run.
            unsafe { slots.put(m, r) };
            filled[m].store(true, Ordering::Release);
        });
        // `run` returned: every member finished (a panic was re-raised above), so slots
        // 0..threads hold their results; nothing else reads or writes them now
        let results = (0..threads).map(|m| {
            assert!(
                filled[m].load(Ordering::Acquire),
                "member {m} stored its result"
            );
            // SAFETY: slot m was written (flag above) and is read once, here.
            unsafe { slots.take(m) }
        });
        results
            .reduce(merge)
            .expect("a team has at least one member")
    }

    /// Per member, the time it spent in the jobs since the last call (`out[m]`, added to; the
    /// counts restart from zero), for the stage profile: the largest against the stage's wall
    /// time is the fork-join cost, the spread among members the imbalance.
    pub fn take_busy(&self, out: &mut [Duration]) {
        for (o, b) in out.iter_mut().zip(&self.shared.busy) {
            *o += Duration::from_nanos(b.swap(0, Ordering::AcqRel));
        }
    }

    /// Number of members (the caller included).
    pub fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    /// Run `job(member)` on every member, the caller as member 0, and return when all are
    /// done. A panic in a worker is re-raised here.
    pub fn run(&self, job: &(dyn Fn(usize) + Sync)) {
        if self.workers.is_empty() {
            timed(&self.shared.busy[0], || job(0));
            return;
        }
        let sh = &*self.shared;
        // SAFETY: no worker reads `job` now (the previous job is finished: `run` waited for
        // it); the pointer's lifetime is erased, and this function does not return before
        // every worker has finished with it.
        unsafe {
            *sh.job.get() = Some(std::mem::transmute::<&(dyn Fn(usize) + Sync), Job>(job));
        }
        sh.panicked.store(false, Ordering::Relaxed);
        sh.done.store(0, Ordering::Relaxed);
        sh.epoch.fetch_add(1, Ordering::SeqCst);
        for (k, p) in sh.parked.iter().enumerate() {
            if p.load(Ordering::SeqCst) {
                self.workers[k].thread().unpark();
            }
        }
        timed(&sh.busy[0], || job(0));
        let mut spins = 0u32;
        while sh.done.load(Ordering::Acquire) < self.workers.len() {
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(4096) {
                // an oversubscribed machine may have descheduled a worker
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
        if sh.panicked.load(Ordering::Acquire) {
            panic!("a DEM worker thread panicked");
        }
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        let sh = &*self.shared;
        sh.stop.store(true, Ordering::SeqCst);
        sh.epoch.fetch_add(1, Ordering::SeqCst);
        for w in &self.workers {
            w.thread().unpark();
        }
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

/// Run `f`, adding its duration in nanoseconds to `slot`.
fn timed<R>(slot: &AtomicU64, f: impl FnOnce() -> R) -> R {
    let t = Instant::now();
    let r = f();
    slot.fetch_add(t.elapsed().as_nanos() as u64, Ordering::AcqRel);
    r
}

fn worker(sh: &Shared, member: usize) {
    // the epoch at spawn time (the caller may already have bumped it before this thread runs)
    let mut seen = 0;
    loop {
        // wait for the next job: spin, then park
        let t0 = Instant::now();
        let mut spins = 0u32;
        loop {
            let e = sh.epoch.load(Ordering::Acquire);
            if e != seen {
                seen = e;
                break;
            }
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(256) && t0.elapsed() > SPIN {
                let flag = &sh.parked[member - 1];
                flag.store(true, Ordering::SeqCst);
                // re-check after announcing: either the caller sees the flag and unparks, or
                // this load sees its bump
                if sh.epoch.load(Ordering::SeqCst) == seen {
                    std::thread::park();
                }
                flag.store(false, Ordering::SeqCst);
            } else {
                std::hint::spin_loop();
            }
        }
        if sh.stop.load(Ordering::SeqCst) {
            return;
        }
        // SAFETY: the caller wrote `job` before bumping `epoch` (acquired above) and keeps the
        // closure alive until `done` counts this worker.
        let job = unsafe { (*sh.job.get()).expect("a job is set before the epoch moves") };
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            timed(&sh.busy[member], || unsafe { (*job)(member) })
        }));
        if r.is_err() {
            sh.panicked.store(true, Ordering::Release);
        }
        sh.done.fetch_add(1, Ordering::AcqRel);
    }
}

/// The result slots of [`Team::reduce`], one per member.
struct Slots<R>([UnsafeCell<MaybeUninit<R>>; MAX_THREADS]);

// SAFETY: each member writes only its own slot, and the caller reads them after the join.
unsafe impl<R: Send> Sync for Slots<R> {}

impl<R> Slots<R> {
    /// # Safety
    /// Only member m writes slot m, once, while nothing reads it.
    unsafe fn put(&self, m: usize, r: R) {
        (*self.0[m].get()).write(r);
    }

    /// # Safety
    /// Slot m was written and is read once, after its writer finished. (A result whose
    /// member's team panicked is never read, and leaks: no slot drops its value.)
    unsafe fn take(&self, m: usize) -> R {
        (*self.0[m].get()).assume_init_read()
    }
}

/// A mutable slice shared by the members of a team, each taking its own disjoint range.
#[derive(Clone, Copy)]
pub struct Disjoint<T> {
    ptr: *mut T,
    len: usize,
}

// SAFETY: members only take pairwise disjoint ranges (the callers' obligation of `range`).
unsafe impl<T: Send> Send for Disjoint<T> {}
unsafe impl<T: Send> Sync for Disjoint<T> {}

impl<T> Disjoint<T> {
    pub fn new(s: &mut [T]) -> Self {
        Self {
            ptr: s.as_mut_ptr(),
            len: s.len(),
        }
    }

    /// Elements `lo..hi`.
    ///
    /// # Safety
    /// No other live reference may overlap `lo..hi` (members of one job take disjoint ranges),
    /// and the slice this was made from must outlive the result.
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn range(&self, lo: usize, hi: usize) -> &mut [T] {
        assert!(
            lo <= hi && hi <= self.len,
            "range {lo}..{hi} of {}",
            self.len
        );
        std::slice::from_raw_parts_mut(self.ptr.add(lo), hi - lo)
    }
}

/// Member `k`'s share of `0..n` when cut at multiples of `align` into `parts` ranges of
/// nearly equal length (the cut depends only on n, align and parts).
pub fn share(n: usize, align: usize, parts: usize, k: usize) -> (usize, usize) {
    let cut = |m: usize| -> usize {
        if m >= parts {
            return n;
        }
        let c = (n * m / parts).div_ceil(align) * align;
        c.min(n)
    };
    (cut(k), cut(k + 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The busy time of each member sums every job since the last take: jobs of 3 and 5 ms
    /// times (m + 1) on member m give at least 8 (m + 1) ms, and the next take starts from zero.
    #[test]
    fn busy_time_sums_the_jobs_since_the_last_take() {
        let team = Team::new(2).unwrap();
        let mut out = [Duration::ZERO; 2];
        team.take_busy(&mut out);
        out = [Duration::ZERO; 2];
        for ms in [3, 5] {
            team.run(&|m| std::thread::sleep(Duration::from_millis(ms * (m as u64 + 1))));
        }
        team.take_busy(&mut out);
        assert!(out[0] >= Duration::from_millis(8), "{out:?}");
        assert!(out[1] >= Duration::from_millis(16), "{out:?}");
        let mut again = [Duration::ZERO; 2];
        team.take_busy(&mut again);
        assert!(again.iter().all(|d| d.is_zero()), "{again:?}");
    }

    /// Every member runs every job exactly once, jobs do not overlap, and the team survives
    /// parking (a pause longer than the spin time) and a panicking job.
    #[test]
    fn members_run_each_job_once() {
        let team = Team::new(3).unwrap();
        let counts: Vec<AtomicUsize> = (0..3).map(|_| AtomicUsize::new(0)).collect();
        for round in 0..2000 {
            if round == 1000 {
                std::thread::sleep(Duration::from_millis(5));
            }
            team.run(&|m| {
                counts[m].fetch_add(1, Ordering::Relaxed);
            });
            for c in &counts {
                assert_eq!(c.load(Ordering::Relaxed), round + 1);
            }
        }
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            team.run(&|m| assert!(m != 2, "member 2 fails"))
        }));
        assert!(r.is_err());
    }

    /// `reduce` merges every member's result once, in member order, for teams of 1 to 5, with
    /// a result that owns heap memory (each slot read exactly once).
    #[test]
    fn reduce_merges_each_result_in_member_order() {
        for threads in 1..=5 {
            let team = Team::new(threads).unwrap();
            for round in 0..200 {
                let r = team.reduce(&|m| format!("{m}.{round} "), |a, b| a + &b);
                let want: String = (0..threads).map(|m| format!("{m}.{round} ")).collect();
                assert_eq!(r, want);
            }
        }
    }

    #[test]
    fn shares_cover_the_range_in_order() {
        for n in [0, 1, 63, 64, 65, 2600, 10_000] {
            for parts in 1..5 {
                let mut next = 0;
                for k in 0..parts {
                    let (lo, hi) = share(n, 64, parts, k);
                    assert_eq!(lo, next);
                    assert!(hi >= lo && (hi == n || hi % 64 == 0));
                    next = hi;
                }
                assert_eq!(next, n);
            }
        }
    }
}
