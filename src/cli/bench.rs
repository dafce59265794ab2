//! `curvbake bench`.

use crate::Result;

#[derive(clap::Args, Debug)]
pub struct BenchArgs {}

pub fn run(_args: BenchArgs) -> Result<()> {
    Err(crate::Error::new("`bench` is not implemented yet"))
}
