//! The `diefill` binary: a thin shell over the library (see `cli`).

/// Large buffers in transparent huge pages (see `huge_pages`).
#[global_allocator]
static ALLOCATOR: diefill::huge_pages::HugePages = diefill::huge_pages::HugePages;

fn main() {
    // Behave like other command-line tools when stdout is closed early
    // (`diefill presets | head`): end quietly instead of panicking on the
    // failed write.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any other
    // thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    std::process::exit(diefill::cli::main());
}
