//! `curvbake inspect`.

use crate::Result;

#[derive(clap::Args, Debug)]
pub struct InspectArgs {}

pub fn run(_args: InspectArgs) -> Result<()> {
    Err(crate::Error::new("`inspect` is not implemented yet"))
}
