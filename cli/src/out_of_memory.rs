//! The binary's global allocator: the system's, with a plain last word when memory runs out.

use std::alloc::{GlobalAlloc, Layout, System};

/// The system allocator, with a plain last word when an allocation fails: Rust's default is
/// "memory allocation of N bytes failed" and SIGABRT (a core dump, temporary files left
/// behind). Here the registered temporary files are removed, one line says what failed and
/// what to try, and the process exits with status 1. Nothing in it allocates. (No code of
/// erasure relies on recovering from a failed allocation, so ending here loses nothing.)
pub struct ExplainedOutOfMemory;

/// Write `bytes` to stderr, ignoring failures (a last word; there is nothing else to do).
fn write_stderr(bytes: &[u8]) {
    // SAFETY: write(2) reads `bytes.len()` bytes from a valid slice.
    unsafe { libc::write(2, bytes.as_ptr().cast(), bytes.len()) };
}

#[cold]
fn out_of_memory(size: usize) -> ! {
    erasure::output::h5file::remove_temporaries_without_allocating();
    let mut digits = [0u8; 20];
    let mut n = size;
    let mut at = digits.len();
    loop {
        at -= 1;
        digits[at] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    write_stderr(b"erasure: error: out of memory: an allocation of ");
    write_stderr(&digits[at..]);
    write_stderr(
        b" bytes failed (the memory this process may use is exhausted: physical memory, a \
cgroup limit, or ulimit -v / -d); try fewer stars (--stars), fewer threads (--threads 1), or \
raise the limit\n",
    );
    // SAFETY: _exit ends the process at once, running no destructor that could allocate.
    unsafe { libc::_exit(1) }
}

// SAFETY: every call is passed on to `System`; only a null result is acted on.
unsafe impl GlobalAlloc for ExplainedOutOfMemory {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract is System's.
        let p = unsafe { System.alloc(layout) };
        if p.is_null() {
            out_of_memory(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract is System's.
        let p = unsafe { System.alloc_zeroed(layout) };
        if p.is_null() {
            out_of_memory(layout.size());
        }
        p
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        // SAFETY: the caller's contract is System's.
        let p = unsafe { System.realloc(ptr, layout, size) };
        if p.is_null() {
            out_of_memory(size);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract is System's.
        unsafe { System.dealloc(ptr, layout) }
    }
}
