//! The system tests in one binary: each file beside this one is a module (`cargo test --release -p
//! snake-tests --test system crawl::` runs one file's). `src/lib.rs` says what each shows.

mod bus_faults;
mod crawl;
mod faults;
mod goldens;
mod postures;
mod reconfiguration;
mod roll;
mod sessions;
mod signed;
mod steering;
