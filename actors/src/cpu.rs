//! Which CPU a trial runs on.
//!
//! A lock-step trial's threads (the simulator, its camera, the actors) take turns: one works
//! while the others wait for it. Spread over two CPUs, every hand-over wakes a thread on the
//! other CPU, an inter-processor interrupt that costs a virtual machine microseconds, and
//! the frame's pixels move between the CPUs' caches with it. On one CPU the same hand-overs
//! are a switch of threads. [`pin`] keeps the calling thread, and the threads it starts while
//! pinned, on one CPU; [`Claims`] hands each of a process's trials running at once a CPU of
//! its own.

use std::collections::BTreeSet;
use std::marker::PhantomData;
use std::sync::Mutex;

/// Why a thread could not be pinned.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CpuError {
    #[error("CPU {cpu} is not one this process may run on (it may use {allowed:?})")]
    NotAllowed { cpu: usize, allowed: Vec<usize> },
    #[error("the kernel refused to pin the thread to CPU {cpu}: {reason}")]
    Refused { cpu: usize, reason: String },
}

/// The calling thread's CPU set.
fn affinity() -> Option<libc::cpu_set_t> {
    // SAFETY: cpu_set_t is plain data for which all zeros is the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `set` is a valid, writable cpu_set_t of the size passed; pid 0 is this thread.
    let rc = unsafe { libc::sched_getaffinity(0, std::mem::size_of_val(&set), &mut set) };
    (rc == 0).then_some(set)
}

/// Sets the calling thread's CPU set.
fn set_affinity(set: &libc::cpu_set_t) -> Result<(), String> {
    // SAFETY: `set` is a valid cpu_set_t of the size passed, only read; pid 0 is this thread.
    match unsafe { libc::sched_setaffinity(0, std::mem::size_of_val(set), set) } {
        0 => Ok(()),
        _ => Err(std::io::Error::last_os_error().to_string()),
    }
}

/// The CPUs in `set`, in increasing order.
fn cpus_of(set: &libc::cpu_set_t) -> Vec<usize> {
    (0..libc::CPU_SETSIZE as usize)
        // SAFETY: CPU_ISSET reads the set at an index below CPU_SETSIZE.
        .filter(|&c| unsafe { libc::CPU_ISSET(c, set) })
        .collect()
}

/// The CPUs the calling thread may run on, in increasing order (empty where the kernel does
/// not say).
pub fn allowed() -> Vec<usize> {
    affinity().map_or_else(Vec::new, |set| cpus_of(&set))
}

/// The CPU the calling thread is running on now (`None` where the kernel does not say).
pub fn current() -> Option<usize> {
    // SAFETY: sched_getcpu takes no arguments and only returns a number.
    usize::try_from(unsafe { libc::sched_getcpu() }).ok()
}

/// While alive, the thread that made it runs on one CPU, as do the threads it starts
/// meanwhile (they keep that CPU for their life). Dropping it gives the thread its CPUs back.
#[must_use = "the thread is unpinned when this is dropped"]
pub struct Pinned {
    previous: libc::cpu_set_t,
    /// Not `Send`: dropped on another thread it would give that thread these CPUs.
    _this_thread: PhantomData<*const ()>,
}

/// Pins the calling thread to `cpu`, which must be one of [`allowed`].
pub fn pin(cpu: usize) -> Result<Pinned, CpuError> {
    let previous = affinity();
    let allowed = previous.as_ref().map_or_else(Vec::new, cpus_of);
    let Some(previous) = previous.filter(|_| allowed.contains(&cpu)) else {
        return Err(CpuError::NotAllowed { cpu, allowed });
    };
    // SAFETY: as in `affinity`.
    let mut only: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `cpu` is below CPU_SETSIZE (it is in the allowed set read above).
    unsafe { libc::CPU_SET(cpu, &mut only) };
    set_affinity(&only).map_err(|reason| CpuError::Refused { cpu, reason })?;
    Ok(Pinned {
        previous,
        _this_thread: PhantomData,
    })
}

impl Drop for Pinned {
    fn drop(&mut self) {
        if let Err(e) = set_affinity(&self.previous) {
            tracing::warn!("cannot give the thread its CPUs back: {e}");
        }
    }
}

/// The CPUs a process's trials running at once hold: each claims a CPU no other of them
/// holds, the one its thread runs on if it is free, else the first free one. (Another
/// process's trials are not counted: the kernel spreads processes, and a CPU set given by
/// Slurm or `taskset` keeps them apart.)
#[derive(Debug, Default)]
pub struct Claims {
    held: Mutex<BTreeSet<usize>>,
}

impl Claims {
    /// A free CPU, held until the claim is dropped (`None`: every allowed CPU is held).
    pub fn claim(&self) -> Option<Claim<'_>> {
        let mut held = self.held.lock().unwrap_or_else(|p| p.into_inner());
        let allowed = allowed();
        let free = |c: &usize| allowed.contains(c) && !held.contains(c);
        let cpu = current()
            .filter(free)
            .or_else(|| allowed.iter().copied().find(free))?;
        held.insert(cpu);
        Some(Claim { claims: self, cpu })
    }
}

/// A CPU held in [`Claims`]; dropping it frees the CPU.
#[derive(Debug)]
pub struct Claim<'a> {
    claims: &'a Claims,
    pub cpu: usize,
}

impl Drop for Claim<'_> {
    fn drop(&mut self) {
        self.claims
            .held
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .remove(&self.cpu);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pinned_thread_and_its_children_stay_on_one_cpu_until_unpinned() {
        let before = allowed();
        let cpu = *before.last().expect("some CPU is allowed");
        let pinned = pin(cpu).expect("pin to an allowed CPU");
        assert_eq!(allowed(), vec![cpu]);
        assert_eq!(current(), Some(cpu));
        let child = std::thread::spawn(|| (allowed(), current()))
            .join()
            .unwrap();
        assert_eq!(child, (vec![cpu], Some(cpu)));
        drop(pinned);
        assert_eq!(allowed(), before);
    }

    #[test]
    fn a_cpu_not_allowed_is_refused_and_changes_nothing() {
        let before = allowed();
        let e = pin(libc::CPU_SETSIZE as usize + 1).err().expect("refused");
        assert!(matches!(e, CpuError::NotAllowed { .. }), "{e}");
        assert_eq!(allowed(), before);
    }

    #[test]
    fn claims_never_hand_out_a_cpu_twice() {
        let claims = Claims::default();
        let n = allowed().len();
        let mut got: Vec<Claim> = std::iter::from_fn(|| claims.claim()).take(n + 1).collect();
        assert_eq!(got.len(), n, "every allowed CPU once, then none");
        assert_eq!(got.iter().map(|c| c.cpu).collect::<BTreeSet<_>>().len(), n);
        let first = got.remove(0).cpu;
        assert_eq!(claims.claim().map(|c| c.cpu), Some(first));
    }
}
