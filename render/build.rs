//! Tells the linker where `scripts/setup.sh` put Embree 4 (`/usr/local/lib`), or where
//! `EMBREE_LIB_DIR` says, since rust-lld does not search `/usr/local/lib` by itself.

fn main() {
    println!("cargo:rerun-if-env-changed=EMBREE_LIB_DIR");
    let dir = std::env::var("EMBREE_LIB_DIR").unwrap_or_else(|_| "/usr/local/lib".into());
    let lib = std::path::Path::new(&dir).join("libembree4.so");
    if !lib.exists() {
        println!(
            "cargo:warning=Embree 4 not found at {} : run scripts/setup.sh, or set EMBREE_LIB_DIR to the folder holding libembree4.so",
            lib.display()
        );
    }
    println!("cargo:rustc-link-search=native={dir}");
}
