/// mimalloc keeps freed memory for reuse: the step's large per-pair arrays (neighbour
/// lists, matrices) are allocated anew every step, and the system allocator would return
/// them to the kernel and take page faults to get them back each time.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// mimalloc 3's `mi_option_purge_delay` (its `mimalloc.h`): milliseconds before freed
/// pages go back to the kernel; -1 keeps them. With the default, the step's arrays of a
/// 140,000-particle scene are returned between steps and faulted in, zeroed, again: the
/// kernel's page clearing then takes longer than the neighbour search itself.
const MI_OPTION_PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;

fn main() {
    // SAFETY: sets an allocator option before any thread is started; mimalloc reads
    // options atomically.
    unsafe { libmimalloc_sys::mi_option_set(MI_OPTION_PURGE_DELAY, -1) };
    std::process::exit(pipeline::cli::run());
}
