//! A fixed team of threads for the step loop: the caller is member 0, `threads - 1` workers
//! are spawned once and wait for jobs by spinning (then parking when idle for a while).
//!
//! A DEM step has two short parallel stages (the pair forces and the per-grain pass, each
//! a few microseconds at N = 2600; every few steps the wall masks, every few hundred the list
//! build); a general work-stealing pool puts its idle threads to sleep between them, and
//! waking them costs as much as the stage. Here a job is handed over by bumping an epoch
//! that the workers spin on, and each worker answers in a mailbox of its own (the epoch it
//! finished, its busy time, its result in [`Team::reduce`]: one cache line), on which the
//! caller spins, so one fork-join moves about three cache lines between cores: the epoch's,
//! and each mailbox there and back. (With the completion count, the job, both members' busy
//! times and the results on shared lines, written by both sides at every job, a fork-join of
//! two took 218 ns here, and up to 1045 ns at times; with the mailboxes 154-183 ns, five runs
//! of `cargo bench --bench team_stream` each.) Every member runs the same closure with its own
//! index; which data a member touches is decided by the caller from the index alone (fixed
//! ranges), so results never depend on timing. With one thread no worker exists and jobs run inline.

use std::cell::UnsafeCell;
use std::mem::MaybeUninit;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The job being run: a closure borrowed from [`Team::run`]'s caller, who waits for all
/// members before returning, so the borrow outlives every use.
type Job = *const (dyn Fn(usize) + Sync);

/// A value alone on its cache lines (128 bytes: the adjacent-line prefetcher of x86 cores
/// fetches 64-byte lines in pairs), so that what one core writes does not evict what another
/// reads: per-member data that the members write while the others work.
#[derive(Debug, Clone, Copy, Default)]
#[repr(align(128))]
pub struct Line<T>(pub T);

/// What the caller writes and the workers read.
struct Head {
    /// Incremented for each job (and at shutdown); workers run a job when it changes.
    epoch: AtomicU64,
    /// Written by the caller before `epoch` is bumped (release), read by workers after they
    /// see the bump (acquire).
    job: UnsafeCell<Option<Job>>,
    stop: AtomicBool,
}

/// What one worker writes and the caller reads.
struct Mailbox {
    /// The last epoch whose job this worker finished.
    done: AtomicU64,
    /// Nanoseconds this worker spent in jobs since it started (each job from its start to its
    /// end, waits inside the job included); only this worker writes it.
    busy: AtomicU64,
    /// The worker's last job panicked.
    panicked: AtomicBool,
    /// Parked (or about to park) waiting for a job.
    parked: AtomicBool,
    /// The worker's result in [`Team::reduce`], written before `done` (so that the caller
    /// fetches one line for both).
    result: UnsafeCell<MaybeUninit<[u64; RESULT_WORDS]>>,
}

/// Largest result of [`Team::reduce`], in 8-byte words (the mailbox fills one 64-byte line).
const RESULT_WORDS: usize = 5;
const _: () = assert!(std::mem::size_of::<Mailbox>() <= 64);

struct Shared {
    head: Line<Head>,
    /// Per worker (member m's at m - 1).
    mail: Vec<Line<Mailbox>>,
}

// SAFETY: `job` is only written by the caller while no worker reads it (between the end of
// one job, when every worker's `done` says it finished, and the next `epoch` bump); the
// closure it points to is `Sync`.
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
    /// The caller's busy time (nanoseconds in jobs), and per member the busy time at the last
    /// [`Team::take_busy`]: the caller's own counters, apart from the workers' mailboxes.
    own_busy: AtomicU64,
    taken: Vec<AtomicU64>,
}

