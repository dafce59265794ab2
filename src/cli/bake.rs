//! `curvbake bake`.

use crate::Result;

#[derive(clap::Args, Debug)]
pub struct BakeArgs {}

pub fn run(_args: BakeArgs) -> Result<()> {
    Err(crate::Error::new("`bake` is not implemented yet"))
}
