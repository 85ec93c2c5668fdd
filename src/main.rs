/// mimalloc keeps freed memory for reuse within a stage (see `pipeline::memory`).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    pipeline::memory::keep_freed_pages();
    std::process::exit(pipeline::cli::run());
}
