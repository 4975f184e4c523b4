//! The executable's allocator, chosen once per process from its subcommand: mimalloc for
//! `sweep`, the system allocator for everything else.
//!
//! mimalloc pays off where millions of small vectors come and go (a sweep over thousands of
//! shapes: 3–8 % less wall time on `sweep polyhex:n=11`), but it costs a short process more than
//! it saves: its start-up and the first touch of a page per size class made `optimize` on the
//! 2×3 rectangle about 0.5 ms slower (a tenth of the whole process). The choice is read from
//! `argv[1]` by a constructor that runs before `main` (glibc passes argc and argv to
//! `.init_array` functions) and frozen by the first allocation, so every block is freed by the
//! allocator that made it: an allocation before the constructor fixes the system allocator for
//! the whole process instead.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU8, Ordering};

/// No allocation yet: the next one fixes [`WANTED`]'s choice.
const UNDECIDED: u8 = 0;
/// The system allocator (glibc's malloc).
const SYSTEM: u8 = 1;
/// mimalloc.
const MIMALLOC: u8 = 2;

/// The allocator every allocation of this process uses, once the first one has run.
static CHOSEN: AtomicU8 = AtomicU8::new(UNDECIDED);

/// The allocator the command line asks for (set before `main`; [`SYSTEM`] until then).
static WANTED: AtomicU8 = AtomicU8::new(SYSTEM);

/// The allocator for a process whose first argument is `subcommand` (`None`: no argument).
pub fn for_subcommand(subcommand: Option<&[u8]>) -> u8 {
    match subcommand {
        Some(b"sweep") => MIMALLOC,
        _ => SYSTEM,
    }
}

/// The choice in force: the first call fixes `wanted`, later calls return that choice whatever
/// they are given.
fn choose(chosen: &AtomicU8, wanted: u8) -> u8 {
    match chosen.load(Ordering::Relaxed) {
        UNDECIDED => {
            match chosen.compare_exchange(UNDECIDED, wanted, Ordering::Relaxed, Ordering::Relaxed) {
                Ok(_) => wanted,
                Err(fixed) => fixed,
            }
        }
        fixed => fixed,
    }
}

/// Reads `argv[1]` before `main` (glibc calls `.init_array` functions with argc, argv, envp).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
extern "C" fn read_subcommand(argc: i32, argv: *const *const std::ffi::c_char, _: usize) {
    let first = (argc > 1 && !argv.is_null())
        .then(|| {
            // SAFETY: glibc passes the process's argv: argc valid pointers to NUL-terminated
            // strings, which live for the whole process.
            unsafe {
                let p = *argv.add(1);
                (!p.is_null()).then(|| std::ffi::CStr::from_ptr(p).to_bytes())
            }
        })
        .flatten();
    WANTED.store(for_subcommand(first), Ordering::Relaxed);
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
#[used]
#[link_section = ".init_array"]
static READ_SUBCOMMAND: extern "C" fn(i32, *const *const std::ffi::c_char, usize) = read_subcommand;

/// The global allocator: mimalloc or the system's, as [`CHOSEN`] says.
pub struct Chosen;

impl Chosen {
    #[inline(always)]
    fn mimalloc() -> bool {
        choose(&CHOSEN, WANTED.load(Ordering::Relaxed)) == MIMALLOC
    }
}

// SAFETY: every call goes to one allocator for the whole process (fixed by the first call), so
// each block is freed or resized by the allocator that made it; both allocators uphold
// GlobalAlloc's contract.
unsafe impl GlobalAlloc for Chosen {
    #[inline]
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if Self::mimalloc() {
            mimalloc::MiMalloc.alloc(layout)
        } else {
            System.alloc(layout)
        }
    }

    #[inline]
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if Self::mimalloc() {
            mimalloc::MiMalloc.alloc_zeroed(layout)
        } else {
            System.alloc_zeroed(layout)
        }
    }

    #[inline]
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if Self::mimalloc() {
            mimalloc::MiMalloc.dealloc(ptr, layout)
        } else {
            System.dealloc(ptr, layout)
        }
    }

    #[inline]
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if Self::mimalloc() {
            mimalloc::MiMalloc.realloc(ptr, layout, new_size)
        } else {
            System.realloc(ptr, layout, new_size)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_sweep_asks_for_mimalloc() {
        assert_eq!(for_subcommand(Some(b"sweep")), MIMALLOC);
        for other in [
            &b"optimize"[..],
            b"--version",
            b"sweeps",
            b"swee",
            b"help",
            b"",
        ] {
            assert_eq!(for_subcommand(Some(other)), SYSTEM, "{other:?}");
        }
        assert_eq!(for_subcommand(None), SYSTEM);
    }

    #[test]
    fn the_first_choice_stays_whatever_is_asked_later() {
        let chosen = AtomicU8::new(UNDECIDED);
        assert_eq!(choose(&chosen, MIMALLOC), MIMALLOC);
        assert_eq!(choose(&chosen, SYSTEM), MIMALLOC);
        let chosen = AtomicU8::new(UNDECIDED);
        assert_eq!(choose(&chosen, SYSTEM), SYSTEM);
        assert_eq!(choose(&chosen, MIMALLOC), SYSTEM);
    }

    #[test]
    fn this_test_process_uses_one_allocator_and_frees_with_it() {
        // The test harness allocated long before this test: the choice is fixed, and a block
        // made, grown and freed here goes through that one allocator.
        let fixed = CHOSEN.load(Ordering::Relaxed);
        assert_ne!(fixed, UNDECIDED);
        let mut v: Vec<u64> = (0..1000).collect();
        v.extend(0..100_000);
        assert_eq!(v.iter().sum::<u64>(), 999 * 1000 / 2 + 99_999 * 100_000 / 2);
        drop(v);
        assert_eq!(CHOSEN.load(Ordering::Relaxed), fixed);
    }
}
