//! CPUs of their own for the members of a [`super::team::Team`], where the process was given
//! exactly as many CPUs as the team has members (a Slurm task's cpuset, `taskset -c`, or a
//! machine of that many cores): member k runs on the k-th CPU the process may use.
//!
//! The members spin on each other at every fork-join (a few microseconds apart), so a while in
//! which the scheduler keeps two of them on one CPU costs a time slice at each hand-over
//! instead of ~0.2 us. On this project's 2-CPU machine (a virtual one whose speed swings by
//! tens of per cent from run to run), N = 2600, two threads, 14 rounds of five runs (`shaker
//! bench dem --no-lammps --n-grains 2600 --cores 2 --repeat 5`), pinned and unpinned builds
//! alternated: the pinned median faster in 9 rounds, by 1.05x in the median round (0.89-1.60x);
//! the mean of the medians 79 300 against 74 100 steps/s, the slowest single run 44 500 against
//! 29 300.
//!
//! Where the process may use more CPUs than the team has members nothing is pinned: other
//! processes (two sweeps on one node) would pin their teams to the same first CPUs, and with
//! CPUs to spare the scheduler keeps spinning threads apart by itself. The caller (member 0) is
//! pinned from its first step loop until the simulation is dropped ([`Pinned`] restores its
//! CPUs), so that threads it starts later (a thread pool of the fits, say) do not inherit one
//! CPU; not for each step loop only, as a pin and its restore cost 5-12 us here (a run of 80
//! steps between two samples takes ~1 ms).

/// The CPU of each of `threads` members, given the CPUs the process may use (`allowed`, in
/// order): those CPUs when there are exactly `threads` of them and more than one; otherwise
/// none (nothing is pinned).
pub fn plan(allowed: &[usize], threads: usize) -> Option<Vec<usize>> {
    (threads > 1 && allowed.len() == threads).then(|| allowed.to_vec())
}

/// The CPUs the calling thread may run on, in increasing order (None where the system does
/// not say).
pub fn allowed() -> Option<Vec<usize>> {
    sys::allowed()
}

/// The calling thread restricted to `cpu`, until the value is dropped, which gives it back
/// the CPUs it had (None, and nothing changed, where the system refuses or does not say).
pub fn pin_current(cpu: usize) -> Option<Pinned> {
    restrict(&[cpu])
}

/// The calling thread restricted to `cpus`, as [`pin_current`].
pub fn restrict(cpus: &[usize]) -> Option<Pinned> {
    let previous = sys::allowed()?;
    let thread = sys::thread();
    sys::set(thread, cpus).then_some(Pinned { previous, thread })
}

/// A thread pinned by [`pin_current`]; restores that thread's CPUs when dropped (on whichever
/// thread drops it).
#[must_use = "the thread is unpinned when this is dropped"]
#[derive(Debug)]
pub struct Pinned {
    previous: Vec<usize>,
    thread: i64,
}

impl Pinned {
    /// Whether the calling thread is the one pinned.
    pub fn is_current(&self) -> bool {
        sys::thread() == self.thread
    }
}

impl Drop for Pinned {
    fn drop(&mut self) {
        sys::set(self.thread, &self.previous);
    }
}

#[cfg(target_os = "linux")]
mod sys {
    /// sched_getaffinity of the calling thread.
    pub fn allowed() -> Option<Vec<usize>> {
        // SAFETY: a zeroed cpu_set_t is a valid empty set; the call writes at most its size.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
                return None;
            }
            let n = libc::CPU_SETSIZE as usize;
            Some((0..n).filter(|&c| libc::CPU_ISSET(c, &set)).collect())
        }
    }

    /// The calling thread's id (gettid).
    pub fn thread() -> i64 {
        // SAFETY: gettid has no preconditions.
        unsafe { libc::gettid() as i64 }
    }

    /// sched_setaffinity of thread `thread` to `cpus`; false where refused (or a CPU is
    /// beyond the set's size, or the thread is gone).
    pub fn set(thread: i64, cpus: &[usize]) -> bool {
        if cpus.is_empty() || cpus.iter().any(|&c| c >= libc::CPU_SETSIZE as usize) {
            return false;
        }
        // SAFETY: as above; every CPU is below CPU_SETSIZE.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            for &c in cpus {
                libc::CPU_SET(c, &mut set);
            }
            let tid = thread as libc::pid_t;
            libc::sched_setaffinity(tid, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
        }
    }
}

#[cfg(not(target_os = "linux"))]
mod sys {
    pub fn allowed() -> Option<Vec<usize>> {
        None
    }
    pub fn thread() -> i64 {
        0
    }
    pub fn set(_: i64, _: &[usize]) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pinned only where the CPUs match the members one to one.
    #[test]
    fn plan_pins_only_a_team_of_exactly_the_allowed_cpus() {
        assert_eq!(plan(&[0, 1], 2), Some(vec![0, 1]));
        assert_eq!(plan(&[3, 7], 2), Some(vec![3, 7]));
        assert_eq!(plan(&[0, 1, 2, 3], 2), None);
        assert_eq!(plan(&[0, 1], 1), None);
        assert_eq!(plan(&[0], 1), None);
        assert_eq!(plan(&[0], 2), None);
    }

    /// A pinned thread runs on its CPU only, and gets its CPUs back when unpinned.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_pinned_thread_is_restored() {
        std::thread::spawn(|| {
            let before = allowed().expect("affinity readable");
            let cpu = *before.last().expect("a CPU");
            {
                let p = pin_current(cpu).expect("pinned");
                assert!(p.is_current());
                assert_eq!(allowed(), Some(vec![cpu]));
                // SAFETY: sched_getcpu has no preconditions.
                assert_eq!(unsafe { libc::sched_getcpu() }, cpu as i32);
                // dropped on another thread: still this thread's CPUs that come back
                std::thread::spawn(move || assert!(!p.is_current()))
                    .join()
                    .unwrap();
            }
            assert_eq!(allowed(), Some(before));
        })
        .join()
        .unwrap();
    }
}