impl Team {
    /// A team of `threads` members (clamped to 1..=[`MAX_THREADS`]).
    pub fn new(threads: usize) -> std::io::Result<Self> {
        let threads = threads.clamp(1, MAX_THREADS);
        let shared = Arc::new(Shared {
            head: Line(Head {
                epoch: AtomicU64::new(0),
                job: UnsafeCell::new(None),
                stop: AtomicBool::new(false),
            }),
            mail: (1..threads)
                .map(|_| {
                    Line(Mailbox {
                        done: AtomicU64::new(0),
                        busy: AtomicU64::new(0),
                        panicked: AtomicBool::new(false),
                        parked: AtomicBool::new(false),
                        result: UnsafeCell::new(MaybeUninit::uninit()),
                    })
                })
                .collect(),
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
        Ok(Self {
            shared,
            workers,
            own_busy: AtomicU64::new(0),
            taken: (0..threads).map(|_| AtomicU64::new(0)).collect(),
        })
    }

    /// Run `job(member)` on every member and merge the results in member order (so an
    /// order-dependent `merge` still gives the same result for the same team size). A result
    /// is at most 40 bytes (`RESULT_WORDS` words, 8-byte aligned; checked at compile time):
    /// each worker's travels in its mailbox, on the line that says it is done.
    pub fn reduce<R: Send>(
        &self,
        job: &(dyn Fn(usize) -> R + Sync),
        merge: impl Fn(R, R) -> R,
    ) -> R {
        const {
            assert!(std::mem::size_of::<R>() <= 8 * RESULT_WORDS);
            assert!(std::mem::align_of::<R>() <= 8);
        }
        let own = UnsafeCell::new(MaybeUninit::<R>::uninit());
        let own = Own(&own);
        let sh = &*self.shared;
        self.run(&|m| {
            let r = job(m);
            let slot = match m {
                0 => own.slot(),
                _ => sh.mail[m - 1].0.result.get().cast::<MaybeUninit<R>>(),
            };
            // SAFETY: member m alone writes slot m (its mailbox's result, or the caller's
            // `own`), once per run; the buffer is large and aligned enough (checked above).
            unsafe { (*slot).write(r) };
        });
        // `run` returned: every member finished its job, storing its result (a panic was
        // re-raised above; the workers' `done`, acquired there, follows their writes), and no
        // worker writes its mailbox's result again before the next job
        // SAFETY: each slot was written (above) and is read once, here.
        let first = unsafe { own.slot().read().assume_init() };
        sh.mail
            .iter()
            .map(|b| unsafe {
                b.0.result
                    .get()
                    .cast::<MaybeUninit<R>>()
                    .read()
                    .assume_init()
            })
            .fold(first, merge)
    }

    /// Per member, the time it spent in the jobs since the last call (`out[m]`, added to), for
    /// the stage profile: the largest against the stage's wall time is the fork-join cost, the
    /// spread among members the imbalance. Reads the workers' counters without writing them.
    pub fn take_busy(&self, out: &mut [Duration]) {
        let total = |m: usize| match m {
            0 => self.own_busy.load(Ordering::Relaxed),
            _ => self.shared.mail[m - 1].0.busy.load(Ordering::Acquire),
        };
        for (m, o) in out.iter_mut().enumerate().take(self.threads()) {
            let now = total(m);
            let last = self.taken[m].swap(now, Ordering::Relaxed);
            *o += Duration::from_nanos(now - last);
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
            timed(&self.own_busy, || job(0));
            return;
        }
        let sh = &*self.shared;
        let head = &sh.head.0;
        // SAFETY: no worker reads `job` now (the previous job is finished: `run` waited for
        // it); the pointer's lifetime is erased, and this function does not return before
        // every worker has finished with it.
        unsafe {
            *head.job.get() = Some(std::mem::transmute::<&(dyn Fn(usize) + Sync), Job>(job));
        }
        let epoch = head.epoch.fetch_add(1, Ordering::SeqCst) + 1;
        for (k, mail) in sh.mail.iter().enumerate() {
            if mail.0.parked.load(Ordering::SeqCst) {
                self.workers[k].thread().unpark();
            }
        }
        // the workers borrow `job` until they are done: a panic of the caller's share waits
        // for them before it goes on
        let own = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            timed(&self.own_busy, || job(0))
        }));
        let mut panicked = false;
        for mail in &sh.mail {
            let mail = &mail.0;
            let mut spins = 0u32;
            while mail.done.load(Ordering::Acquire) != epoch {
                spins = spins.wrapping_add(1);
                if spins.is_multiple_of(4096) {
                    // an oversubscribed machine may have descheduled a worker
                    std::thread::yield_now();
                } else {
                    std::hint::spin_loop();
                }
            }
            if mail.panicked.load(Ordering::Relaxed) {
                mail.panicked.store(false, Ordering::Relaxed);
                panicked = true;
            }
        }
        if let Err(e) = own {
            std::panic::resume_unwind(e);
        }
        if panicked {
            panic!("a DEM worker thread panicked");
        }
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        let head = &self.shared.head.0;
        head.stop.store(true, Ordering::SeqCst);
        head.epoch.fetch_add(1, Ordering::SeqCst);
        for w in &self.workers {
            w.thread().unpark();
        }
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

/// Run `f`, adding its duration in nanoseconds to `slot` (written by this thread only).
fn timed<R>(slot: &AtomicU64, f: impl FnOnce() -> R) -> R {
    let t = Instant::now();
    let r = f();
    let ns = t.elapsed().as_nanos() as u64;
    slot.store(slot.load(Ordering::Relaxed) + ns, Ordering::Relaxed);
    r
}

fn worker(sh: &Shared, member: usize) {
    let head = &sh.head.0;
    let mail = &sh.mail[member - 1].0;
    // the epoch at spawn time (the caller may already have bumped it before this thread runs)
    let mut seen = 0;
    loop {
        // wait for the next job: spin, then park
        let t0 = Instant::now();
        let mut spins = 0u32;
        loop {
            let e = head.epoch.load(Ordering::Acquire);
            if e != seen {
                seen = e;
                break;
            }
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(256) && t0.elapsed() > SPIN {
                mail.parked.store(true, Ordering::SeqCst);
                // re-check after announcing: either the caller sees the flag and unparks, or
                // this load sees its bump
                if head.epoch.load(Ordering::SeqCst) == seen {
                    std::thread::park();
                }
                mail.parked.store(false, Ordering::SeqCst);
            } else {
                std::hint::spin_loop();
            }
        }
        if head.stop.load(Ordering::SeqCst) {
            return;
        }
        // SAFETY: the caller wrote `job` before bumping `epoch` (acquired above) and keeps the
        // closure alive until `done` says this worker finished.
        let job = unsafe { (*head.job.get()).expect("a job is set before the epoch moves") };
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            timed(&mail.busy, || unsafe { (*job)(member) })
        }));
        if r.is_err() {
            mail.panicked.store(true, Ordering::Relaxed);
        }
        // release: the job's writes (and `busy`, `panicked`) before the caller sees it done
        mail.done.store(seen, Ordering::Release);
    }
}

