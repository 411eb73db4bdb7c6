//! `--threads N` of `plan`, `check`, `certify`, `verify`, `falsify` and `report`: the threads a
//! command's parallel work runs on (default: all cores, rayon's global pool).
//! No output depends on the count: parallel results are collected in input
//! order (tests/threads.rs compares the bytes for 1, 2 and 4 threads).

use anyhow::Context;

/// The `--threads` flag, flattened into a command's arguments.
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct Threads {
    /// Threads (default: all cores); the output is the same for every count.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub threads: Option<u64>,
}

impl Threads {
    /// Runs `work` on the asked number of threads (on the global pool when
    /// none is asked).
    pub fn run<T: Send>(
        self,
        work: impl FnOnce() -> anyhow::Result<T> + Send,
    ) -> anyhow::Result<T> {
        match self.threads {
            None => work(),
            Some(n) => rayon::ThreadPoolBuilder::new()
                .num_threads(n as usize)
                .build()
                .context("starting the threads")?
                .install(work),
        }
    }
}
