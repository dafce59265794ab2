//! `curvbake shader`.

use crate::Result;

#[derive(clap::Args, Debug)]
pub struct ShaderArgs {}

pub fn run(_args: ShaderArgs) -> Result<()> {
    Err(crate::Error::new("`shader` is not implemented yet"))
}