/// The caller's own result slot in [`Team::reduce`] (written by member 0 only).
struct Own<'a, R>(&'a UnsafeCell<MaybeUninit<R>>);

// SAFETY: only member 0, the caller, writes or reads it.
unsafe impl<R: Send> Sync for Own<'_, R> {}

impl<R> Own<'_, R> {
    fn slot(&self) -> *mut MaybeUninit<R> {
        self.0.get()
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
    use std::sync::atomic::AtomicUsize;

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
    /// parking (a pause longer than the spin time) and a panicking job, which is reported
    /// by that job only.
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
        // the failure is reported once: the next jobs run on every member again
        for _ in 0..3 {
            team.run(&|m| {
                counts[m].fetch_add(1, Ordering::Relaxed);
            });
        }
        for c in &counts {
            assert_eq!(c.load(Ordering::Relaxed), 2003);
        }
    }

    /// A panic of the caller's own share reaches the caller only after every worker finished
    /// the job (which borrows the caller's frame), and the team goes on.
    #[test]
    fn a_panicking_caller_waits_for_the_workers() {
        let team = Team::new(3).unwrap();
        let finished = AtomicUsize::new(0);
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            team.run(&|m| {
                if m == 0 {
                    // unwinds at once (no panic hook, which may take longer than the
                    // workers' job)
                    std::panic::resume_unwind(Box::new("the caller's share fails"));
                }
                std::thread::sleep(Duration::from_millis(20));
                finished.fetch_add(1, Ordering::SeqCst);
            })
        }));
        assert!(r.is_err());
        assert_eq!(finished.load(Ordering::SeqCst), 2);
        assert_eq!(team.reduce(&|m| m, |a, b| a + b), 3);
    }

    /// `reduce` merges every member's result once, in member order, for teams of 1 to 5, with
    /// a result that owns heap memory (each slot read exactly once) and with the largest
    /// result a mailbox holds.
    #[test]
    fn reduce_merges_each_result_in_member_order() {
        for threads in 1..=5 {
            let team = Team::new(threads).unwrap();
            for round in 0..200 {
                let r = team.reduce(&|m| format!("{m}.{round} "), |a, b| a + &b);
                let want: String = (0..threads).map(|m| format!("{m}.{round} ")).collect();
                assert_eq!(r, want);
                // the largest result a mailbox holds (five words), each word of it read back
                let word = |m: usize, k: usize| (m * 1000 + round * 10 + k) as u64;
                let r = team.reduce(
                    &|m| std::array::from_fn::<u64, 5, _>(|k| word(m, k)),
                    |a, b| std::array::from_fn(|k| a[k] * 31 + b[k]),
                );
                let want = (1..threads).fold(std::array::from_fn(|k| word(0, k)), |a, m| {
                    std::array::from_fn(|k| a[k] * 31 + word(m, k))
                });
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
