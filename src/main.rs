/// mimalloc keeps freed memory for reuse: the step's large per-pair arrays (neighbour
/// lists, matrices) are allocated anew every step, and the system allocator would return
/// them to the kernel and take page faults to get them back each time.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    std::process::exit(pipeline::cli::run());
}
